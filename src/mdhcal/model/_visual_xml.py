"""The ``<visual>`` elements of a parsed URDF: what each draws, and a copy Pinocchio can place without meshes.

:func:`read_visuals` reads every link's visuals from the lxml tree (document
order) and rewrites them in that in-memory tree: each geometry becomes a small
sphere, so that Pinocchio's geometry parser gives the placements without
opening a mesh file (and without failing on a missing one). What is drawn is
kept on our side: the resolved mesh file, or the primitive's size.

A mesh that cannot be resolved (or a geometry that is not a mesh, box,
cylinder or sphere) gets a stand-in, in this order: the link's collision
geometry when it is a primitive or a mesh that resolves (with the collision's
origin); else a box spanning the origins of the link's child joints; else a
4 cm box at the visual's origin. Each stand-in comes with a note.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import InputError
from .packages import resolve_mesh

if TYPE_CHECKING:
    from lxml import etree

PRIMITIVES = ("box", "cylinder", "sphere")
_FALLBACK_BOX = 0.04  # [m] side of the box drawn when nothing tells the link's size
_PLACEHOLDER = "0.01"  # [m] radius of the sphere Pinocchio places instead of each geometry
_DIRS_QUOTED = 3  # searched folders named in a note


@dataclass(frozen=True)
class Shape:
    """What one geometry draws (see :class:`mdhcal.model.visuals.Visual`)."""

    kind: str
    mesh_path: Path | None = None
    mesh_scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    size: tuple[float, ...] = ()


@dataclass(frozen=True)
class VisualRecord:
    """One ``<visual>``: its link, its index among the link's visuals, shape, colour and note."""

    link: str
    index: int
    shape: Shape
    rgba: tuple[float, float, float, float] | None
    note: str | None


@dataclass(frozen=True)
class _Context:
    source: Path
    urdf_dir: Path
    package_dirs: tuple[Path, ...]


def read_visuals(
    root: etree._Element, source: Path, package_dirs: Sequence[Path], mesh_dir: Path | None = None
) -> list[VisualRecord]:
    """Read every ``<visual>`` and replace its geometry in ``root`` by a placeholder sphere.

    Args:
        root: The ``<robot>`` element (checked by :func:`mdhcal.model._urdf_tree.read_urdf_xml`); changed in place.
        source: The URDF file (relative mesh paths start beside it).
        package_dirs: Where ``package://`` is looked up (:func:`mdhcal.model.packages.find_package_dirs`).
        mesh_dir: Where relative mesh paths start; None for the URDF's folder.

    Raises:
        InputError: for a visual without geometry, or a size, scale or colour that is not finite numbers.
    """
    context = _Context(source, source.parent if mesh_dir is None else Path(mesh_dir), tuple(package_dirs))
    colours = _named_colours(root, source)
    records = []
    for link in root.findall("link"):
        for index, visual in enumerate(link.findall("visual")):
            shape, reason = _shape(visual, context)
            note = None
            if shape is None:
                shape, how = _stand_in(link, root, visual, index, context)
                note = f"link {link.get('name')}: {reason}: {how}"
            records.append(VisualRecord(link.get("name"), index, shape, _colour(visual, colours, source), note))
            _put_placeholder(visual)
    return records


# --- geometry -------------------------------------------------------------------------------------------------------


def _geometry(element: etree._Element, source: Path) -> etree._Element:
    geometry = element.find("geometry")
    if geometry is None or len(geometry) == 0:
        raise InputError(f"<{element.tag}> without a geometry", path=source, line=element.sourceline)
    return geometry[0]


def _shape(element: etree._Element, context: _Context) -> tuple[Shape | None, str | None]:
    """The shape of a visual or collision element, or (None, why it cannot be drawn)."""
    geometry = _geometry(element, context.source)
    kind = geometry.tag
    if kind == "mesh":
        uri = geometry.get("filename")
        if not uri:
            raise InputError("<mesh> without a filename", path=context.source, line=geometry.sourceline)
        scale = _numbers(geometry, "scale", 3, context.source, default=(1.0, 1.0, 1.0), signed=True)
        path = resolve_mesh(uri, context.urdf_dir, context.package_dirs)
        if path is None:
            return None, f"mesh {uri} {_not_found(uri, context)}"
        return Shape("mesh", mesh_path=path, mesh_scale=scale), None
    if kind == "box":
        return Shape("box", size=_numbers(geometry, "size", 3, context.source)), None
    if kind == "cylinder":
        size = tuple(_numbers(geometry, name, 1, context.source)[0] for name in ("radius", "length"))
        return Shape("cylinder", size=size), None
    if kind == "sphere":
        return Shape("sphere", size=_numbers(geometry, "radius", 1, context.source)), None
    return None, f"geometry <{kind}> is not drawn"


