"""The boundaries between stages: cli/ on top, private modules, curated exports, Pinocchio in model/ only.

A stage is a top-level name of the package: a subpackage (model/, calibration/,
cli/, ...) or a module (simulation.py, units.py, ...); ``__main__`` belongs to
cli, the package's ``__init__`` is a stage of its own. The package's own private
modules (mdhcal/_yaml.py, ...) are the base every stage may use. Each rule lists
its violations, and a synthetic tree shows that it catches them.
"""

from __future__ import annotations

import ast
import importlib
import re
from pathlib import Path

import pytest

from .source_tree import (
    PACKAGE,
    ROOT,
    Import,
    imports_of,
    internal,
    listed,
    make_tree,
    module_name,
    modules_in,
    modules_under,
    parsed,
    stage_key,
    targets,
)

PINOCCHIO = {"pinocchio", "pin"}
UNTIL_THE_MOVE = pytest.mark.xfail(strict=True, reason="until the library move lands")


def cli_imports(package: Path = PACKAGE) -> list[str]:
    """Modules outside cli/ that import mdhcal.cli (or anything in it)."""
    found = []
    for path in modules_under(package):
        here = module_name(path, package)
        if stage_key(here) == "cli":
            continue
        for imp in imports_of(path, package):
            if any(stage_key(t) == "cli" for t in targets(imp, package) if t != "mdhcal"):
                found.append(f"{here}:{imp.line} imports {imp.module} {', '.join(imp.names)}".rstrip())
    return found


_PRIVATE_CLI = re.compile(r"mdhcal\.cli\._\w+(\.\w+)*")
_PRIVATE_CLI_IN_CODE = re.compile(r"^\s*(from|import)\s+(mdhcal\.cli\._\w+)", re.M)  # code run in a child


def private_cli_imports(files: list[Path], root: Path = ROOT) -> list[str]:
    """Imports of ``mdhcal.cli._*`` in ``files`` (tests, scripts), and dotted strings naming it (monkeypatch)."""
    found = []
    for path in files:
        lines: list[tuple[int, str]] = []
        for node in ast.walk(parsed(path)):
            if isinstance(node, ast.ImportFrom) and not node.level and node.module:
                names = [node.module, *(f"{node.module}.{a.name}" for a in node.names)]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.Constant) and isinstance(node.value, str):
                names = [node.value, *(m.group(2) for m in _PRIVATE_CLI_IN_CODE.finditer(node.value))]
            else:
                continue
            hits = sorted({n for n in names if _PRIVATE_CLI.fullmatch(n)})
            if hits:
                lines.append((node.lineno, hits[0]))
        found += [f"{path.relative_to(root)}:{line} {name}" for line, name in sorted(lines)]
    return found


def private_module_imports(package: Path = PACKAGE) -> list[str]:
    """Imports of a private module (a ``_name`` below a stage) from another stage."""
    found = []
    for path in modules_under(package):
        here = module_name(path, package)
        for imp in imports_of(path, package):
            for target in sorted(targets(imp, package)):
                parts = target.split(".")
                private = any(p.startswith("_") for p in parts[2:])
                if private and stage_key(target) != stage_key(here):
                    found.append(f"{here}:{imp.line} imports {target}")
    return found


def public_names(init: Path) -> set[str]:
    """The names of a package's ``__all__``, read from its source (a literal list, ``+=`` allowed)."""
    names: set[str] = set()
    for node in ast.parse(init.read_text(encoding="utf-8")).body:
        if isinstance(node, (ast.Assign, ast.AnnAssign, ast.AugAssign)) and node.value is not None:
            assigned = node.targets if isinstance(node, ast.Assign) else [node.target]
            if any(isinstance(t, ast.Name) and t.id == "__all__" for t in assigned):
                names |= set(ast.literal_eval(node.value))
    return names


