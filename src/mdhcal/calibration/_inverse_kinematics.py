"""Damped least-squares inverse kinematics of the flange pose, batched over targets.

:func:`solve` finds, for every target pose ``T_d``, the joint values ``q``
with ``T(q + dq(q)) = T_d`` (``dq`` an optional joint deflection) by
Levenberg-Marquardt: the robot gives every target's flange pose and
LOCAL_WORLD_ALIGNED frame Jacobian (batched), numpy solves the n x n damped normal
equations of all targets at once.

The error is written in base axes, ``e = [p - p_d, log(R R_d^T)]``: its first
half is the flange position error [m], the norm of its second half the
rotation angle [rad]. Its Jacobian is the frame Jacobian with the inverse left
Jacobian of SO(3) on the rotation rows (exact, not the small-angle identity).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..exceptions import CompensationError
from ..model.robot import MdhRobot
from ..model.rotations import rotation_vectors
from ..model.urdf import FLANGE_FRAME

Array = npt.NDArray[np.float64]
Deflection = Callable[[Array], Array]
"""Joint deflection model: commands [rad], shape (M, n) -> deflections [rad], shape (M, n)."""

MIN_DAMPING = 1e-10  # [m^2 ~ rad^2], keeps the normal equations regular at a singularity
# [m^2 ~ rad^2]: above it a step is below 1e-9 |e| rad (J^T J is a few m^2 at most), so a row
# whose rejected steps have pushed its damping this far has stalled and stops (no overflow).
MAX_DAMPING = 1e10


@dataclass(frozen=True, eq=False)
class PoseSolution:
    """What :func:`solve` found, one row per target.

    Attributes:
        q: Joint values [rad], shape (N, n); the last iterate where not converged.
        position_error: Flange position error, norm [m], shape (N,).
        orientation_error: Angle of the flange rotation error [rad], shape (N,).
        converged: Both errors within their tolerances, shape (N,).
        iterations: Steps taken (0 when the start already fits), shape (N,).
        stalled: Not converged and stopped because no step lowered the error, shape (N,).
    """

    q: Array
    position_error: Array
    orientation_error: Array
    converged: npt.NDArray[np.bool_]
    iterations: npt.NDArray[np.int64]
    stalled: npt.NDArray[np.bool_]


def solve(
    robot: MdhRobot,
    targets: Array,
    q_start: Array,
    deflection: Deflection | None,
    position_tolerance: float,
    orientation_tolerance: float,
    max_iterations: int,
) -> PoseSolution:
    """Levenberg-Marquardt over all targets; only unconverged rows are evaluated.

    A step is kept when it lowers the row's error norm (then that row's damping
    scale drops, to at least 1); otherwise it is rejected and the scale grows 10x.
    A row whose damping passes ``MAX_DAMPING`` has stalled (a local minimum,
    an unreachable target): it stops with its last iterate, so the damping stays
    finite and only finite steps reach the solver and the kinematics.

    Args:
        robot: The model to solve on.
        targets: Flange poses to reach [m], shape (N, 4, 4).
        q_start: Starting joint values [rad], shape (N, n).
        deflection: Optional joint deflection (see :data:`Deflection`).
        position_tolerance: Flange position error to reach [m].
        orientation_tolerance: Flange rotation error to reach [rad].
        max_iterations: Steps per target at most.
    """
    q = q_start.copy()
    error, jac = error_and_jacobian(robot, q, targets, deflection)
    iterations = np.zeros(len(q), dtype=np.int64)
    scale = np.ones(len(q))
    stalled = np.zeros(len(q), dtype=bool)

    def unconverged(e: Array) -> npt.NDArray[np.bool_]:
        return (np.linalg.norm(e[:, :3], axis=1) > position_tolerance) | (
            np.linalg.norm(e[:, 3:], axis=1) > orientation_tolerance
        )

    active = unconverged(error)
    for _ in range(max_iterations):
        rows = np.flatnonzero(active)
        if rows.size == 0:
            break
        q_trial = q[rows] + damped_step(jac[rows], error[rows], scale[rows])
        better = np.zeros(rows.size, dtype=bool)
        finite = np.flatnonzero(np.all(np.isfinite(q_trial), axis=1))  # a non-finite step is rejected
        e_trial, j_trial = error_and_jacobian(robot, q_trial[finite], targets[rows[finite]], deflection)
        better[finite] = np.linalg.norm(e_trial, axis=1) < np.linalg.norm(error[rows[finite]], axis=1)
        kept, kept_trial = rows[better], better[finite]
        q[kept], error[kept], jac[kept] = q_trial[better], e_trial[kept_trial], j_trial[kept_trial]
        scale[kept] = np.maximum(scale[kept] / 10.0, 1.0)
        scale[rows[~better]] *= 10.0
        iterations[rows] += 1
        stalled[rows] = damping(error[rows], scale[rows]) > MAX_DAMPING
        active[rows] = unconverged(error[rows]) & ~stalled[rows]
    position_error = np.linalg.norm(error[:, :3], axis=1)
    orientation_error = np.linalg.norm(error[:, 3:], axis=1)
    converged = (position_error <= position_tolerance) & (orientation_error <= orientation_tolerance)
    return PoseSolution(q, position_error, orientation_error, converged, iterations, stalled & unconverged(error))


def damped_step(jac: Array, error: Array, scale: Array) -> Array:
    """Batched LM step ``-(J^T J + lambda I)^-1 J^T e``, ``lambda = scale (|e|^2 + min)``.

    The damping vanishes with the error, so convergence stays quadratic
    (Sugihara's choice), and stays finite at a singular Jacobian.

    Args:
        jac: Error Jacobians, shape (M, 6, n). error: shape (M, 6). scale: shape (M,).

    Returns:
        Joint steps [rad], shape (M, n).
    """
    lam = damping(error, scale)
    jac_t = jac.transpose(0, 2, 1)
    normal = jac_t @ jac + lam[:, None, None] * np.eye(jac.shape[2])
    return -np.linalg.solve(normal, jac_t @ error[:, :, None])[:, :, 0]


def damping(error: Array, scale: Array) -> Array:
    """LM damping ``scale (|e|^2 + min)`` [m^2 ~ rad^2], shape (M,) from errors (M, 6) and scales (M,)."""
    return scale * (np.einsum("ki,ki->k", error, error) + MIN_DAMPING)


def error_and_jacobian(robot: MdhRobot, q: Array, targets: Array, deflection: Deflection | None) -> tuple[Array, Array]:
    """Pose error of the (deflected) arm at commands ``q`` and its Jacobian in q.

    Returns:
        ``[p - p_d, log(R R_d^T)]`` [m, rad], shape (M, 6); d(error)/dq, shape (M, 6, n),
        with the deflection's own Jacobian neglected.
    """
    q_arm = q if deflection is None else q + _deflections(deflection, q)
    poses, jac = robot.frame_placements_and_jacobians(q_arm, FLANGE_FRAME)
    error = pose_error(poses, targets)
    jac[:, 3:, :] = inverse_left_jacobian_so3(error[:, 3:]) @ jac[:, 3:, :]
    return error, jac


def pose_error(poses: Array, targets: Array) -> Array:
    """``[p - p_d, log(R R_d^T)]`` in base axes [m, rad], shape (M, 6), from (M, 4, 4) each."""
    rotation = rotation_vectors(poses[:, :3, :3] @ targets[:, :3, :3].transpose(0, 2, 1))
    return np.column_stack([poses[:, :3, 3] - targets[:, :3, 3], rotation])


def inverse_left_jacobian_so3(phi: Array) -> Array:
    """``d log(exp(w) R) / dw`` at ``log R = phi``, shape (M, 3, 3) from (M, 3) [rad].

    ``J_l^-1(phi) = I - K/2 + (1/t^2 - (1 + cos t) / (2 t sin t)) K^2`` with
    ``K = [phi]x``, ``t = |phi|``; the factor's series is used below t = 1e-4.
    """
    t = np.linalg.norm(phi, axis=1)
    small = t < 1e-4
    t_safe = np.where(small, 1.0, t)
    exact = 1.0 / t_safe**2 - (1.0 + np.cos(t_safe)) / np.maximum(2.0 * t_safe * np.sin(t_safe), 1e-300)
    factor = np.where(small, 1.0 / 12.0 + t**2 / 720.0, exact)
    skew = np.zeros((len(phi), 3, 3))
    skew[:, 0, 1], skew[:, 0, 2], skew[:, 1, 2] = -phi[:, 2], phi[:, 1], -phi[:, 0]
    skew -= skew.transpose(0, 2, 1)
    return np.eye(3) - 0.5 * skew + factor[:, None, None] * (skew @ skew)


def _deflections(deflection: Deflection, q: Array) -> Array:
    """Call the deflection model and check what it returns, shape (M, n) [rad]."""
    dq = np.asarray(deflection(q.copy()), dtype=float)
    if dq.shape != q.shape:
        raise CompensationError(f"deflection returned shape {dq.shape} for joint values of shape {q.shape}")
    if not np.all(np.isfinite(dq)):
        raise CompensationError("deflection returned non-finite values")
    return dq
