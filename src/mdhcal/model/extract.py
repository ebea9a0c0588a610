"""MD-H table of any serial chain in a URDF, and the corrected chain written back.

:func:`extract_mdh` reads the URDF with yourdfpy and composes the joint origins
along the chain from ``base_frame`` to ``tip_frame`` at the zero configuration
(forward kinematics at q = 0). That gives each moving joint's axis as a line in
the base frame: direction u_i, through the joint frame's origin p_i. The MD-H
frames follow from those lines, link by link (frame i-1 has z along axis i and
its origin on it; link i goes from axis i to axis i+1):

* axes that are not parallel: the common normal gives theta_offset (from
  x_(i-1) to the normal), d (along axis i to its foot), a (its length) and
  alpha (the twist about it); frame i sits at the foot on axis i+1 with x
  along the normal. Intersecting axes have a = 0; x is then the normal
  direction closer to x_(i-1) (the smaller |theta_offset|).
* parallel or nearly parallel axes (angle below ``parallel_tolerance_deg``):
  the common normal is ill-defined and its d would explode (a 0.01 deg tilt
  over 0.6 m puts it kilometres away). Following Hayati, frame i sits where
  axis i+1 meets the plane through o_(i-1) normal to axis i, so d = 0, a is
  the distance in that plane, and alpha and beta (Ry) carry the small tilt.
  Such links carry a beta parameter.
* the last link: frame N has z along axis N and its origin at the foot of the
  tip origin on it, x along the tip's x axis projected (a_N = alpha_N = 0).

Frame 0 has z along axis 1, its origin at the foot of the base origin on axis 1
and x along the base's x axis projected. The table's ``base`` is frame 0 in the
base frame and its ``tool`` the tip frame in frame N, so the fixed joints before
the first moving joint and after the last one end up there. A prismatic joint
gives a prismatic link (d is its variable); its line runs through its URDF joint
frame's origin. The joint variable is the URDF's (same sign, same zero), so the
table's limits are the URDF's; a continuous joint has none (q_min -inf, q_max +inf).

Joints that are not on the chain are not part of the model: the table is the
chain with them at zero. Mimic joints on the chain are held at zero too (their
origin is fixed), as are fixed joints.

:mod:`mdhcal.model.urdf_correction` writes a corrected table back into the
original URDF.

The default ``parallel_tolerance_deg`` of 5 deg: real arms have consecutive
axes at 0 or 90 deg, a few at 30-60 deg; calibrated URDFs tilt them by
hundredths of a degree. Below 5 deg a common normal can lie more than 11 times
the axis distance away; Hayati's parameters stay bounded there.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ..exceptions import ModelError, clipped
from ..units import DEG
from ._urdf_chain import MOVING, as_urdf, axis_line, chain_joints, inverse_transform, is_moving, zero_placements
from .mdh import MdhLink, MdhTable
from .rotations import rot_z

if TYPE_CHECKING:
    import yourdfpy

Array = npt.NDArray[np.float64]

# Lengths below this are zero [m]: a, and the in-plane offset of coincident axes.
_LENGTH_EPS = 1e-12
# Axes closer than this are parallel whatever the tolerance [rad]: no common normal exists.
_ANGLE_FLOOR = 1e-9


@dataclass(frozen=True)
class MdhExtraction:
    """The MD-H model of a URDF chain, and how it sits in the URDF.

    Attributes:
        table: The MD-H table; its joint names are the URDF's moving joints.
        joint_names: URDF joints moved by q, in chain order (the table's joints).
        chain_joint_names: Every URDF joint from ``base_frame`` to ``tip_frame``
            (fixed and mimic ones included), in chain order.
        base_frame: URDF link the table's base is expressed in.
        tip_frame: URDF link whose placement the table's flange is.
        transforms_joint_to_link: Per moving joint j, the placement of its URDF
            child link (the joint frame) in the MD-H frame ``link_j`` (frame
            j-1 moved by q_j), shape (4, 4) each, read-only. Constant: both
            frames are fixed to body j.
    """

    table: MdhTable
    joint_names: tuple[str, ...]
    chain_joint_names: tuple[str, ...]
    base_frame: str
    tip_frame: str
    transforms_joint_to_link: tuple[Array, ...] = field(compare=False, repr=False)


def extract_mdh(
    urdf: str | Path | yourdfpy.URDF,
    base_frame: str,
    tip_frame: str,
    *,
    parallel_tolerance_deg: float = 5.0,
) -> MdhExtraction:
    """The MD-H table of the serial chain from ``base_frame`` to ``tip_frame``.

    Args:
        urdf: A URDF file (read without meshes) or a yourdfpy URDF.
        base_frame: URDF link of the base; it must be an ancestor of ``tip_frame``.
        tip_frame: URDF link of the tip (flange, tool).
        parallel_tolerance_deg: Consecutive axes closer than this angle [deg]
            get Hayati's parameters (d = 0, beta) instead of a common normal.

    Returns:
        The table, with base and tool, and the joint-frame transforms.

    Raises:
        ModelError: for unknown frames, a tip not below the base, a chain
            without moving joints, or a floating / planar joint on the chain.
    """
    if not 0.0 <= parallel_tolerance_deg < 90.0:
        raise ValueError(f"parallel_tolerance_deg must be in [0, 90), got {parallel_tolerance_deg}")
    robot = as_urdf(urdf).robot
    chain = chain_joints(robot, base_frame, tip_frame)
    moving = [joint for joint in chain if is_moving(joint)]
    if not moving:
        raise ModelError(f"no moving joint between '{clipped(base_frame)}' and '{clipped(tip_frame)}'")
    placements, tip = zero_placements(chain)
    axes = [axis_line(placements[joint.name], joint) for joint in moving]
    tolerance = max(parallel_tolerance_deg * DEG, _ANGLE_FLOOR)

    frame = _frame_zero(axes[0])
    base = frame
    links, frames = [], [frame]
    for i, joint in enumerate(moving):
        if i + 1 < len(moving):
            params = _link_to_axis(frame, *axes[i + 1], tolerance)
        else:
            params = _last_link(frame, tip)
        links.append(_mdh_link(joint, *params))
        frame = frame @ links[-1].transform(0.0)
        frames.append(frame)
    tool = inverse_transform(frame) @ tip
    table = MdhTable(links=tuple(links), name=robot.name or "robot", base=_snap(base), tool=_snap(tool))
    transforms = []
    for joint, mdh_frame in zip(moving, frames[:-1], strict=True):
        relative = inverse_transform(mdh_frame) @ placements[joint.name]
        relative.setflags(write=False)
        transforms.append(relative)
    return MdhExtraction(
        table=table,
        joint_names=tuple(joint.name for joint in moving),
        chain_joint_names=tuple(joint.name for joint in chain),
        base_frame=base_frame,
        tip_frame=tip_frame,
        transforms_joint_to_link=tuple(transforms),
    )


def _perpendicular_x(reference: Array, z: Array) -> Array:
    """The columns of ``reference`` (x first, then y) projected normal to ``z``, unit."""
    for column in (reference[:, 0], reference[:, 1]):
        x = column - (column @ z) * z
        if np.linalg.norm(x) > 1e-6:
            return x / np.linalg.norm(x)
    raise AssertionError("x and y cannot both be parallel to z")


def _frame(origin: Array, x: Array, z: Array) -> Array:
    out = np.eye(4)
    out[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    out[:3, 3] = origin
    return out


def _frame_zero(axis: tuple[Array, Array]) -> Array:
    """MD-H frame 0 in the base: z on axis 1, at the foot of the base origin, x from the base x."""
    point, z = axis
    origin = point - (point @ z) * z
    return _frame(origin, _perpendicular_x(np.eye(3), z), z)


def _link_to_axis(
    frame: Array, point: Array, direction: Array, tolerance: float
) -> tuple[float, float, float, float, float | None]:
    """(theta_offset, d, a, alpha, beta) of the link from ``frame``'s z axis to the next axis line."""
    rotation, origin = frame[:3, :3], frame[:3, 3]
    p = rotation.T @ (point - origin)  # next axis in frame i-1
    w = rotation.T @ direction
    normal = np.array([-w[1], w[0], 0.0])  # e_z x w
    angle = np.arctan2(np.linalg.norm(normal), abs(w[2]))
    if angle < tolerance:
        return _hayati(p, w)
    # closest points of t e_z and p + s w; w0^2 + w1^2 = |e_z|^2 |w|^2 - (e_z . w)^2 without cancellation
    denom = normal @ normal
    t = (p[2] * (w @ w) - w[2] * (w @ p)) / denom
    s = (w[2] * p[2] - w @ p) / denom
    gap = p + s * w - np.array([0.0, 0.0, t])
    x = normal / np.linalg.norm(normal)
    a = float(gap @ x)
    if abs(a) < _LENGTH_EPS:  # intersecting axes: the normal direction closer to x_(i-1)
        a = 0.0
        if x[0] < -1e-12 or (abs(x[0]) <= 1e-12 and x[1] < 0):
            x = -x
    elif a < 0.0:
        x, a = -x, -a
    theta = float(np.arctan2(x[1], x[0]))
    return theta, float(t), a, _twist(theta, w)[0], None


def _hayati(p: Array, w: Array) -> tuple[float, float, float, float, float]:
    """Parallel axes: frame i where the next axis meets the plane z = 0, d = 0, tilt in alpha and beta."""
    c = p - (p[2] / w[2]) * w  # on the next axis, in the plane z = 0
    a = float(np.hypot(c[0], c[1]))
    if a < _LENGTH_EPS:  # coincident axes: keep x
        theta, a = 0.0, 0.0
    else:
        theta = float(np.arctan2(c[1], c[0]))
    alpha, beta = _twist(theta, w)
    return theta, 0.0, a, alpha, beta


def _twist(theta: float, w: Array) -> tuple[float, float]:
    """(alpha, beta) with Rz(theta) Rx(alpha) Ry(beta) e_z = w."""
    local = rot_z(theta).T @ w  # = (sin b, -sin a cos b, cos a cos b)
    return float(np.arctan2(-local[1], local[2])), float(np.arcsin(np.clip(local[0], -1.0, 1.0)))


def _last_link(frame: Array, tip: Array) -> tuple[float, float, float, float, None]:
    """Frame N on axis N at the foot of the tip origin, x from the tip's x: (theta, d, 0, 0, None)."""
    rotation = frame[:3, :3]
    d = float(rotation[:, 2] @ (tip[:3, 3] - frame[:3, 3]))
    x = rotation.T @ _perpendicular_x(tip[:3, :3], rotation[:, 2])
    return float(np.arctan2(x[1], x[0])), d, 0.0, 0.0, None


def _mdh_link(joint: yourdfpy.Joint, theta: float, d: float, a: float, alpha: float, beta: float | None) -> MdhLink:
    kind = MOVING[joint.type]
    limit = joint.limit
    bounded = joint.type != "continuous" and limit is not None and limit.lower is not None and limit.upper is not None
    extras = {}
    if joint.type == "continuous":
        extras.update(q_min=-np.inf, q_max=np.inf)
    elif bounded:
        if not float(limit.lower) < float(limit.upper):  # the file check refuses NaN and lower > upper
            reason = f"joint '{clipped(joint.name)}': limit lower={limit.lower:g} is not below upper={limit.upper:g}"
            raise ModelError(f"{reason}: a joint of the chain must move to be calibrated")
        extras.update(q_min=float(limit.lower), q_max=float(limit.upper))
    if limit is not None and limit.effort is not None:
        extras["effort"] = float(limit.effort)
    if limit is not None and limit.velocity is not None:
        extras["velocity"] = float(limit.velocity)
    return MdhLink(
        theta_offset=theta, d=d, a=a, alpha=alpha, beta=beta, joint_name=joint.name, joint_type=kind, **extras
    )


def _snap(transform: Array, tol: float = 1e-15) -> Array:
    """Rounding noise removed: entries within ``tol`` of 0 or +-1 become exact, so identities stay identities."""
    out = transform.copy()
    for value in (0.0, 1.0, -1.0):
        out[np.abs(out - value) < tol] = value
    return out


__all__ = ["MdhExtraction", "chain_joints", "extract_mdh"]
