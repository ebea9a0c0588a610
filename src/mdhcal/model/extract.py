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
table's limits are the URDF's; a continuous joint gets [-pi, pi].

Joints that are not on the chain are not part of the model: the table is the
chain with them at zero. Mimic joints on the chain are held at zero too (their
origin is fixed), as are fixed joints.

:func:`corrected_urdf_from_extraction` writes a corrected table back into the
original URDF: every link, joint, mesh and other element is kept, and only the
``origin`` of the chain's moving joints (plus the first joint after the last
moving one, which carries the corrected ``T_N . tool``) change, so that each
URDF link keeps its constant placement in the MD-H frame of its body
(:attr:`MdhExtraction.transforms_joint_to_link`); axes stay as they are.
:func:`corrected_urdf_xml` makes the same change in the original file's text,
for what yourdfpy does not keep (``<gazebo>``, ``<transmission>``, comments).

The default ``parallel_tolerance_deg`` of 5 deg: real arms have consecutive
axes at 0 or 90 deg, a few at 30-60 deg; calibrated URDFs tilt them by
hundredths of a degree. Below 5 deg a common normal can lie more than 11 times
the axis distance away; Hayati's parameters stay bounded there.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ..exceptions import ModelError
from .mdh import PRISMATIC, REVOLUTE, MdhLink, MdhTable
from .rotations import rot_z
from .urdf import load_urdf, origin_attributes

if TYPE_CHECKING:
    import yourdfpy

Array = npt.NDArray[np.float64]

_MOVING = {"revolute": REVOLUTE, "continuous": REVOLUTE, "prismatic": PRISMATIC}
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
    robot = _as_urdf(urdf).robot
    chain = chain_joints(robot, base_frame, tip_frame)
    moving = [joint for joint in chain if _is_moving(joint)]
    if not moving:
        raise ModelError(f"no moving joint between '{base_frame}' and '{tip_frame}'")
    placements, tip = _zero_placements(chain)
    axes = [_axis_line(placements[joint.name], joint) for joint in moving]
    tolerance = max(np.radians(parallel_tolerance_deg), _ANGLE_FLOOR)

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
    tool = _inverse(frame) @ tip
    table = MdhTable(links=tuple(links), name=robot.name or "robot", base=_snap(base), tool=_snap(tool))
    transforms = []
    for joint, mdh_frame in zip(moving, frames[:-1], strict=True):
        relative = _inverse(mdh_frame) @ placements[joint.name]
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


