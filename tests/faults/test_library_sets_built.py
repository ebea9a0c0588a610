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
