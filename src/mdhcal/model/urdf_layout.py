"""The URDF of an MD-H table: frame names, joint origins, link looks, and its text.

Each MD-H link becomes the origin of the next joint: the URDF frame ``link_i``
is frame i-1 turned by q_i about its z axis (moved by q_i along it for a
prismatic joint), and the origin of joint i+1 in ``link_i`` is
``T_i(q=0) = Rz(theta_offset) . Tz(d) . Tx(a) . Rx(alpha) . Ry(beta)``.
The last link's transform is the origin of the fixed joint ``flange_joint``;
beta is the y-rotation inside that origin. A fixed frame ``smr`` holds the
measured point (the target sphere) at a configurable offset in the flange frame.

The table's fixed transforms map onto the two ends of that chain::

    origin of joint_1     = base                 (frame 0 in base_link)
    origin of joint_(i+1) = T_i(0)
    origin of flange_joint = T_N(0) . tool       (the flange is the tip)

so ``link_1`` at q_1 = 0 is MD-H frame 0, and ``flange`` is the tool frame. A
prismatic joint is a URDF ``prismatic`` joint along z, its limits in metres; a
revolute joint without limits is a URDF ``continuous`` joint (no lower, no upper).
With identity base and tool (the default) nothing changes.

:func:`table_urdf_text` writes that URDF with lxml alone: the very text that
:func:`mdhcal.model.urdf.urdf_to_string` makes of
:func:`mdhcal.model.urdf.table_to_urdf` through yourdfpy (a test holds the two
to the byte), without importing yourdfpy and trimesh (about 0.6 s). The
Pinocchio model of a table and the corrected URDF of ``mdhcal identify`` are
made from it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from lxml import etree

from ..exceptions import ModelError
from .mdh import MdhLink, MdhTable
from .rotations import matrix_to_rpy, rpy_to_matrix

Array = npt.NDArray[np.float64]

BASE_LINK = "base_link"
FLANGE_FRAME = "flange"
FLANGE_JOINT = "flange_joint"
POINT_FRAME = "smr"
POINT_JOINT = "smr_joint"

# name -> rgba of the materials the generated URDF defines
MATERIALS = {
    "arm": (1.0, 0.4, 0.0, 1.0),  # industrial orange
    "joint": (0.25, 0.25, 0.25, 1.0),
    "base": (0.35, 0.35, 0.35, 1.0),
}
_EPS = np.finfo(float).eps * 4.0


@dataclass(frozen=True)
class Visual:
    """A drawn part of a generated link: a box or a cylinder along its z axis.

    Attributes:
        name: Visual name.
        origin: Placement in the link frame, shape (4, 4) [m].
        material: One of :data:`MATERIALS`.
        box: Box size (x, y, z) [m], shape (3,), or None.
        cylinder: (radius, length) [m], or None.
    """

    name: str
    origin: Array
    material: str
    box: Array | None = None
    cylinder: tuple[float, float] | None = None


@dataclass(frozen=True)
class Inertial:
    """Mass properties of a generated link: centre of mass, mass [kg], inertia tensor [kg m^2], shape (3, 3)."""

    origin: Array
    mass: float
    inertia: Array


@dataclass(frozen=True)
class LinkLook:
    """Everything of a generated link but its placement: name, mass properties, visuals."""

    name: str
    inertial: Inertial | None = None
    visuals: tuple[Visual, ...] = ()


def link_name(index: int) -> str:
    """URDF link moved by joint ``index`` (1-based)."""
    return f"link_{index}"


def joint_origins(table: MdhTable) -> dict[str, Array]:
    """Joint name -> URDF origin (4x4) that the table gives, flange joint included.

    The first joint's origin is the table's ``base``; the flange joint's is
    ``T_N(0) . tool``.
    """
    origins = {table.links[0].joint_name: table.transform_frame0_to_base}
    for i in range(1, table.n_joints):
        origins[table.links[i].joint_name] = table.links[i - 1].transform(0.0)
    origins[FLANGE_JOINT] = table.transform_flange_to_link_n()
    return origins


def urdf_joint_type(link: MdhLink) -> str:
    """The URDF type of a link's joint: ``revolute``, ``prismatic``, or ``continuous`` (revolute, no limits)."""
    return "continuous" if link.is_continuous else link.joint_type


def check_joint_names(table: MdhTable) -> None:
    """Raise :class:`ModelError` when a joint takes a name of the frames the URDF adds."""
    reserved = {FLANGE_JOINT, POINT_JOINT} & set(table.joint_names)
    if reserved:
        raise ModelError(f"joint names {sorted(reserved)} are reserved for the frames the URDF adds")