def corrected_urdf_from_extraction(
    urdf: str | Path | yourdfpy.URDF, extraction: MdhExtraction, corrected_table: MdhTable
) -> yourdfpy.URDF:
    """The original URDF with the chain moved to ``corrected_table``.

    Each moving joint's origin is set so that its child link sits at
    ``link_j . transforms_joint_to_link[j]`` of the corrected model (base
    included); the first joint on the chain after the last moving joint takes
    the corrected ``T_N(0) . tool``, so the tip and what hangs on it follow.
    Everything else yourdfpy holds (links, meshes, inertias, axes, limits,
    other joints' origins, materials) is kept as it is; for the elements
    yourdfpy drops when it writes, use :func:`corrected_urdf_xml`.

    Args:
        urdf: The URDF the extraction was made from (file or yourdfpy URDF).
        extraction: From :func:`extract_mdh`.
        corrected_table: The extraction's table with changed parameters (same
            joints and joint types; base and tool may change).

    Returns:
        A new yourdfpy URDF (no scene graph, no meshes loaded).

    Raises:
        ModelError: if the URDF chain, its joint placements or the table's
            joints differ from the extraction's, or the tip is the last moving
            joint's own child link and the correction moves it off that axis
            (no joint after it to carry the tool).
    """
    import yourdfpy

    source = _as_urdf(urdf)
    robot = copy.deepcopy(source.robot)
    chain = chain_joints(robot, extraction.base_frame, extraction.tip_frame)
    if tuple(joint.name for joint in chain) != extraction.chain_joint_names:
        raise ModelError(f"the URDF chain differs from the extraction's: {extraction.chain_joint_names}")
    table = extraction.table
    if corrected_table.joint_names != table.joint_names or corrected_table.joint_types != table.joint_types:
        raise ModelError(f"corrected table joints differ from the extraction's {table.joint_names}")
    placements, _ = _zero_placements(chain)
    for name, expected in _joint_frames(extraction, table).items():
        if np.abs(placements[name] - expected).max() > 1e-9:
            raise ModelError(f"joint '{name}' of the URDF is not where the extraction found it")
    link_frames = _link_frames(corrected_table)
    tip = link_frames[-1] @ corrected_table.transform_flange_to_link_n()
    targets = _joint_frames(extraction, corrected_table)
    if chain[-1].name in targets:  # the tip is the last moving joint's own child link
        targets[chain[-1].name] = _tip_on_last_axis(chain[-1], link_frames[-1], tip, extraction.tip_frame)
    last_moving = max(k for k, joint in enumerate(chain) if joint.name in targets)
    placement = np.eye(4)
    for k, joint in enumerate(chain):
        if joint.name in targets:
            joint.origin = _inverse(placement) @ targets[joint.name]
        elif k == last_moving + 1:
            rest = np.eye(4)
            for after in chain[k + 1 :]:
                rest = rest @ _origin(after)
            joint.origin = _inverse(placement) @ tip @ _inverse(rest)
        placement = placement @ _origin(joint)
    return yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)


def corrected_urdf_xml(path: str | Path, extraction: MdhExtraction, corrected_table: MdhTable) -> str:
    """The original URDF file's text with only the corrected joint origins rewritten.

    yourdfpy does not keep ``<gazebo>``, ``<transmission>``, comments or
    ``<safety_controller>`` when it writes a URDF; this edits the original XML
    tree instead, so every other element and attribute stays as it was. The
    origins are those of :func:`corrected_urdf_from_extraction`; origins that
    move by less than 1e-13 are left untouched.

    Args:
        path: The URDF file the extraction was made from.
        extraction: From :func:`extract_mdh`.
        corrected_table: The corrected table.

    Returns:
        URDF XML text (UTF-8, with XML declaration).
    """
    from lxml import etree

    original = load_urdf(path)
    corrected = corrected_urdf_from_extraction(original, extraction, corrected_table)
    tree = etree.parse(str(path))
    elements = {element.get("name"): element for element in tree.getroot().findall("joint")}
    for before, after in zip(original.robot.joints, corrected.robot.joints, strict=True):
        if np.abs(_origin(before) - _origin(after)).max() < 1e-13:
            continue
        element = elements[after.name]
        origin = element.find("origin")
        if origin is None:
            origin = etree.Element("origin")
            element.insert(0, origin)
        for key, value in origin_attributes(after.origin).items():
            origin.set(key, value)
    return etree.tostring(tree, xml_declaration=True, encoding="UTF-8").decode("utf-8")


def _link_frames(table: MdhTable) -> list[Array]:
    """MD-H frame ``link_j`` at q = 0 (frame j-1) in the base, for each joint j."""
    frames = [table.base_transform]
    for link in table.links[:-1]:
        frames.append(frames[-1] @ link.transform(0.0))
    return frames


def _joint_frames(extraction: MdhExtraction, table: MdhTable) -> dict[str, Array]:
    """URDF joint name -> its frame in the base at q = 0, as ``table`` puts it."""
    pairs = zip(extraction.joint_names, _link_frames(table), extraction.transforms_joint_to_link, strict=True)
    return {name: frame @ relative for name, frame, relative in pairs}


