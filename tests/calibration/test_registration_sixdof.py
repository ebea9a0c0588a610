"""Registering a new set-up with a 6-DoF probe: the rotations weighted by their sigma_deg (issue 23).

The checks are independent of the fit: the truth of noise-free data, a closed-form Kabsch fit of a
one-orientation session, the weighted sum of squares of brute-force perturbations (the residuals
computed by :meth:`Calibration.residuals` and :meth:`Calibration.orientation_residuals`, not by the
fit), and the simulator's truth seen through the calibration's gauge (registration_sessions.py).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from mdhcal.calibration import TrackerRegistration, register
from mdhcal.exceptions import ImpossibleData
from mdhcal.model.robot import MdhRobot
from mdhcal.model.rotations import exp_so3, log_so3, matrix_to_rpy, rpy_to_matrix, xyz_rpy_from_transform
from mdhcal.workflow import update, validate

from . import registration_sessions as sessions

NEW_OFFSET = np.array([0.07, 0.03, 0.11])
NEW_PROBE = rpy_to_matrix(np.radians([4.0, 3.0, -20.0]))


@pytest.fixture(scope="module")
def calibration():
    return sessions.six_dof_calibration()


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.linalg.norm(log_so3(a.T @ b))))


def _exact(calibration, q: np.ndarray, transform: np.ndarray):
    """Noise-free tracker-frame points and rotations of the calibration's own model at ``q``
    (offset NEW_OFFSET, probe NEW_PROBE)."""
    flange = np.asarray(calibration.flange_pose(q))
    inverse = np.linalg.inv(transform)
    points = flange[:, :3, 3] + flange[:, :3, :3] @ NEW_OFFSET
    template = sessions.six_dof_session(q, 0)
    return replace(
        template,
        points=(points @ inverse[:3, :3].T + inverse[:3, 3])[:, None, :],
        orientations=inverse[:3, :3] @ flange[:, :3, :3] @ NEW_PROBE,
    )


def test_exact_spread_data_give_the_transform_the_offset_and_the_probe_rotation(calibration):
    transform = sessions.moved_tracker()
    data = _exact(calibration, sessions.spread_q(12, 21), transform)
    registration = register(calibration, data)
    assert registration.held == () and registration.notes == ()
    assert registration.registered[-3:] == ("probe_rx", "probe_ry", "probe_rz")
    np.testing.assert_allclose(registration.transform_tracker_to_base, transform, atol=1e-9)
    np.testing.assert_allclose(registration.target_offsets, [NEW_OFFSET], atol=1e-9)
    assert _angle_deg(registration.probe_rotation, NEW_PROBE) < 1e-7
    assert registration.rotation_rmse < 1e-10


def test_exact_one_orientation_data_match_a_closed_form_kabsch_fit(calibration):
    """One flange orientation: the offset is held; Kabsch gives the tracker, one rotation the probe."""
    robot = MdhRobot.from_table(calibration.corrected_table, calibration.target_offsets[0])
    start = sessions.spread_q(1, 3)[0]
    home = robot.flange_poses(start[None])[0]
    targets = np.repeat(home[None], 12, axis=0)
    targets[:, :3, 3] += np.random.default_rng(3).uniform(-0.2, 0.2, size=(12, 3))
    q = sessions.reach(robot, start, targets)
    flange = np.asarray(calibration.flange_pose(q))
    np.testing.assert_allclose(flange, targets, atol=1e-10)  # a geometric calibration: the corrected chain
    data = _exact(calibration, q, sessions.moved_tracker())
    registration = register(calibration, data)
    # closed form: the model points with the calibration's offset, Kabsch of the centred points
    measured = np.asarray(data.points)[:, 0]
    model = flange[:, :3, 3] + flange[:, :3, :3] @ calibration.target_offsets[0]
    u, _, vt = np.linalg.svd((measured - measured.mean(0)).T @ (model - model.mean(0)))
    turn = vt.T @ np.diag([1.0, 1.0, np.linalg.det(vt.T @ u.T)]) @ u.T
    shift = model.mean(0) - turn @ measured.mean(0)
    probe = flange[0, :3, :3].T @ turn @ data.orientations[0]
    np.testing.assert_allclose(registration.transform_tracker_to_base[:3, :3], turn, atol=1e-10)
    np.testing.assert_allclose(registration.transform_tracker_to_base[:3, 3], shift, atol=1e-9)
    np.testing.assert_allclose(registration.target_offsets, calibration.target_offsets, atol=1e-12)
    assert _angle_deg(registration.probe_rotation, probe) < 1e-7
    assert _angle_deg(probe, NEW_PROBE) < 1e-7  # the probe's rotation does not merge with anything
    assert set(registration.held) == {"base_tx", "base_ty", "base_tz", "target1_x", "target1_y", "target1_z"}
    assert "probe_rx" not in " ".join(registration.notes)


def _weighted_chi2(calibration, data, registration, xyz, rpy, offsets, probe) -> float:
    """Points over their sigma and rotations over their sigma_deg, by the calibration's own residuals."""
    moved = replace(
        registration.apply(calibration),
        registration=TrackerRegistration(xyz, rpy),
        target_offsets=offsets,
        probe_rotation=probe,
    )
    points = moved.residuals(data)[data.visible] / np.asarray(data.sigma)[:, None]
    turns = moved.orientation_residuals(data) / np.asarray(data.orientation_sigma)[:, None]
    return float(np.sum(points**2) + np.sum(turns**2))


