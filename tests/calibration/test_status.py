"""The status of a corrected command: codes and SI numbers, and the text of the CSV status column."""

from __future__ import annotations

import pytest

from mdhcal.calibration.status import (
    JointLimitExceeded,
    LargeCorrection,
    NotConverged,
    RowStatus,
    StatusCode,
    TargetOutsideLimits,
)
from mdhcal.units import DEG, MM

ARM = ("revolute",) * 6
WITH_SLIDE = ("prismatic",) + ("revolute",) * 6  # a slide under the arm: joint 0 in m, the others in rad


def test_an_ok_row_has_no_reasons_and_says_ok() -> None:
    status = RowStatus()
    assert status.ok and status.code is StatusCode.OK and status.codes == (StatusCode.OK,)
    assert status.format(ARM) == "ok" and str(StatusCode.OK) == "ok"


def test_every_reason_in_one_row_in_the_order_of_today() -> None:
    status = RowStatus(
        (
            TargetOutsideLimits(1, "joint_2", value=95.0 * DEG, limit=85.0 * DEG),
            NotConverged(position_error=2.05e-3, orientation_error=0.0123 * DEG, iterations=20, stalled=True),
            JointLimitExceeded(1, "joint_2", value=-50.05 * DEG, limit=-50.0 * DEG),
            JointLimitExceeded(4, "joint_5", value=122.55 * DEG, limit=122.5 * DEG),
            LargeCorrection(3, "joint_4", amount=11.38 * DEG, limit=5.0 * DEG),
            LargeCorrection(5, "joint_6", amount=11.379 * DEG, limit=5.0 * DEG),
        )
    )
    assert not status.ok and status.code is StatusCode.TARGET_OUTSIDE_LIMITS
    assert status.codes == (
        StatusCode.TARGET_OUTSIDE_LIMITS,
        StatusCode.NOT_CONVERGED,
        StatusCode.JOINT_LIMIT,
        StatusCode.CORRECTION_TOO_LARGE,
    )
    assert status.format(ARM) == (
        "target outside joint limits: joint_2 = 95.000 deg > 85.000 deg; "
        "no convergence: 2.05 mm / 0.0123 deg after 20 iterations (stalled: no step lowers the error); "
        "outside joint limits: joint_2 = -50.050 deg < -50.000 deg, joint_5 = 122.550 deg > 122.500 deg; "
        "correction too large (max 5.000 deg): joint_4 moves 11.380 deg, joint_6 moves 11.379 deg"
    )


def test_a_prismatic_joint_is_written_in_mm_and_each_distinct_bound_once() -> None:
    limit = JointLimitExceeded(0, "torso", value=0.3512, limit=0.35)
    assert RowStatus((limit,)).format(WITH_SLIDE) == "outside joint limits: torso = 351.200 mm > 350.000 mm"
    assert RowStatus((limit,)).format(("revolute",)) == "outside joint limits: torso = 20.122 deg > 20.054 deg"
    slide = LargeCorrection(0, "torso", amount=0.09, limit=5.0 * DEG)  # the same SI limit is 87.266 mm on a slide
    wrist = LargeCorrection(4, "joint_5", amount=11.38 * DEG, limit=5.0 * DEG)
    assert RowStatus((slide,)).format(WITH_SLIDE) == "correction too large (max 87.266 mm): torso moves 90.000 mm"
    assert RowStatus((slide, wrist)).format(WITH_SLIDE) == (
        "correction too large (max 87.266 mm, 5.000 deg): torso moves 90.000 mm, joint_5 moves 11.380 deg"
    )
    elbow = LargeCorrection(2, "joint_3", amount=6.0 * DEG, limit=5.0 * DEG)
    assert RowStatus((wrist, slide, elbow)).format(WITH_SLIDE) == (
        "correction too large (max 5.000 deg, 87.266 mm): joint_5 moves 11.380 deg, torso moves 90.000 mm, "
        "joint_3 moves 6.000 deg"
    )
    assert 0.09 / MM == pytest.approx(90.0)  # the amounts are SI, the text is mm


def test_statuses_compare_by_value() -> None:
    first = RowStatus([LargeCorrection(3, "joint_4", 0.2, 0.1)])
    assert first == RowStatus((LargeCorrection(3, "joint_4", 0.2, 0.1),)) and first != RowStatus()
    assert first.reasons[0].code is StatusCode.CORRECTION_TOO_LARGE