def _tip_on_last_axis(joint: yourdfpy.Joint, link_frame: Array, tip: Array, tip_frame: str) -> Array:
    """The corrected tip as the last joint's child frame, if its axis stays the joint's axis.

    Corrections of theta_N and d_N keep the tip on axis N; a_N, alpha_N, beta_N
    or a changed tool move it off, and a URDF joint turns about an axis through
    its own frame's origin.
    """
    relative = _inverse(link_frame) @ tip  # tip in link_N
    axis = _axis_line(np.eye(4), joint)[1]
    if np.hypot(relative[0, 3], relative[1, 3]) < 1e-12 and np.allclose(
        relative[:3, :3] @ axis, [0, 0, 1], rtol=0.0, atol=1e-12
    ):
        return tip
    raise ModelError(
        f"tip '{tip_frame}' is the child link of joint '{joint.name}': a corrected a, alpha, beta of the last "
        "link or a corrected tool cannot be written into its origin; extract to a fixed frame after it"
    )


def chain_joints(robot: yourdfpy.Robot, base_frame: str, tip_frame: str) -> list[yourdfpy.Joint]:
    """URDF joints from ``base_frame`` down to ``tip_frame``, in chain order.

    Raises:
        ModelError: for an unknown link or a tip that is not below the base.
    """
    names = [link.name for link in robot.links]
    for frame in (base_frame, tip_frame):
        if frame not in names:
            raise ModelError(f"URDF '{robot.name}' has no link '{frame}' (links: {', '.join(names)})")
    by_child = {joint.child: joint for joint in robot.joints}
    chain, frame = [], tip_frame
    while frame != base_frame:
        if frame not in by_child:
            raise ModelError(f"link '{tip_frame}' is not below '{base_frame}' in URDF '{robot.name}'")
        joint = by_child[frame]
        chain.append(joint)
        frame = joint.parent
    for joint in chain:
        if joint.type not in (*_MOVING, "fixed"):
            raise ModelError(
                f"joint '{joint.name}' on the chain is {joint.type}; only serial 1-DOF chains are supported"
            )
    return chain[::-1]


def _as_urdf(urdf: str | Path | yourdfpy.URDF) -> yourdfpy.URDF:
    import yourdfpy

    return urdf if isinstance(urdf, yourdfpy.URDF) else load_urdf(urdf)


def _is_moving(joint: yourdfpy.Joint) -> bool:
    return joint.type in _MOVING and joint.mimic is None


def _origin(joint: yourdfpy.Joint) -> Array:
    return np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=float)


def _zero_placements(chain: list[yourdfpy.Joint]) -> tuple[dict[str, Array], Array]:
    """Placement of each chain joint's frame in the base at q = 0, and of the tip."""
    placements, placement = {}, np.eye(4)
    for joint in chain:
        placement = placement @ _origin(joint)
        placements[joint.name] = placement
    return placements, placement


def _axis_line(placement: Array, joint: yourdfpy.Joint) -> tuple[Array, Array]:
    """(point [m], unit direction) of a joint's axis in the base, shape (3,) each."""
    axis = np.array([1.0, 0.0, 0.0]) if joint.axis is None else np.asarray(joint.axis, dtype=float)
    norm = np.linalg.norm(axis)
    if norm == 0.0:
        raise ModelError(f"joint '{joint.name}' has a zero axis")
    return placement[:3, 3].copy(), placement[:3, :3] @ (axis / norm)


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
    kind = _MOVING[joint.type]
    limit = joint.limit
    bounded = joint.type != "continuous" and limit is not None and limit.lower is not None and limit.upper is not None
    extras = {}
    if bounded and limit.lower < limit.upper:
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


def _inverse(transform: Array) -> Array:
    """Inverse of a rigid transform, with an exact last row."""
    out = np.eye(4)
    out[:3, :3] = transform[:3, :3].T
    out[:3, 3] = -transform[:3, :3].T @ transform[:3, 3]
    return out


__all__ = ["MdhExtraction", "chain_joints", "corrected_urdf_from_extraction", "corrected_urdf_xml", "extract_mdh"]
