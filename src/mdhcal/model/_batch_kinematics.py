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


def _motions(q: Array, prismatic: bool, axis: int) -> Array:
    """The joint's own motion for each value [rad or m], shape (N, 4, 4)."""
    motion = np.zeros((len(q), 4, 4))
    motion[:, 3, 3] = 1.0
    if prismatic:
        motion[:, [0, 1, 2], [0, 1, 2]] = 1.0
        motion[:, axis, 3] = q
        return motion
    i, k = (axis + 1) % 3, (axis + 2) % 3  # rotation about e_axis turns e_i towards e_k
    c, s = np.cos(q), np.sin(q)
    motion[:, axis, axis] = 1.0
    motion[:, i, i] = c
    motion[:, k, k] = c
    motion[:, i, k] = -s
    motion[:, k, i] = s
    return motion


def joint_placements(model: pin.Model, q: Array) -> Array | None:
    """Placement of every moving joint's frame in the base for each configuration.

    Args:
        model: A Pinocchio model of one-axis joints.
        q: Joint values [rad or m], shape (N, nq).

    Returns:
        Homogeneous transforms, shape (N, njoints - 1, 4, 4), or None for other joint types.
    """
    axes = _joint_axes(model)
    if axes is None:
        return None
    n = model.njoints - 1
    out = np.empty((len(q), n, 4, 4))
    for j, (prismatic, axis) in enumerate(axes, start=1):
        local = model.jointPlacements[j].homogeneous @ _motions(q[:, model.joints[j].idx_q], prismatic, axis)
        parent = model.parents[j]
        out[:, j - 1] = local if parent == 0 else out[:, parent - 1] @ local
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
