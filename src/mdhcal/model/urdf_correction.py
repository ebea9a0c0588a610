"""A corrected MD-H table written back into the URDF it was extracted from.

:func:`corrected_urdf_from_extraction` writes a corrected table back into the
original URDF: every link, joint, mesh and other element is kept, and only the
``origin`` of the chain's moving joints (plus the first joint after the last
moving one, which carries the corrected ``T_N . tool``) change, so that each
URDF link keeps its constant placement in the MD-H frame of its body
(:attr:`MdhExtraction.transforms_joint_to_link`); axes stay as they are.
:func:`corrected_urdf_xml` makes the same change in the original file's text,
for what yourdfpy does not keep (``<gazebo>``, ``<transmission>``, comments).

The extraction itself is :func:`mdhcal.model.extract.extract_mdh`.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ..exceptions import ModelError, clipped
from ._urdf_chain import as_urdf, axis_line, chain_joints, inverse_transform, joint_origin, zero_placements
from ._urdf_tree import read_urdf_xml
from .extract import MdhExtraction
from .mdh import MdhTable
from .urdf import load_urdf, origin_attributes

if TYPE_CHECKING:
    import yourdfpy

Array = npt.NDArray[np.float64]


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
        extraction: From :func:`mdhcal.model.extract.extract_mdh`.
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

    source = as_urdf(urdf)
    robot = copy.deepcopy(source.robot)
    chain = chain_joints(robot, extraction.base_frame, extraction.tip_frame)
    if tuple(joint.name for joint in chain) != extraction.chain_joint_names:
        raise ModelError(f"the URDF chain differs from the extraction's: {extraction.chain_joint_names}")
    table = extraction.table
    if corrected_table.joint_names != table.joint_names or corrected_table.joint_types != table.joint_types:
        raise ModelError(f"corrected table joints differ from the extraction's {table.joint_names}")
    placements, _ = zero_placements(chain)
    for name, expected in _joint_frames(extraction, table).items():
        if np.abs(placements[name] - expected).max() > 1e-9:
            raise ModelError(f"joint '{clipped(name)}' of the URDF is not where the extraction found it")
    link_frames = _link_frames(corrected_table)
    tip = link_frames[-1] @ corrected_table.transform_flange_to_link_n()
    targets = _joint_frames(extraction, corrected_table)
    if chain[-1].name in targets:  # the tip is the last moving joint's own child link
        targets[chain[-1].name] = _tip_on_last_axis(chain[-1], link_frames[-1], tip, extraction.tip_frame)
    last_moving = max(k for k, joint in enumerate(chain) if joint.name in targets)
    placement = np.eye(4)
    for k, joint in enumerate(chain):
        if joint.name in targets:
            joint.origin = inverse_transform(placement) @ targets[joint.name]
        elif k == last_moving + 1:
            rest = np.eye(4)
            for after in chain[k + 1 :]:
                rest = rest @ joint_origin(after)
            joint.origin = inverse_transform(placement) @ tip @ inverse_transform(rest)
        placement = placement @ joint_origin(joint)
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
        extraction: From :func:`mdhcal.model.extract.extract_mdh`.
        corrected_table: The corrected table.

    Returns:
        URDF XML text (UTF-8, with XML declaration).
    """
    from lxml import etree

    original = load_urdf(path)
    corrected = corrected_urdf_from_extraction(original, extraction, corrected_table)
    tree = read_urdf_xml(Path(path).read_bytes(), path)
    elements = {element.get("name"): element for element in tree.getroot().findall("joint")}
    for before, after in zip(original.robot.joints, corrected.robot.joints, strict=True):
        if np.abs(joint_origin(before) - joint_origin(after)).max() < 1e-13:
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
    frames = [table.transform_frame0_to_base]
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
    relative = inverse_transform(link_frame) @ tip  # tip in link_N
    axis = axis_line(np.eye(4), joint)[1]
    if np.hypot(relative[0, 3], relative[1, 3]) < 1e-12 and np.allclose(
        relative[:3, :3] @ axis, [0, 0, 1], rtol=0.0, atol=1e-12
    ):
        return tip
    raise ModelError(
        f"tip '{clipped(tip_frame)}' is the child link of joint '{clipped(joint.name)}': a "
        "corrected a, alpha, beta of the last "
        "link or a corrected tool cannot be written into its origin; extract to a fixed frame after it"
    )


__all__ = ["corrected_urdf_from_extraction", "corrected_urdf_xml"]
