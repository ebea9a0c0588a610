"""Sessions of a moved set-up for the registration tests: a calibration, and later sessions on the true arm.

The calibration comes from 40 simulated tracker-frame poses (Table 5 errors). A later session is
measured on the same true arm through another tracker transform (600 mm and 30 deg away) and another
probe offset. Its poses are spread (the simulator's sampler), or made by a small Newton inverse
kinematics on the true arm (numerical Jacobian, independent of the code under test): at one flange
orientation spread in a box, or on one straight line at one orientation. A 6-DoF session adds the
probe's measured rotations (the probe remounted turned by 3 deg as well as moved).
"""

from __future__ import annotations

from dataclasses import replace
from functools import lru_cache

import numpy as np
from scipy.spatial.transform import Rotation

from mdhcal.analysis.sampling import sample_poses
from mdhcal.calibration import TrackerRegistration, evaluate
from mdhcal.model.loading import load_robot
from mdhcal.model.robot import MdhRobot
from mdhcal.model.rotations import rpy_to_matrix, xyz_rpy_from_transform
from mdhcal.resources import load_default_table
from mdhcal.simulation import in_tracker_frame, simulate_measurements, true_table, with_orientations
from mdhcal.workflow import calibrate, register, simulate, tracker_pose, validate

SIGMA = 1e-5  # [m] 0.01 mm
FIRST_TRACKER = tracker_pose()  # the calibration session's
FIRST_OFFSET = np.array([0.06, 0.04, 0.1])
MOVED_OFFSET = np.array([0.064, 0.036, 0.105])  # the probe remounted: 4, -4, 5 mm
FIRST_PROBE = rpy_to_matrix(np.radians([1.0, -2.0, 30.0]))  # a 6-DoF probe's rotation in the true flange
MOVED_PROBE = FIRST_PROBE @ rpy_to_matrix(np.radians([0.0, 0.0, 3.0]))  # remounted: turned 3 deg about its z
SIGMA_DEG = 0.002


def moved_tracker() -> np.ndarray:
    """The later session's tracker: yawed 30 deg more, its head 600 mm from the first's."""
    moved = tracker_pose(yaw_deg=160.0)
    moved[:3, 3] = FIRST_TRACKER[:3, 3] + np.array([0.36, -0.48, 0.0])  # |(0.36, -0.48)| = 0.6 m
    return moved


@lru_cache(maxsize=1)
def calibration():
    """The geometric calibration of the first session (40 poses, seed 1)."""
    robot = load_robot()
    sim = simulate(robot, 40, seed=1, transform_tracker_to_base=FIRST_TRACKER, target_offsets=[FIRST_OFFSET])
    return calibrate(robot, sim.data).calibration


@lru_cache(maxsize=1)
def six_dof_calibration():
    """The first session's calibration with a 6-DoF probe (40 poses, seed 1, rotations at 0.002 deg)."""
    robot = load_robot()
    sim = simulate(
        robot,
        40,
        seed=1,
        transform_tracker_to_base=FIRST_TRACKER,
        target_offsets=[FIRST_OFFSET],
        orientation_sigma=np.radians(SIGMA_DEG),
        probe_rotation=FIRST_PROBE,
    )
    return calibrate(robot, sim.data).calibration


@lru_cache(maxsize=1)
def true_robot() -> MdhRobot:
    """The arm the simulator measures (Table 5 errors on the default table)."""
    table = load_default_table()
    return MdhRobot.from_table(true_table(table, "table5")[0], FIRST_OFFSET)


def session(q: np.ndarray, seed: int, transform=None, offset=MOVED_OFFSET, noise_mm: float = 0.01):
    """The true arm measured at ``q`` through ``transform`` (default :func:`moved_tracker`) with ``offset``."""
    transform = moved_tracker() if transform is None else transform
    rng = np.random.default_rng(seed)
    data = simulate_measurements(true_robot(), q, rng, target_offsets=[offset], noise_mm=noise_mm)
    return in_tracker_frame(data, transform)


def six_dof_session(q: np.ndarray, seed: int, transform=None, probe=MOVED_PROBE, sigma_deg: float = SIGMA_DEG):
    """:func:`session` with the 6-DoF probe's rotations ``R_flange(q) probe`` (noise ``sigma_deg`` per axis)."""
    transform = moved_tracker() if transform is None else transform
    rng = np.random.default_rng(seed)
    data = simulate_measurements(true_robot(), q, rng, target_offsets=[MOVED_OFFSET])
    return in_tracker_frame(with_orientations(data, true_robot(), probe, sigma_deg, rng), transform)


