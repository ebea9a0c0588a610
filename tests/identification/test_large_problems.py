"""What a problem of many poses does differently, and the same answer it must give: its passes' blocks on threads
(summed in the blocks' order: the same bits as one thread), and its start at the fit of a regular subsample
(the same solution as from the nominal model)."""

from __future__ import annotations

import os

import numpy as np
import pytest

from mdhcal import _threads
from mdhcal.identification import _blocked, _warm_start, jacobian
from mdhcal.identification._deletion import FirstRound
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify
from mdhcal.identification.solvers import solve
from mdhcal.report.summary import identifiability_text
from mdhcal.simulation import sample_poses, simulate_measurements

from ..helpers import SPHERE_OFFSET as OFFSET


@pytest.fixture(scope="module")
def problem(cell):
    table, nominal, true = cell
    rng = np.random.default_rng(11)
    q = sample_poses(table, 600, rng, robot=nominal)
    return build_identification_problem(nominal, simulate_measurements(true, q, rng, target_offsets=[OFFSET]))


def _pass(problem, x, workers: int, monkeypatch) -> tuple:
    monkeypatch.setattr(_blocked, "block_workers", lambda _problem: workers)
    problem.forget_evaluations()
    n = len(problem.parameters)
    free = np.arange(n)
    visit = FirstRound(len(problem.q), free, np.eye(n) * 1e6, np.zeros(n))
    equations, factor = _blocked._accumulate(problem, x, None, with_factor=True, visit=visit)
    return equations, factor, visit.quadratic.copy(), visit.rss, problem.residuals(x).copy()


def test_a_pass_on_threads_gives_the_bits_of_one_thread(problem, monkeypatch) -> None:
    monkeypatch.setattr(_blocked, "BLOCK_POSES", 37)  # 17 blocks, the last one short
    x = np.full(len(problem.parameters), 2e-5)
    one = _pass(problem, x, 1, monkeypatch)
    three = _pass(problem, x, 3, monkeypatch)
    for field in ("normal", "gradient", "cost", "squared_m", "rows", "point_rows"):
        np.testing.assert_array_equal(getattr(three[0], field), getattr(one[0], field))
    for got, expected in zip(three[1:], one[1:], strict=True):
        np.testing.assert_array_equal(got, expected)
    residual_rows, jac_rows = problem.stacked(x)  # the whole problem at once: an independent sum
    gram = jac_rows.T @ jac_rows
    np.testing.assert_allclose(three[0].normal, jac_rows.T @ jac_rows, rtol=0, atol=1e-12 * np.abs(gram).max())
    # R^T R = J^T J, whatever the signs and the order of the blocks' QR
    np.testing.assert_allclose(three[1].T @ three[1], gram, rtol=0, atol=1e-12 * np.abs(gram).max())


def test_a_pass_of_pinocchios_loop_or_a_probe_stays_on_one_thread(problem, monkeypatch) -> None:
    monkeypatch.setattr(_blocked, "BLOCK_POSES", 37)
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1
    assert problem.nominal.batched and _blocked.block_workers(problem) == min(_threads.MAX_WORKERS, cores)
    monkeypatch.setattr(type(problem.nominal), "batched", property(lambda _robot: False))
    assert _blocked.block_workers(problem) == 1


def test_points_of_many_blocks_on_threads_are_the_md_h_products(problem, monkeypatch) -> None:
    monkeypatch.setattr(jacobian, "_BLOCK_ROWS", 37)
    monkeypatch.setattr(jacobian, "usable_workers", lambda _blocks: 3)
    robot, q = problem.nominal, problem.q
    points = jacobian.predict_points(robot, q, [OFFSET, -OFFSET])
    flange = np.stack([robot.table.flange_transform(pose) for pose in q])  # the plain MD-H product, pose by pose
    for sphere, offset in enumerate((OFFSET, -OFFSET)):
        expected = flange[:, :3, 3] + flange[:, :3, :3] @ offset
        np.testing.assert_allclose(points[:, sphere], expected, rtol=0, atol=1e-12)


def test_a_large_problem_starts_at_a_subsample_fit_and_ends_at_the_same_solution(problem, monkeypatch) -> None:
    cold = solve(problem)
    assert cold.start_stride == 1  # 600 poses: no subsample
    monkeypatch.setattr(_warm_start, "SUBSAMPLE_POSES", 100)  # 1 pose in 6
    problem.forget_evaluations()
    warm = solve(problem)
    assert warm.start_stride == 6 and warm.converged
    assert len(warm.history) < len(cold.history)  # the passes over every pose started near the solution
    np.testing.assert_array_equal(warm.free, cold.free)
    scale = np.sqrt(np.diag(cold.covariance))
    np.testing.assert_array_less(np.abs(warm.values - cold.values)[cold.free], 1e-4 * scale)
    result = identify(problem)
    assert "started at the fit of 1 pose in 6" in identifiability_text(result)


def test_a_subsample_that_cannot_be_fitted_leaves_the_start(problem, monkeypatch) -> None:
    monkeypatch.setattr(_warm_start, "SUBSAMPLE_POSES", 2)  # 1 pose in 300: 2 poses, fewer equations than columns
    x = np.zeros(len(problem.parameters))
    start, stride, damping = _warm_start.subsample_start(problem, x, solve, 1e-3)
    assert stride == 1 and damping == 1e-3 and start is x
    assert solve(problem).start_stride == 1


def test_a_subsample_start_holds_the_columns_a_cold_start_holds(cell, monkeypatch) -> None:
    # 100 poses six times over: the fitted start turned the tie between the parallel axes' dd2 and dd3 the other way
    table, nominal, true = cell
    rng = np.random.default_rng(11)
    q = np.tile(sample_poses(table, 100, rng, robot=nominal), (6, 1))
    data = simulate_measurements(true, q, rng, target_offsets=[OFFSET])
    problem = build_identification_problem(nominal, data)
    cold = solve(problem)
    monkeypatch.setattr(_warm_start, "SUBSAMPLE_POSES", 100)  # 1 pose in 6
    problem.forget_evaluations()
    warm = solve(problem)
    assert warm.start_stride == 6 and warm.converged and cold.converged
    np.testing.assert_array_equal(warm.free, cold.free)
    np.testing.assert_array_equal(warm.identifiability.singular_values, cold.identifiability.singular_values)
    scale = np.sqrt(np.diag(cold.covariance))
    np.testing.assert_array_less(np.abs(warm.values - cold.values)[cold.free], 1e-4 * scale)


def test_an_iteration_cap_caps_the_subsample_fit_too(problem, monkeypatch) -> None:
    cold = solve(problem, max_iterations=1)
    monkeypatch.setattr(_warm_start, "SUBSAMPLE_POSES", 100)
    problem.forget_evaluations()
    warm = solve(problem, max_iterations=1)  # the subsample's fit stops unconverged: the start asked
    assert warm.start_stride == 1 and not warm.converged
    np.testing.assert_array_equal(warm.values, cold.values)
