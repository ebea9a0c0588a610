"""Planned poses keep away from singularities: the flange dexterity, and compensate accepts every planned pose."""

from __future__ import annotations

import numpy as np
import pytest

import mdhcal
from mdhcal import MdhRobot, MdhTable
from mdhcal.analysis.candidates import candidate_pool
from mdhcal.analysis.planning import plan_poses
from mdhcal.analysis.sampling import MIN_DEXTERITY, characteristic_length, flange_dexterity
from mdhcal.calibration.compensation import solve_joint_commands
from mdhcal.simulation import sample_poses, true_table

OFFSET = np.array([0.060, 0.040, 0.100])  # [m] target sphere in the flange frame
# The pose `plan-poses --n 50 --pool 2000 --seed 1` chose before the bound (M016): the elbow is
# stretched, and compensate found no command for it.
STRETCHED = np.radians(
    [
        -165.9576574660582,
        -40.68928092344328,
        -88.49152163409902,
        -78.30955752135678,
        -117.49360370217886,
        -165.49846673396888,
    ]
)


def _finite_difference_dexterity(robot: MdhRobot, q: np.ndarray, length: float) -> float:
    """Smallest singular value of [dp / L; dphi] / dq by central differences of the flange pose."""
    from scipy.spatial.transform import Rotation

    h, columns = 1e-6, []
    for j in range(len(q)):
        step = np.zeros(len(q))
        step[j] = h
        plus, minus = robot.flange_poses(q + step)[0], robot.flange_poses(q - step)[0]
        turn = Rotation.from_matrix(plus[:3, :3] @ minus[:3, :3].T).as_rotvec()
        columns.append(np.concatenate([(plus[:3, 3] - minus[:3, 3]) / length, turn]) / (2 * h))
    return float(np.linalg.svd(np.column_stack(columns), compute_uv=False)[-1])


def test_dexterity_is_the_smallest_singular_value_of_the_scaled_flange_jacobian(table: MdhTable) -> None:
    robot = MdhRobot.from_table(table, OFFSET)
    length = characteristic_length(table)
    links = table.links
    assert length == pytest.approx(links[0].a + sum(np.hypot(k.a, k.d) for k in links[1:]))  # 2.956 m
    q = np.vstack([sample_poses(table, 4, np.random.default_rng(0), robot=robot), STRETCHED])
    expected = [_finite_difference_dexterity(robot, row, length) for row in q]
    np.testing.assert_allclose(flange_dexterity(robot, q), expected, rtol=1e-5, atol=1e-8)
    assert flange_dexterity(robot, STRETCHED)[0] < 0.1 * MIN_DEXTERITY < min(expected[:4])


@pytest.mark.parametrize("criterion", ["d", "rmse"])
def test_planned_poses_pass_compensates_singularity_checks(table: MdhTable, criterion: str) -> None:
    """`plan-poses --n 50 --pool 2000 --seed 1`: compensate (Table 5 errors as the calibration) takes every pose."""
    nominal = MdhRobot.from_table(table, OFFSET)
    calibrated = nominal.with_table(true_table(table, "table5")[0])
    plan = mdhcal.plan_poses(table, 50, pool_size=2000, criterion=criterion, seed=1, target_offsets=[OFFSET]).plan
    assert plan.dexterity >= MIN_DEXTERITY
    assert flange_dexterity(nominal, plan.q).min() == pytest.approx(plan.dexterity)
    result = solve_joint_commands(nominal, calibrated, plan.q)
    assert result.n_ok == 50, [s for s in result.status_text if s != "ok"]


def test_without_the_bound_the_plan_takes_a_pose_compensate_refuses(table: MdhTable) -> None:
    nominal = MdhRobot.from_table(table, OFFSET)
    calibrated = nominal.with_table(true_table(table, "table5")[0])
    rng_pool, rng_plan = np.random.default_rng(1).spawn(2)  # mdhcal.plan_poses's streams for seed 1
    pool = candidate_pool(table, 2000, rng_pool, target_offset=OFFSET, robot=nominal, min_dexterity=None)
    plan = plan_poses(nominal, pool, 50, rng=rng_plan, min_dexterity=None)
    assert plan.dexterity < MIN_DEXTERITY
    assert solve_joint_commands(nominal, calibrated, plan.q).n_ok < 50
    with pytest.raises(ValueError, match="keep away from singularities"):
        plan_poses(nominal, pool[flange_dexterity(nominal, pool) < MIN_DEXTERITY][:60], 50)
