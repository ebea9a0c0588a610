"""A fast start: importing mdhcal, its command line, --help and --version load no heavy library.

Facts about ``sys.modules`` in a fresh interpreter, not timings
(scripts/bench_startup.py times them).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from .helpers import HEAVY, modules_loaded

# Cheaper, and still not needed before a command runs.
DEFERRED = ("scipy.linalg", "scipy.optimize", "scipy.spatial", "scipy.special", "importlib.metadata")


def test_importing_the_package_and_its_command_line_loads_no_heavy_library() -> None:
    assert modules_loaded("import mdhcal, mdhcal.cli", *HEAVY, *DEFERRED) == []


@pytest.mark.parametrize("argv", [["--help"], ["--version"], ["identify", "--help"]])
def test_help_and_version_load_no_heavy_library(argv: list[str]) -> None:
    code = (
        "import contextlib, io\nfrom mdhcal.cli import main\n"
        f"with contextlib.redirect_stdout(io.StringIO()):\n    assert main({argv!r}) == 0"
    )
    assert modules_loaded(code, *HEAVY, *DEFERRED) == []


def test_identify_without_report_loads_no_heavy_library(tmp_path: Path) -> None:
    from mdhcal.cli import main

    assert main(["-q", "simulate", "--poses", "15", "--seed", "2", "-o", str(tmp_path / "data.csv")]) == 0
    code = (
        "import contextlib, io\nfrom mdhcal.cli import main\nwith contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert main(['-q', 'identify', '--data', 'data.csv', '--out', 'out', '--no-report']) == 0"
    )
    assert modules_loaded(code, *HEAVY, cwd=tmp_path) == []
    assert (tmp_path / "out" / "corrected.urdf").is_file()
