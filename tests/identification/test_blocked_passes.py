"""The passes over many poses (issue 24, linear cost): component-major frames, the residuals a pass keeps,
the outlier test from known normal equations, one BLAS thread."""

from __future__ import annotations

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

from mdhcal import MdhRobot, load_default_table
from mdhcal._blas import one_blas_thread
from mdhcal.identification import _blocked
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.robust import flag_outliers
from mdhcal.simulation import sample_poses, simulate_measurements, true_table

OFFSET = np.array([0.060, 0.040, 0.100])  # [m] sphere in the flange


@pytest.fixture(scope="module")
def problem():
    table = load_default_table()
    nominal = MdhRobot.from_table(table, OFFSET)
    rng = np.random.default_rng(3)
    q = sample_poses(table, 40, rng, robot=nominal)
    data = simulate_measurements(nominal.with_table(true_table(table, "table5")[0]), q, rng, target_offsets=[OFFSET])
    return build_identification_problem(nominal, data)


def test_joint_frames_are_the_joint_placements_component_major(rng) -> None:
    robot = MdhRobot.from_table(load_default_table())
    q = rng.uniform(-2.0, 2.0, size=(17, robot.nq))
    placements = robot.joint_placements(q)  # (N, n, 4, 4)
    rotations, origins = robot.joint_frames(q)
    np.testing.assert_allclose(rotations, np.moveaxis(placements[:, :, :3, :3], 0, -1), atol=1e-14)
    np.testing.assert_allclose(origins, np.moveaxis(placements[:, :, :3, 3], 0, -1), atol=1e-14)
    last_rotations, last_origins = robot.joint_frames(q, last_only=True)
    np.testing.assert_array_equal(last_rotations, rotations[-1:])
    np.testing.assert_array_equal(last_origins, origins[-1:])


def test_a_pass_keeps_the_residuals_it_found(problem, monkeypatch) -> None:
    monkeypatch.setattr(_blocked, "BLOCK_POSES", 7)  # several blocks, the last one short
    x = np.full(len(problem.parameters), 1e-5)
    fresh = problem.measured_in_base(x) - _points(problem, x)
    _blocked.normal_equations(problem, x)
    kept = problem.residuals(x)
    np.testing.assert_allclose(kept, fresh, rtol=0, atol=1e-12)
    assert not kept.flags.writeable
    problem.forget_evaluations()
    assert problem.residuals(x) is not kept


def _points(problem, x: np.ndarray) -> np.ndarray:
    """The model points of ``problem`` at ``x`` from the MD-H product, independently of the blocked pass."""
    robot, offsets = problem.model(x)
    flange = np.stack([robot.table.flange_transform(q) for q in problem.q])
    return flange[:, None, :3, 3] + np.einsum("mij,sj->msi", flange[:, :3, :3], offsets)


def test_outlier_test_from_known_normal_equations_is_the_same(problem) -> None:
    x = np.zeros(len(problem.parameters))
    residual, jac = problem.evaluate(x)
    sigma = problem.sigma[..., None]
    whitened_residual, whitened_jac = residual / sigma, jac / sigma[..., None]
    residual_rows, jac_rows = problem.stacked(x)
    known = jac_rows.T @ jac_rows, jac_rows.T @ residual_rows
    plain = flag_outliers(whitened_residual, whitened_jac, problem.visible)
    shortcut = flag_outliers(whitened_residual, whitened_jac, problem.visible, normal_equations=known)
    np.testing.assert_allclose(shortcut.statistic, plain.statistic, rtol=1e-9)
    assert shortcut.flagged.tolist() == plain.flagged.tolist() and shortcut.rounds == plain.rounds


def _blas_threads() -> list[int]:
    return [pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas"]


@pytest.mark.skipif(not _blas_threads(), reason="no BLAS found by threadpoolctl in this process")
def test_one_blas_thread_restores_the_count() -> None:
    with threadpool_limits(limits=2, user_api="blas"):  # a known count, whatever the machine's
        before = _blas_threads()
        with one_blas_thread():
            with one_blas_thread():  # nested: the inner one restores 1
                assert set(_blas_threads()) == {1}
            assert set(_blas_threads()) == {1}
        assert _blas_threads() == before