def test_the_registration_is_the_minimum_of_points_and_rotations_over_their_sigmas(calibration):
    data = sessions.six_dof_session(sessions.spread_q(30, 11), 11)
    registration = register(calibration, data, 10)
    rows = data.subset(registration.rows)
    xyz, rpy = xyz_rpy_from_transform(registration.transform_tracker_to_base)
    probe, offsets = registration.probe_rotation, registration.target_offsets
    best = _weighted_chi2(calibration, rows, registration, xyz, rpy, offsets, probe)
    rng = np.random.default_rng(0)
    for _ in range(12):  # every small move of the 12 registered numbers raises the weighted sum of squares
        dx, dr, do, dp = (
            rng.normal(0, 2e-6, 3),
            rng.normal(0, 2e-7, 3),
            rng.normal(0, 2e-6, (1, 3)),
            rng.normal(0, 3e-6, 3),
        )
        moved = _weighted_chi2(calibration, rows, registration, xyz + dx, rpy + dr, offsets + do, probe @ exp_so3(dp))
        assert moved > best
    for k in range(3):  # the probe's rotation alone: each axis, both ways (a points-only fit would not see it)
        for sign in (1, -1):
            turned = probe @ exp_so3(sign * 1e-6 * np.eye(3)[k])
            assert _weighted_chi2(calibration, rows, registration, xyz, rpy, offsets, turned) > best
    points_only = register(calibration, replace(data, orientations=None, orientation_sigma=None), 10)
    assert np.all(registration.rpy_std < points_only.rpy_std)  # the rotations inform the tracker's turn


def test_a_one_orientation_session_registers_the_remounted_probes_rotation(calibration):
    data = sessions.six_dof_session(sessions.one_orientation_q(24, 3), 5)
    check = validate(calibration, data, register=10)
    registration = check.registration
    assert {"probe_rx", "probe_ry", "probe_rz"} <= set(registration.registered) - set(registration.held)
    assert len(registration.notes) == 1 and "target1_x, target1_y, target1_z merge with base_t" in registration.notes[0]
    assert _angle_deg(registration.probe_rotation, sessions.true_probe_rotation(calibration)) < 0.005  # deg
    assert _angle_deg(calibration.probe_rotation, sessions.true_probe_rotation(calibration)) > 2.9  # turned 3 deg
    assert check.orientation.n_poses == 14 and check.orientation.rmse_after < np.radians(2 * np.sqrt(3) * 0.002)
    text = "\n".join(registration.lines())
    assert "probe rotation in the flange rpy_deg" in text and "orientation rmse" in text
    payload = check.to_dict()["registration"]
    rpy = np.degrees(matrix_to_rpy(registration.probe_rotation))
    np.testing.assert_allclose(payload["probe_rpy_deg"], rpy)
    assert payload["fit"]["orientation_rmse_deg"] < 2 * np.sqrt(3) * 0.002


