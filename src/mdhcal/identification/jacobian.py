"""The identification Jacobian dp/dx (Eq. 5), analytic, from Pinocchio placements.

For the measured point p (a target sphere fixed in the flange frame) and link i
with URDF frame ``link_i`` (frame i-1 turned by q_i, placement from Pinocchio),
z its z axis and x' = R_link_i Rz(theta_offset_i) e_x::

    dtheta_i : z  x (p - o_link_i)        (joint i's own Jacobian column)
    dd_i     : z                          (translation along z)
    da_i     : x'                         (translation along x')
    dalpha_i : x' x (p - o_i)             (rotation about x' through frame i's origin)
    dbeta_i  : y_i x (p - o_i)            (rotation about frame i's y axis)

where o_i = o_link_i + d_i z + a_i x' is the origin of frame i. A rotation error
about a unit axis u through o moves p by u x (p - o); a translation along u
moves it by u. Target-offset parameters move p by the flange rotation's column.

The same columns hold for a prismatic joint i: ``link_i`` is frame i-1 moved by
q_i along z, so o_link_i lies on the same z line (dtheta_i is still a rotation
about it) and dd_i is joint i's own Jacobian column. The table's ``base`` is
inside Pinocchio's placements and its ``tool`` inside the flange, so both are
covered; they are fixed, not parameters.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..model.robot import MdhRobot
from .parameters import KINEMATIC, TARGET, ParameterSet

Array = npt.NDArray[np.float64]

_POSITION_KINDS = ("x", "y", "z")
_BLOCK_ROWS = 1 << 13  # poses whose placements are computed at once (bounds the scratch arrays)


def predict_points(robot: MdhRobot, q: npt.ArrayLike, target_offsets: npt.ArrayLike) -> Array:
    """Base-frame positions of the target spheres.

    Args:
        robot: The model (its table holds the current parameters).
        q: Joint values [rad], shape (M, n).
        target_offsets: Sphere centres in the flange frame [m], shape (S, 3).

    Returns:
        Positions [m], shape (M, S, 3).
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    offsets = np.asarray(target_offsets, dtype=float).reshape(-1, 3)
    out = np.empty((len(q), len(offsets), 3))
    for start in range(0, len(q), _BLOCK_ROWS):  # a block at a time: the (M, 4, 4) placements stay small
        flange = robot.flange_poses(q[start : start + _BLOCK_ROWS])
        out[start : start + _BLOCK_ROWS] = flange[:, None, :3, 3] + np.einsum("mij,sj->msi", flange[:, :3, :3], offsets)
    return out


def identification_jacobian(
    robot: MdhRobot, q: npt.ArrayLike, parameters: ParameterSet, target_offsets: npt.ArrayLike
) -> tuple[Array, Array]:
    """Analytic dp/dx for every pose, sphere and parameter.

    Args:
        robot: The model at the current parameters.
        q: Joint values [rad, m for prismatic joints], shape (M, n).
        parameters: Columns; kinematic and target groups are handled here.
        target_offsets: Sphere centres in the flange frame [m], shape (S, 3).

    Returns:
        ``(points, jacobian)``: predicted positions [m], shape (M, S, 3), and
        dp/dx, shape (M, S, 3, P), in m per SI unit of each parameter.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    offsets = np.asarray(target_offsets, dtype=float).reshape(-1, 3)
    points, jac = np.empty((len(q), len(offsets), 3)), np.empty((len(q), len(offsets), 3, len(parameters)))
    for start in range(0, len(q), _BLOCK_ROWS):  # a block at a time: the per-link arrays stay small
        block = slice(start, start + _BLOCK_ROWS)
        points[block], jac[block] = _jacobian_block(robot, q[block], parameters, offsets)
    return points, jac


def _jacobian_block(robot: MdhRobot, q: Array, parameters: ParameterSet, offsets: Array) -> tuple[Array, Array]:
    """:func:`identification_jacobian` of a block of poses, offsets of shape (S, 3)."""
    table = robot.table
    joints = robot.joint_placements(q)  # (M, n, 4, 4): placement of link_i
    flange = joints[:, -1] @ table.transform_flange_to_link_n()
    points = flange[:, None, :3, 3] + np.einsum("mij,sj->msi", flange[:, :3, :3], offsets)

    columns = _kinematic_columns(joints, table, points)
    m, s = points.shape[:2]
    jac = np.zeros((m, s, 3, len(parameters)))
    for k, p in enumerate(parameters):
        if p.group == KINEMATIC:
            jac[..., k] = columns[p.kind][p.index - 1]
        elif p.group == TARGET:
            if p.kind in _POSITION_KINDS:  # the probe's rotation (probe_rx, ...) moves no sphere centre
                jac[:, p.index - 1, :, k] = flange[:, :3, _POSITION_KINDS.index(p.kind)]
        else:
            raise ValueError(f"parameter group {p.group!r} has no Jacobian here ({p.name})")
    return points, jac


def _kinematic_columns(joints: Array, table, points: Array) -> dict[str, Array]:
    """Per kind: dp/dparam for every link at once, shape (n, M, S, 3)."""
    rotation = joints[:, :, :3, :3]  # (M, n, 3, 3)
    origin = joints[:, :, :3, 3]  # (M, n, 3)
    theta = np.array([link.theta_offset for link in table.links])
    alpha = np.array([link.alpha for link in table.links])
    d = np.array([link.d for link in table.links])
    a = np.array([link.a for link in table.links])
    c, s = np.cos(theta), np.sin(theta)
    zeros = np.zeros_like(theta)
    # x' = R Rz(theta_offset) e_x; y axis of frame i = R Rz(theta_offset) Rx(alpha) e_y (Ry keeps y)
    x_local = np.stack([c, s, zeros], axis=1)
    y_local = np.stack([-s * np.cos(alpha), c * np.cos(alpha), np.sin(alpha)], axis=1)
    z = rotation[..., 2]
    x_prime = _turn(rotation, x_local)
    y_frame = _turn(rotation, y_local)
    frame_origin = origin + d[None, :, None] * z + a[None, :, None] * x_prime
    lever_joint = points[:, None, :, :] - origin[:, :, None, :]  # (M, n, S, 3)
    lever_frame = points[:, None, :, :] - frame_origin[:, :, None, :]
    shape = lever_joint.shape
    columns = {
        "theta": _cross(z[:, :, None, :], lever_joint),
        "d": np.broadcast_to(z[:, :, None, :], shape),
        "a": np.broadcast_to(x_prime[:, :, None, :], shape),
        "alpha": _cross(x_prime[:, :, None, :], lever_frame),
        "beta": _cross(y_frame[:, :, None, :], lever_frame),
    }
    return {kind: np.moveaxis(value, 1, 0) for kind, value in columns.items()}


def _turn(rotation: Array, local: Array) -> Array:
    """R_i v_i per pose and link: rotations (M, n, 3, 3), local vectors (n, 3) -> (M, n, 3) (faster than einsum)."""
    return sum(rotation[..., j] * local[:, j, None] for j in range(3))


def _cross(u: Array, v: Array) -> Array:
    """u x v over the last axis (of size 3), broadcast; written out, it is several times faster than np.cross."""
    out = np.empty(np.broadcast_shapes(u.shape, v.shape))
    out[..., 0] = u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1]
    out[..., 1] = u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2]
    out[..., 2] = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    return out
