"""The outlier test's first round taken in the solver's last pass, and the closed-form deletion quadratic."""

from __future__ import annotations

import numpy as np
import pytest

from mdhcal import MdhRobot, load_default_table
from mdhcal.identification import _deletion
from mdhcal.identification._deletion import quadratics
from mdhcal.identification._point_units import distances, from_median
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.robust import flag_outliers
from mdhcal.identification.solvers import solve
from mdhcal.simulation import sample_poses, simulate_measurements, true_table

OFFSET = np.array([0.060, 0.040, 0.100])  # [m] sphere in the flange


def test_the_closed_form_quadratic_is_lapacks(rng) -> None:
    """e^T (I -+ H)^-1 e for one sphere (3 x 3, by the adjugate) against np.linalg.solve, both signs."""
    poses, f = 200, 9
    jac = rng.normal(size=(3 * poses, f))
    inverse = np.linalg.inv(jac.T @ jac + np.eye(f))
    refit = rng.normal(size=(poses, 3))
    sign = np.where(rng.random(poses) < 0.5, -1.0, 1.0)
    blocks = jac.reshape(poses, 3, f)
    expected = [
        e @ np.linalg.solve(np.eye(3) + s * a @ inverse @ a.T, e) for e, a, s in zip(refit, blocks, sign, strict=True)
    ]
    np.testing.assert_allclose(quadratics(refit, jac, inverse, sign), expected, rtol=1e-12)
    two = np.concatenate([blocks, blocks[::-1]], axis=1).reshape(-1, f)  # two spheres (6 x 6): by LAPACK
    both = np.concatenate([refit, refit[::-1]], axis=1)
    leverage = np.einsum("mrf,fg,msg->mrs", two.reshape(poses, 6, f), inverse, two.reshape(poses, 6, f))
    expected = [e @ np.linalg.solve(np.eye(6) - h, e) for e, h in zip(both, leverage, strict=True)]
    np.testing.assert_allclose(quadratics(both, two, inverse, -1.0), expected, rtol=1e-10)


@pytest.fixture(scope="module")
def solved():
    """A 150-pose cell without outliers, solved as identify solves it: the problem, the solution, its round."""
    table = load_default_table()
    nominal = MdhRobot.from_table(table, OFFSET)
    true = nominal.with_table(true_table(table, "table5")[0])
    rng = np.random.default_rng(4)
    data = simulate_measurements(true, sample_poses(table, 150, rng, robot=nominal), rng, target_offsets=[OFFSET])
    problem = build_identification_problem(nominal, data, target_offsets=np.array([OFFSET]))
    solution = solve(problem, outlier_round=True)
    return problem, solution, _deletion.first_round(problem, solution.values, solution.free)


def _test(problem, solution, first_round=None):
    """The outlier test at the solution, with its own pass over the Jacobian or with the given first round."""
    x, free = solution.values, solution.free

    def jacobian(poses: slice) -> np.ndarray:
        _, jac = problem.evaluate_poses(x, poses)
        return jac[..., free] / problem.sigma[poses][..., None, None]

    residuals = problem.residuals(x) / problem.sigma[..., None]
    prior = problem.prior_precision[np.ix_(free, free)]
    return flag_outliers(residuals, jacobian, problem.visible, prior, first_round=first_round)


def test_the_last_pass_takes_the_first_round(solved) -> None:
    """The round the solver's last pass took: q_i with M and the step of the point before, within 1e-6 of the
    test's own pass at the solution; the same flags and noise."""
    problem, solution, first = solved
    assert solution.converged and first is not None
    own, taken = _test(problem, solution), _test(problem, solution, (first[0].copy(), first[1]))
    assert taken.rounds == own.rounds == 1
    assert np.array_equal(taken.flagged, own.flagged)
    np.testing.assert_allclose(taken.statistic, own.statistic, rtol=1e-6)
    assert taken.noise == pytest.approx(own.noise, rel=1e-9)
    assert _deletion.first_round(problem, solution.values, solution.free) is None  # taken once, then forgotten


def test_no_round_without_the_option_or_at_another_point(solved) -> None:
    problem, solution, _ = solved
    plain = solve(problem)
    assert _deletion.first_round(problem, plain.values, plain.free) is None
    solve(problem, outlier_round=True)
    assert _deletion.first_round(problem, solution.values + 1e-9, solution.free) is None  # another x: not used


def test_distances_are_numpys_to_the_bit(rng) -> None:
    """The point check's distances, a coordinate or a block of rows at a time, are the whole-array formulas'."""
    points, others = rng.normal(size=(70001, 3)), rng.normal(size=(70001, 3))
    assert np.array_equal(distances(points, others), np.linalg.norm(points - others, axis=1))
    offsets = points - np.median(points, axis=0)
    assert np.array_equal(from_median(points), np.sqrt(np.einsum("ki,ki->k", offsets, offsets)))
