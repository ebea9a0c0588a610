"""The one home of the folds and the CV RMSE: the model choice, the forward selection and the screen agree."""

from __future__ import annotations

import numpy as np
import pytest

from mdhcal.identification._linearised_folds import LinearisedFolds
from mdhcal.identification.cross_validation import choose_model
from mdhcal.identification.folds import (
    CvScore,
    cross_validated_rmse,
    find_sweeps,
    fold_errors,
    make_folds,
    pooled_rmse,
    pose_folds,
)
from mdhcal.identification.parameters import ParameterSet
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.selection import forward_selection
from mdhcal.simulation import sample_poses, simulate_measurements

from ..helpers import joint_sweeps


def _sweeps(cell, length: int = 6, seed: int = 4):
    """One sweep per joint from a common pose, over +-40 deg each, then 6 random poses."""
    return joint_sweeps(cell, (length,) * 6, seed, n_random=6)


def test_the_forward_selection_holds_out_the_poses_the_model_choice_does(cell) -> None:
    """Same seed, same data: one partition, the stratified one (the selection's old default was not)."""
    table, nominal, _ = cell
    data = _sweeps(cell)
    kinematic = ParameterSet.kinematic(table)
    always = kinematic.select(["dtheta2", "dtheta3"])
    choice = choose_model(nominal, data, kinematic, subsets=False, n_folds=4, seed=2)
    selection = forward_selection(
        nominal, data, always, kinematic.without(always.names), n_folds=4, seed=2, score=lambda _: 1.0
    )
    assert len(choice.sweeps) == 6 and choice.stratified
    assert len(selection.folds) == len(choice.folds) == 4
    assert all(np.array_equal(a, b) for a, b in zip(selection.folds, choice.folds, strict=True))
    # every sweep is dealt over all 4 folds, which a plain shuffle of the 42 poses does not do
    fold_of = {int(i): k for k, fold in enumerate(choice.folds) for i in fold}
    assert all({fold_of[i] for i in sweep.poses} == {0, 1, 2, 3} for sweep in find_sweeps(data.q))
    plain = make_folds(len(data), 4, seed=2)
    assert not all(np.array_equal(a, b) for a, b in zip(plain, choice.folds))
    assert all(np.array_equal(a, b) for a, b in zip(pose_folds(data.q, 4, 2), choice.folds, strict=True))


def test_cv_score_against_numpy() -> None:
    rng = np.random.default_rng(0)
    errors = (rng.normal(size=(4, 3)), np.zeros((0, 3)), rng.normal(size=(7, 3)))
    score = CvScore.of(errors)
    squared = [float(e @ e) for fold in errors for e in fold]  # |e_k|^2, 11 of them
    mse = sum(squared) / 11
    assert score.rmse == pytest.approx(np.sqrt(mse), rel=1e-14)
    spread = np.sqrt(sum((s - mse) ** 2 for s in squared) / 10)  # sample std of |e_k|^2
    assert score.se == pytest.approx(spread / np.sqrt(11) / (2 * np.sqrt(mse)), rel=1e-12)
    assert score.fold_rmse[0] == pytest.approx(np.sqrt(sum(squared[:4]) / 4), rel=1e-14)
    assert np.isnan(score.fold_rmse[1])
    assert score.fold_rmse[2] == pytest.approx(np.sqrt(sum(squared[4:]) / 7), rel=1e-14)
    assert CvScore.of((np.ones((1, 3)),)).se == 0.0
    assert pooled_rmse(np.vstack(errors)) == score.rmse


def test_every_cv_rmse_is_the_one_of_the_refits(cell) -> None:
    """The model choice's candidates, the selection's score and the screen: one formula on the same folds."""
    table, nominal, _ = cell
    rng = np.random.default_rng(5)
    data = simulate_measurements(cell[2], sample_poses(table, 24, rng, robot=nominal), rng)
    parameters = ParameterSet.kinematic(table)
    choice = choose_model(nominal, data, parameters, subsets=False, n_folds=3, seed=1)
    (candidate,) = choice.candidates
    errors = fold_errors(nominal, data, parameters, choice.folds)
    assert cross_validated_rmse(nominal, data, parameters, choice.folds) == candidate.cv_rmse
    squared = np.concatenate([np.sum(e**2, axis=1) for e in errors])
    assert candidate.cv_rmse == pytest.approx(np.sqrt(squared.mean()), rel=1e-14)
    assert candidate.fold_rmse == CvScore.of(errors).fold_rmse
    screen = LinearisedFolds(build_identification_problem(nominal, data, parameters), choice.folds)
    linear = screen.errors(parameters)
    assert screen.rmse(parameters) == pytest.approx(np.sqrt(np.mean(np.sum(linear**2, axis=1))), rel=1e-14)
    assert screen.rmse(parameters) == pytest.approx(candidate.cv_rmse, rel=0.05)
