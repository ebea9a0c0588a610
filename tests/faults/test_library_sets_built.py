"""A MeasurementSet built in Python, or changed with dataclasses.replace, that is not a set: an mdhcal error
naming the field (a ValueError too, as before), never a raw ValueError, pathlib's TypeError, an IndexError
deep in calibrate, or the URDF parser's 'The XML stream does not contain a valid URDF model'."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import mdhcal
from mdhcal.exceptions import InputError, MeasurementsError


@pytest.fixture(scope="module")
def fit(data: Path):
    return mdhcal.load_measurements(data, mdhcal.load_robot()).split()[0]


@pytest.mark.parametrize(
    ("change", "field", "words"),
    [
        ({"q": "nan"}, "q", "joint values must be finite"),
        ({"q": "text"}, "q", "expected numbers, got"),
        ({"sigma": "zero"}, "sigma", "must be finite and > 0"),
        ({"target_offsets": "nan"}, "target_offsets", "the sphere offsets must be finite numbers"),
        ({"target_offsets": "far"}, "target_offsets", "more than 100 m from the flange"),
        ({"lines": (1, 2)}, "lines", "line numbers or none"),
        ({"frame": "world"}, "frame", "frame must be one of"),
    ],
)
def test_a_set_changed_into_nonsense_names_the_field(fit, change: dict, field: str, words: str) -> None:
    (name, how), m = next(iter(change.items())), len(fit)
    value = (
        {
            "nan": np.full((m, 6), np.nan) if name == "q" else np.full((1, 3), np.nan),
            "text": [["a"] * 6] * m,
            "zero": np.zeros(m),
            "far": np.full((1, 3), 1e6),
        }.get(how, how)
        if isinstance(how, str)
        else how
    )
    with pytest.raises(MeasurementsError, match=words) as caught:
        dataclasses.replace(fit, **{name: value})
    assert caught.value.field == field and isinstance(caught.value, (mdhcal.MdhcalError, ValueError))


def test_calibrate_names_a_set_without_the_robots_joints(fit) -> None:
    """q of shape (M, 0) was an IndexError in the joint check of calibrate."""
    robot = mdhcal.load_robot()
    blind = mdhcal.MeasurementSet(q=np.zeros((len(fit), 0)), points=fit.points)
    with pytest.raises(InputError, match="the data have 0 joints, the robot 6") as caught:
        mdhcal.calibrate(robot, blind)
    assert caught.value.field == "q"


def test_a_source_that_is_no_path_is_named(fit) -> None:
    with pytest.raises(InputError, match=r"expected a path") as caught:
        dataclasses.replace(fit, source=123)
    assert caught.value.field == "source"


def test_validate_on_no_rows_says_so(fit) -> None:
    """It said 'no all rows (see the 'set' column)'."""
    calibration = mdhcal.calibrate(mdhcal.load_robot(), fit).calibration
    with pytest.raises(InputError, match=r": no rows at all$"):
        mdhcal.validate(calibration, fit.subset([]))


@pytest.mark.parametrize("field", ["pose_ids", "payload_kg", "lines", "temperature_c"])
def test_targets_of_another_row_count_name_the_field(field: str, tmp_path: Path) -> None:
    """Targets changed with dataclasses.replace: compensate solved them and Commands.save failed with a raw
    'expected 17 columns of one length' (pose_ids, payload_kg), or wrote rows with no lines (lines)."""
    program = tmp_path / "program.csv"
    program.write_text(
        "pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,payload_kg,temp_c\nT1,10,20,-30,40,50,60,0,20\n"
        "T2,-20,60,-40,10,30,0,0,21\n",
        encoding="utf-8",
    )
    targets = mdhcal.load_targets(program, mdhcal.load_robot())
    assert len(targets.pose_ids) == 2
    one = {"pose_ids": ("T1",), "payload_kg": np.zeros(1), "lines": (2,), "temperature_c": np.full(1, 20.0)}
    with pytest.raises(MeasurementsError, match=r"expected one per target row \(2\), got") as caught:
        dataclasses.replace(targets, **{field: one[field]})
    assert caught.value.field == field
    assert list(tmp_path.iterdir()) == [program]


def test_a_prediction_of_text_joints_or_payload_names_the_field(fit) -> None:
    """Calibration.joint_deflection('abc') and flange_pose(q, payload_kg='x') were numpy's raw ValueError."""
    calibration = mdhcal.calibrate(mdhcal.load_robot(), fit).calibration
    for call, field in [
        (lambda: calibration.joint_deflection("abc", payload_kg=0), "q"),
        (lambda: calibration.flange_pose([0, 0, 0, 0, 0, "a"], payload_kg=0), "q"),
        (lambda: calibration.flange_pose([0.0] * 6, payload_kg="x"), "payload_kg"),
    ]:
        with pytest.raises(InputError, match="expected numbers, got") as caught:
            call()
        assert caught.value.field == field
    assert calibration.flange_pose([0.0] * 6, payload_kg=0).shape == (4, 4)
