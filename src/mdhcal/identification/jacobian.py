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

from .._threads import in_order, usable_workers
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

    def block(poses: slice) -> None:  # a block at a time: the frames stay small
        rotations, origins = robot.joint_frames(q[poses], last_only=True)
        points = _sphere_points(robot.table, rotations, origins, offsets)[0]
        out[poses] = _pose_major(points, rotations.shape[-1])

    blocks = [slice(start, start + _BLOCK_ROWS) for start in range(0, len(q), _BLOCK_ROWS)]
    for _ in in_order(block, blocks, usable_workers(len(blocks)) if robot.batched else 1):
        pass
    return out


def _sphere_points(table, rotations: Array, origins: Array, offsets: Array) -> tuple[list[Array], Array]:
    """The spheres' base positions, one (3, B) vector per sphere, and the flange rotation (3, 3, B).

    Args:
        table: The MD-H table (its flange and tool beyond ``link_N``).
        rotations, origins: The joints' frames, component-major (:meth:`MdhRobot.joint_frames`).
        offsets: Sphere centres in the flange frame [m], shape (S, 3).
    """
    flange = table.transform_flange_to_link_n()
    rotation = sum(rotations[-1][:, j, None] * flange[j, :3, None] for j in range(3))  # (3, 3, B)
    origin = origins[-1] + sum(rotations[-1][:, j] * flange[j, 3] for j in range(3))
    return [origin + sum(rotation[:, j] * offset[j] for j in range(3)) for offset in offsets], rotation


def _pose_major(points: list[Array], n_poses: int) -> Array:
    """Per-sphere (3, B) vectors as positions of shape (B, S, 3)."""
    if not points:
        return np.empty((n_poses, 0, 3))
    return np.stack(points, axis=1).transpose(2, 1, 0)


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
        dp/dx, shape (M, S, 3, P), in m per SI unit of each parameter: a view of
        a parameter-major array (:func:`column_array`), each column contiguous.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    offsets = np.asarray(target_offsets, dtype=float).reshape(-1, 3)
    points, jac = np.empty((len(q), len(offsets), 3)), column_array((len(q), len(offsets), 3), len(parameters))
    columns = np.moveaxis(jac, -1, 0)  # (P, M, S, 3), contiguous
    for start in range(0, len(q), _BLOCK_ROWS):  # a block at a time: the per-link arrays stay small
        block = slice(start, start + _BLOCK_ROWS)
        points[block] = _jacobian_block(robot, q[block], parameters, offsets, columns[:, block])
    return points, jac


def column_array(shape: tuple[int, ...], n_columns: int) -> Array:
    """Zeros of shape ``shape + (n_columns,)``, stored parameter-major: ``np.moveaxis(out, -1, 0)`` is contiguous.

    Each column is one contiguous block, so a column is written at once, and the stacked Jacobian
    (K, P) of every row is a view whose ``J^T J`` is one product, without a copy.
    """
    return np.moveaxis(np.zeros((n_columns, *shape)), 0, -1)


def _jacobian_block(robot: MdhRobot, q: Array, parameters: ParameterSet, offsets: Array, out: Array) -> Array:
    """:func:`identification_jacobian` of a block of B poses into ``out`` (P, B, S, 3); returns the points (B, S, 3).

    The frames come component-major (each entry a vector over the poses, :meth:`MdhRobot.joint_frames`),
    and every column is taken for all poses at once, as (3, B) vectors.
    """
    rotations, origins = robot.joint_frames(q)  # (n, 3, 3, B), (n, 3, B): link_i's frame
    points, flange_rotation = _sphere_points(robot.table, rotations, origins, offsets)
    links = _LinkColumns(rotations, origins, robot.table, points)
    for k, p in enumerate(parameters):
        if p.group == KINEMATIC:
            links.write(p.kind, p.index - 1, out[k])
        elif p.group == TARGET:
            if p.kind in _POSITION_KINDS:  # the probe's rotation (probe_rx, ...) moves no sphere centre
                out[k, :, p.index - 1, :] = flange_rotation[:, _POSITION_KINDS.index(p.kind)].T
        else:
            raise ValueError(f"parameter group {p.group!r} has no Jacobian here ({p.name})")
    return _pose_major(points, len(q))


class _LinkColumns:
    """The kinematic columns of one block, per link, each a (3, B) vector per sphere (Eq. 5, module docstring).

    The axes of a link (z, x', y of frame i, frame i's origin) are taken once, when a column first needs them.
    """

    def __init__(self, rotations: Array, origins: Array, table, points: list[Array]) -> None:
        self.rotations, self.origins, self.table, self.points = rotations, origins, table, points
        self._axes: dict[int, tuple[Array, Array, Array]] = {}
        self._levers: dict[tuple[int, bool], list[Array]] = {}

    def axes(self, i: int) -> tuple[Array, Array, Array]:
        """z, x' = R Rz(theta_offset) e_x and frame i's origin."""
        if i not in self._axes:
            link, rotation = self.table.links[i], self.rotations[i]
            c, s = np.cos(link.theta_offset), np.sin(link.theta_offset)
            z = rotation[:, 2]
            x_prime = rotation[:, 0] * c + rotation[:, 1] * s
            frame_origin = self.origins[i] + link.d * z + link.a * x_prime
            self._axes[i] = z, x_prime, frame_origin
        return self._axes[i]

    def y_axis(self, i: int) -> Array:
        """y of frame i = R Rz(theta_offset) Rx(alpha) e_y (the beta columns' axis only: taken when asked)."""
        link, rotation = self.table.links[i], self.rotations[i]
        c, s = np.cos(link.theta_offset), np.sin(link.theta_offset)
        y_frame = rotation[:, 0] * (-s * np.cos(link.alpha)) + rotation[:, 1] * (c * np.cos(link.alpha))
        y_frame += rotation[:, 2] * np.sin(link.alpha)
        return y_frame

    def write(self, kind: str, i: int, out: Array) -> None:
        """dp/d(kind of link i) for each sphere into ``out``, shape (B, S, 3), a component at a time."""
        z, x_prime, _ = self.axes(i)
        if kind in ("d", "a"):
            for sphere in range(len(self.points)):
                out[:, sphere, :] = (z if kind == "d" else x_prime).T
            return
        axis = self.y_axis(i) if kind == "beta" else z if kind == "theta" else x_prime
        for sphere, lever in enumerate(self.levers(i, kind == "theta")):
            _cross_into(axis, lever, out[:, sphere, :])

    def levers(self, i: int, joint: bool) -> list[Array]:
        """p - o_link_i (``joint``) or p - o_i for each sphere, (3, B) each, taken once per link."""
        key = (i, joint)
        if key not in self._levers:
            origin = self.origins[i] if joint else self.axes(i)[2]
            self._levers[key] = [p - origin for p in self.points]
        return self._levers[key]


def _cross_into(u: Array, v: Array, out: Array) -> None:
    """u x v of (3, B) vectors into ``out`` (B, 3); written out, it is several times faster than np.cross."""
    out[:, 0] = u[1] * v[2] - u[2] * v[1]
    out[:, 1] = u[2] * v[0] - u[0] * v[2]
    out[:, 2] = u[0] * v[1] - u[1] * v[0]
