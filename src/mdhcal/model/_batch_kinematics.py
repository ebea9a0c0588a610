"""Forward kinematics of many configurations at once, from a Pinocchio model's placements.

Pinocchio's ``forwardKinematics`` runs one configuration per call; a loop over
a million poses from Python takes a minute. For a chain of one-axis joints
(revolute or prismatic about x, y or z) the same products are taken here for
all configurations at once, with numpy::

    oMi[j] = oMi[parent(j)] . jointPlacement[j] . motion_j(q_j)

The placements are read from the model at every call, so that a table mapped
onto the model in place (:meth:`mdhcal.model.robot.MdhRobot.assign_table`) is
seen. Other joint types make :func:`joint_placements` return None: the caller
then loops over Pinocchio.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pinocchio as pin

Array = npt.NDArray[np.float64]

_AXES = {"X": 0, "Y": 1, "Z": 2}


def _joint_axes(model: pin.Model) -> list[tuple[bool, int]] | None:
    """(prismatic, axis index) per moving joint, or None when a joint is not a one-axis joint."""
    out = []
    for j in range(1, model.njoints):
        joint = model.joints[j]
        kind = joint.shortname()  # JointModelRZ, JointModelPX, ...
        if len(kind) != 12 or kind[10] not in "RP" or kind[11] not in _AXES or joint.nq != 1:
            return None
        out.append((kind[10] == "P", _AXES[kind[11]]))
    return out


def _local(placement: Array, q: Array, prismatic: bool, axis: int) -> tuple[list[list], list]:
    """jointPlacement . motion(q) as rotation entries [i][k] and translation entries [i], each a scalar or (N,)."""
    rotation = [[placement[i, k] for k in range(3)] for i in range(3)]
    translation = [placement[i, 3] for i in range(3)]
    if prismatic:
        return rotation, [translation[i] + rotation[i][axis] * q for i in range(3)]
    a, b = (axis + 1) % 3, (axis + 2) % 3  # rotation about e_axis turns e_a towards e_b
    c, s = np.cos(q), np.sin(q)
    for row in rotation:
        row[a], row[b] = c * row[a] + s * row[b], c * row[b] - s * row[a]
    return rotation, translation


def _compose(parent: tuple[list[list], list], local: tuple[list[list], list]) -> tuple[list[list], list]:
    """parent . local, entry by entry over all configurations at once."""
    (pr, pt), (lr, lt) = parent, local
    rotation = [[pr[i][0] * lr[0][k] + pr[i][1] * lr[1][k] + pr[i][2] * lr[2][k] for k in range(3)] for i in range(3)]
    translation = [pr[i][0] * lt[0] + pr[i][1] * lt[1] + pr[i][2] * lt[2] + pt[i] for i in range(3)]
    return rotation, translation


def joint_placements(model: pin.Model, q: Array) -> Array | None:
    """Placement of every moving joint's frame in the base for each configuration.

    The products are taken entry by entry over all configurations (vectors of length N), which numpy
    does some ten times faster than a stack of N small matrix products.

    Args:
        model: A Pinocchio model of one-axis joints.
        q: Joint values [rad or m], shape (N, nq).

    Returns:
        Homogeneous transforms, shape (N, njoints - 1, 4, 4), or None for other joint types.
    """
    axes = _joint_axes(model)
    if axes is None:
        return None
    out = np.zeros((len(q), model.njoints - 1, 4, 4))
    out[..., 3, 3] = 1.0
    placements: dict[int, tuple[list[list], list]] = {}
    for j, (prismatic, axis) in enumerate(axes, start=1):
        local = _local(model.jointPlacements[j].homogeneous, q[:, model.joints[j].idx_q], prismatic, axis)
        parent = model.parents[j]
        placement = local if parent == 0 else _compose(placements[parent], local)
        placements[j] = placement
        rotation, translation = placement
        for i in range(3):
            out[:, j - 1, i, 3] = translation[i]
            for k in range(3):
                out[:, j - 1, i, k] = rotation[i][k]
    return out


def frame_placements(model: pin.Model, q: Array, frame_id: int) -> Array | None:
    """Placement of one frame in the base for each configuration, shape (N, 4, 4); None as :func:`joint_placements`."""
    frame = model.frames[frame_id]
    joint = frame.parentJoint
    if joint == 0:
        return np.broadcast_to(frame.placement.homogeneous, (len(q), 4, 4)).copy()
    joints = joint_placements(model, q)
    if joints is None:
        return None
    return joints[:, joint - 1] @ frame.placement.homogeneous
