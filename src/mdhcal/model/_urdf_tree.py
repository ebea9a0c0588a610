"""A URDF read strictly and checked to be a tree before anything walks it.

:func:`read_urdf_xml` parses the XML with lxml in strict mode: a file that is
not well-formed is refused with its line (no recovery mode repairs it in
silence), entities are never expanded nor read (a DOCTYPE that declares one,
or names an external DTD, is refused), and no network is used. :func:`check_urdf_element` then checks the
``<robot>`` element: link and joint names unique, every joint's parent and
child links defined, each link the child of at most one joint, no loop,
exactly one root link, and every numeric value (origins, axes, limits, masses,
inertias, geometry: :mod:`mdhcal.model._urdf_numbers`). :func:`check_robot_tree`
checks the same structure, origins, axes and limits on yourdfpy objects built in memory.

lxml is imported by the functions that need it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import InputError, ModelError, clipped
from ._urdf_numbers import check_urdf_numbers

if TYPE_CHECKING:
    import yourdfpy
    from lxml import etree

_TREE = "a URDF must be a tree"
_LOOP_PATH_CHARS = 120  # longest loop path quoted in a message


@dataclass(frozen=True)
class _Edge:
    """One joint of the kinematic graph: its name, parent and child links, and its line (or None)."""

    name: str
    parent: str
    child: str
    line: int | None = None


class _NotATree(Exception):
    def __init__(self, reason: str, line: int | None) -> None:
        super().__init__(reason)
        self.reason, self.line = reason, line


def read_urdf_xml(data: bytes, source: str | Path) -> etree._ElementTree:
    """Parse URDF XML strictly and check its kinematic tree.

    Args:
        data: The file's bytes.
        source: The file it came from, for messages.

    Returns:
        The parsed document (comments and every element kept).

    Raises:
        InputError: for XML that is not well-formed (with its line), a DOCTYPE
            that declares entities or names an external DTD, or a robot that is
            not a tree (:func:`check_urdf_element`).
    """
    from lxml import etree

    parser = etree.XMLParser(recover=False, resolve_entities=False, no_network=True, load_dtd=False, huge_tree=False)
    try:
        root = etree.fromstring(data, parser=parser)
    except etree.XMLSyntaxError as err:
        message = re.sub(r", line \d+, column (\d+)$", r" (column \1)", err.msg or str(err))
        raise InputError(f"not well-formed XML: {message}", path=source, line=err.lineno) from err
    tree = root.getroottree()
    _check_no_dtd_content(tree.docinfo, data, source)
    check_urdf_element(root, source)
    return tree


def read_urdf_file(path: Path) -> etree._Element:
    """The ``<robot>`` element of a URDF file, read strictly (:func:`read_urdf_xml`) and checked to be a tree."""
    if not path.is_file():
        raise InputError("URDF file not found", path=path)
    try:
        data = path.read_bytes()
    except OSError as err:
        raise InputError(f"cannot read URDF: {err.strerror or err}", path=path) from err
    return read_urdf_xml(data, path).getroot()


def _check_no_dtd_content(docinfo: etree.DocInfo, data: bytes, source: str | Path) -> None:
    """Refuse a DOCTYPE that names an external DTD or declares entities (neither is read)."""
    line = data[: data.find(b"<!DOCTYPE")].count(b"\n") + 1 if b"<!DOCTYPE" in data else None
    external = docinfo.system_url or docinfo.public_id
    if external:
        reason = f"the DOCTYPE names an external DTD ({external[:80]}), which is not read: remove it"
        raise InputError(reason, path=source, line=line)
    dtd = docinfo.internalDTD
    entities = [] if dtd is None else [entity.name for entity in dtd.iterentities()]
    if entities:
        reason = (
            f"the DOCTYPE declares entity '{clipped(entities[0])}', and entities are not read: expand it in the file"
        )
        raise InputError(reason, path=source, line=line)


def check_urdf_element(root: etree._Element, source: str | Path) -> None:
    """Check that a ``<robot>`` element describes a tree with finite joint origins and axes.

    Raises:
        InputError: naming the file, the line and the joint or link.
    """
    if root.tag != "robot":
        raise InputError(f"the root element is <{root.tag}>, not <robot>", path=source, line=root.sourceline)
    links = []
    for element in root.findall("link"):
        name = element.get("name")
        if not name:
            raise InputError("a <link> without a name", path=source, line=element.sourceline)
        links.append((name, element.sourceline))
    edges = []
    for element in root.findall("joint"):
        edges.append(_joint_edge(element, source))
    check_urdf_numbers(root, source)
    try:
        _check_tree(links, edges)
    except _NotATree as err:
        raise InputError(err.reason, path=source, line=err.line) from None


def check_robot_tree(robot: yourdfpy.Robot) -> None:
    """The checks of :func:`check_urdf_element` on a yourdfpy robot (no lines to name).

    Raises:
        ModelError: naming the joint or link.
    """
    name = f"URDF '{clipped(robot.name)}'"
    edges = [_Edge(joint.name, joint.parent, joint.child) for joint in robot.joints]
    try:
        _check_tree([(link.name, None) for link in robot.links], edges)
    except _NotATree as err:
        raise ModelError(f"{name}: {err.reason}") from None
    for joint in robot.joints:
        for field, values in (("origin", joint.origin), ("axis", joint.axis)):
            if values is not None and not np.all(np.isfinite(np.asarray(values, dtype=float))):
                raise ModelError(f"{name}: joint '{clipped(joint.name)}' has a {field} that is not finite")
        limit = joint.limit
        bounds = () if limit is None else [v for v in (limit.lower, limit.upper) if v is not None]
        if not all(math.isfinite(float(v)) for v in bounds) or (len(bounds) == 2 and bounds[0] > bounds[1]):
            raise ModelError(
                f"{name}: joint '{clipped(joint.name)}' has limits {bounds} that are not finite and in order"
            )


# --- private helpers ------------------------------------------------------


def _joint_edge(element: etree._Element, source: str | Path) -> _Edge:
    name = element.get("name")
    if not name:
        raise InputError("a <joint> without a name", path=source, line=element.sourceline)
    links = []
    for role in ("parent", "child"):
        tag = element.find(role)
        link = None if tag is None else tag.get("link")
        if not link:
            raise InputError(f"joint '{clipped(name)}' has no <{role} link=...>", path=source, line=element.sourceline)
        links.append(link)
    return _Edge(name, links[0], links[1], element.sourceline)


def _check_tree(links: Sequence[tuple[str, int | None]], edges: Sequence[_Edge]) -> None:
    """Raise :class:`_NotATree` unless the links and joints form one tree."""
    if not links:
        raise _NotATree("the URDF has no link", None)
    lines: dict[str, int | None] = {}
    for name, line in links:
        if name in lines:
            raise _NotATree(f"link '{clipped(name)}' is defined twice{_first(lines[name])}: {_TREE}", line)
        lines[name] = line
    parent_joint: dict[str, _Edge] = {}
    joint_lines: dict[str, int | None] = {}
    for edge in edges:
        if edge.name in joint_lines:
            raise _NotATree(f"joint '{clipped(edge.name)}' is defined twice{_first(joint_lines[edge.name])}", edge.line)
        joint_lines[edge.name] = edge.line
        for role, link in (("parent", edge.parent), ("child", edge.child)):
            if link not in lines:
                raise _NotATree(
                    f"joint '{clipped(edge.name)}': {role} link '{clipped(link)}' is not a link of the URDF", edge.line
                )
        if edge.parent == edge.child:
            raise _NotATree(
                f"joint '{clipped(edge.name)}' joins link '{clipped(edge.child)}' to itself: {_TREE}", edge.line
            )
        if edge.child in parent_joint:
            first = parent_joint[edge.child].name
            reason = (
                f"joint '{clipped(edge.name)}' makes link '{clipped(edge.child)}' the child "
                f"of a second joint ('{clipped(first)}'): {_TREE}"
            )
            raise _NotATree(reason, edge.line)
        parent_joint[edge.child] = edge
    _check_no_loop(list(lines), parent_joint, edges)
    roots = [name for name in lines if name not in parent_joint]
    if len(roots) > 1:
        both = f"links '{clipped(roots[0])}' and '{clipped(roots[1])}'"
        reason = f"{both} are both roots (no joint has them as child): {_TREE}"
        raise _NotATree(reason, lines[roots[1]])


def _check_no_loop(links: list[str], parent_joint: dict[str, _Edge], edges: Sequence[_Edge]) -> None:
    """Walk up from every link once (each link has at most one parent joint): O(links)."""
    walk_of: dict[str, int] = {}
    for walk, start in enumerate(links):
        link = start
        while link not in walk_of:
            walk_of[link] = walk
            if link not in parent_joint:
                break
            link = parent_joint[link].parent
        else:
            if walk_of[link] == walk:  # back at a link of this walk: a loop through it
                _raise_loop(link, parent_joint, edges)


def _raise_loop(link: str, parent_joint: dict[str, _Edge], edges: Sequence[_Edge]) -> None:
    loop = [parent_joint[link]]
    while loop[-1].parent != link:
        loop.append(parent_joint[loop[-1].parent])
    order = {edge.name: k for k, edge in enumerate(edges)}
    closing = max(loop, key=lambda edge: order[edge.name])  # the last one in the file closes the loop
    path = " -> ".join(edge.parent for edge in reversed(loop)) + f" -> {link}"
    if len(path) > _LOOP_PATH_CHARS:
        path = f"{len(loop)} joints"
    reason = f"joint '{clipped(closing.name)}' ({closing.parent} -> {closing.child}) closes a loop ({path}): {_TREE}"
    raise _NotATree(reason, closing.line)


def _first(line: int | None) -> str:
    return "" if line is None else f" (first on line {line})"


__all__ = ["check_robot_tree", "check_urdf_element", "read_urdf_xml"]
