"""Shared test helpers: repository paths, the command line in a test, example-robot-data URDFs, random tables.

Fixtures live in ``conftest.py`` (which may call these); tests import helpers
from here, never from ``conftest``.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from dataclasses import fields, is_dataclass, replace
from importlib.metadata import distribution
from pathlib import Path

import numpy as np
import pytest

import mdhcal
from mdhcal import MdhTable
from mdhcal.cli import main
from mdhcal.measurements import MeasurementSet
from mdhcal.model.robot import MdhRobot

ROOT = Path(__file__).resolve().parents[1]
# Heavy to import, and needed only by some commands: imported inside the functions that use them.
HEAVY = ("yourdfpy", "trimesh", "matplotlib", "meshcat", "scipy.stats")


# --- the command line in a test: exit code, one error line, the state of an output folder -------------------------


def run(*argv: object) -> tuple[int, str, str]:
    """main(argv) with stdout and stderr captured: (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


def one_error_line(err: str, *fragments: str) -> str:
    """The one ``mdhcal: error:`` line of ``err``, short, no internal error, holding every fragment."""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith("mdhcal: error: ") and "internal error" not in line and "Traceback" not in err, err
    assert len(line) < 400, f"{len(line)} characters"
    for fragment in fragments:
        assert fragment in line, (fragment, line)
    return line


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` with its bytes ({} when there is no folder)."""
    if not folder.exists():
        return {}
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def manifest_names(path: Path) -> list[str]:
    """The file names a set's manifest.yaml lists (read with a regular expression of its own, not mdhcal's reader)."""
    return re.findall(r"^  (\S+): [0-9a-f]{64}$", path.read_text(encoding="utf-8"), re.M)


def child_env() -> dict[str, str]:
    """The environment of a child interpreter that imports the mdhcal under test (whatever its working folder)."""
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(mdhcal.__file__).parents[1]), *sys.path])}


def modules_loaded(code: str, *names: str, cwd: Path | None = None) -> list[str]:
    """The ``names`` that are in ``sys.modules`` after running ``code`` in a fresh interpreter."""
    probe = f"{code}\nimport sys\nprint(' '.join(m for m in {names!r} if m in sys.modules))"
    command = [sys.executable, "-c", probe]
    done = subprocess.run(command, capture_output=True, text=True, cwd=cwd, timeout=120, env=child_env())
    assert done.returncode == 0, done.stderr
    return done.stdout.split()


def svg_charts(page: str) -> list[ET.Element]:
    """The HTML page's inline SVG charts, parsed (each must be well-formed XML)."""
    return [ET.fromstring(text) for text in re.findall(r'<svg class="chart.*?</svg>', page, re.S)]


# --- robots, tables and joint values ---------------------------------------------------------------------------------


def example_robot_urdf(relative: str) -> Path:
    """A URDF of example-robot-data, found through the installed distribution."""
    dist = distribution("example-robot-data")
    for file in dist.files or []:
        if str(file).replace("\\", "/").endswith(relative):
            return Path(dist.locate_file(file))
    raise FileNotFoundError(f"example-robot-data has no {relative}")


def perturbed_table(table: MdhTable, rng: np.random.Generator, beta_links: tuple[int, ...] = (2, 3, 5)) -> MdhTable:
    """The table with random errors on every parameter and beta on ``beta_links``."""
    links = []
    for i, link in enumerate(table.links, start=1):
        beta = rng.normal(0.0, 0.02) if (i in beta_links or link.has_beta) else None
        links.append(
            replace(
                link,
                theta_offset=link.theta_offset + rng.normal(0.0, 0.02),
                d=link.d + rng.normal(0.0, 0.005),
                a=link.a + rng.normal(0.0, 0.005),
                alpha=link.alpha + rng.normal(0.0, 0.02),
                beta=beta,
            )
        )
    return replace(table, links=tuple(links))


def random_configurations(table: MdhTable, rng: np.random.Generator, n: int) -> np.ndarray:
    """Uniform joint values inside the table's limits [rad], shape (n, N)."""
    return rng.uniform(table.lower_limits, table.upper_limits, size=(n, table.n_joints))


def assert_tables_close(first: MdhTable, second: MdhTable, atol: float = 1e-12) -> None:
    """Same joints, betas and limits; parameters equal to ``atol`` [m, rad]."""
    assert first.joint_names == second.joint_names
    assert first.beta_links == second.beta_links
    for one, two in zip(first.links, second.links):
        for name in ("theta_offset", "d", "a", "alpha", "q_min", "q_max"):
            assert getattr(one, name) == pytest.approx(getattr(two, name), abs=atol), name
        assert (one.beta or 0.0) == pytest.approx(two.beta or 0.0, abs=atol)
        assert (one.inertia is None) == (two.inertia is None)


def assert_same_to_the_bit(first: object, second: object, where: str = "") -> None:
    """Equal values, arrays equal to the bit (same shape, dtype and bytes), through dataclasses and containers."""
    if isinstance(first, np.ndarray) or isinstance(second, np.ndarray):
        a, b = np.asarray(first), np.asarray(second)
        assert a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes(), where
    elif is_dataclass(first) and not isinstance(first, type):
        assert type(first) is type(second), where
        for f in fields(first):
            assert_same_to_the_bit(getattr(first, f.name), getattr(second, f.name), f"{where}.{f.name}")
    elif isinstance(first, dict):
        assert isinstance(second, dict) and list(first) == list(second), where
        for key in first:
            assert_same_to_the_bit(first[key], second[key], f"{where}[{key!r}]")
    elif isinstance(first, (list, tuple)):
        assert type(first) is type(second) and len(first) == len(second), where
        for k, (a, b) in enumerate(zip(first, second, strict=True)):
            assert_same_to_the_bit(a, b, f"{where}[{k}]")
    elif isinstance(first, float):
        assert isinstance(second, float) and np.float64(first).tobytes() == np.float64(second).tobytes(), where
    else:
        assert type(first) is type(second) and first == second, where


# --- the shipped arm with the paper's Table 5 errors: a simulated cell ---------------------------------------------

SPHERE_OFFSET = np.array([0.06, 0.04, 0.1])  # [m] the target sphere in the flange frame


def table5_cell(offset: np.ndarray = SPHERE_OFFSET) -> tuple[MdhTable, MdhRobot, MdhRobot]:
    """The shipped table, its nominal robot and the true one (Table 5's errors), sphere at ``offset`` [m]."""
    from mdhcal.model.robot import MdhRobot
    from mdhcal.resources import load_default_table
    from mdhcal.simulation import true_table

    table = load_default_table()
    nominal = MdhRobot.from_table(table, offset)
    return table, nominal, nominal.with_table(true_table(table, "table5")[0])


def joint_sweeps(
    cell: tuple[MdhTable, MdhRobot, MdhRobot], lengths: tuple[int, ...], seed: int, n_random: int = 0
) -> MeasurementSet:
    """Measurements of one sweep per joint from a common pose, each over +-40 deg, in a row (the way cells often
    measure), then ``n_random`` random poses; all from ``np.random.default_rng(seed)``."""
    from mdhcal.simulation import sample_poses, simulate_measurements
    from mdhcal.units import DEG

    table, nominal, true = cell
    rng = np.random.default_rng(seed)
    home = sample_poses(table, 1, rng, robot=nominal)[0]
    rows = []
    for joint, length in enumerate(lengths):
        for value in np.linspace(-40.0, 40.0, length) * DEG:
            q = home.copy()
            q[joint] += value
            rows.append(q)
    if n_random:
        rows.extend(sample_poses(table, n_random, rng, robot=nominal))
    return simulate_measurements(true, np.array(rows), rng)
