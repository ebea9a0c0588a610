"""MD-H table <-> URDF, through yourdfpy.

The layout (frame names, joint origins, link looks) is
:mod:`mdhcal.model.urdf_layout`; here it becomes a ``yourdfpy.URDF`` that can
be edited (:func:`apply_table`, :func:`set_target_offset`), written and read.
yourdfpy (with trimesh) is imported by the functions that need it, not by
this module.

yourdfpy converts a 4x4 origin to URDF rpy (fixed axes, R = Rz(yaw) Ry(pitch)
Rx(roll)) itself; we never write ``rpy = (alpha, beta, theta)``.
"""

from __future__ import annotations

import contextlib
import functools
import io
import logging
import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ..exceptions import InputError, ModelError, clipped
from ._urdf_tree import read_urdf_file
from .mdh import MdhTable
from .urdf_layout import (
    BASE_LINK,
    FLANGE_FRAME,
    FLANGE_JOINT,
    MATERIALS,
    POINT_FRAME,
    POINT_JOINT,
    LinkLook,
    check_joint_names,
    joint_origins,
    link_looks,
    link_name,
    origin_attributes,
    precise_rpy,
    translation,
    urdf_joint_type,
)

if TYPE_CHECKING:
    import yourdfpy

Array = npt.NDArray[np.float64]


def table_to_urdf(table: MdhTable, target_offset: Sequence[float] = (0.0, 0.0, 0.0)) -> yourdfpy.URDF:
    """Build the URDF of an MD-H table.

    Args:
        table: The MD-H table.
        target_offset: Position of the measured point in the flange frame [m], shape (3,).

    Returns:
        A yourdfpy URDF with links base_link, link_1..link_N, flange, smr.
        Its text is :func:`mdhcal.model.urdf_layout.table_urdf_text`.
    """
    import yourdfpy

    check_joint_names(table)
    origins = joint_origins(table)
    joints = []
    parent = BASE_LINK
    for i, link in enumerate(table.links, start=1):
        lower, upper = (None, None) if link.is_continuous else (link.q_min, link.q_max)
        joints.append(
            yourdfpy.Joint(
                name=link.joint_name,
                type=urdf_joint_type(link),
                parent=parent,
                child=link_name(i),
                origin=origins[link.joint_name],
                axis=np.array([0.0, 0.0, 1.0]),
                limit=yourdfpy.Limit(effort=link.effort, velocity=link.velocity, lower=lower, upper=upper),
            )
        )
        parent = link_name(i)
    joints.append(
        yourdfpy.Joint(name=FLANGE_JOINT, type="fixed", parent=parent, child=FLANGE_FRAME, origin=origins[FLANGE_JOINT])
    )
    joints.append(
        yourdfpy.Joint(
            name=POINT_JOINT, type="fixed", parent=FLANGE_FRAME, child=POINT_FRAME, origin=translation(target_offset)
        )
    )
    links = [_yourdfpy_link(look) for look in link_looks(table)]
    materials = [yourdfpy.Material(name=n, color=yourdfpy.Color(rgba=np.array(c))) for n, c in MATERIALS.items()]
    robot = yourdfpy.Robot(name=table.name, links=links, joints=joints, materials=materials)
    return yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)


def apply_table(urdf: yourdfpy.URDF, table: MdhTable) -> yourdfpy.URDF:
    """A copy of ``urdf`` whose joint origins are those of ``table``.

    Names, limits, inertias and visuals are kept; only joint origins change.
    ``urdf`` must have the layout of :func:`table_to_urdf`; to correct any
    other URDF, see :func:`mdhcal.model.urdf_correction.corrected_urdf_from_extraction`.
    """
    import yourdfpy

    robot = _copy_robot(urdf.robot)
    by_name = {joint.name: joint for joint in robot.joints}
    for name, origin in joint_origins(table).items():
        if name not in by_name:
            raise ModelError(f"URDF '{clipped(robot.name)}' has no joint '{clipped(name)}' to take the MD-H origin")
        by_name[name].origin = origin
    for link in table.links:
        urdf_type = by_name[link.joint_name].type
        if (urdf_type == "prismatic") != link.is_prismatic:
            raise ModelError(
                f"joint '{clipped(link.joint_name)}' is {urdf_type} in the URDF but {link.joint_type} in the table"
            )
    return yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)


def set_target_offset(urdf: yourdfpy.URDF, target_offset: Sequence[float]) -> yourdfpy.URDF:
    """A copy of ``urdf`` with the measured point ``smr`` at ``target_offset`` [m] in the flange."""
    import yourdfpy

    robot = _copy_robot(urdf.robot)
    for joint in robot.joints:
        if joint.name == POINT_JOINT:
            joint.origin = translation(target_offset)
            break
    else:
        raise ModelError(f"URDF '{robot.name}' has no joint '{POINT_JOINT}'")
    return yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)


