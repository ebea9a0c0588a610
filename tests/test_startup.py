"""A fast start: importing mdhcal, its command line, --help and --version load no heavy library.

Facts about ``sys.modules`` in a fresh interpreter, not timings
(scripts/bench_startup.py times them).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

# Heavy to import, and needed only by some commands: imported inside the functions that use them.
HEAVY = ("yourdfpy", "trimesh", "matplotlib", "meshcat", "scipy.stats")
# Cheaper, and still not needed before a command runs.
DEFERRED = ("scipy.linalg", "scipy.optimize", "scipy.spatial", "scipy.special", "importlib.metadata")


def _loaded(code: str, *names: str, cwd: Path | None = None) -> list[str]:
    """The ``names`` that are in ``sys.modules`` after running ``code`` in a fresh interpreter."""
    probe = f"{code}\nimport sys\nprint(' '.join(m for m in {names!r} if m in sys.modules))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=cwd, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout.split()


def test_importing_the_package_and_its_command_line_loads_no_heavy_library() -> None:
    assert _loaded("import mdhcal, mdhcal.cli", *HEAVY, *DEFERRED) == []


@pytest.mark.parametrize("argv", [["--help"], ["--version"], ["identify", "--help"]])
def test_help_and_version_load_no_heavy_library(argv: list[str]) -> None:
    code = (
        "import contextlib, io\nfrom mdhcal.cli import main\n"
        f"with contextlib.redirect_stdout(io.StringIO()):\n    assert main({argv!r}) == 0"
    )
    assert _loaded(code, *HEAVY, *DEFERRED) == []


def test_identify_without_report_loads_no_heavy_library(tmp_path: Path) -> None:
    from mdhcal.cli import main

    assert main(["-q", "simulate", "--poses", "15", "--seed", "2", "-o", str(tmp_path / "data.csv")]) == 0
    code = (
        "import contextlib, io\nfrom mdhcal.cli import main\nwith contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert main(['-q', 'identify', '--data', 'data.csv', '--out', 'out', '--no-report']) == 0"
    )
    assert _loaded(code, *HEAVY, cwd=tmp_path) == []
    assert (tmp_path / "out" / "corrected.urdf").is_file()
