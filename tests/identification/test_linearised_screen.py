"""The forward steps' screen: bordered solves against plain least squares, and the batched screen against
the per-subset linearised CV RMSE."""

from __future__ import annotations

import numpy as np

from mdhcal.identification import IdentificationOptions
from mdhcal.identification._bordered import bordered_solutions
from mdhcal.identification._linearised_folds import LinearisedFolds
from mdhcal.identification.folds import pose_folds
from mdhcal.identification.parameters import ParameterSet
from mdhcal.identification.problem import build_identification_problem
from mdhcal.model.robot import MdhRobot
from mdhcal.resources import load_default_table
from mdhcal.simulation import sample_poses, simulate_measurements, true_table


def test_bordered_solutions_are_least_squares_and_refuse_a_dependent_column() -> None:
    rng = np.random.default_rng(11)
    jac = rng.normal(size=(60, 9)) * np.logspace(-3, 3, 9)  # columns of very different norms
    jac[:, 8] = jac[:, 0] * 2.0 - jac[:, 1]  # column 8: a combination of base columns 0 and 1
    b = rng.normal(size=60)
    base, candidates = np.array([0, 1, 2, 3]), np.array([4, 5, 6, 7, 8])
    y_base, y_own, exact = bordered_solutions(jac.T @ jac, jac.T @ b, base, candidates)
    assert exact.tolist() == [True, True, True, True, False]
    for r, c in enumerate(candidates[:4]):
        columns = np.append(base, c)
        expected = np.linalg.lstsq(jac[:, columns], b, rcond=None)[0]
        np.testing.assert_allclose(np.append(y_base[:, r], y_own[r]), expected, rtol=1e-8)


def test_the_batched_screen_is_each_subsets_linearised_cv_rmse() -> None:
    table = load_default_table()
    nominal = MdhRobot.from_table(table, np.array([0.06, 0.04, 0.1]))
    rng = np.random.default_rng(12)
    q = sample_poses(table, 30, rng, robot=nominal)
    data = simulate_measurements(nominal.with_table(true_table(table, "table5")[0]), q, rng, scale={2: 2e-4})
    problem = build_identification_problem(nominal, data, None, IdentificationOptions(scale=(1, 2, 3), harmonic=(1,)))
    screen = LinearisedFolds(problem, pose_folds(data.q, 5, 0))
    chosen = ParameterSet(problem.parameters.parameters[:10])
    remaining = list(problem.parameters.parameters[10:])
    batched = screen.screen(chosen, remaining)
    one_by_one = [screen.rmse(chosen + ParameterSet((p,))) for p in remaining]
    np.testing.assert_allclose(batched, one_by_one, rtol=1e-10)