def _cross_stage_imports(package: Path) -> list[tuple[str, str, Import]]:
    """(where, stage, import) for every import from another stage (``from mdhcal import`` is test_layout's)."""
    found = []
    for path in modules_under(package):
        here = module_name(path, package)
        for imp in imports_of(path, package):
            stage = stage_key(imp.module)
            if internal(imp.module) and stage not in ("", stage_key(here)):
                found.append((f"{here}:{imp.line}", stage, imp))
    return found


def names_outside_all(package: Path = PACKAGE) -> list[str]:
    """Names another stage takes that are not its exports.

    From a subpackage stage the exports are its package's ``__all__``, read from the source (a lazy
    package keeps its ``__all__`` and answers with ``__getattr__``); from a module stage
    (simulation.py, units.py, ...) every name without a leading underscore. The import may name
    one of the stage's modules (``from ..calibration.files import X``) when X is an export.
    """
    exports = {p.parent.name: public_names(p) for p in package.glob("*/__init__.py")}
    found = []
    for where, stage, imp in _cross_stage_imports(package):
        for name in imp.names:
            if stage in exports and name not in exports[stage]:
                found.append(f"{where} imports {name} from {imp.module}, not in mdhcal.{stage}.__all__")
            elif stage not in exports and name.startswith("_") and not name.startswith("__"):
                found.append(f"{where} imports the private {imp.module}.{name}")
    return found


def pinocchio_imports(package: Path = PACKAGE) -> list[str]:
    """Imports of Pinocchio outside model/ (``import pinocchio as pin``, ``from pinocchio import``, import_module)."""
    found = []
    for path in modules_under(package):
        here = module_name(path, package)
        if stage_key(here) == "model":
            continue
        for node in ast.walk(parsed(path)):
            if isinstance(node, ast.Import):
                roots = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                roots = [node.module or ""]
            elif isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", None)) in {
                "import_module",
                "__import__",
            }:
                roots = [a.value for a in node.args[:1] if isinstance(a, ast.Constant) and isinstance(a.value, str)]
            else:
                continue
            if PINOCCHIO & {r.split(".")[0] for r in roots}:
                found.append(f"{here}:{node.lineno}")
    return found


def test_nothing_outside_cli_imports_cli() -> None:
    found = cli_imports()
    assert not found, f"modules outside cli/ that import mdhcal.cli:{listed(found)}"


@UNTIL_THE_MOVE
def test_tests_and_scripts_do_not_import_private_cli_modules() -> None:
    """Tests and scripts reach the command line through mdhcal.cli.main and the console script only."""
    files = sorted((ROOT / "tests").rglob("*.py")) + sorted((ROOT / "scripts").rglob("*.py"))
    found = private_cli_imports([f for f in files if f != Path(__file__)])  # this file's cases are strings
    assert not found, f"tests and scripts that import mdhcal.cli._*:{listed(found)}"


def test_no_private_module_is_imported_from_another_stage() -> None:
    found = private_module_imports()
    assert not found, f"private modules imported from another stage:{listed(found)}"


def test_other_stages_use_only_a_stages_curated_exports() -> None:
    found = names_outside_all()
    assert not found, f"names imported from another stage outside its __all__ ({len(found)}):{listed(found)}"


@pytest.mark.parametrize("init", sorted(PACKAGE.glob("*/__init__.py")), ids=lambda p: p.parent.name)
def test_every_name_of_a_stages_all_is_there(init: Path) -> None:
    """A stage's ``__all__`` (read from its source) names only what its package gives (lazily for report)."""
    package = importlib.import_module(module_name(init))
    missing = sorted(name for name in public_names(init) if not hasattr(package, name))
    assert not missing, f"{package.__name__}.__all__ names that the package does not give: {missing}"


def test_pinocchio_is_imported_only_in_model() -> None:
    found = pinocchio_imports()
    assert not found, f"Pinocchio imported outside model/:{listed(found)}"


# --- each checker catches what it is for: synthetic package trees ---------------------------------------------------