def link_looks(table: MdhTable) -> list[LinkLook]:
    """The links of the URDF of ``table``, in order: base_link, link_1..link_N, flange, smr."""
    looks = [_base_link(table)]
    looks += [_arm_link(table, i) for i in range(1, table.n_joints + 1)]
    return [*looks, _flange_link(table), LinkLook(POINT_FRAME)]


def translation(offset: Sequence[float]) -> Array:
    """The 4x4 transform of a translation [m], shape (3,)."""
    transform = np.eye(4)
    transform[:3, 3] = np.asarray(offset, dtype=float).reshape(3)
    return transform


def origin_attributes(origin: Array) -> dict[str, str]:
    """URDF ``xyz`` and ``rpy`` attribute text of a 4x4 origin, accurate to rounding."""
    origin = np.asarray(origin, dtype=float)
    return {
        "xyz": " ".join(str(float(v)) for v in origin[:3, 3]),
        "rpy": " ".join(str(float(v)) for v in matrix_to_rpy(origin[:3, :3])),
    }


def precise_rpy(origin: Array, rpy_text: str) -> str:
    """``rpy_text`` if it rebuilds the rotation of ``origin`` to 1e-12, else an accurate one.

    The textbook rpy (yourdfpy's) loses ~1e-7 near pitch = +-90 deg.
    """
    rpy = np.array([float(v) for v in rpy_text.split()])
    if np.abs(rpy_to_matrix(rpy) - np.asarray(origin)[:3, :3]).max() > 1e-12:
        return origin_attributes(origin)["rpy"]
    return rpy_text


def table_urdf_text(
    table: MdhTable, target_offset: Sequence[float] = (0.0, 0.0, 0.0), *, nominal: MdhTable | None = None
) -> str:
    """The URDF text of ``table`` (UTF-8 with XML declaration), without yourdfpy.

    Args:
        table: The MD-H table; its joint origins are written.
        target_offset: Position of the measured point in the flange frame [m], shape (3,).
        nominal: Names, limits, inertias and visuals from this table instead
            (the URDF of ``nominal`` with the joint origins of ``table``, as
            :func:`mdhcal.model.urdf.apply_table` makes it); default ``table``.

    Returns:
        ``urdf_to_string(table_to_urdf(table, target_offset))``, or with
        ``nominal``, ``urdf_to_string(set_target_offset(apply_table(table_to_urdf(nominal), table), target_offset))``.

    Raises:
        ModelError: on reserved joint names, or when ``table`` and ``nominal``
            differ in joint names or types.
    """
    looks = nominal or table
    check_joint_names(looks)
    if table.joint_names != looks.joint_names or table.joint_types != looks.joint_types:
        raise ModelError(f"the table's joints {table.joint_names} differ from the nominal {looks.joint_names}")
    robot = etree.Element("robot", attrib={"name": looks.name})
    for look in link_looks(looks):
        _write_link(robot, look)
    origins = joint_origins(table)
    parent = BASE_LINK
    for i, link in enumerate(looks.links, start=1):
        kind = urdf_joint_type(link)
        joint = _write_joint(robot, link.joint_name, kind, parent, link_name(i), origins[link.joint_name])
        etree.SubElement(joint, "axis", attrib={"xyz": "0.0 0.0 1.0"})
        limit = {"effort": link.effort, "velocity": link.velocity}
        if not link.is_continuous:
            limit.update(lower=link.q_min, upper=link.q_max)
        etree.SubElement(joint, "limit", attrib={k: str(v) for k, v in limit.items()})
        parent = link_name(i)
    _write_joint(robot, FLANGE_JOINT, "fixed", parent, FLANGE_FRAME, origins[FLANGE_JOINT])
    _write_joint(robot, POINT_JOINT, "fixed", FLANGE_FRAME, POINT_FRAME, translation(target_offset))
    for name, rgba in MATERIALS.items():
        material = etree.SubElement(robot, "material", attrib={"name": name})
        etree.SubElement(material, "color", attrib={"rgba": _text(np.array(rgba))})
    tree = etree.ElementTree(robot)
    return etree.tostring(tree, xml_declaration=True, encoding="UTF-8", pretty_print=True).decode("utf-8")


def _text(values: Array) -> str:
    """Numbers as yourdfpy writes them: ``str`` of each, space-separated."""
    return " ".join(map(str, values))


def _write_origin(parent, origin: Array) -> None:
    """``<origin>`` as yourdfpy writes it (trimesh's sxyz Euler angles), made precise where needed."""
    m = np.asarray(origin, dtype=np.float64)
    cy = np.sqrt(m[0, 0] * m[0, 0] + m[1, 0] * m[1, 0])
    if cy > _EPS:
        rpy = (np.arctan2(m[2, 1], m[2, 2]), np.arctan2(-m[2, 0], cy), np.arctan2(m[1, 0], m[0, 0]))
    else:
        rpy = (np.arctan2(-m[1, 2], m[1, 1]), np.arctan2(-m[2, 0], cy), 0.0)
    attrib = {"xyz": _text(m[:3, 3]), "rpy": precise_rpy(m, _text(rpy))}
    etree.SubElement(parent, "origin", attrib=attrib)


