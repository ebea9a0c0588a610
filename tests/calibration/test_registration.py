"""Registering a new set-up with the calibration frozen (issue 23, deliverables 1 and 2).

The sessions are measured on the simulator's true arm through a moved tracker (600 mm and 30 deg
away) with a moved probe (registration_sessions.py). The checks are independent of the fit: the
truth the simulator used, brute-force perturbations of the result, and hand-made degenerate poses.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from mdhcal.calibration import TrackerRegistration, evaluate, register, spread_poses
from mdhcal.exceptions import ImpossibleData, InputError
from mdhcal.model.rotations import xyz_rpy_from_transform
from mdhcal.workflow import validate

from . import registration_sessions as sessions


@pytest.fixture(scope="module")
def calibration():
    return sessions.calibration()


@pytest.fixture(scope="module")
def spread(calibration):
    """A 30-pose session of the moved set-up."""
    return sessions.session(sessions.spread_q(30, 11), 11)


def _true_calibration(calibration):
    truth = TrackerRegistration.of(sessions.true_registration(calibration, sessions.moved_tracker()), np.zeros(6))
    return replace(calibration, registration=truth, target_offsets=sessions.true_offsets(calibration))


def _chi2(calibration, data, registration, xyz, rpy, offsets) -> float:
    moved = replace(registration.apply(calibration), registration=TrackerRegistration(xyz, rpy), target_offsets=offsets)
    return float(np.sum(moved.residuals(data)[data.visible] ** 2))


def test_registration_is_the_least_squares_minimum(calibration, spread):
    registration = register(calibration, spread, 10)
    rows = spread.subset(registration.rows)
    xyz, rpy = xyz_rpy_from_transform(registration.transform_tracker_to_base)
    best = _chi2(calibration, rows, registration, xyz, rpy, registration.target_offsets)
    rng = np.random.default_rng(0)
    for _ in range(12):  # every small move of the registered numbers raises the sum of squares
        dx, dr, do = rng.normal(0, 2e-6, 3), rng.normal(0, 1e-6, 3), rng.normal(0, 2e-6, (1, 3))
        assert _chi2(calibration, rows, registration, xyz + dx, rpy + dr, registration.target_offsets + do) > best


def test_registration_finds_the_moved_tracker_and_probe(calibration, spread):
    registration = register(calibration, spread, 10)
    true_xyz, true_rpy = xyz_rpy_from_transform(sessions.true_registration(calibration, sessions.moved_tracker()))
    xyz, rpy = xyz_rpy_from_transform(registration.transform_tracker_to_base)
    assert np.all(np.abs(xyz - true_xyz) < 5 * registration.xyz_std + 5e-6)
    assert np.all(np.abs(rpy - true_rpy) < 5 * registration.rpy_std + 2e-6)
    assert np.all(np.abs(registration.target_offsets - sessions.true_offsets(calibration)) < 2e-5)
    assert registration.notes == () and registration.held == ()
    assert len(registration.pose_ids) == 10 and "kinematic: 25" in registration.frozen


def test_validate_scores_the_rest_through_the_registration(calibration, spread):
    check = validate(calibration, spread, register=10)
    assert check.n_poses == 20 and not set(check.registration.pose_ids) & set(check.evaluation.labels)
    rest = spread.subset(~np.isin(np.arange(len(spread)), check.registration.rows))
    true_rmse = evaluate(rest, _true_calibration(calibration)).after.total.rmse
    assert check.after.total.rmse < 1.4 * true_rmse  # Cramer-Rao: about 1.14 for 9 numbers on 10 poses
    assert check.after.total.rmse < 3e-5
    payload = check.to_dict()["registration"]
    assert payload["n_poses"] == 10 and payload["frame"] == "tracker" and len(payload["target_offsets_mm"]) == 1


def test_validate_takes_a_registration_and_pose_ids(calibration, spread):
    ids = list(spread.pose_ids[:8])
    by_ids = validate(calibration, spread, register=ids)
    passed = validate(calibration, spread, register=register(calibration, spread, ids))
    assert by_ids.registration.pose_ids == tuple(ids) and by_ids.n_poses == passed.n_poses == 22
    assert by_ids.after.total.rmse == passed.after.total.rmse


def test_spread_poses_are_deterministic_and_spread(calibration, spread):
    rows = spread_poses(calibration, spread, 10)
    assert np.array_equal(rows, spread_poses(calibration, spread, 10)) and len(set(rows)) == 10
    flange = calibration.flange_pose(spread.q)[:, :3, 3]

    def nearest(chosen):
        d = np.linalg.norm(flange[chosen, None] - flange[None, chosen], axis=2)
        return np.min(d[~np.eye(len(chosen), dtype=bool)])

    assert nearest(rows) > nearest(np.arange(10))  # farther apart than the first ten
    assert np.array_equal(spread_poses(calibration, spread, 99), np.arange(30))


def test_one_orientation_keeps_the_offset_with_a_note(calibration):
    data = sessions.session(sessions.one_orientation_q(24, 3), 5)
    check = validate(calibration, data, register=10)
    registration = check.registration
    assert len(registration.notes) == 1 and "target1_x, target1_y, target1_z merge with base_t" in registration.notes[0]
    assert np.allclose(registration.target_offsets, calibration.target_offsets, atol=1e-9)  # its previous value
    rest = data.subset(~np.isin(np.arange(len(data)), registration.rows))
    assert check.after.total.rmse < 1.4 * evaluate(rest, _true_calibration(calibration)).after.total.rmse


def test_a_straight_line_keeps_the_turn_about_it_with_a_note(calibration):
    data = sessions.session(sessions.line_q(24, 4), 6)
    check = validate(calibration, data, register=10)
    notes = check.registration.notes
    assert any("the turn about" in n and "base_rx" in n for n in notes), notes
    axis = np.array([float(v) for v in notes[-1].split("the turn about (")[1].split(")")[0].split(",")])
    line = np.array([1.0, 0.5, -0.3]) / np.linalg.norm([1.0, 0.5, -0.3])  # in the true base frame
    assert abs(abs(axis @ line) - 1) < 1e-3
    rest = data.subset(~np.isin(np.arange(len(data)), check.registration.rows))
    assert check.after.total.rmse < 1.4 * evaluate(rest, _true_calibration(calibration)).after.total.rmse


def test_points_of_another_arm_are_refused(calibration, spread):
    points = np.array(spread.points)
    points[:, :, 2] *= 1.01  # 1 % off in z: 10-20 mm over the workspace
    with pytest.raises(ImpossibleData, match="cannot be this arm's"):
        register(calibration, replace(spread, points=points), 10)


def test_a_gross_registering_pose_is_refused_by_name(calibration, spread):
    rows = spread_poses(calibration, spread, 10)
    points = np.array(spread.points)
    points[rows[4]] += 0.002
    with pytest.raises(ImpossibleData, match=f"registering pose {spread.pose_ids[rows[4]]} .*gross error"):
        register(calibration, replace(spread, points=points), 10)


def test_too_few_or_unknown_poses_are_refused(calibration, spread):
    with pytest.raises(InputError, match="2 registering poses; the tracker frame needs at least 3"):
        register(calibration, spread, list(spread.pose_ids[:2]))
    with pytest.raises(InputError, match="no pose 'nope'"):
        register(calibration, spread, ["nope"])


@pytest.mark.slow
def test_acceptance_ten_seeds_of_a_moved_tracker():
    """Issue 23: K = 10 re-registration reproduces the full session's within 3 of its own sigmas.

    "The scored RMSE on the rest" is validate's: the model against the measured points, as the user
    runs it; "scoring with the true registration" is the same validate through the true tracker. The
    noise is in both, so the registration's own uncertainty (9 numbers from 3K coordinates) adds about
    3 / K of the scored variance: its Cramer-Rao bound is 1.12 at K = 10 (a translation alone: 1.049),
    within 5 % only from about K = 30. The test asserts that the registration reaches the bound at
    K = 10 (within 5 %), and the issue's 5 % at K = 30. scripts/registration_acceptance.py prints the
    figures, and the noise-free reading beside them.
    """
    figures = [sessions.acceptance_figures(seed) for seed in range(10)]
    assert max(f["z_max"] for f in figures) <= 3.0
    ratio = np.mean([f["ratio_measured"] for f in figures])
    bound = np.mean([f["crb_measured"] for f in figures])
    assert abs(ratio / bound - 1.0) < 0.05 and bound > 1.05  # efficient; and the 5 % lies below the bound
    at_30 = [sessions.acceptance_figures(seed, k=30) for seed in range(10)]
    assert np.mean([f["ratio_measured"] for f in at_30]) < 1.05
    assert max(f["z_max"] for f in at_30) <= 3.0


def test_an_update_from_one_orientation_keeps_what_it_cannot_see(calibration):
    from mdhcal.workflow import update

    data = sessions.session(sessions.one_orientation_q(12, 3), 5)
    outcome = update(calibration, data)  # was refused: rank below 0.9 of the model's
    result = outcome.result
    assert result.held and not result.problems()
    note = [w for w in result.warnings if "the new poses cannot see" in w]
    assert len(note) == 1 and result.held[0] in note[0] and "keep their previous value" in note[0]
    previous = dict(zip(calibration.parameters.names, calibration.values, strict=True))
    updated = dict(zip(outcome.calibration.parameters.names, outcome.calibration.values, strict=True))
    assert all(updated[n] == previous[n] for n in result.held if n in previous and not n.startswith(("base", "target")))
    assert outcome.calibration.identification.warnings == ()  # nothing untrusted recorded


def test_view_draws_the_points_through_the_sessions_registration(calibration, spread):
    from mdhcal.workflow import view

    scene = view(calibration, spread, register=10)
    miss = np.linalg.norm(scene.measured - scene.predicted_after, axis=1)
    assert np.sqrt(np.mean(miss**2)) < 3e-5  # through the calibration session's tracker: metres off
    unregistered = view(calibration, spread)
    assert np.min(np.linalg.norm(unregistered.measured - unregistered.predicted_after, axis=1)) > 0.1


def test_registering_every_pose_leaves_none_to_score(calibration, spread):
    with pytest.raises(InputError, match="all 30 poses register the session: none is left to score"):
        validate(calibration, spread, register=99)
    with pytest.raises(InputError, match="1 registering poses; the tracker frame needs at least 3"):
        register(calibration, spread, spread.pose_ids[0])  # one id, not its characters
