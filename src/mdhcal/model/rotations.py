"""Rotations and rigid transforms: the one home of roll-pitch-yaw and of the SO(3) exponential in mdhcal.

URDF's convention throughout: roll-pitch-yaw about fixed axes,
``R = Rz(yaw) Ry(pitch) Rx(roll)``, angles in rad.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]


def rot_x(angle: float) -> Array:
    """Rotation about x by ``angle`` [rad], shape (3, 3)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> Array:
    """Rotation about y by ``angle`` [rad], shape (3, 3)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> Array:
    """Rotation about z by ``angle`` [rad], shape (3, 3)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_to_matrix(rpy: npt.ArrayLike) -> Array:
    """URDF roll-pitch-yaw (fixed axes, R = Rz(yaw) Ry(pitch) Rx(roll)) [rad] -> rotation, shape (3, 3)."""
    roll, pitch, yaw = np.asarray(rpy, dtype=float).reshape(3)
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def rpy_to_matrices(rpy: npt.ArrayLike) -> Array:
    """:func:`rpy_to_matrix` of each row, all at once (the same operations, the same bits), (M, 3) -> (M, 3, 3)."""
    roll, pitch, yaw = np.asarray(rpy, dtype=float).reshape(-1, 3).T
    zero, one = np.zeros(len(roll)), np.ones(len(roll))

    def stack(*entries: Array) -> Array:
        return np.stack(entries, axis=1).reshape(-1, 3, 3)

    cx, sx, cy, sy, cz, sz = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    about_x = stack(one, zero, zero, zero, cx, -sx, zero, sx, cx)
    about_y = stack(cy, zero, sy, zero, one, zero, -sy, zero, cy)
    about_z = stack(cz, -sz, zero, sz, cz, zero, zero, zero, one)
    return about_z @ about_y @ about_x


def matrix_to_rpy(rotation: npt.ArrayLike) -> Array:
    """Rotation, shape (3, 3) -> URDF (roll, pitch, yaw) [rad], shape (3,).

    Accurate to rounding everywhere, also near pitch = +-90 deg where roll and
    yaw are ill-defined: yaw and pitch come from the first column, and roll
    from what is left, ``(Rz(yaw) Ry(pitch))^T R``, so the three always
    rebuild ``R`` (the textbook formulas lose ~1e-7 there).
    """
    r = np.asarray(rotation, dtype=float)
    yaw = np.arctan2(r[1, 0], r[0, 0])
    pitch = np.arctan2(-r[2, 0], np.hypot(r[0, 0], r[1, 0]))
    rest = (rot_z(yaw) @ rot_y(pitch)).T @ r  # = Rx(roll)
    return np.array([np.arctan2(rest[2, 1], rest[1, 1]), pitch, yaw])


def matrices_to_rpy(rotations: npt.ArrayLike) -> Array:
    """:func:`matrix_to_rpy` of each rotation, all at once, shape (M, 3, 3) -> (M, 3) [rad].

    The same operations as :func:`matrix_to_rpy` on stacks (the same bits), linear in M.
    """
    r = np.asarray(rotations, dtype=float).reshape(-1, 3, 3)
    yaw = np.arctan2(r[:, 1, 0], r[:, 0, 0])
    pitch = np.arctan2(-r[:, 2, 0], np.hypot(r[:, 0, 0], r[:, 1, 0]))
    cz, sz, cy, sy = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
    zero, one = np.zeros(len(r)), np.ones(len(r))
    about_z = np.stack([cz, -sz, zero, sz, cz, zero, zero, zero, one], axis=1).reshape(-1, 3, 3)
    about_y = np.stack([cy, zero, sy, zero, one, zero, -sy, zero, cy], axis=1).reshape(-1, 3, 3)
    rest = (about_z @ about_y).transpose(0, 2, 1) @ r  # = Rx(roll)
    return np.column_stack([np.arctan2(rest[:, 2, 1], rest[:, 1, 1]), pitch, yaw])


