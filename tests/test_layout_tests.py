"""The tests' own layout: shared code in tests/helpers.py or a named harness, files named for what they test.

A harness (``tiago.py``, ``chromium.py``, ``source_tree.py``,
``report/scene_data.py``, ``measurements/csv_cases.py``) holds data or a tool
several test modules share; a test module (``test_*.py``) imports helpers and
harnesses, never another test module or a conftest.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

from .source_tree import ROOT, listed, make_tree, parsed


def imports_of_test_modules(tests: Path) -> list[str]:
    """Imports, in any file under ``tests``, of a test module (``test_*.py``) or of a ``conftest``."""
    found = []
    for path in sorted(tests.rglob("*.py")):
        package = path.relative_to(tests.parent).parts[:-1]
        for node in ast.walk(parsed(path)):
            if isinstance(node, ast.ImportFrom):
                base = list(package[: len(package) - node.level + 1]) if node.level else []
                module = base + (node.module.split(".") if node.module else [])
                candidates = [module, *(module + [a.name] for a in node.names)]
            elif isinstance(node, ast.Import):
                candidates = [a.name.split(".") for a in node.names]
            else:
                continue
            for parts in candidates:
                is_file = parts[:1] == [tests.name] and tests.parent.joinpath(*parts).with_suffix(".py").is_file()
                if is_file and (parts[-1].startswith("test_") or parts[-1] == "conftest"):
                    found.append(f"{path.relative_to(tests.parent)}:{node.lineno} imports {'.'.join(parts)}")
    return found


def test_no_test_module_imports_another() -> None:
    """Shared code lives in tests/helpers.py or a named harness (tiago.py, chromium.py, report/scene_data.py)."""
    found = imports_of_test_modules(ROOT / "tests")
    assert not found, f"files under tests/ that import a test module or a conftest:{listed(found)}"


def cli_runners(tests: Path) -> list[str]:
    """Files under ``tests`` other than helpers.py that capture stdout or stderr themselves (a runner of their own)."""
    found = []
    for path in sorted(tests.rglob("*.py")):
        if path == tests / "helpers.py":
            continue
        for node in ast.walk(parsed(path)):
            name = getattr(node, "func", None)
            if isinstance(node, ast.Call) and getattr(name, "attr", getattr(name, "id", None)) in _REDIRECTS:
                found.append(f"{path.relative_to(tests.parent)}:{node.lineno}")
    return found


_REDIRECTS = {"redirect_stdout", "redirect_stderr"}


def test_one_cli_runner() -> None:
    """The command line runs in a test through tests/helpers.run (exit code, stdout, stderr), pytest's capsys or a
    subprocess; a second runner drifts from the first."""
    found = cli_runners(ROOT / "tests")
    assert not found, f"runners outside tests/helpers.py:{listed(found)}"


def test_test_files_are_named_for_what_they_test_not_for_a_round() -> None:
    """tests/faults/ is organised by class of fault (outputs, options, meshes, ...), not by review round."""
    rounds = [str(p.relative_to(ROOT)) for p in (ROOT / "tests").rglob("*.py") if re.search(r"round_?\d", p.stem)]
    assert not rounds, f"test files named after a development round: {rounds}"


def test_test_module_import_check_flags(tmp_path: Path) -> None:
    tests = make_tree(
        tmp_path,
        {
            "helpers.py": "def run(): ...",
            "conftest.py": "",
            "cli/test_a.py": "from .test_b import run\nfrom ..helpers import run",
            "cli/test_b.py": "from .. import helpers",
            "test_c.py": "from tests.cli.test_b import run\nfrom tests import helpers",
            "report/scene_data.py": "from . import test_scene\nfrom ..conftest import rng",
            "report/test_scene.py": "",
        },
        name="tests",
    )
    found = [f.split()[0] for f in imports_of_test_modules(tests)]
    assert found == ["tests/cli/test_a.py:1", "tests/report/scene_data.py:1", "tests/report/scene_data.py:2"] + [
        "tests/test_c.py:1"
    ], found


def test_cli_runner_check_flags(tmp_path: Path) -> None:
    tests = make_tree(
        tmp_path,
        {
            "helpers.py": "import contextlib\nwith contextlib.redirect_stdout(out): main()",
            "cli/test_a.py": "from contextlib import redirect_stderr\nwith redirect_stderr(err): main()",
            "cli/test_b.py": "CODE = 'with contextlib.redirect_stdout(io.StringIO()): main()'",
        },
        name="tests",
    )
    assert cli_runners(tests) == ["tests/cli/test_a.py:2"]
