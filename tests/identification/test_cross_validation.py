"""The model choice by cross-validation: seeded folds of whole poses, sweeps, extrapolation, the CV RMSE itself."""

from __future__ import annotations

import numpy as np
import pytest

from mdhcal.identification._linearised_folds import LinearisedFolds
from mdhcal.identification.cross_validation import (
    Candidate,
    Family,
    _choose,
    choose_model,
    family_of,
    gravity_joints,
    model_families,
)
from mdhcal.identification.folds import find_extrapolations, find_sweeps, fold_errors, make_folds, sweeps_in_one_fold
from mdhcal.identification.parameters import ParameterSet, apply_errors, kinematic_parameter
from mdhcal.identification.problem import build_identification_problem
from mdhcal.measurements import MeasurementSet
from mdhcal.model.robot import MdhRobot
from mdhcal.simulation import sample_poses, simulate_measurements
from mdhcal.units import DEG

from ..helpers import SPHERE_OFFSET, joint_sweeps

OFFSET = SPHERE_OFFSET  # [m] the cell fixture's sphere


def _offsets(spheres: int) -> np.ndarray:
    return OFFSET + 0.05 * np.arange(spheres)[:, None] * np.array([1.0, -1.0, 0.5])


def _random(cell, n: int, seed: int, spheres: int = 1) -> MeasurementSet:
    table, nominal, true = cell
    rng = np.random.default_rng(seed)
    q = sample_poses(table, n, rng, robot=nominal)
    return simulate_measurements(true, q, rng, target_offsets=_offsets(spheres))


def _sweeps(cell, lengths=(8, 8, 8, 8, 8, 8), seed: int = 4) -> MeasurementSet:
    """One sweep per joint from a common pose, each over +-40 deg, in a row: the way cells often measure."""
    return joint_sweeps(cell, lengths, seed)


def test_folds_are_seeded_and_partition_whole_poses() -> None:
    folds = make_folds(53, 5, seed=3)
    again = make_folds(53, 5, seed=3)
    other = make_folds(53, 5, seed=4)
    assert all(np.array_equal(a, b) for a, b in zip(folds, again))
    assert not all(np.array_equal(a, b) for a, b in zip(folds, other))
    assert np.array_equal(np.sort(np.concatenate(folds)), np.arange(53))  # every pose exactly once
    assert sorted(len(f) for f in folds) == [10, 10, 11, 11, 11]
    # without sweeps: the split forward_selection has always used (seeded permutation, array_split)
    expected = np.array_split(np.random.default_rng(3).permutation(53), 5)
    assert all(np.array_equal(f, np.sort(e)) for f, e in zip(folds, expected))


def test_fold_errors_hold_out_every_sphere_of_a_pose(cell) -> None:
    """With 3 spheres per pose, a fold's held-out errors are exactly its poses' 3 spheres each."""
    data = _random(cell, 15, seed=2, spheres=3)
    _, nominal, _ = cell
    folds = make_folds(len(data), 3, seed=0)
    parameters = ParameterSet.kinematic(nominal.table).select(["dtheta2", "dtheta3", "da2", "dd1"])
    errors = fold_errors(nominal, data, parameters, folds, target_offsets=_offsets(3))
    assert [len(e) for e in errors] == [3 * len(f) for f in folds]


def _fd_jacobian(robot: MdhRobot, parameters: ParameterSet, x, q, step: float = 1e-7):
    """d(point)/dx by central differences of the forward kinematics, shape (3M, P)."""
    from mdhcal.identification.jacobian import predict_points

    def points(values):
        return predict_points(robot.with_table(apply_errors(robot.table, parameters, values)), q, OFFSET[None])

    columns = []
    for k in range(len(x)):
        dx = np.zeros(len(x))
        dx[k] = step
        columns.append(((points(x + dx) - points(x - dx)) / (2 * step)).reshape(-1))
    return points(x).reshape(-1), np.column_stack(columns)