def test_a_straight_line_gets_the_turn_about_it_from_the_rotations(calibration):
    """With the probe's rotation kept at the calibration's, the rotations give the turn about the line,
    which the points alone cannot see (they keep the start's: the first session's tracker)."""
    data = sessions.six_dof_session(sessions.line_q(24, 4), 6, probe=sessions.FIRST_PROBE)
    truth = sessions.true_registration(calibration, sessions.moved_tracker())
    six = validate(calibration, data, register=10).registration
    alone = register(calibration, replace(data, orientations=None, orientation_sigma=None), 10)
    assert _angle_deg(six.transform_tracker_to_base[:3, :3], truth[:3, :3]) < 0.005  # deg
    assert _angle_deg(alone.transform_tracker_to_base[:3, :3], truth[:3, :3]) > 1.0
    note = next(n for n in six.notes if "probe_r" in n)
    assert "merge with" in note and "base_r" in note and "no measured point or rotation" in note


def test_rotations_that_do_not_follow_the_flange_are_refused(calibration):
    data = sessions.six_dof_session(sessions.spread_q(12, 11), 11)
    turns = np.random.default_rng(4).normal(0.0, np.radians(1.0), size=(len(data), 3))
    wrong = replace(data, orientations=np.array([r @ exp_so3(t) for r, t in zip(data.orientations, turns)]))
    with pytest.raises(ImpossibleData, match="cannot be a probe fixed in this arm's flange"):
        register(calibration, wrong)


def test_an_update_from_one_orientation_registers_the_probes_rotation(calibration):
    data = sessions.six_dof_session(sessions.one_orientation_q(12, 3), 5)
    outcome = update(calibration, data)
    result = outcome.result
    assert not result.problems()
    assert not {"probe_rx", "probe_ry", "probe_rz"} & set(result.held)
    assert (
        _angle_deg(outcome.calibration.probe_rotation, sessions.true_probe_rotation(calibration)) < 0.02
    )  # deg: merges with the wrist at one orientation, set by the prior


def test_an_update_of_a_points_only_calibration_registers_the_probes_rotation():
    """The calibration has no probe rotation: the update adds its columns, as it adds a new tracker's."""
    previous = sessions.calibration()
    assert previous.probe_rotation is None and "probe_rx" not in previous.parameters.names
    data = sessions.six_dof_session(sessions.one_orientation_q(12, 3), 5)
    outcome = update(previous, data)
    assert {"probe_rx", "probe_ry", "probe_rz"} <= set(outcome.result.identified)
    assert _angle_deg(outcome.calibration.probe_rotation, sessions.true_probe_rotation(previous)) < 0.02  # deg


def test_without_the_calibrations_probe_rotation_the_rotations_mean_starts_it():
    """A points-only calibration: the probe's rotation starts from the rotations' mean seen from the flange."""
    previous = sessions.calibration()
    spread = register(previous, sessions.six_dof_session(sessions.spread_q(30, 11), 11), 10)
    assert _angle_deg(spread.probe_rotation, sessions.true_probe_rotation(previous)) < 0.005  # deg
    line = register(previous, sessions.six_dof_session(sessions.line_q(24, 4), 6), 10)
    note = next(n for n in line.notes if "probe_r" in n)
    assert "kept at the start's value (the rotations' mean)" in note


def test_exact_base_frame_data_give_the_offset_and_the_probe_rotation(calibration):
    data = replace(_exact(calibration, sessions.spread_q(8, 21), np.eye(4)), frame="base")
    registration = register(calibration, data)
    assert registration.registered == ("target1_x", "target1_y", "target1_z", "probe_rx", "probe_ry", "probe_rz")
    np.testing.assert_allclose(registration.target_offsets, [NEW_OFFSET], atol=1e-9)
    assert _angle_deg(registration.probe_rotation, NEW_PROBE) < 1e-7
    np.testing.assert_array_equal(registration.transform_tracker_to_base, np.eye(4))
