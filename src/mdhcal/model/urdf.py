"""MD-H table <-> URDF, through yourdfpy.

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
prismatic joint is a URDF ``prismatic`` joint along z, its limits in metres.
With identity base and tool (the default) nothing changes.

yourdfpy converts a 4x4 origin to URDF rpy (fixed axes, R = Rz(yaw) Ry(pitch)
Rx(roll)) itself; we never write ``rpy = (alpha, beta, theta)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt
import yourdfpy

from ..exceptions import InputError, ModelError
from .mdh import MdhTable
from .rotations import matrix_to_rpy, rpy_to_matrix

Array = npt.NDArray[np.float64]

BASE_LINK = "base_link"
FLANGE_FRAME = "flange"
FLANGE_JOINT = "flange_joint"
POINT_FRAME = "smr"
POINT_JOINT = "smr_joint"

_ARM_RGBA = (1.0, 0.4, 0.0, 1.0)  # industrial orange
_JOINT_RGBA = (0.25, 0.25, 0.25, 1.0)
_BASE_RGBA = (0.35, 0.35, 0.35, 1.0)


def link_name(index: int) -> str:
    """URDF link moved by joint ``index`` (1-based)."""
    return f"link_{index}"


def table_to_urdf(table: MdhTable, target_offset: Sequence[float] = (0.0, 0.0, 0.0)) -> yourdfpy.URDF:
    """Build the URDF of an MD-H table.

    Args:
        table: The MD-H table.
        target_offset: Position of the measured point in the flange frame [m], shape (3,).

    Returns:
        A yourdfpy URDF with links base_link, link_1..link_N, flange, smr.
    """
    materials = [
        yourdfpy.Material(name="arm", color=yourdfpy.Color(rgba=np.array(_ARM_RGBA))),
        yourdfpy.Material(name="joint", color=yourdfpy.Color(rgba=np.array(_JOINT_RGBA))),
        yourdfpy.Material(name="base", color=yourdfpy.Color(rgba=np.array(_BASE_RGBA))),
    ]
    reserved = {FLANGE_JOINT, POINT_JOINT} & set(table.joint_names)
    if reserved:
        raise ModelError(f"joint names {sorted(reserved)} are reserved for the frames the URDF adds")
    origins = joint_origins(table)
    links = [_base_link(table)]
    joints = []
    parent = BASE_LINK
    for i, link in enumerate(table.links, start=1):
        links.append(_arm_link(table, i))
        joints.append(
            yourdfpy.Joint(
                name=link.joint_name,
                type=link.joint_type,
                parent=parent,
                child=link_name(i),
                origin=origins[link.joint_name],
                axis=np.array([0.0, 0.0, 1.0]),
                limit=yourdfpy.Limit(effort=link.effort, velocity=link.velocity, lower=link.q_min, upper=link.q_max),
            )
        )
        parent = link_name(i)
    links.append(_flange_link(table))
    joints.append(
        yourdfpy.Joint(name=FLANGE_JOINT, type="fixed", parent=parent, child=FLANGE_FRAME, origin=origins[FLANGE_JOINT])
    )
    links.append(yourdfpy.Link(name=POINT_FRAME))
    joints.append(
        yourdfpy.Joint(
            name=POINT_JOINT, type="fixed", parent=FLANGE_FRAME, child=POINT_FRAME, origin=_translation(target_offset)
        )
    )
    robot = yourdfpy.Robot(name=table.name, links=links, joints=joints, materials=materials)
    return yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)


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


def apply_table(urdf: yourdfpy.URDF, table: MdhTable) -> yourdfpy.URDF:
    """A copy of ``urdf`` whose joint origins are those of ``table``.

    Names, limits, inertias and visuals are kept; only joint origins change.
    ``urdf`` must have the layout of :func:`table_to_urdf`; to correct any
    other URDF, see :func:`mdhcal.model.urdf_correction.corrected_urdf_from_extraction`.
    """
    robot = _copy_robot(urdf.robot)
    by_name = {joint.name: joint for joint in robot.joints}
    for name, origin in joint_origins(table).items():
        if name not in by_name:
            raise ModelError(f"URDF '{robot.name}' has no joint '{name}' to take the MD-H origin")
        by_name[name].origin = origin
    for link in table.links:
        urdf_type = by_name[link.joint_name].type
        if (urdf_type == "prismatic") != link.is_prismatic:
            raise ModelError(f"joint '{link.joint_name}' is {urdf_type} in the URDF but {link.joint_type} in the table")
    return yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)


def set_target_offset(urdf: yourdfpy.URDF, target_offset: Sequence[float]) -> yourdfpy.URDF:
    """A copy of ``urdf`` with the measured point ``smr`` at ``target_offset`` [m] in the flange."""
    robot = _copy_robot(urdf.robot)
    for joint in robot.joints:
        if joint.name == POINT_JOINT:
            joint.origin = _translation(target_offset)
            break
    else:
        raise ModelError(f"URDF '{robot.name}' has no joint '{POINT_JOINT}'")
    return yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)


def urdf_to_string(urdf: yourdfpy.URDF) -> str:
    """URDF XML text.

    Origins are written as yourdfpy writes them, except where its rpy would not
    rebuild the origin to 1e-12 (near pitch = +-90 deg, where it loses ~1e-7);
    there :func:`mdhcal.model.mdh.matrix_to_rpy` writes an accurate one. Mesh file
    names are written as they are stored (yourdfpy would resolve them).
    """
    # yourdfpy's write_xml_string drops its keyword arguments; format the tree ourselves.
    from lxml import etree

    writer = _PreciseOriginURDF(
        robot=urdf.robot, build_scene_graph=False, load_meshes=False, filename_handler=_keep_filename
    )
    return etree.tostring(writer.write_xml(), xml_declaration=True, encoding="UTF-8", pretty_print=True).decode("utf-8")


def _keep_filename(fname: str) -> str:
    return fname


def origin_attributes(origin: Array) -> dict[str, str]:
    """URDF ``xyz`` and ``rpy`` attribute text of a 4x4 origin, accurate to rounding."""
    origin = np.asarray(origin, dtype=float)
    return {
        "xyz": " ".join(str(float(v)) for v in origin[:3, 3]),
        "rpy": " ".join(str(float(v)) for v in matrix_to_rpy(origin[:3, :3])),
    }


class _PreciseOriginURDF(yourdfpy.URDF):
    """yourdfpy's writer with origins that survive the text round trip."""

    def _write_origin(self, xml_parent, origin) -> None:
        super()._write_origin(xml_parent, origin)
        if origin is None:
            return
        element = xml_parent[-1]
        rpy = np.array([float(v) for v in element.get("rpy").split()])
        if np.abs(rpy_to_matrix(rpy) - np.asarray(origin)[:3, :3]).max() > 1e-12:
            element.set("rpy", origin_attributes(origin)["rpy"])


