"""The package layout is its data flow: every import points to an earlier stage, and no two modules import each other.

The imports are read from the source with :mod:`ast` (top-level and
function-level ones alike), so a lazy import cannot hide a backward arrow.
"""

from __future__ import annotations

import ast
import itertools
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "mdhcal"

# The stages in data-flow order; a module may import from its own stage and the ones before it.
STAGES = (
    ("_version", "exceptions", "units", "_arrays", "_text", "_yaml", "_runs", "_atomic"),
    ("model", "resources"),
    ("measurements",),
    ("identification",),
    ("calibration",),
    ("analysis",),
    ("simulation",),
    ("report",),
    ("cli", "__main__"),
)
RANK = {name: rank for rank, names in enumerate(STAGES) for name in names}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def package_of(path: Path) -> str:
    name = module_name(path)
    return name if path.name == "__init__.py" else name.rsplit(".", 1)[0]


def internal_imports(path: Path) -> set[str]:
    """The mdhcal modules (or packages) that ``path`` imports, as absolute dotted names."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package_of(path).split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target == "mdhcal" or target.startswith("mdhcal."):
                # `from . import x` may name a submodule: count it as one when it is a file or a folder
                for alias in node.names:
                    candidate = f"{target}.{alias.name}"
                    if _exists(candidate):
                        found.add(candidate)
                found.add(target)
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name == "mdhcal" or a.name.startswith("mdhcal.")}
    found.discard(module_name(path))
    return found


def _exists(dotted: str) -> bool:
    relative = Path(*dotted.split(".")[1:])
    return (PACKAGE / relative).with_suffix(".py").is_file() or (PACKAGE / relative / "__init__.py").is_file()


def stage_of(dotted: str) -> int | None:
    """The stage rank of an mdhcal module; None for the package itself (its ``__init__`` re-exports)."""
    parts = dotted.split(".")
    return None if len(parts) == 1 else RANK[parts[1]]


MODULES = sorted(PACKAGE.rglob("*.py"))


def test_every_module_belongs_to_a_stage() -> None:
    names = {module_name(p).split(".")[1] for p in MODULES if module_name(p) != "mdhcal"}
    assert names <= set(RANK), f"modules outside the stage list: {sorted(names - set(RANK))}"


@pytest.mark.parametrize("path", [p for p in MODULES if module_name(p) != "mdhcal"], ids=module_name)
def test_imports_point_to_earlier_stages(path: Path) -> None:
    here = stage_of(module_name(path))
    backward = sorted(
        target
        for target in internal_imports(path)
        if stage_of(target) is None or stage_of(target) > here  # the top-level package counts as the last stage
    )
    assert not backward, f"{module_name(path)} (stage {here}) imports later stages: {backward}"


def test_no_two_modules_import_each_other() -> None:
    graph = {module_name(p): internal_imports(p) for p in MODULES}
    mutual = [(a, b) for a, b in itertools.combinations(sorted(graph), 2) if b in graph[a] and a in graph[b]]
    # A package's __init__ re-exporting its own module, which imports a sibling through the
    # package, is the one legitimate pair; anything else is a cycle.
    mutual = [(a, b) for a, b in mutual if not (b.startswith(a + ".") or a.startswith(b + "."))]
    assert not mutual, f"modules that import each other: {mutual}"


def test_no_import_cycles() -> None:
    graph = {module_name(p): {t for t in internal_imports(p) if t in _names()} for p in MODULES}
    # packages import their own modules; a module importing its own package is allowed as long as
    # that package's __init__ does not import it back (checked by the mutual-import test)
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if nxt.startswith(node + ".") or node.startswith(nxt + "."):
                continue  # package <-> own submodule
            if state.get(nxt) == 1:
                cycle = stack[stack.index(nxt) :] + [nxt]
                raise AssertionError(f"import cycle: {' -> '.join(cycle)}")
            if nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for name in sorted(graph):
        if name not in state:
            visit(name)


def _names() -> set[str]:
    return {module_name(p) for p in MODULES}


def test_package_init_imports_in_stage_order_without_noqa() -> None:
    source = (PACKAGE / "__init__.py").read_text(encoding="utf-8")
    assert "noqa: E402" not in source
    ranks = [stage_of(t) for t in _ordered_imports(PACKAGE / "__init__.py")]
    assert ranks == sorted(ranks), f"__init__ imports stages out of order: {ranks}"


def _ordered_imports(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = []
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module:
            out.append(f"mdhcal.{node.module}")
    return out


def test_curated_public_names() -> None:
    import mdhcal

    assert 20 <= len(mdhcal.__all__) <= 32
    missing = [name for name in mdhcal.__all__ if not hasattr(mdhcal, name)]
    assert not missing
    # no module shares its name with a function it exports (``import mdhcal.identify`` once gave a function)
    for path in MODULES:
        stem = path.stem
        tree = ast.parse(path.read_text(encoding="utf-8"))
        functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
        assert stem not in functions, f"{module_name(path)} defines a function of its own name"


def test_library_errors_do_not_name_cli_flags_or_commands() -> None:
    """Only cli/ knows flags ('--frame') and commands ('mdhcal identify'); the library names data."""
    import re

    flag = re.compile(r"""["'][^"']*(?<![\w-])--[a-z][a-z-]+[^"']*["']""")
    command = re.compile(
        r"""["'][^"']*\bmdhcal (demo|simulate|identify|validate|update|compensate|sensitivity|plan-poses|view)\b"""
    )
    offenders = []
    for path in MODULES:
        if module_name(path).startswith("mdhcal.cli") or module_name(path) == "mdhcal.__main__":
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.Raise) and node.exc is not None:
                text = ast.get_source_segment(path.read_text(encoding="utf-8"), node.exc) or ""
                if flag.search(text) or command.search(text):
                    offenders.append(f"{module_name(path)}:{node.lineno}")
    assert not offenders, f"library errors that name CLI flags or commands: {offenders}"
