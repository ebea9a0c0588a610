"""The default gravity joints of ``--select cv``: the joints whose axis is not along gravity in most poses.

A revolute joint whose axis is along gravity carries no gravity torque (no
column); a prismatic joint along gravity carries the constant weight, which its
joint offset already absorbs. Every other joint may deflect under gravity, and
is a candidate: forward selection keeps only the columns that lower the CV RMSE.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..model.robot import Robot
from ..units import DEG

GRAVITY_AXIS_TOLERANCE = 1.0 * DEG  # [rad] an axis this close to gravity's direction is along it
GRAVITY_AXIS_SHARE = 0.5  # a joint is a gravity joint when its axis is off gravity in more than this share of poses


def joint_axes(robot: Robot, q: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Unit axis of every joint in the base frame, shape (M, n, 3) (:meth:`mdhcal.model.Robot.joint_axes`)."""
    return robot.joint_axes(q)


def gravity_joints(robot: Robot, q: npt.ArrayLike, tolerance: float = GRAVITY_AXIS_TOLERANCE) -> tuple[int, ...]:
    """1-based joints whose axis is more than ``tolerance`` [rad] from gravity in over half the poses ``q``.

    Args:
        robot: The nominal robot (gravity: its Pinocchio model's, the base frame's -z by default).
        q: Joint values of the identification poses [rad or m], shape (M, n).
        tolerance: Angle from gravity's direction (either sense) below which an axis is along gravity.
    """
    down = np.asarray(robot.model.gravity.linear, dtype=float)
    down = down / np.linalg.norm(down)
    along = np.abs(joint_axes(robot, q) @ down) > np.cos(tolerance)  # (M, n)
    off = np.mean(~along, axis=0) > GRAVITY_AXIS_SHARE
    return tuple(int(j) + 1 for j in np.flatnonzero(off))