def true_probe_rotation(calibration, probe=MOVED_PROBE) -> np.ndarray:
    """The probe's true rotation seen from the calibration's flange, shape (3, 3).

    In the calibration's base the true flange is ``C R_flange(q)`` (:func:`true_registration`); the
    probe seen from the calibration's flange is ``R_cal(q)^T C R_flange(q) probe``, the same at every
    pose to the calibration's accuracy: its chordal mean over 50 spread poses.
    """
    q = spread_q(50, 77)
    frame = (calibration.transform_tracker_to_base @ np.linalg.inv(FIRST_TRACKER))[:3, :3]
    seen = np.einsum(
        "mji,jk,mkl->mil", calibration.flange_pose(q)[:, :3, :3], frame, true_robot().flange_poses(q)[:, :3, :3]
    )
    return Rotation.from_matrix(seen @ probe).mean().as_matrix()


def spread_q(n: int, seed: int) -> np.ndarray:
    """``n`` poses from the simulator's sampler, shape (n, 6) [rad]."""
    table = load_default_table()
    return sample_poses(table, n, np.random.default_rng(seed), robot=MdhRobot.from_table(table, FIRST_OFFSET))


def reach(robot: MdhRobot, q_start: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Joint values putting the flange at ``targets`` (M, 4, 4) from ``q_start``: Newton, numerical Jacobian."""
    out = []
    q = np.array(q_start, dtype=float)
    steps = np.vstack([np.zeros(len(q)), 1e-7 * np.eye(len(q))])
    for target in targets:
        for _ in range(20):
            poses = robot.flange_poses(q + steps)  # q and its 6 nudged copies in one call
            error = _pose_error(poses[0], target)
            if np.linalg.norm(error) < 1e-12:
                break
            jac = np.stack([(_pose_error(p, target) - error) / 1e-7 for p in poses[1:]], axis=1)
            q = q - np.linalg.lstsq(jac, error, rcond=None)[0]
        out.append(q.copy())
    return np.array(out)


def _pose_error(pose: np.ndarray, target: np.ndarray) -> np.ndarray:
    turn = Rotation.from_matrix(pose[:3, :3] @ target[:3, :3].T).as_rotvec()
    return np.concatenate([pose[:3, 3] - target[:3, 3], turn])


def one_orientation_q(n: int, seed: int) -> np.ndarray:
    """``n`` poses at the orientation of a spread pose, positions in a 0.4 m box about it."""
    robot = true_robot()
    start = spread_q(1, seed)[0]
    home = robot.flange_poses(start[None])[0]
    shifts = np.random.default_rng(seed).uniform(-0.2, 0.2, size=(n, 3))
    targets = np.repeat(home[None], n, axis=0)
    targets[:, :3, 3] += shifts
    return reach(robot, start, targets)


def line_q(n: int, seed: int, direction=(1.0, 0.5, -0.3), length: float = 0.5) -> np.ndarray:
    """``n`` poses on a straight line of ``length`` [m] along ``direction`` (base frame), one orientation."""
    robot = true_robot()
    start = spread_q(1, seed)[0]
    home = robot.flange_poses(start[None])[0]
    unit = np.asarray(direction) / np.linalg.norm(direction)
    targets = np.repeat(home[None], n, axis=0)
    targets[:, :3, 3] += np.linspace(-length / 2, length / 2, n)[:, None] * unit
    return reach(robot, start, targets)


def true_registration(calibration, transform: np.ndarray) -> np.ndarray:
    """A session's true tracker transform in the calibration's base frame, shape (4, 4).

    The calibration's base is the true one moved by ``C = T1_identified T1_true^-1`` (its base
    parameters merge with the first links'); the session's true transform seen from it is ``C T``.
    """
    frame = calibration.transform_tracker_to_base @ np.linalg.inv(FIRST_TRACKER)
    return frame @ transform


def true_offsets(calibration) -> np.ndarray:
    """The moved probe's true offset in the calibration's flange frame [m], shape (1, 3).

    The calibration's flange is the true one shifted (its offsets merge with the last links'):
    the probe's move is added to the calibration's offset. The frames' turn (a few 0.01 deg)
    would move the 7 mm move by about 2 um, well below sigma.
    """
    return calibration.target_offsets + (MOVED_OFFSET - FIRST_OFFSET)


def acceptance_figures(seed: int, n_poses: int = 60, k: int = 10, six_dof: bool = False) -> dict[str, float]:
    """One seed of the acceptance: K-pose registration against the full session's, and the scores.

    ``six_dof``: the 6-DoF calibration, and sessions with the probe's rotations (the same points).

    The rest of the session (the poses that did not register) is scored two ways, each through the
    K-pose registration and through the true one:

    - ``measured``: what ``validate`` scores, the model against the measured (noisy) points;
    - ``clean``: the model against the noise-free points (the calibration's own error only).

    Returns:
        ``z_max``: the largest |K-pose - full-session| over xyz, rpy and offsets, in the K-pose
        registration's own stated sigmas; per reading ``rmse_<reading>_mm`` (through the K-pose
        registration), ``rmse_<reading>_true_mm``, ``ratio_<reading>`` and ``crb_<reading>``, the
        Cramer-Rao prediction of that ratio (:func:`predicted_ratio`).
    """
    cal = six_dof_calibration() if six_dof else calibration()
    q = spread_q(n_poses, 100 + seed)
    data = six_dof_session(q, seed) if six_dof else session(q, seed)
    full = register(cal, data)
    check = validate(cal, data, register=k)
    few = check.registration
    xyz_f, rpy_f = xyz_rpy_from_transform(full.transform_tracker_to_base)
    xyz_k, rpy_k = xyz_rpy_from_transform(few.transform_tracker_to_base)
    difference = np.concatenate([xyz_k - xyz_f, rpy_k - rpy_f, (few.target_offsets - full.target_offsets).ravel()])
    sigma = np.concatenate([few.xyz_std, few.rpy_std, few.target_offsets_std.ravel()])
    truth = TrackerRegistration.of(true_registration(cal, moved_tracker()), np.zeros(6))
    true_cal = replace(cal, registration=truth, target_offsets=true_offsets(cal))
    left = ~np.isin(np.arange(len(data)), few.rows)
    out = {"z_max": float(np.max(np.abs(difference) / sigma))}
    for reading, rest in (("measured", data.subset(left)), ("clean", session(q, seed, noise_mm=0.0).subset(left))):
        rmse, rmse_true = evaluate(rest, few.apply(cal)).after.total.rmse, evaluate(rest, true_cal).after.total.rmse
        out[f"rmse_{reading}_mm"], out[f"rmse_{reading}_true_mm"] = rmse * 1e3, rmse_true * 1e3
        out[f"ratio_{reading}"] = rmse / rmse_true
        out[f"crb_{reading}"] = predicted_ratio(few.apply(cal), few, rest, rmse_true)
    assert abs(out["rmse_measured_mm"] - check.after.total.rmse * 1e3) < 1e-12  # the measured reading: validate's
    return out


def predicted_ratio(calibration_registered, registration, rest, rmse_true: float) -> float:
    """The Cramer-Rao prediction of the scored RMSE's ratio to the true registration's.

    The registration's covariance at the stated sigma (the stated one divided by its variance factor,
    which the calibration's own error raises above 1) carried to the scored points by a
    central-difference Jacobian of their residuals: E[rmse^2] = rmse_true^2 + mean trace(J C J^T).
    The registering and the scored poses are distinct, so their noises are independent.
    """
    xyz, rpy = xyz_rpy_from_transform(registration.transform_tracker_to_base)
    theta = np.concatenate([xyz, rpy, registration.target_offsets.ravel()])

    def residuals(values: np.ndarray) -> np.ndarray:
        moved = replace(
            calibration_registered,
            registration=TrackerRegistration(values[:3], values[3:6]),
            target_offsets=values[6:].reshape(-1, 3),
        )
        return moved.residuals(rest)[rest.visible]  # (K, 3)

    columns = []
    for k in range(len(theta)):
        step = np.zeros(len(theta))
        step[k] = 1e-6
        columns.append((residuals(theta + step) - residuals(theta - step)) / 2e-6)
    jac = np.stack(columns, axis=-1)  # (K, 3, P)
    covariance = registration.covariance[: len(theta), : len(theta)] / max(1.0, registration.variance_factor)
    added = np.einsum("kip,pq,kiq->k", jac, covariance, jac).mean()
    return float(np.sqrt(1.0 + added / rmse_true**2))