def test_cv_rmse_of_a_fold_equals_a_plain_gauss_newton_refit(cell) -> None:
    """Fold 1 of the geometric candidate, recomputed: Gauss-Newton with numpy lstsq on the training poses."""
    table, nominal, _ = cell
    data = _random(cell, 30, seed=5)
    parameters = ParameterSet.kinematic(table)
    choice = choose_model(nominal, data, parameters, subsets=False, n_folds=3, seed=1)
    candidate = choice.best
    assert candidate.name == "geometric" and len(candidate.fold_rmse) == 3
    fold = choice.folds[0]
    train = np.setdiff1d(np.arange(len(data)), fold)
    x = np.zeros(len(parameters))
    for _ in range(6):
        model, jac = _fd_jacobian(nominal, parameters, x, data.q[train])
        x = x + np.linalg.lstsq(jac, data.points[train].reshape(-1) - model, rcond=1e-9)[0]
    predicted, _ = _fd_jacobian(nominal, parameters, x, data.q[fold])
    errors = data.points[fold].reshape(-1, 3) - predicted.reshape(-1, 3)
    expected = np.sqrt(np.mean(np.sum(errors**2, axis=1)))
    assert 1e-5 < expected < 5e-5  # near sqrt(3) sigma: the refit took
    assert candidate.fold_rmse[0] == pytest.approx(expected, rel=2e-3)
    overall = np.sqrt(np.mean([f**2 * len(k) for f, k in zip(candidate.fold_rmse, choice.folds)]) * 3 / len(data))
    assert candidate.cv_rmse == pytest.approx(overall, rel=1e-9)


def test_linearised_folds_agree_with_refits(cell) -> None:
    """The screen of the forward selection: within a few per cent of the refitted CV RMSE."""
    table, nominal, _ = cell
    data = _random(cell, 40, seed=6)
    parameters = ParameterSet.kinematic(table)
    folds = make_folds(len(data), 5, seed=0)
    refit = np.vstack(fold_errors(nominal, data, parameters, folds))
    linear = LinearisedFolds(build_identification_problem(nominal, data, parameters), folds).errors(parameters)
    assert linear.shape == refit.shape
    rms = float(np.sqrt(np.mean(np.sum(refit**2, axis=1))))
    assert float(np.sqrt(np.mean(np.sum(linear**2, axis=1)))) == pytest.approx(rms, rel=0.03)


def test_sweeps_are_found_and_dealt_over_every_fold(cell) -> None:
    data = _sweeps(cell)
    sweeps = find_sweeps(data.q)
    assert [s.joint for s in sweeps] == [1, 2, 3, 4, 5, 6]
    assert [sorted(s.poses) for s in sweeps] == [list(range(8 * j, 8 * j + 8)) for j in range(6)]
    folds = make_folds(len(data), 5, seed=0, sweeps=sweeps)
    assert np.array_equal(np.sort(np.concatenate(folds)), np.arange(48))
    fold_of = {int(i): k for k, f in enumerate(folds) for i in f}
    for sweep in sweeps:
        assert {fold_of[i] for i in sweep.poses} == set(range(5))  # every fit sees every sweep
        neighbours = zip(sweep.poses[:-1], sweep.poses[1:])
        assert all(fold_of[a] != fold_of[b] for a, b in neighbours)
    assert sweeps_in_one_fold(sweeps, folds) == ()
    assert find_extrapolations(data.q, folds) == ()  # a held-out end lies one step (1/7) beyond its fit


def test_a_sweep_left_out_is_named_as_extrapolation(cell) -> None:
    data = _sweeps(cell)
    sweeps = find_sweeps(data.q)
    by_sweep = tuple(np.array(sorted(s.poses)) for s in sweeps)  # leave-one-sweep-out
    assert sweeps_in_one_fold(sweeps, by_sweep) == sweeps
    found = find_extrapolations(data.q, by_sweep)
    # its fit saw the sweep's joint at one value (the common pose): every pose of the sweep more than
    # 20 % of the 80 deg range from it is named, all but the two at +-5.7 deg
    expected = {(i, j + 1) for j in range(6) for i in range(8 * j, 8 * j + 8) if i % 8 not in (3, 4)}
    assert {(e.pose, e.joint) for e in found} == expected
    worst = found[0]
    assert worst.fraction == pytest.approx(0.5, rel=1e-6)  # 40 deg beyond, of a range of 80 deg
    assert worst.beyond == pytest.approx(40 * DEG, rel=1e-6)


def test_a_short_sweep_makes_the_choice_rest_on_extrapolation(cell) -> None:
    """A 3-pose sweep of joint 6 cannot reach every fold: its held-out ends are 40 deg beyond their fit."""
    table, nominal, _ = cell
    data = _sweeps(cell, lengths=(8, 8, 8, 8, 8, 3))
    choice = choose_model(nominal, data, ParameterSet.kinematic(table), subsets=False)
    assert choice.stratified and [s.joint for s in choice.sweeps] == [1, 2, 3, 4, 5, 6]
    assert choice.rests_on_extrapolation
    assert {e.joint for e in choice.extrapolations} == {6}
    assert {e.pose for e in choice.extrapolations} == {40, 42}  # the two ends of the short sweep