def _write_link(parent, look: LinkLook) -> None:
    element = etree.SubElement(parent, "link", attrib={"name": look.name})
    if look.inertial is not None:
        inertial = etree.SubElement(element, "inertial")
        _write_origin(inertial, look.inertial.origin)
        etree.SubElement(inertial, "mass", attrib={"value": str(look.inertial.mass)})
        tensor = look.inertial.inertia
        keys = {"ixx": (0, 0), "ixy": (0, 1), "ixz": (0, 2), "iyy": (1, 1), "iyz": (1, 2), "izz": (2, 2)}
        etree.SubElement(inertial, "inertia", attrib={k: str(tensor[ij]) for k, ij in keys.items()})
    for visual in look.visuals:
        item = etree.SubElement(element, "visual", attrib={"name": visual.name})
        geometry = etree.SubElement(item, "geometry")
        if visual.box is not None:
            etree.SubElement(geometry, "box", attrib={"size": _text(visual.box)})
        else:
            radius, length = visual.cylinder
            etree.SubElement(geometry, "cylinder", attrib={"radius": str(radius), "length": str(length)})
        _write_origin(item, visual.origin)
        etree.SubElement(item, "material", attrib={"name": visual.material})


def _write_joint(parent, name: str, kind: str, parent_link: str, child_link: str, origin: Array):
    joint = etree.SubElement(parent, "joint", attrib={"name": name, "type": kind})
    etree.SubElement(joint, "parent", attrib={"link": parent_link})
    etree.SubElement(joint, "child", attrib={"link": child_link})
    _write_origin(joint, origin)
    return joint


def _inertial(table: MdhTable, index: int) -> Inertial | None:
    inertia = table.links[index - 1].inertia
    if inertia is None:
        return None
    ixx, iyy, izz, ixy, ixz, iyz = inertia.inertia
    tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    return Inertial(origin=translation(inertia.com), mass=inertia.mass, inertia=tensor)


def _cylinder_between(start: Array, end: Array, radius: float, material: str, name: str) -> Visual | None:
    """A cylinder whose axis runs from ``start`` to ``end`` (link frame, [m]); None when they meet."""
    axis = end - start
    length = float(np.linalg.norm(axis))
    if length < 1e-6:
        return None
    origin = np.eye(4)
    origin[:3, :3] = _frame_with_z(axis / length)
    origin[:3, 3] = (start + end) / 2.0
    return Visual(name=name, origin=origin, material=material, cylinder=(radius, length))


def _frame_with_z(z: Array) -> Array:
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _arm_link(table: MdhTable, index: int) -> LinkLook:
    """Link ``index``: a joint housing about z, then the d and a legs of T_i."""
    link = table.links[index - 1]
    r = link.radius
    corner = np.array([0.0, 0.0, link.d])
    end = np.array([link.a * np.cos(link.theta_offset), link.a * np.sin(link.theta_offset), link.d])
    visuals = (
        _cylinder_between(np.array([0, 0, -0.6 * r]), np.array([0, 0, 0.6 * r]), 0.8 * r, "joint", "housing"),
        _cylinder_between(np.zeros(3), corner, 0.6 * r, "arm", "offset_d"),
        _cylinder_between(corner, end, 0.6 * r, "arm", "length_a"),
    )
    return LinkLook(link_name(index), _inertial(table, index), tuple(v for v in visuals if v is not None))


def _base_link(table: MdhTable) -> LinkLook:
    size = max(0.3, 2.5 * table.links[0].radius)
    foot = Visual(name="foot", origin=translation([0.0, 0.0, -0.1]), material="base", box=np.array([size, size, 0.2]))
    return LinkLook(BASE_LINK, visuals=(foot,))


def _flange_link(table: MdhTable) -> LinkLook:
    r = 0.6 * table.links[-1].radius
    plate = _cylinder_between(np.array([0, 0, -0.02]), np.zeros(3), r, "joint", "plate")
    return LinkLook(FLANGE_FRAME, visuals=(plate,) if plate is not None else ())


__all__ = [
    "BASE_LINK",
    "FLANGE_FRAME",
    "FLANGE_JOINT",
    "MATERIALS",
    "POINT_FRAME",
    "POINT_JOINT",
    "Inertial",
    "LinkLook",
    "Visual",
    "check_joint_names",
    "joint_origins",
    "link_looks",
    "link_name",
    "origin_attributes",
    "precise_rpy",
    "table_urdf_text",
    "translation",
    "urdf_joint_type",
]
