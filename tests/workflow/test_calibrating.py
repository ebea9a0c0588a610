"""mdhcal.calibrate: trust in the library (UntrustedResult, ImpossibleData) and the options it checks."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import mdhcal
from mdhcal.exceptions import ImpossibleData, OptionsError
from mdhcal.simulation import sample_poses, simulate_measurements, true_table
from mdhcal.units import MM_PER_M

OFFSET = np.array([[0.060, 0.040, 0.100]])  # [m]


def _data(q: np.ndarray, seed: int = 0) -> mdhcal.MeasurementSet:
    table = mdhcal.load_default_table()
    true = mdhcal.MdhRobot.from_table(true_table(table)[0], OFFSET[0])
    return simulate_measurements(true, q, np.random.default_rng(seed))


@pytest.fixture(scope="module")
def robot():
    return mdhcal.load_robot()


def test_a_joint_held_still_raises_untrusted_result_with_its_findings(robot) -> None:
    q = sample_poses(robot.table, 40, np.random.default_rng(2))
    q[:, 2] = q[0, 2]
    data = _data(q)
    with pytest.raises(mdhcal.UntrustedResult, match="rank 19 of 25") as caught:
        mdhcal.calibrate(robot, data, target_offsets=OFFSET)
    assert [f.code for f in caught.value.findings][:1] == ["rank_deficient"]
    assert caught.value.result.rank == 19
    run = mdhcal.calibrate(robot, data, target_offsets=OFFSET, accept_untrusted=True)
    assert [f.code for f in run.untrusted] == [f.code for f in caught.value.findings]
    assert run.calibration.identification.warnings  # the problems travel with the calibration


def test_points_in_millimetres_read_as_metres_are_refused_even_when_accepted(robot) -> None:
    data = _data(sample_poses(robot.table, 30, np.random.default_rng(3)))
    in_mm = dataclasses.replace(data, points=data.points * MM_PER_M)  # the unit error a user makes
    with pytest.raises(ImpossibleData) as caught:
        mdhcal.calibrate(robot, in_mm, target_offsets=OFFSET, accept_untrusted=True)
    assert caught.value.findings[0].code == "units"


def test_options_are_checked_against_the_robot(robot) -> None:
    data = _data(sample_poses(robot.table, 30, np.random.default_rng(4)))
    with pytest.raises(OptionsError, match="joint 7 does not exist") as caught:
        mdhcal.calibrate(robot, data, gravity=(2, 7))
    assert caught.value.option == "gravity"
    with pytest.raises(OptionsError, match="carries no gravity torque in any pose") as caught:
        mdhcal.calibrate(robot, data, gravity=(1,))
    with pytest.raises(OptionsError, match="chooses the parameters itself"):
        mdhcal.calibrate(robot, data, select="cv", params="kinematic")
    with pytest.raises(OptionsError, match="2 offsets"):
        mdhcal.calibrate(robot, data, target_offsets=np.vstack([OFFSET, OFFSET]))


def test_the_run_saves_atomically_and_refuses_a_foreign_folder(robot, tmp_path: Path) -> None:
    data = _data(sample_poses(robot.table, 30, np.random.default_rng(5)))
    run = mdhcal.calibrate(robot, data, target_offsets=OFFSET)
    files = run.save(tmp_path / "calib", report=False)
    assert sorted(files) == ["calibration", "manifest", "table", "urdf"]
    reloaded = mdhcal.load_calibration(files["calibration"])
    np.testing.assert_allclose(reloaded.values, run.calibration.values, rtol=1e-9, atol=1e-12)
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine", encoding="utf-8")
    with pytest.raises(mdhcal.MdhcalError, match="notes.txt|not written by mdhcal|refus"):
        run.save(foreign)
    assert (foreign / "notes.txt").read_text(encoding="utf-8") == "mine"
