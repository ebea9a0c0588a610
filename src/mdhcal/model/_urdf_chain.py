"""The serial chain of a URDF at q = 0: its joints from base to tip, their placements and axis lines.

Shared by the extraction of an MD-H table (:mod:`mdhcal.model.extract`) and the
corrected URDF written back (:mod:`mdhcal.model.urdf_correction`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ..exceptions import ModelError, clipped
from ._urdf_tree import check_robot_tree
from .mdh import PRISMATIC, REVOLUTE
from .urdf import load_urdf

if TYPE_CHECKING:
    import yourdfpy

Array = npt.NDArray[np.float64]

MOVING = {"revolute": REVOLUTE, "continuous": REVOLUTE, "prismatic": PRISMATIC}


def chain_joints(robot: yourdfpy.Robot, base_frame: str, tip_frame: str) -> list[yourdfpy.Joint]:
    """URDF joints from ``base_frame`` down to ``tip_frame``, in chain order.

    Raises:
        ModelError: for a robot that is not a tree, an unknown link or a tip that is not below the base.
    """
    check_robot_tree(robot)
    names = [link.name for link in robot.links]
    for frame in (base_frame, tip_frame):
        if frame not in names:
            raise ModelError(f"URDF '{clipped(robot.name)}' has no link '{clipped(frame)}' (links: {', '.join(names)})")
    by_child = {joint.child: joint for joint in robot.joints}
    chain, frame = [], tip_frame
    while frame != base_frame:
        if frame not in by_child:
            raise ModelError(
                f"link '{clipped(tip_frame)}' is not below '{clipped(base_frame)}' in URDF '{clipped(robot.name)}'"
            )
        joint = by_child[frame]
        chain.append(joint)
        frame = joint.parent
    for joint in chain:
        if joint.type not in (*MOVING, "fixed"):
            raise ModelError(
                f"joint '{clipped(joint.name)}' on the chain is {joint.type}; only serial 1-DOF chains are supported"
            )
    return chain[::-1]


def as_urdf(urdf: str | Path | yourdfpy.URDF) -> yourdfpy.URDF:
    """The URDF itself, or the file read without meshes."""
    import yourdfpy

    return urdf if isinstance(urdf, yourdfpy.URDF) else load_urdf(urdf)


def is_moving(joint: yourdfpy.Joint) -> bool:
    """A joint that q moves: revolute, continuous or prismatic, and not a mimic."""
    return joint.type in MOVING and joint.mimic is None


def joint_origin(joint: yourdfpy.Joint) -> Array:
    """The joint's origin, the placement of its frame in its parent link (4, 4); identity when absent."""
    return np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=float)


def zero_placements(chain: list[yourdfpy.Joint]) -> tuple[dict[str, Array], Array]:
    """Placement of each chain joint's frame in the base at q = 0, and of the tip."""
    placements, placement = {}, np.eye(4)
    for joint in chain:
        placement = placement @ joint_origin(joint)
        placements[joint.name] = placement
    return placements, placement


def axis_line(placement: Array, joint: yourdfpy.Joint) -> tuple[Array, Array]:
    """(point [m], unit direction) of a joint's axis in the base, shape (3,) each."""
    axis = np.array([1.0, 0.0, 0.0]) if joint.axis is None else np.asarray(joint.axis, dtype=float)
    norm = np.linalg.norm(axis)
    if norm == 0.0:
        raise ModelError(f"joint '{clipped(joint.name)}' has a zero axis")
    return placement[:3, 3].copy(), placement[:3, :3] @ (axis / norm)


def inverse_transform(transform: Array) -> Array:
    """Inverse of a rigid transform, with an exact last row."""
    out = np.eye(4)
    out[:3, :3] = transform[:3, :3].T
    out[:3, 3] = -transform[:3, :3].T @ transform[:3, 3]
    return out
