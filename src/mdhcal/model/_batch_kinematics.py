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


def one_axis_joints(model: pin.Model) -> bool:
    """Whether every moving joint of ``model`` is a one-axis joint: what this module takes."""
    return _joint_axes(model) is not None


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


Entries = tuple[list[list], list]
"""A placement for all configurations: rotation entries [i][k] and translation entries [i], each a scalar or (N,)."""


def _chain(model: pin.Model, q: Array, axes: list[tuple[bool, int]]) -> dict[int, Entries]:
    """The base placement of every moving joint's frame (after its motion), entry by entry."""
    placements: dict[int, Entries] = {}
    for j, (prismatic, axis) in enumerate(axes, start=1):
        local = _local(model.jointPlacements[j].homogeneous, q[:, model.joints[j].idx_q], prismatic, axis)
        parent = model.parents[j]
        placements[j] = local if parent == 0 else _compose(placements[parent], local)
    return placements


def _fill(out: Array, placement: Entries) -> None:
    """Write a placement's entries into homogeneous transforms ``out``, shape (N, 4, 4) (last row preset)."""
    rotation, translation = placement
    for i in range(3):
        out[:, i, 3] = translation[i]
        for k in range(3):
            out[:, i, k] = rotation[i][k]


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
    for j, placement in _chain(model, q, axes).items():
        _fill(out[:, j - 1], placement)
    return out


def joint_frames(model: pin.Model, q: Array, last_only: bool = False) -> tuple[Array, Array] | None:
    """Rotation and origin of every moving joint's frame in the base, component-major (configurations last).

    The same products as :func:`joint_placements`, laid out so that each entry is one contiguous
    vector over the configurations: what a column-by-column Jacobian reads.

    Args:
        model: A Pinocchio model of one-axis joints.
        q: Joint values [rad or m], shape (N, nq).
        last_only: Only the last joint's frame (where the flange hangs): shapes (1, 3, 3, N) and (1, 3, N).

    Returns:
        Rotations, shape (njoints - 1, 3, 3, N), and origins [m], shape (njoints - 1, 3, N); None for
        other joint types.
    """
    axes = _joint_axes(model)
    if axes is None:
        return None
    chain = _chain(model, q, axes)
    kept = [model.njoints - 1] if last_only else sorted(chain)
    rotations, origins = np.empty((len(kept), 3, 3, len(q))), np.empty((len(kept), 3, len(q)))
    for row, j in enumerate(kept):
        rotation, translation = chain[j]
        for i in range(3):
            origins[row, i] = translation[i]
            for k in range(3):
                rotations[row, i, k] = rotation[i][k]
    return rotations, origins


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


def _frame_entries(model: pin.Model, q: Array, frame_id: int) -> tuple[Entries, dict[int, Entries]] | None:
    """The frame's placement and the joints' (:func:`_chain`), entry by entry; None as :func:`joint_placements`."""
    axes = _joint_axes(model)
    if axes is None:
        return None
    frame = model.frames[frame_id]
    fixed = frame.placement.homogeneous
    local = ([[fixed[i, k] for k in range(3)] for i in range(3)], [fixed[i, 3] for i in range(3)])
    if frame.parentJoint == 0:
        return ([[np.full(len(q), v) for v in row] for row in local[0]], [np.full(len(q), v) for v in local[1]]), {}
    chain = _chain(model, q, axes)
    return _compose(chain[frame.parentJoint], local), chain


def frame_placements_and_jacobians(model: pin.Model, q: Array, frame_id: int) -> tuple[Array, Array] | None:
    """Placement of one frame and its Jacobian for each configuration, from one pass down the chain.

    The Jacobian is Pinocchio's LOCAL_WORLD_ALIGNED frame Jacobian: column ``v`` of a joint that
    supports the frame is ``[z x (p - o); z]`` for a revolute and ``[z; 0]`` for a prismatic joint
    (``z`` its axis, ``o`` its origin, ``p`` the frame's origin, all in the base); 0 for the others.

    Args:
        model: A Pinocchio model of one-axis joints.
        q: Joint values [rad or m], shape (N, nq).
        frame_id: The frame.

    Returns:
        Placements [m], shape (N, 4, 4), and Jacobians (linear rows first) [m/rad, 1], shape (N, 6, nv);
        None for other joint types.
    """
    placed = _frame_entries(model, q, frame_id)
    if placed is None:
        return None
    tip, chain = placed
    placements = np.zeros((len(q), 4, 4))
    placements[:, 3, 3] = 1.0
    _fill(placements, tip)
    jacobians = np.zeros((len(q), 6, model.nv))
    axes = _joint_axes(model)
    assert axes is not None  # one-axis joints: _frame_entries checked
    joint = model.frames[frame_id].parentJoint
    for j in list(model.supports[joint])[1:] if joint else ():  # the universe (0) first, then down to `joint`
        prismatic, axis = axes[j - 1]
        rotation, origin = chain[j]
        column, z = model.joints[j].idx_v, [rotation[i][axis] for i in range(3)]
        if prismatic:
            for i in range(3):
                jacobians[:, i, column] = z[i]
            continue
        lever = [tip[1][i] - origin[i] for i in range(3)]
        for i in range(3):
            a, b = (i + 1) % 3, (i + 2) % 3
            jacobians[:, i, column] = z[a] * lever[b] - z[b] * lever[a]
            jacobians[:, 3 + i, column] = z[i]
    return placements, jacobians
