"""Issue 19's script, with ``import mdhcal`` alone: load, split, calibrate (select cv, gravity), validate, save.

The data are simulated here (a true arm with Table 5 errors, the shipped URDF's
chain base_link -> flange with a sphere), the files ``save`` writes are compared
with those ``mdhcal identify`` writes for the same inputs, and the accuracy with
a plain numpy MD-H product.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import mdhcal
from tests.helpers import ROOT, manifest_names
from tests.helpers import run as run_cli

OFFSET_MM = (60.0, 40.0, 100.0)
N_FIT, N_HELD_OUT, SIGMA_MM = 18, 10, 0.01
URDF = ROOT / "urdf" / "kr210_r2700.urdf"


def _mdh_point(table: mdhcal.MdhTable, q: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """The sphere centre [m]: base . prod Rz(theta) Tz(d) Tx(a) Rx(alpha) Ry(beta) . tool, in plain numpy."""

    def rot(axis: int, angle: float) -> np.ndarray:
        c, s = np.cos(angle), np.sin(angle)
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        r = np.eye(4)
        r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
        return r

    def move(axis: int, length: float) -> np.ndarray:
        t = np.eye(4)
        t[axis, 3] = length
        return t

    pose = np.array(table.base, dtype=float)
    for link, value in zip(table.links, q):
        theta = link.theta_offset + (0.0 if link.is_prismatic else value)
        d = link.d + (value if link.is_prismatic else 0.0)
        pose = pose @ rot(2, theta) @ move(2, d) @ move(0, link.a) @ rot(0, link.alpha) @ rot(1, link.beta or 0.0)
    pose = pose @ np.array(table.tool, dtype=float)
    return (pose @ np.append(offset, 1.0))[:3]


@pytest.fixture(scope="module")
def tracker_csv(tmp_path_factory) -> tuple[Path, mdhcal.MdhTable]:
    """A tracker file with a target-offset comment and a 'set' column; and the true table."""
    from mdhcal.simulation import sample_poses, simulate_measurements, true_table

    folder = tmp_path_factory.mktemp("script")
    nominal = mdhcal.load_robot(URDF, base_frame="base_link", tip_frame="flange").table
    rng = np.random.default_rng(19)
    true, _, _ = true_table(nominal, "table5", rng=rng)
    offset = np.array(OFFSET_MM) / 1000.0
    robot = mdhcal.MdhRobot.from_table(true, offset)
    q = sample_poses(nominal, N_FIT + N_HELD_OUT, rng)
    sets = ["identification"] * N_FIT + ["validation"] * N_HELD_OUT
    data = simulate_measurements(robot, q, rng, noise_mm=SIGMA_MM, sets=sets)
    mdhcal.save_measurements(data, folder / "plain.csv")
    path = folder / "tracker.csv"
    path.write_text("# target_offset_mm: 60, 40, 100\n" + (folder / "plain.csv").read_text(encoding="utf-8"))
    return path, true


def _without_run_id(path: Path) -> list[str]:
    """The file's lines but those of the run (its id, its time)."""
    text = path.read_text(encoding="utf-8")
    text = re.sub(r"\d{4}-\d\d-\d\d[T ]\d\d:\d\d(:\d\d\+00:00| UTC)", "TIME", text)
    return [line for line in text.splitlines() if "mdhcal run:" not in line and "run_id" not in line]


def test_the_issue_script_runs_with_import_mdhcal_alone(tracker_csv, tmp_path: Path) -> None:
    path, true = tracker_csv
    robot = mdhcal.load_robot(URDF, base_frame="base_link", tip_frame="flange")
    data = mdhcal.load_measurements(path, robot)  # every '#' comment the CLI reads
    np.testing.assert_allclose(data.target_offsets, [np.array(OFFSET_MM) / 1000.0])
    fit, held_out = data.split()
    assert (len(fit), len(held_out)) == (N_FIT, N_HELD_OUT)
    run = mdhcal.calibrate(robot, fit, select="cv", gravity=(2, 3))
    assert run.choice is not None and run.validation is None  # the fit rows only: nothing held out inside
    check = mdhcal.validate(run, held_out)
    assert check.rows == "validation" and check.n_poses == N_HELD_OUT
    # the calibrated arm against the truth by a plain MD-H product, on the held-out poses
    predicted = held_out.points[:, 0] - run.calibration.residuals(held_out)[:, 0]  # the calibrated model's points
    exact = np.array([_mdh_point(true, q, np.array(OFFSET_MM) / 1000.0) for q in held_out.q])
    rms_truth = float(np.sqrt(np.mean(np.sum((predicted - exact) ** 2, axis=1))))
    measured = float(np.sqrt(np.mean(np.sum((held_out.points[:, 0] - exact) ** 2, axis=1))))
    assert rms_truth < 4 * SIGMA_MM / 1000.0  # within a few sigma of the true arm
    # validate's "after" is the RMS distance to the measured points: the truth's error and the noise
    assert check.after.total.rmse == pytest.approx(np.hypot(rms_truth, measured), rel=0.35)
    assert check.before.total.rmse > 20 * check.after.total.rmse  # Table 5 errors are millimetres
    files = run.save(tmp_path / "calib")
    assert sorted(p.name for p in files.values()) == sorted(mdhcal.workflow.OUTPUT_NAMES)
    assert '<link name="smr"' in (tmp_path / "calib" / "corrected.urdf").read_text(encoding="utf-8")


@pytest.mark.slow  # the library's set against the CLI's (--select cv twice, about 7 s): .ci/run runs it
def test_save_writes_the_files_of_the_command_line(tracker_csv, tmp_path: Path) -> None:
    path, _ = tracker_csv
    robot = mdhcal.load_robot(URDF, base_frame="base_link", tip_frame="flange")
    run = mdhcal.calibrate(robot, mdhcal.load_measurements(path, robot), select="cv", gravity=(2, 3))
    assert run.validation is not None and run.n_validation == N_HELD_OUT
    library = run.save(tmp_path / "library")
    argv = ["identify", "--data", path, "--out", tmp_path / "cli", "--select", "cv", "--gravity", "2,3"]
    argv += ["--urdf", URDF, "--base-frame", "base_link", "--tip-frame", "flange", "-q"]
    code, stdout, stderr = run_cli(*argv)
    assert code == 0, stderr
    chosen = re.search(r"chosen: (.+?) \(", stdout).group(1)
    assert chosen == run.choice.best.name
    for kind, written in library.items():
        if kind == "manifest":  # the SHA-256 of files that differ in their run id: the same files listed
            expected = sorted(p.name for p in library.values() if p.name != written.name)
            assert manifest_names(written) == manifest_names(tmp_path / "cli" / written.name) == expected
            continue
        assert _without_run_id(written) == _without_run_id(tmp_path / "cli" / written.name), kind