def write_urdf(urdf: yourdfpy.URDF, path: str | Path) -> None:
    """Write a URDF file (UTF-8, with XML declaration)."""
    Path(path).write_text(urdf_to_string(urdf), encoding="utf-8")


def load_urdf(path: str | Path) -> yourdfpy.URDF:
    """Read a URDF with yourdfpy; meshes are not loaded.

    Raises:
        InputError: if the file cannot be read or parsed.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError("URDF file not found", path=path)
    try:
        return yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
    except Exception as err:  # yourdfpy/lxml raise many types; keep the message
        line = getattr(err, "lineno", None)
        raise InputError(f"cannot parse URDF: {err}", path=path, line=line) from err


def _copy_robot(robot: yourdfpy.Robot) -> yourdfpy.Robot:
    import copy

    return copy.deepcopy(robot)


def _translation(offset: Sequence[float]) -> Array:
    transform = np.eye(4)
    transform[:3, 3] = np.asarray(offset, dtype=float).reshape(3)
    return transform


def _inertial(table: MdhTable, index: int) -> yourdfpy.Inertial | None:
    inertia = table.links[index - 1].inertia
    if inertia is None:
        return None
    ixx, iyy, izz, ixy, ixz, iyz = inertia.inertia
    tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    return yourdfpy.Inertial(origin=_translation(inertia.com), mass=inertia.mass, inertia=tensor)


def _cylinder_between(start: Array, end: Array, radius: float, material: str, name: str) -> yourdfpy.Visual | None:
    """A cylinder visual whose axis runs from ``start`` to ``end`` (link frame, [m])."""
    axis = end - start
    length = float(np.linalg.norm(axis))
    if length < 1e-6:
        return None
    origin = np.eye(4)
    origin[:3, :3] = _frame_with_z(axis / length)
    origin[:3, 3] = (start + end) / 2.0
    geometry = yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=radius, length=length))
    return yourdfpy.Visual(name=name, origin=origin, geometry=geometry, material=yourdfpy.Material(name=material))


def _frame_with_z(z: Array) -> Array:
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _arm_link(table: MdhTable, index: int) -> yourdfpy.Link:
    """Link ``index``: a joint housing about z, then the d and a legs of T_i."""
    link = table.links[index - 1]
    r = link.radius
    visuals = []
    housing = _cylinder_between(np.array([0, 0, -0.6 * r]), np.array([0, 0, 0.6 * r]), 0.8 * r, "joint", "housing")
    visuals.append(housing)
    corner = np.array([0.0, 0.0, link.d])
    end = np.array([link.a * np.cos(link.theta_offset), link.a * np.sin(link.theta_offset), link.d])
    visuals.append(_cylinder_between(np.zeros(3), corner, 0.6 * r, "arm", "offset_d"))
    visuals.append(_cylinder_between(corner, end, 0.6 * r, "arm", "length_a"))
    return yourdfpy.Link(
        name=link_name(index), inertial=_inertial(table, index), visuals=[v for v in visuals if v is not None]
    )


def _base_link(table: MdhTable) -> yourdfpy.Link:
    size = max(0.3, 2.5 * table.links[0].radius)
    origin = _translation([0.0, 0.0, -0.1])
    box = yourdfpy.Geometry(box=yourdfpy.Box(size=np.array([size, size, 0.2])))
    visual = yourdfpy.Visual(name="foot", origin=origin, geometry=box, material=yourdfpy.Material(name="base"))
    return yourdfpy.Link(name=BASE_LINK, visuals=[visual])


def _flange_link(table: MdhTable) -> yourdfpy.Link:
    r = 0.6 * table.links[-1].radius
    visual = _cylinder_between(np.array([0, 0, -0.02]), np.zeros(3), r, "joint", "plate")
    return yourdfpy.Link(name=FLANGE_FRAME, visuals=[visual] if visual is not None else [])
