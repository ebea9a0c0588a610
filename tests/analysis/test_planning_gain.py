"""Planning pays (issue 24): 25 planned poses against random ones from the same kind of pool, judged by the
Cramer-Rao error that identification itself reports at exact validation poses over the workspace or a cell.

The expected error comes from the identification, not from the planner: the posterior covariance identify
reports for the poses, pushed through the Jacobian at the validation poses. ``scripts/bench_planning.py``
measures the same by simulated identifications (6 random truths, 10 noise draws per set: 0.842x random for the
default criterion and 0.857x for rmse over the whole workspace, 0.824x in a work cell; expected by Cramer-Rao
0.819x, 0.812x and 0.782x).
"""

from __future__ import annotations

import numpy as np
import pytest

from mdhcal import MdhRobot, MdhTable
from mdhcal.analysis.candidates import candidate_pool
from mdhcal.identification.jacobian import identification_jacobian
from mdhcal.identification.parameters import KINEMATIC, ParameterSet
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify
from mdhcal.simulation import sample_poses, simulate_measurements
from mdhcal.workflow.planning import plan_poses

OFFSET = np.array([0.060, 0.040, 0.100])  # [m] plan-poses' default sphere
CELL = ((1.2, 2.2), (-0.6, 0.6), (0.3, 1.5))  # [m] a work cell in front of the arm, flange origin
N_POSES, N_RANDOM = 25, 20


@pytest.fixture(scope="module")
def nominal(table: MdhTable) -> MdhRobot:
    return MdhRobot.from_table(table, OFFSET)


def _cell(table: MdhTable, robot: MdhRobot, n: int, rng: np.random.Generator) -> np.ndarray:
    q = sample_poses(table, 100 * n, rng, robot=robot)  # about 2 % reach into the cell
    flange = robot.flange_poses(q)[:, :3, 3]
    inside = np.all([(flange[:, k] >= lo) & (flange[:, k] <= hi) for k, (lo, hi) in enumerate(CELL)], axis=0)
    assert inside.sum() >= n
    return q[inside][:n]


def _expected_rmse(nominal: MdhRobot, q: np.ndarray, validation: np.ndarray) -> float:
    """sqrt(trace(J_V C J_V^T) / rows) [m]: C the covariance identify reports for the poses ``q``, J_V the
    Jacobian of its free kinematic columns at the ``validation`` poses."""
    data = simulate_measurements(nominal, q, np.random.default_rng(0), noise_mm=0.0, target_offsets=[OFFSET])
    result = identify(build_identification_problem(nominal, data), known_sigma=True)
    free = [result.parameters.parameters[i] for i in result.free]
    judged = [k for k, p in enumerate(free) if p.group == KINEMATIC]
    _, jac = identification_jacobian(nominal, validation, ParameterSet(tuple(free[k] for k in judged)), OFFSET[None])
    rows = jac[:, 0].reshape(-1, len(judged))
    return float(np.sqrt(np.trace(rows @ result.covariance[np.ix_(judged, judged)] @ rows.T) / len(rows)))


@pytest.mark.slow  # 21 identifications and a plan of 25 of 1500 poses: a few seconds each
@pytest.mark.parametrize("where", ["workspace", "cell"])
def test_25_planned_poses_beat_random_ones_by_the_identified_covariance(table, nominal, where) -> None:
    """The default criterion over the whole workspace, and ``--working`` (criterion rmse) for a cell: at most
    0.85x the mean of random sets of a pool like the planner's, and better than every one of them.

    The expected ratio is about 0.82 over the workspace and 0.78 in the cell (the benchmark, 200 random sets);
    with 20 random sets the mean scatters by about 0.02, so the margin to 0.85 is thin by nature: 25 poses
    are close to the 23 parameters, where random sets are already good (the benchmark's ``--sizes``).
    """
    rng = np.random.default_rng(24)
    working = _cell(table, nominal, 40, rng) if where == "cell" else None
    validation = _cell(table, nominal, 60, rng) if where == "cell" else sample_poses(table, 120, rng, robot=nominal)
    planned = plan_poses(table, N_POSES, pool_size=1500, seed=3, working=working)
    assert planned.options.criterion == ("rmse" if where == "cell" else "d")
    pool = candidate_pool(table, 1500, rng, target_offset=tuple(OFFSET), robot=nominal)
    sets = [pool[rng.choice(len(pool), N_POSES, replace=False)] for _ in range(N_RANDOM)]
    random = [_expected_rmse(nominal, q, validation) for q in sets]
    random.append(_expected_rmse(nominal, np.asarray(planned.random_q), validation))  # plan-poses' own random set
    plan = _expected_rmse(nominal, np.asarray(planned.plan.q), validation)
    assert plan < min(random)
    assert plan / np.mean(random) <= 0.85


def test_the_random_set_is_from_the_pool_and_the_size_of_the_plan(table) -> None:
    planned = plan_poses(table, 8, pool_size=200, seed=1)
    assert planned.random_q.shape == planned.plan.q.shape and not planned.random_q.flags.writeable
    within = (planned.random_q >= table.lower_limits) & (planned.random_q <= table.upper_limits)
    assert within.all() and len({row.tobytes() for row in planned.random_q}) == 8
