"""Test harness: the package's modules and their imports, read from the source with :mod:`ast`.

Top-level and function-level imports alike, so a lazy import cannot hide a
backward arrow. Every reader takes the package folder, so the layout tests can
run it on a synthetic tree (:func:`make_tree`) and show what it catches.
"""

from __future__ import annotations

import ast
import functools
from dataclasses import dataclass
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "mdhcal"
ROOT = PACKAGE.parents[1]


def module_name(path: Path, package: Path = PACKAGE) -> str:
    parts = path.relative_to(package.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def package_of(path: Path, package: Path = PACKAGE) -> str:
    name = module_name(path, package)
    return name if path.name == "__init__.py" else name.rsplit(".", 1)[0]


@dataclass(frozen=True)
class Import:
    """One import statement's module (absolute dotted name) and the names it takes (empty for ``import x``)."""

    line: int
    module: str
    names: tuple[str, ...]


@functools.cache
def parsed(path: Path) -> ast.Module:
    """The syntax tree of a source file (read once per test session)."""
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


@functools.cache
def imports_of(path: Path, package: Path = PACKAGE) -> tuple[Import, ...]:
    """Every import of ``path``, top-level and function-level alike, relative ones resolved (read once)."""
    tree = parsed(path)
    found: list[Import] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            target = node.module or ""
            if node.level:
                base = package_of(path, package).split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            found.append(Import(node.lineno, target, tuple(a.name for a in node.names)))
        elif isinstance(node, ast.Import):
            found += [Import(node.lineno, a.name, ()) for a in node.names]
    return tuple(found)


def internal(dotted: str) -> bool:
    return dotted == "mdhcal" or dotted.startswith("mdhcal.")


def targets(found: Import, package: Path = PACKAGE) -> set[str]:
    """The mdhcal modules (or packages) one import loads: its module, and the names that are modules."""
    if not internal(found.module):
        return set()
    # `from . import x` may name a submodule: count it as one when it is a file or a folder
    return {found.module} | {f"{found.module}.{n}" for n in found.names if _exists(f"{found.module}.{n}", package)}


def internal_imports(path: Path, package: Path = PACKAGE) -> set[str]:
    """The mdhcal modules (or packages) that ``path`` imports, as absolute dotted names."""
    found = set().union(*(targets(i, package) for i in imports_of(path, package)))
    found.discard(module_name(path, package))
    return found


def _exists(dotted: str, package: Path = PACKAGE) -> bool:
    relative = Path(*dotted.split(".")[1:])
    return (package / relative).with_suffix(".py").is_file() or (package / relative / "__init__.py").is_file()


def stage_key(dotted: str) -> str:
    parts = dotted.split(".")
    key = parts[1] if len(parts) > 1 else ""
    return "cli" if key == "__main__" else key


def modules_under(package: Path) -> list[Path]:
    return sorted(package.rglob("*.py"))


def listed(found: list[str]) -> str:
    return "\n  " + "\n  ".join(found)


def make_tree(root: Path, files: dict[str, str], name: str = "mdhcal") -> Path:
    """A package ``name`` under ``root`` holding ``files`` (path: source); every folder gets an ``__init__.py``."""
    package = root / name
    for relative, text in {"__init__.py": "", **files}.items():
        path = package / relative
        for folder in reversed(path.relative_to(package).parents):
            (package / folder).mkdir(parents=True, exist_ok=True)
            (package / folder / "__init__.py").touch()
        path.write_text(text, encoding="utf-8")
    return package


def _modules_in(found: list[str]) -> list[str]:
    return sorted(f.split(":")[0] for f in found)


def modules_in(found: list[str]) -> list[str]:
    """The module names of ``"module:line ..."`` findings, sorted."""
    return sorted(f.split(":")[0] for f in found)
