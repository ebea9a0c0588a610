"""The rmse criterion: predicted validation RMSE at working poses, its rank-R updates, and its greedy search."""

from __future__ import annotations

import numpy as np
import pytest

from mdhcal import MdhRobot, MdhTable
from mdhcal.analysis.candidates import candidate_pool
from mdhcal.analysis.information import pool_information
from mdhcal.analysis.planning import plan_poses
from mdhcal.analysis.working import gains, woodbury_add, woodbury_remove, working_criterion
from mdhcal.identification.jacobian import identification_jacobian
from mdhcal.identification.parameters import ParameterSet, base_parameters, target_parameters
from mdhcal.identification.problem import DEFAULT_PRIOR, build_identification_problem
from mdhcal.identification.result import identify, residuals_in_base
from mdhcal.simulation import in_tracker_frame, sample_poses, simulate_measurements, tracker_transform, true_table

OFFSET = np.array([0.060, 0.040, 0.100])  # [m] target sphere in the flange frame
SIGMA = 1e-5  # [m]


@pytest.fixture(scope="module")
def nominal(table: MdhTable) -> MdhRobot:
    return MdhRobot.from_table(table, OFFSET)


@pytest.fixture(scope="module")
def pool(table: MdhTable, nominal: MdhRobot) -> np.ndarray:
    return candidate_pool(table, 150, np.random.default_rng(3), target_offset=OFFSET, robot=nominal)


@pytest.fixture(scope="module")
def working(table: MdhTable, nominal: MdhRobot) -> np.ndarray:
    return sample_poses(table, 30, np.random.default_rng(4), robot=nominal)


def _spd(rng: np.random.Generator, f: int) -> np.ndarray:
    a = rng.normal(size=(2 * f, f))
    return a.T @ a + 0.1 * np.eye(f)


def test_woodbury_updates_are_the_direct_inverse(rng) -> None:
    m, block = _spd(rng, 9), rng.normal(size=(3, 9))
    inverse = np.linalg.inv(m)
    np.testing.assert_allclose(woodbury_add(inverse, block), np.linalg.inv(m + block.T @ block), rtol=1e-9, atol=1e-12)
    big = m + block.T @ block
    np.testing.assert_allclose(woodbury_remove(np.linalg.inv(big), block), inverse, rtol=1e-9, atol=1e-12)


def test_gains_are_the_fall_of_the_trace(rng) -> None:
    m, blocks = _spd(rng, 7), rng.normal(size=(20, 6, 7))  # 6-row blocks: two spheres
    w = rng.normal(size=(40, 7))
    gram = w.T @ w
    inverse = np.linalg.inv(m)
    direct = [np.trace(gram @ inverse) - np.trace(gram @ np.linalg.inv(m + b.T @ b)) for b in blocks]
    np.testing.assert_allclose(gains(blocks, inverse, gram), direct, rtol=1e-9)


def test_predicted_rmse_is_trace_of_the_identified_covariance(nominal, pool, working) -> None:
    """sqrt(trace(J_W C J_W^T) / (3 M_W)) with C and J_W of the identification itself, in SI: tracker frame."""
    parameters = ParameterSet.kinematic(nominal.table) + base_parameters() + target_parameters(1)
    plan = plan_poses(nominal, pool, 14, criterion="rmse", working=working, parameters=parameters)
    true = nominal.with_table(true_table(nominal.table, "table5")[0])
    data = in_tracker_frame(
        simulate_measurements(true, plan.q, np.random.default_rng(0), target_offsets=[OFFSET]), tracker_transform()
    )
    result = identify(build_identification_problem(nominal, data, parameters), known_sigma=True)
    free = [result.parameters.parameters[i] for i in result.free]
    assert {p.name for p in free} == set(plan.parameters.names)
    judged = [k for k, p in enumerate(free) if p.group != "base"]  # registration: a nuisance
    _, jac = identification_jacobian(nominal, working, ParameterSet(tuple(free[k] for k in judged)), OFFSET[None])
    jw = jac[:, 0].reshape(-1, len(judged))
    covariance = result.covariance[np.ix_(judged, judged)]
    expected = np.sqrt(np.trace(jw @ covariance @ jw.T) / len(jw))
    assert plan.predicted_rmse == pytest.approx(expected, rel=0.02)  # Jacobians at nominal vs calibrated