def urdf_to_string(urdf: yourdfpy.URDF) -> str:
    """URDF XML text.

    Origins are written as yourdfpy writes them, except where its rpy would not
    rebuild the origin to 1e-12 (near pitch = +-90 deg, where it loses ~1e-7);
    there :func:`mdhcal.model.rotations.matrix_to_rpy` writes an accurate one. Mesh file
    names are written as they are stored (yourdfpy would resolve them).
    """
    # yourdfpy's write_xml_string drops its keyword arguments; format the tree ourselves.
    from lxml import etree

    writer = _precise_origin_urdf()(
        robot=urdf.robot, build_scene_graph=False, load_meshes=False, filename_handler=_keep_filename
    )
    return etree.tostring(writer.write_xml(), xml_declaration=True, encoding="UTF-8", pretty_print=True).decode("utf-8")


def _keep_filename(fname: str) -> str:
    return fname


@functools.cache
def _precise_origin_urdf() -> type:
    """yourdfpy's writer with origins that survive the text round trip (made on first use)."""
    import yourdfpy

    class _PreciseOriginURDF(yourdfpy.URDF):
        def _write_origin(self, xml_parent, origin) -> None:
            super()._write_origin(xml_parent, origin)
            if origin is not None:
                element = xml_parent[-1]
                element.set("rpy", precise_rpy(origin, element.get("rpy")))

    return _PreciseOriginURDF


def write_urdf(urdf: yourdfpy.URDF, path: str | Path) -> None:
    """Write a URDF file (UTF-8, with XML declaration)."""
    Path(path).write_text(urdf_to_string(urdf), encoding="utf-8")


def load_urdf(path: str | Path) -> yourdfpy.URDF:
    """Read a URDF with yourdfpy; meshes are not loaded.

    The XML is parsed strictly and checked to be a tree first
    (:func:`mdhcal.model._urdf_tree.read_urdf_xml`): yourdfpy gets a
    well-formed document without entities, so it never falls back to its
    recovering parser.

    Raises:
        InputError: if the file cannot be read, is not well-formed XML (with
            its line), is not a tree, or has a joint origin or axis that is not
            finite (naming the joint).
    """
    import yourdfpy
    from lxml import etree

    path = Path(path)
    root = read_urdf_file(path)
    with _held_log_records("yourdfpy") as records:
        try:
            urdf = yourdfpy.URDF.load(
                io.BytesIO(etree.tostring(root, encoding="UTF-8")),
                build_scene_graph=False,
                load_meshes=False,
                mesh_dir=os.path.dirname(str(path)),
            )
        except Exception as err:  # yourdfpy raises many types; keep the message
            raise _parse_error(err, records, path) from err
    for record in records:  # it loaded: its warnings go on to its log
        logging.getLogger(record.name).handle(record)
    return urdf


@contextlib.contextmanager
def _held_log_records(name: str) -> Iterator[list[logging.LogRecord]]:
    """The log records of logger ``name`` (and below) in the block, held back from the log."""
    records: list[logging.LogRecord] = []
    handler = logging.Handler(logging.WARNING)
    handler.emit = records.append  # type: ignore[method-assign]
    logger = logging.getLogger(name)
    saved = logger.handlers, logger.propagate
    logger.handlers, logger.propagate = [handler], False
    try:
        yield records
    finally:
        logger.handlers, logger.propagate = saved


def _parse_error(err: Exception, records: list[logging.LogRecord], path: Path) -> InputError:
    """One error of a failed load: yourdfpy logs the XML error, then fails on what it recovered."""
    first = next((r for r in records if r.levelno >= logging.ERROR), None)
    cause = None if first is None else first.msg
    if isinstance(cause, Exception):  # lxml's XMLSyntaxError: its words and line, without the file again
        line = getattr(cause, "lineno", None)
        return InputError(f"invalid XML: {getattr(cause, 'msg', None) or cause}", path=path, line=line)
    return InputError(f"cannot parse URDF: {err}", path=path, line=getattr(err, "lineno", None))


def _copy_robot(robot: yourdfpy.Robot) -> yourdfpy.Robot:
    import copy

    return copy.deepcopy(robot)


def _yourdfpy_link(look: LinkLook) -> yourdfpy.Link:
    import yourdfpy

    inertial = None
    if look.inertial is not None:
        item = look.inertial
        inertial = yourdfpy.Inertial(origin=item.origin, mass=item.mass, inertia=item.inertia)
    visuals = []
    for visual in look.visuals:
        if visual.box is not None:
            geometry = yourdfpy.Geometry(box=yourdfpy.Box(size=visual.box))
        else:
            radius, length = visual.cylinder
            geometry = yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=radius, length=length))
        material = yourdfpy.Material(name=visual.material)
        visuals.append(yourdfpy.Visual(name=visual.name, origin=visual.origin, geometry=geometry, material=material))
    return yourdfpy.Link(name=look.name, inertial=inertial, visuals=visuals)


__all__ = [
    "BASE_LINK",
    "FLANGE_FRAME",
    "FLANGE_JOINT",
    "POINT_FRAME",
    "POINT_JOINT",
    "apply_table",
    "joint_origins",
    "link_name",
    "load_urdf",
    "origin_attributes",
    "set_target_offset",
    "table_to_urdf",
    "urdf_to_string",
    "write_urdf",
]
