"""A fast start: importing mdhcal, its command line, --help and --version load no heavy library.

Facts about ``sys.modules`` in a fresh interpreter, not timings
(scripts/bench_startup.py times them).
"""

from __future__ import annotations

import os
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


# Imports each module in a child forked from an interpreter that holds the third-party libraries (numpy,
# Pinocchio, ...) but no mdhcal module: a fresh mdhcal for each, without paying numpy's and Pinocchio's
# start-up once per module. Prints each module's error, or nothing.
_IMPORT_EACH_FIRST = """
import importlib, os, sys, traceback
import lxml.etree, numpy, pinocchio, yaml
assert not [m for m in sys.modules if m.split('.')[0] == 'mdhcal'], 'the parent must hold no mdhcal module'
children = []
for name in sys.argv[1:]:  # all at once: the imports overlap on the cores (each child's error < a pipe's buffer)
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(read)
        try:
            importlib.import_module(name)
        except BaseException:
            os.write(write, traceback.format_exc()[-300:].encode())
        os._exit(0)
    os.close(write)
    children.append((name, pid, read))
for name, pid, read in children:
    with os.fdopen(read, 'rb') as pipe:
        err = pipe.read().decode()
    status = os.waitpid(pid, 0)[1]
    if err or status:
        print(f'{name}: status {status}: {err}')
"""


@pytest.mark.skipif(not hasattr(os, "fork"), reason="the probe forks a fresh mdhcal per module")
def test_each_command_imports_first_in_a_fresh_interpreter() -> None:
    """With the names lazy, nothing imports a stage before a command's run does: a module imported first
    must not meet a cycle (mdhcal.resources <-> mdhcal.model did, for 'mdhcal example')."""
    from mdhcal.cli.flags import COMMANDS, module_name

    firsts = [f"mdhcal.cli.{module_name(c)}" for c in COMMANDS] + ["mdhcal.resources", "mdhcal.workflow.example"]
    env = child_env() | {"OPENBLAS_NUM_THREADS": "1"}  # no BLAS thread in the parent that forks
    done = subprocess.run(
        [sys.executable, "-c", _IMPORT_EACH_FIRST, *firsts], capture_output=True, text=True, timeout=120, env=env
    )
    assert done.returncode == 0 and done.stderr == "", done.stderr
    assert done.stdout == "", done.stdout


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
