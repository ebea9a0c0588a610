"""A fast start: importing mdhcal, its command line, --help and --version load no heavy library.

Facts about ``sys.modules`` in a fresh interpreter, not timings
(scripts/bench_startup.py times them).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from .helpers import HEAVY, child_env, modules_loaded

# Cheaper, and still not needed before a command runs.
DEFERRED = ("scipy.linalg", "scipy.optimize", "scipy.spatial", "scipy.special", "importlib.metadata")


def test_importing_the_package_and_its_command_line_loads_no_heavy_library() -> None:
    assert modules_loaded("import mdhcal, mdhcal.cli", *HEAVY, *DEFERRED) == []


@pytest.mark.parametrize("flag", ["--help", "--version"])
def test_python_m_mdhcal_help_and_version_import_neither_numpy_nor_pinocchio(flag: str) -> None:
    """``python -m mdhcal --help`` as a user runs it; ``-X importtime`` lists every module it imports (issue 24)."""
    command = [sys.executable, "-X", "importtime", "-m", "mdhcal", flag]
    done = subprocess.run(command, capture_output=True, text=True, timeout=60, env=child_env())
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("usage: mdhcal" if flag == "--help" else "mdhcal ")
    imported = {line.rsplit("|", 1)[-1].strip() for line in done.stderr.splitlines() if line.startswith("import time:")}
    assert {"mdhcal.cli", "argparse"} <= imported  # the probe sees the command line's own imports
    assert sorted(m for m in imported if m.split(".")[0] in ("numpy", "pinocchio", "scipy", "yaml")) == []
    stages = {m.split(".")[1] for m in imported if m.startswith("mdhcal.")}
    assert stages == {"_version", "_lazy", "cli", "exceptions"}  # no stage of the library (_lazy: the lazy names)


def test_a_command_imports_its_own_job_only(tmp_path: Path) -> None:
    """``mdhcal simulate`` loads the simulation job, not identify's, update's, the report's or the planner's."""
    code = (
        "import contextlib, io\nfrom mdhcal.cli import main\nwith contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert main(['-q', 'simulate', '--poses', '3', '-o', 'data.csv']) == 0"
    )
    jobs = ("mdhcal.workflow.simulating", "mdhcal.workflow.calibrating", "mdhcal.workflow.update_run")
    others = ("mdhcal.workflow.planning", "mdhcal.workflow.viewing", "mdhcal.report", "mdhcal.cli.identify")
    assert modules_loaded(code, *jobs, *others, cwd=tmp_path) == ["mdhcal.workflow.simulating"]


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
    # no scipy at all: on clean data a bound decides every pose's outlier tail (mdhcal.identification._tails);
    # the stages import their names on first use: none of the Cartesian compensation, the update or the choice
    unused = ("mdhcal.calibration.cartesian", "mdhcal.calibration.update", "mdhcal.identification._linearised_folds")
    assert modules_loaded(code, *HEAVY, "scipy", *unused, cwd=tmp_path) == []
    assert (tmp_path / "out" / "corrected.urdf").is_file()


def test_each_command_imports_first_in_a_fresh_interpreter() -> None:
    """With the names lazy, nothing imports a stage before a command's run does: a module imported first
    must not meet a cycle (mdhcal.resources <-> mdhcal.model did, for 'mdhcal example')."""
    from mdhcal.cli.flags import COMMANDS, module_name

    firsts = [f"mdhcal.cli.{module_name(c)}" for c in COMMANDS] + ["mdhcal.resources", "mdhcal.workflow.example"]
    runs = [  # at once: each a fresh interpreter, their start-up times overlapped
        (name, subprocess.Popen([sys.executable, "-c", f"import {name}"], stderr=subprocess.PIPE, env=child_env()))
        for name in firsts
    ]
    failed = {name: run.communicate(timeout=120)[1].decode()[-300:] for name, run in runs}
    assert {name: err for name, err in failed.items() if err or dict(runs)[name].returncode} == {}


@pytest.mark.parametrize("given", [{}, {"OMP_NUM_THREADS": "2"}])
def test_a_command_runs_with_one_blas_thread_unless_the_user_set_a_count(given: dict[str, str]) -> None:
    """OpenBLAS's threads spin on matrices of tens of columns: the command line asks for one, before numpy loads."""
    code = (
        "import contextlib, io, os\nfrom mdhcal.cli import main\nwith contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert main(['--version']) == 0\nprint(os.environ.get('OPENBLAS_NUM_THREADS'))"
    )
    names = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
    env = {k: v for k, v in child_env().items() if k not in names} | given
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == (["None"] if given else ["1"])