def test_cli_import_check_flags(tmp_path: Path) -> None:
    package = make_tree(
        tmp_path,
        {
            "cli/__init__.py": "def main(): ...",
            "cli/identify.py": "from ..workflow.jobs import calibrate\nfrom . import main",
            "workflow/jobs.py": "def calibrate():\n    from ..cli import main",
            "calibration/files.py": "import mdhcal.cli.identify",
            "model/robot.py": "from .. import cli",
            "__main__.py": "from .cli import main",
        },
    )
    assert modules_in(cli_imports(package)) == [
        "mdhcal.calibration.files",
        "mdhcal.model.robot",
        "mdhcal.workflow.jobs",
    ]


def test_private_cli_check_flags(tmp_path: Path) -> None:
    test = tmp_path / "tests" / "test_x.py"
    test.parent.mkdir()
    test.write_text(
        "from mdhcal.cli._model import Model\n"
        "import mdhcal.cli._files\n"
        "from mdhcal.cli import _print\n"
        "monkeypatch.setattr('mdhcal.cli._trust.check', f)\n"
        "CHILD = '''\nimport mdhcal.cli._identification as identification\n'''\n"
        "from mdhcal.cli import main, build_parser\n"
        "subprocess.run(['mdhcal', 'identify', '--help'])\n"
        "'''see mdhcal.cli._model in the docs'''\n",
        encoding="utf-8",
    )
    found = private_cli_imports([test], root=tmp_path)
    assert [f.split()[0] for f in found] == [f"tests/test_x.py:{k}" for k in (1, 2, 3, 4, 5)], found


def test_private_module_check_flags(tmp_path: Path) -> None:
    package = make_tree(
        tmp_path,
        {
            "_yaml.py": "",
            "calibration/_file_format.py": "X = 1",
            "calibration/files.py": "from ._file_format import X\nfrom .._yaml import load",
            "analysis/planning.py": "from ..calibration._file_format import X",
            "report/scene.py": "from ..calibration import _file_format",
            "cli/_scene.py": "",
            "__main__.py": "from .cli import _scene",
        },
    )
    assert modules_in(private_module_imports(package)) == ["mdhcal.analysis.planning", "mdhcal.report.scene"]


def test_curated_exports_check_flags(tmp_path: Path) -> None:
    package = make_tree(
        tmp_path,
        {
            "simulation.py": "_noise = 1\nsimulate = 2",
            "calibration/__init__.py": "from .files import Calibration, load_it\n__all__ = ['Calibration']",
            "calibration/files.py": "Calibration = load_it = None",
            "calibration/update.py": "from .files import load_it",
            "report/html.py": "from ..calibration import Calibration, load_it\n"
            "from ..simulation import _noise, simulate",
            "cli/validate.py": "from ..calibration.files import Calibration, load_it\nimport mdhcal.calibration.files",
        },
    )
    outside = names_outside_all(package)  # an export through the module (Calibration) is fine
    assert [f.split(" imports ")[1].split()[0] for f in outside] == ["load_it", "load_it", "the"], outside
    assert modules_in(outside) == ["mdhcal.cli.validate", "mdhcal.report.html", "mdhcal.report.html"]
    assert "mdhcal.simulation._noise" in outside[2]


def test_pinocchio_check_flags(tmp_path: Path) -> None:
    package = make_tree(
        tmp_path,
        {
            "model/robot.py": "import pinocchio as pin",
            "model/visuals.py": "def f():\n    from pinocchio import SE3",
            "identification/problem.py": "import pinocchio as pin",
            "analysis/working.py": "def f():\n    from pinocchio.utils import zero",
            "report/scene.py": "import importlib\npin = importlib.import_module('pinocchio')",
            "calibration/files.py": "import pinocchio_like\nimport numpy as pin",
        },
    )
    found = modules_in(pinocchio_imports(package))
    assert found == ["mdhcal.analysis.working", "mdhcal.identification.problem", "mdhcal.report.scene"]