def test_the_one_standard_error_rule() -> None:
    def candidate(name: str, n: int, rmse: float, se: float) -> Candidate:
        parameters = ParameterSet(tuple(kinematic_parameter("d", k) for k in range(1, n + 1)))
        return Candidate(name, name, parameters, rmse, (rmse,), se)

    small, large = candidate("small", 3, 1.04, 0.05), candidate("large", 6, 1.00, 0.05)
    assert _choose([large, small]) == 1  # within one se of the lowest: the smaller model
    assert _choose([large, candidate("small", 3, 1.06, 0.05)]) == 0  # beyond it: the better one
    assert _choose([candidate("failed", 2, float("inf"), float("inf")), large]) == 1
    tied = candidate("tied", 3, 1.04 * (1.0 + 1e-12), 0.05)  # an equivalent model: the same RMSE to round-off
    assert _choose([large, tied, small]) == 1 and _choose([large, small, tied]) == 1  # the earlier of the tie
    assert _choose([large, candidate("lower", 3, 1.04 * (1.0 - 1e-6), 0.05), small]) == 1  # beyond round-off
    assert _choose([large, small, candidate("lower", 3, 1.04 * (1.0 - 1e-6), 0.05)]) == 2


def test_families_are_defined_once_simplest_first() -> None:
    gravity = ParameterSet((kinematic_parameter("d", 1),))
    scale = ParameterSet((kinematic_parameter("a", 1),))
    names = [f.name for f in model_families(gravity, scale)]
    assert names == ["geometric", "geometric + gravity", "geometric + scale", "geometric + gravity + scale"]
    assert [f.name for f in model_families(None, scale)] == ["geometric", "geometric + scale"]
    assert model_families()[0] == Family("geometric", ParameterSet(()))


def test_gravity_data_choose_the_gravity_family(cell) -> None:
    """One seed of scripts/bench_select.py's acceptance, without subsets: the generating family wins."""
    from mdhcal.identification.parameters import GRAVITY

    table, nominal, true = cell
    rng = np.random.default_rng(11)
    q = sample_poses(table, 40, rng, robot=nominal)
    payload = np.array([0.0, 210.0])[np.arange(40) % 2]
    data = simulate_measurements(true, q, rng, payload_kg=payload, compliance={2: 5e-8, 3: 1e-7})
    gravity = build_identification_problem(nominal, data, None, gravity=(2, 3)).parameters.group(GRAVITY)
    choice = choose_model(nominal, data, ParameterSet.kinematic(table), model_families(gravity), subsets=False)
    rmse = {c.name: c.cv_rmse for c in choice.candidates}
    assert choice.best.name == "geometric + gravity"
    assert rmse["geometric"] > 10 * rmse["geometric + gravity"]


def test_default_gravity_joints_are_those_off_the_vertical(cell) -> None:
    """Joint 1 of the default robot turns about the base's vertical z: no gravity torque; 2 to 6 are off it."""
    table, nominal, _ = cell
    q = sample_poses(table, 20, np.random.default_rng(1), robot=nominal)
    z_axes = nominal.joint_placements(q)[:, :, :3, 2]  # MD-H: each joint turns about its frame's z
    tilt = np.degrees(np.arccos(np.clip(np.abs(z_axes[..., 2]), 0.0, 1.0)))  # (M, n) from the vertical
    expected = tuple(int(j) + 1 for j in np.flatnonzero(np.mean(tilt > 1.0, axis=0) > 0.5))
    assert expected == (2, 3, 4, 5, 6)
    assert gravity_joints(nominal, q) == expected
    # with joints 2, 3 and 5 at poses that hold the wrist axis (joint 4) vertical in 12 of 20 poses, it drops out
    upright = q.copy()
    upright[:12, 1], upright[:12, 2] = 0.0, 0.0
    wrist = nominal.joint_placements(upright)[:, 3, :3, 2]
    vertical = np.degrees(np.arccos(np.clip(np.abs(wrist[:, 2]), 0.0, 1.0))) < 1.0
    assert (vertical.sum() > 10) == (4 not in gravity_joints(nominal, upright))