def rotation_vectors(rotations: npt.ArrayLike) -> Array:
    """The SO(3) logarithm of each rotation, all at once: ``w`` with ``exp([w]x) = R``, ``|w|`` in [0, pi].

    ``|w| = atan2(|v|, (tr R - 1) / 2)`` with ``v = vee(R - R^T) / 2 = sin|w| u`` (accurate at small
    angles); within ``cos|w| < -0.99`` of a half turn, where ``v`` vanishes, the axis comes from the
    symmetric part, ``(R + R^T) / 2 - cos|w| I = (1 - cos|w|) u u^T``, signed along ``v``.

    Args:
        rotations: Rotation matrices, shape (M, 3, 3).

    Returns:
        Rotation vectors [rad], shape (M, 3).
    """
    r = np.asarray(rotations, dtype=float).reshape(-1, 3, 3)
    v = 0.5 * np.stack([r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]], axis=1)
    sine, cosine = np.linalg.norm(v, axis=1), 0.5 * (np.trace(r, axis1=1, axis2=2) - 1.0)
    angle = np.arctan2(sine, cosine)
    out = np.where(sine > 0.0, angle / np.where(sine > 0.0, sine, 1.0), 1.0)[:, None] * v
    half_turn = np.flatnonzero(cosine < -0.99)
    if half_turn.size:
        c = cosine[half_turn]
        symmetric = 0.5 * (r[half_turn] + r[half_turn].transpose(0, 2, 1)) - c[:, None, None] * np.eye(3)
        k = np.argmax(np.diagonal(symmetric, axis1=1, axis2=2), axis=1)
        column = symmetric[np.arange(half_turn.size), :, k]
        axis = column / np.sqrt(symmetric[np.arange(half_turn.size), k, k] * (1.0 - c))[:, None]
        sign = np.where(np.einsum("ki,ki->k", axis, v[half_turn]) < 0.0, -1.0, 1.0)
        out[half_turn] = (sign * angle[half_turn])[:, None] * axis
    return out


def transform_from_xyz_rpy(xyz: npt.ArrayLike, rpy: npt.ArrayLike) -> Array:
    """The 4x4 transform of a translation [m] and a URDF roll-pitch-yaw [rad]."""
    transform = np.eye(4)
    transform[:3, :3] = rpy_to_matrix(rpy)
    transform[:3, 3] = np.asarray(xyz, dtype=float).reshape(3)
    return transform


def xyz_rpy_from_transform(transform: npt.ArrayLike) -> tuple[Array, Array]:
    """Translation [m], shape (3,), and URDF roll-pitch-yaw [rad], shape (3,), of a 4x4 transform."""
    matrix = np.asarray(transform, dtype=float)
    return matrix[:3, 3].copy(), matrix_to_rpy(matrix[:3, :3])


def exp_so3(rotation_vector: npt.ArrayLike) -> Array:
    """The rotation matrix, shape (3, 3), of a rotation vector [rad], shape (3,): the SO(3) exponential.

    Rodrigues' formula: a rotation by ``|w|`` about ``w / |w|`` (Pinocchio's ``exp3``).
    """
    import pinocchio as pin

    return np.asarray(pin.exp3(np.asarray(rotation_vector, dtype=float).reshape(3)), dtype=float)


def right_jacobian_so3(rotation_vector: npt.ArrayLike) -> Array:
    """The right Jacobian of the SO(3) exponential at a rotation vector [rad], shape (3,); returns shape (3, 3).

    ``Exp(w + dw) = Exp(w) Exp(Jr(w) dw)`` to first order (Pinocchio's ``Jexp3``); the left
    Jacobian is its transpose, ``Jl(w) = Jr(w)^T``.
    """
    import pinocchio as pin

    return np.asarray(pin.Jexp3(np.asarray(rotation_vector, dtype=float).reshape(3)), dtype=float)


def log_so3(rotation: npt.ArrayLike) -> Array:
    """The rotation vector [rad], shape (3,), of a rotation matrix, shape (3, 3): the SO(3) logarithm (``log3``)."""
    import pinocchio as pin

    return np.asarray(pin.log3(np.asarray(rotation, dtype=float).reshape(3, 3)), dtype=float)


def log_so3_jacobian(rotation: npt.ArrayLike) -> Array:
    """The Jacobian of the SO(3) logarithm at a rotation, shape (3, 3) -> (3, 3) (Pinocchio's ``Jlog3``).

    ``Log(R Exp(v)) = Log(R) + Jlog(R) v`` to first order: the inverse of the right Jacobian at ``Log(R)``.
    """
    import pinocchio as pin

    return np.asarray(pin.Jlog3(np.asarray(rotation, dtype=float).reshape(3, 3)), dtype=float)


__all__ = [
    "exp_so3",
    "log_so3",
    "log_so3_jacobian",
    "matrices_to_rpy",
    "matrix_to_rpy",
    "right_jacobian_so3",
    "rotation_vectors",
    "rot_x",
    "rot_y",
    "rot_z",
    "rpy_to_matrices",
    "rpy_to_matrix",
    "transform_from_xyz_rpy",
    "xyz_rpy_from_transform",
]