def _not_found(uri: str, context: _Context) -> str:
    """Where a mesh that cannot be resolved was looked for (:func:`mdhcal.model.packages.resolve_mesh`)."""
    scheme, sep, rest = uri.partition("://")
    if not sep:
        scheme, rest = "", uri
    if scheme in ("package", "model"):
        folders, tail = list(context.package_dirs), ["the URDF's folder and those above it"]
    elif scheme in ("", "file") and not Path(rest).is_absolute():
        folders, tail = [context.urdf_dir, *context.package_dirs], []
    elif scheme in ("", "file"):
        return "not found"
    else:
        return f"not read (scheme '{scheme}')"
    names = [str(p) for p in folders[:_DIRS_QUOTED]]
    if len(folders) > _DIRS_QUOTED:
        names.append(f"{len(folders) - _DIRS_QUOTED} more")
    return f"not found (searched {', '.join(names + tail)})"


def _stand_in(
    link: etree._Element, root: etree._Element, visual: etree._Element, index: int, context: _Context
) -> tuple[Shape, str]:
    """A shape for a visual that cannot be drawn, and how it is drawn; sets the visual's origin to match."""
    collisions = link.findall("collision")
    ordered = collisions[index : index + 1] + [c for k, c in enumerate(collisions) if k != index]
    for collision in ordered:
        shape, _ = _shape(collision, context)
        if shape is not None:
            _set_origin(visual, collision.find("origin"))
            what = f"mesh {shape.mesh_path.name}" if shape.kind == "mesh" else shape.kind
            return shape, f"drawn as its collision {what}"
    name = link.get("name")
    points = [np.zeros(3)] + [
        _xyz(joint.find("origin")) for joint in root.findall("joint") if joint.find("parent").get("link") == name
    ]
    low, high = np.min(points, axis=0), np.max(points, axis=0)
    if np.any(high - low > 0.0):
        centre = 0.5 * (low + high)
        origin = visual.makeelement("origin", {"xyz": " ".join(repr(float(v)) for v in centre), "rpy": "0 0 0"})
        _set_origin(visual, origin)
        size = tuple(float(max(v, _FALLBACK_BOX)) for v in high - low)
        return Shape("box", size=size), "drawn as a box spanning its child joints"
    return Shape("box", size=(_FALLBACK_BOX,) * 3), f"drawn as a {round(_FALLBACK_BOX * 100)} cm box"


def _xyz(origin: etree._Element | None) -> np.ndarray:
    text = None if origin is None else origin.get("xyz")
    return np.zeros(3) if text is None else np.array([float(v) for v in text.split()])  # checked finite before


def _set_origin(visual: etree._Element, origin: etree._Element | None) -> None:
    old = visual.find("origin")
    if old is not None:
        visual.remove(old)
    if origin is not None:
        visual.insert(0, copy.deepcopy(origin))


def _put_placeholder(visual: etree._Element) -> None:
    geometry = visual.find("geometry")
    for child in list(geometry):
        geometry.remove(child)
    geometry.append(geometry.makeelement("sphere", {"radius": _PLACEHOLDER}))


# --- numbers and colours ---------------------------------------------------------------------------------------------


def _numbers(
    element: etree._Element,
    attribute: str,
    count: int,
    source: Path,
    default: tuple[float, ...] | None = None,
    signed: bool = False,
) -> tuple[float, ...]:
    """``count`` finite numbers, not negative unless ``signed``, from an attribute (``default`` when absent)."""
    text = element.get(attribute)
    if text is None and default is not None:
        return default
    try:
        values = tuple(float(v) for v in (text or "").split())
    except ValueError:
        values = ()
    if len(values) != count or not all(math.isfinite(v) and (signed or v >= 0.0) for v in values):
        what = ("a number" if count == 1 else f"{count} numbers") + ", finite" + ("" if signed else " and not negative")
        reason = f'<{element.tag}> {attribute}="{(text or "")[:40]}" is not {what}'
        raise InputError(reason, path=source, line=element.sourceline, field=f"{element.tag} {attribute}")
    return values


def _rgba(material: etree._Element, source: Path) -> tuple[float, float, float, float] | None:
    color = material.find("color")
    if color is None or color.get("rgba") is None:
        return None
    values = _numbers(color, "rgba", 4, source)
    return tuple(min(v, 1.0) for v in values)


def _named_colours(root: etree._Element, source: Path) -> dict[str, tuple[float, float, float, float]]:
    """Material name -> colour, for every named material with a colour (top-level ones first)."""
    colours: dict[str, tuple[float, float, float, float]] = {}
    for material in [*root.findall("material"), *root.iterfind("link/visual/material")]:
        rgba = _rgba(material, source)
        if material.get("name") and rgba is not None:
            colours.setdefault(material.get("name"), rgba)
    return colours


def _colour(visual: etree._Element, colours: dict, source: Path) -> tuple[float, float, float, float] | None:
    material = visual.find("material")
    if material is None:
        return None
    own = _rgba(material, source)
    return own if own is not None else colours.get(material.get("name"))