def test_family_of_names_the_groups_a_subset_holds() -> None:
    from mdhcal.identification.parameters import parameter_from_name

    def columns(*names: str) -> ParameterSet:
        return ParameterSet(tuple(parameter_from_name(n) for n in names))

    families = model_families(columns("g2_m3", "g3_m3"), columns("s1", "s2"))
    assert family_of(columns("dtheta1", "base_tx"), families) == "geometric"
    assert family_of(columns("dtheta1", "g3_m3"), families) == "geometric + gravity"
    assert family_of(columns("dtheta1", "s2"), families) == "geometric + scale"
    assert family_of(columns("g2_m3", "s1"), families) == "geometric + gravity + scale"


def test_a_gravity_subset_takes_only_the_columns_that_predict(cell) -> None:
    """Deflection on joints 2 and 3 only, gravity offered on 2 to 6: the subset keeps a few columns, mostly of 2, 3."""
    from mdhcal.identification.parameters import GRAVITY

    table, nominal, true = cell
    rng = np.random.default_rng(12)
    q = sample_poses(table, 40, rng, robot=nominal)
    data = simulate_measurements(true, q, rng, compliance={2: 5e-8, 3: 1e-7})
    gravity = build_identification_problem(nominal, data, None, gravity=(2, 3, 4, 5, 6)).parameters.group(GRAVITY)
    assert {p.index for p in gravity} == {2, 3, 4, 5, 6}
    choice = choose_model(nominal, data, ParameterSet.kinematic(table), model_families(gravity))
    by_name = {c.name: c for c in choice.candidates}
    subset = by_name["geometric + gravity, forward subset"]
    kept = subset.parameters.group(GRAVITY)
    assert 0 < len(kept) < len(gravity) / 3
    assert sum(p.index <= 3 for p in kept) > 2 * sum(p.index > 3 for p in kept)  # mostly the deflecting joints'
    assert subset.family == "geometric + gravity"
    assert subset.cv_rmse < by_name["geometric + gravity"].cv_rmse  # the extra joints' columns only fit noise
    assert subset.cv_rmse < 0.2 * by_name["geometric"].cv_rmse


def test_a_step_beyond_the_noise_is_a_paired_gain_of_two_standard_errors(cell) -> None:
    """LinearisedFolds.significant against the paired statistic computed here with numpy."""
    table, nominal, _ = cell
    data = _random(cell, 30, seed=8)
    kinematic = ParameterSet.kinematic(table)
    folds = make_folds(len(data), 5, seed=0)
    screen = LinearisedFolds(build_identification_problem(nominal, data, kinematic + _scales()), folds)
    chosen = kinematic.select(["dtheta1", "dtheta2", "dtheta3", "dtheta4", "dtheta5", "dtheta6"])
    remaining = list(kinematic.without(chosen.names))
    best = remaining[int(np.argmin(screen.screen(chosen, remaining)))]  # the MD-H error forward selection adds first
    for added in (ParameterSet((best,)), _scales().select(["s6"])):  # s6: a scale error the data do not hold
        larger = chosen + added
        screen.linearise(chosen)
        gain = np.sum(screen.errors(chosen) ** 2, axis=1) - np.sum(screen.errors(larger) ** 2, axis=1)
        statistic = np.mean(gain) / (np.std(gain, ddof=1) / np.sqrt(len(gain)))
        assert screen.significant(chosen, larger) == (statistic > 2.0)
        assert (statistic > 2.0) == (list(added.names) != ["s6"])


def _scales() -> ParameterSet:
    from mdhcal.identification.parameters import scale_parameters

    return scale_parameters(range(1, 7))


def test_forward_selection_stops_at_a_step_that_is_not_significant(cell) -> None:
    from mdhcal.identification.selection import forward_selection

    table, nominal, _ = cell
    data = _random(cell, 20, seed=9)
    kinematic = ParameterSet.kinematic(table)
    always = kinematic.select(["dtheta2", "dtheta3"])
    asked = []

    def never(chosen: ParameterSet, larger: ParameterSet) -> bool:
        asked.append(larger.names)
        return False

    folds = make_folds(len(data), 4, seed=0)
    screen = LinearisedFolds(build_identification_problem(nominal, data, kinematic), folds)
    selection = forward_selection(
        nominal,
        data,
        always,
        kinematic.without(always.names),
        folds=folds,
        screen=screen.screen,
        score=screen.rmse,
        significant=never,
    )
    assert selection.parameters.names == always.names and len(asked) == 1