@pytest.mark.slow  # several seconds: the README's command leaves it to .ci/run's slow run
def test_predicted_rmse_matches_a_monte_carlo_of_identifications(nominal, pool, working) -> None:
    plan = plan_poses(nominal, pool, 12, criterion="rmse", working=working, prior={})
    true = nominal.with_table(true_table(nominal.table, "table5")[0])
    rng = np.random.default_rng(11)
    exact = simulate_measurements(true, working, rng, noise_mm=0.0, target_offsets=[OFFSET])
    squares = []
    for _ in range(100):  # 100 identifications of 12 poses with 0.01 mm noise
        data = simulate_measurements(true, plan.q, rng, noise_mm=SIGMA * 1e3, target_offsets=[OFFSET])
        result = identify(build_identification_problem(nominal, data, prior={}), method="ls")
        squares.append(np.mean(residuals_in_base(result.corrected_robot(nominal), exact, result.target_offsets) ** 2))
    assert np.sqrt(np.mean(squares)) == pytest.approx(plan.predicted_rmse, rel=0.1)


def test_greedy_takes_the_best_candidate_and_the_exchange_only_improves(nominal, pool, working) -> None:
    info = pool_information(nominal, pool)
    judge = working_criterion(nominal, info, working, sigma=SIGMA, prior=DEFAULT_PRIOR)
    greedy_only = plan_poses(nominal, pool, 12, criterion="rmse", working=working, max_passes=0)
    chosen = greedy_only.indices
    start = np.diag(judge.ridge + np.where(judge.ridge > 0, 0.0, 1e-6))
    allowed = np.flatnonzero([k not in chosen[:5] for k in range(len(pool))])
    so_far = start + sum(info.blocks[k].T @ info.blocks[k] for k in chosen[:5])
    traces = [np.trace(judge.gram @ np.linalg.inv(so_far + info.blocks[k].T @ info.blocks[k])) for k in allowed]
    assert chosen[5] == allowed[int(np.argmin(traces))]  # the 6th pose, by brute force
    plan = plan_poses(nominal, pool, 12, criterion="rmse", working=working)
    assert np.all(np.diff(plan.history) < 0.0) and plan.history[0] == pytest.approx(greedy_only.predicted_rmse)
    assert plan.value == plan.predicted_rmse == pytest.approx(plan.history[-1])
    rng = np.random.default_rng(5)
    for _ in range(20):
        rows = rng.choice(len(pool), 12, replace=False)
        assert judge.rmse(np.einsum("nrf,nrg->fg", info.blocks[rows], info.blocks[rows])) > plan.predicted_rmse
    d_plan = plan_poses(nominal, pool, 12, working=working)
    assert plan.predicted_rmse < 0.95 * d_plan.predicted_rmse  # the D-optimal set is not the one for these poses


def test_rmse_needs_working_poses(nominal, pool) -> None:
    with pytest.raises(ValueError, match="needs working poses"):
        plan_poses(nominal, pool, 12, criterion="rmse")


def test_rmse_plan_validates_better_than_random_at_the_working_poses(table, nominal) -> None:
    """A small case of ``scripts/bench_planning.py`` (case rmse over the workspace: 0.81x random expected by
    Cramer-Rao, 6 truths); the acceptance itself is ``test_planning_gain.py``."""
    true = nominal.with_table(true_table(table, "table5")[0])
    rng = np.random.default_rng(2)
    pool = candidate_pool(table, 400, rng, target_offset=OFFSET, robot=nominal)
    plan = plan_poses(nominal, pool, 25, criterion="rmse", working=sample_poses(table, 100, rng, robot=nominal))
    random = rng.choice(len(pool), 25, replace=False)
    held_out = simulate_measurements(
        true, sample_poses(table, 60, rng, robot=nominal), rng, noise_mm=0.0, target_offsets=[OFFSET]
    )

    def validated(q: np.ndarray) -> float:
        out = []
        for _ in range(4):
            data = simulate_measurements(true, q, rng, noise_mm=0.01, target_offsets=[OFFSET])
            result = identify(build_identification_problem(nominal, data))
            errors = residuals_in_base(result.corrected_robot(nominal), held_out, result.target_offsets)
            out.append(np.mean(errors**2))
        return float(np.sqrt(np.mean(out)))

    assert validated(plan.q) < 0.92 * validated(pool[random])
