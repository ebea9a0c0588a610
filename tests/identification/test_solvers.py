"""How the solvers stop: only the convergence test reports converged; every other exit says why it stopped."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest

from mdhcal import MdhRobot, MdhTable
from mdhcal.exceptions import IdentificationError
from mdhcal.identification import solvers
from mdhcal.identification._uncertainty import normal_inverse
from mdhcal.identification.problem import IdentificationProblem, build_identification_problem
from mdhcal.identification.result import identify
from mdhcal.identification.solvers import StopReason, solve
from mdhcal.simulation import corrupt, simulate_experiment

OFFSET = np.array([0.06, 0.04, 0.1])  # [m] the sphere of the paper's experiment


@pytest.fixture(scope="module")
def experiment(table: MdhTable):
    return simulate_experiment(table, target_offset=OFFSET, seed=3)


@pytest.fixture(scope="module")
def problem(table: MdhTable, experiment) -> IdentificationProblem:
    return build_identification_problem(
        MdhRobot.from_table(table).with_target_offset(OFFSET), experiment.identification
    )


class _UphillJacobian(IdentificationProblem):
    """The problem with the sign of its Jacobian flipped: every step the model proposes raises the cost."""

    def whitened(self, x, residual, jac, poses, weights=None, consistent=False, overwrite=False):
        residual, jac = super().whitened(x, residual, jac, poses, weights, consistent, overwrite)
        return residual, -jac  # the rows of stacked() and of the blocked passes alike


def _uphill(problem: IdentificationProblem) -> IdentificationProblem:
    return _UphillJacobian(**{f.name: getattr(problem, f.name) for f in fields(problem) if f.init})


def _cost(problem: IdentificationProblem, x: np.ndarray) -> float:
    residual, _ = problem.stacked(x)
    return float(residual @ residual)


@pytest.mark.parametrize("method", ["damped", "ls", "gd"])
def test_a_solver_that_meets_its_tolerance_reports_converged(problem, method: str) -> None:
    solution = solve(problem, method=method, tolerance=1e-3 if method == "gd" else 1e-10)
    assert solution.converged and solution.stop_reason is StopReason.CONVERGED
    assert len(solution.history) - 1 < (2000 if method == "gd" else 100)  # before the cap
    assert _cost(problem, solution.values) < 1e-2 * _cost(problem, np.zeros(len(problem.parameters)))


@pytest.mark.parametrize("method", ["damped", "ls", "gd"])
def test_the_iteration_cap_is_not_convergence(problem, method: str) -> None:
    solution = solve(problem, method=method, max_iterations=1)
    assert not solution.converged and solution.stop_reason is StopReason.MAX_ITERATIONS
    assert len(solution.history) == 2  # the start and one step
    converged = solve(problem, method="damped")
    assert _cost(problem, solution.values) > (1 + 1e-3) * _cost(problem, converged.values)  # really not there yet


def test_damped_steps_that_never_lower_the_cost_stop_at_the_damping_limit(problem) -> None:
    uphill = _uphill(problem)
    solution = solve(uphill, method="damped", initial_damping=1e-3)
    assert not solution.converged and solution.stop_reason is StopReason.DAMPING_LIMIT
    assert not any(h.accepted for h in solution.history[1:])
    dampings = np.array([h.damping for h in solution.history[1:]])  # lambda grew 10x per rejection up to the bound
    np.testing.assert_allclose(dampings, 1e-3 * 10.0 ** np.arange(len(dampings)), rtol=1e-9)
    assert dampings[-2] * 10 <= solvers.MAX_DAMPING < dampings[-1] * 10
    np.testing.assert_array_equal(solution.values, np.zeros(len(problem.parameters)))  # no step was taken


def test_gradient_descent_without_a_descent_step_reports_a_failed_line_search(problem) -> None:
    solution = solve(_uphill(problem), method="gd")
    assert not solution.converged and solution.stop_reason is StopReason.LINE_SEARCH_FAILED
    assert len(solution.history) == 2 and not solution.history[-1].accepted
    assert solution.history[-1].damping < 1e-9  # halved far below any useful step size before it gave up
    np.testing.assert_array_equal(solution.values, np.zeros(len(problem.parameters)))


def test_robust_weights_that_do_not_settle_are_not_convergence(table: MdhTable, experiment, monkeypatch) -> None:
    rng = np.random.default_rng(11)
    dirty = corrupt(experiment.identification, [3, 20, 41], rng, 1.0, 3.0)
    problem = build_identification_problem(MdhRobot.from_table(table).with_target_offset(OFFSET), dirty)
    settled = solve(problem, loss="huber")
    assert settled.converged and settled.stop_reason is StopReason.CONVERGED
    assert settled.weights[[3, 20, 41]].max() < 0.5  # the outliers were down-weighted over several rounds
    monkeypatch.setattr(solvers, "IRLS_ROUNDS", 1)
    once = solve(problem, loss="huber")
    assert not once.converged and once.stop_reason is StopReason.REWEIGHTING_LIMIT
    assert "after 1 reweightings" in once.stop_reason.explanation


def test_the_result_carries_the_reason(problem) -> None:
    result = identify(problem, max_iterations=1)
    assert not result.converged and result.stop_reason is StopReason.MAX_ITERATIONS
    assert result.stop_reason.value == "max_iterations"
    # no convergence makes the result untrustworthy: a problem, and the first warning
    assert [p.code for p in result.problems()] == ["not_converged"]
    assert (
        result.warnings[0]
        == "not trustworthy: not converged (max_iterations): the solver did not converge within its iteration cap"
    )
    assert result.iterations == 1
    uphill = identify(_uphill(problem))
    assert uphill.stop_reason is StopReason.DAMPING_LIMIT
    assert any("no step lowered the cost" in w for w in uphill.warnings)
    good = identify(problem)
    assert good.converged and good.stop_reason is StopReason.CONVERGED and good.stop_reason.value == "converged"
    assert good.problems() == () and not any(w.startswith("not trustworthy") for w in good.warnings)


def test_the_covariance_is_the_inverse_normal_matrix_by_cholesky_or_lu(problem, rng) -> None:
    solution = solve(problem)
    residual, jac = problem.stacked(solution.values)
    free = solution.free
    normal = jac[:, free].T @ jac[:, free] + problem.prior_precision[np.ix_(free, free)]
    factor = float(residual @ residual) / (len(residual) - len(free))
    np.testing.assert_allclose(solution.covariance, np.linalg.inv(normal) * factor, rtol=1e-9, atol=0.0)
    assert solution.variance_factor == pytest.approx(factor, rel=1e-12)
    indefinite = np.diag([2.0, -4.0, 8.0])  # Cholesky rejects it; LU inverts it
    np.testing.assert_allclose(normal_inverse(indefinite), np.diag([0.5, -0.25, 0.125]), rtol=1e-15)
    a = rng.normal(size=(40, 6))
    np.testing.assert_allclose(normal_inverse(a.T @ a) @ (a.T @ a), np.eye(6), atol=1e-12)
    with pytest.raises(IdentificationError, match="normal matrix is singular at the solution"):
        normal_inverse(np.zeros((3, 3)))
