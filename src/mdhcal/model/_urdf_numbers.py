"""Every numeric value of a URDF checked before anything uses it: finite, of the right count and sign.

A NaN limit read as "no limit" became +-180 deg, a lower limit above the upper one the
same, and ``-inf`` an internal error; a NaN mass or origin reached Pinocchio. Here each
number of the ``<robot>`` element is checked where it stands, and a bad one is refused
with the file, its line, the element and the value:

- joints: ``origin xyz rpy`` and ``axis xyz`` (three finite numbers; the axis not zero),
  ``limit lower upper`` (finite, lower not above upper), ``effort velocity`` (finite, not
  negative), ``dynamics``, ``mimic``, ``safety_controller`` and ``calibration`` values (finite);
- links: ``inertial`` origin, ``mass value`` (finite, not negative) and the ``inertia``
  moments (finite, ixx, iyy, izz not negative); ``visual`` and ``collision`` origins and
  geometry sizes (finite, not negative; a mesh scale of one or three numbers).

Every origin offset is also within the model file's length range (100 m), every origin angle and
revolute limit within ten turns and every prismatic limit within 100 m: a value of 1e300 is finite,
but overflowed the kinematics into NaN (Pinocchio's own parser then printed its errors) or was
refused only after the fit, as a field of no file.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

from ..exceptions import InputError, clipped
from ..units import DEG, MM
from .mdh_yaml import LENGTH_RANGE_MM, LIMIT_RANGE_DEG, MASS_LIMIT_KG

if TYPE_CHECKING:
    from lxml import etree

_TRIPLES = (("origin", "xyz"), ("origin", "rpy"))
_JOINT_SCALARS = {
    "limit": (("lower", False), ("upper", False), ("effort", True), ("velocity", True)),
    "dynamics": (("damping", False), ("friction", False)),
    "mimic": (("multiplier", False), ("offset", False)),
    "safety_controller": (("soft_lower_limit", False), ("soft_upper_limit", False), ("k_position", False)),
    "calibration": (("rising", False), ("falling", False)),
}
_INERTIA = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")
_GEOMETRY = {"box": (("size", 3),), "cylinder": (("radius", 1), ("length", 1)), "sphere": (("radius", 1),)}
_QUOTED = 40  # characters of a bad value quoted in a message
_MAX_LENGTH = LENGTH_RANGE_MM[1] * MM  # [m] an origin offset, a prismatic limit
_MAX_ANGLE = LIMIT_RANGE_DEG[1] * DEG  # [rad] an origin angle, a revolute limit
_BOUNDS = {"xyz": (_MAX_LENGTH, "m"), "rpy": (_MAX_ANGLE, "rad")}
_UNIT_HINT = "(a URDF is in metres and radians: another unit?)"


def check_urdf_numbers(root: etree._Element, source: str | Path) -> None:
    """Check every numeric value of the ``<robot>`` element ``root``.

    Raises:
        InputError: naming the file, the line, the element (``joint 'j1' limit lower``) and the value.
    """
    for joint in root.findall("joint"):
        where = f"joint '{clipped(joint.get('name'))}'"
        for tag, attribute in (*_TRIPLES, ("axis", "xyz")):
            values = _numbers(joint.find(tag), attribute, 3, where, source)
            moving = joint.get("type") in ("revolute", "continuous", "prismatic")
            if tag == "axis" and moving and values is not None and not any(values):
                _refuse(joint.find(tag), where, f"{tag} {attribute}", "is zero: a joint needs a direction", source)
        for tag, attributes in _JOINT_SCALARS.items():
            element = joint.find(tag)
            for attribute, positive in attributes:
                value = _numbers(element, attribute, 1, where, source)
                if positive and value is not None and value[0] < 0:
                    _refuse(element, where, f"{tag} {attribute}", "is negative", source)
        _check_limit_order(joint.find("limit"), where, source)
        _check_limit_range(joint, where, source)
    for link in root.findall("link"):
        where = f"link '{clipped(link.get('name'))}'"
        _check_inertial(link.find("inertial"), where, source)
        for kind in ("visual", "collision"):
            for element in link.findall(kind):
                _check_shape(element, f"{where} {kind}", source)


def _check_limit_order(limit: etree._Element | None, where: str, source: str | Path) -> None:
    if limit is None or limit.get("lower") is None or limit.get("upper") is None:
        return
    if float(limit.get("lower")) > float(limit.get("upper")):
        reason = f'lower="{limit.get("lower")}" is above upper="{limit.get("upper")}"'
        raise InputError(f"{where}: limit {reason}", path=source, line=limit.sourceline, field="limit lower")


def _check_limit_range(joint: etree._Element, where: str, source: str | Path) -> None:
    limit = joint.find("limit")
    if limit is None or joint.get("type") not in ("revolute", "prismatic"):  # a continuous joint has no limit
        return
    bound, unit = (_MAX_LENGTH, "m") if joint.get("type") == "prismatic" else (_MAX_ANGLE, "rad")
    for attribute in ("lower", "upper"):
        text = limit.get(attribute)
        if text is not None and abs(float(text)) > bound:
            _refuse(limit, where, f"limit {attribute}", f"is beyond +-{bound:g} {unit} {_UNIT_HINT}", source)


def _check_inertial(inertial: etree._Element | None, where: str, source: str | Path) -> None:
    if inertial is None:
        return
    where = f"{where} inertial"
    for tag, attribute in _TRIPLES:
        _numbers(inertial.find(tag), attribute, 3, where, source)
    mass = inertial.find("mass")
    value = _numbers(mass, "value", 1, where, source)
    if value is not None and value[0] < 0:
        _refuse(mass, where, "mass value", "is negative", source)
    if value is not None and value[0] > MASS_LIMIT_KG:
        _refuse(mass, where, "mass value", f"is above {MASS_LIMIT_KG:g} kg (a link of the heaviest arm)", source)
    inertia = inertial.find("inertia")
    for k, attribute in enumerate(_INERTIA):
        moment = _numbers(inertia, attribute, 1, where, source)
        if k < 3 and moment is not None and moment[0] < 0:
            _refuse(inertia, where, f"inertia {attribute}", "is negative", source)


def _check_shape(element: etree._Element, where: str, source: str | Path) -> None:
    for tag, attribute in _TRIPLES:
        _numbers(element.find(tag), attribute, 3, where, source)
    geometry = element.find("geometry")
    if geometry is None:
        return
    for shape in geometry:
        for attribute, count in _GEOMETRY.get(str(shape.tag), ()):
            text = shape.get(attribute)
            values = None if text is None else _floats(text)
            if text is not None and (len(values) != count or not all(0 <= v < math.inf for v in values)):
                what = "a number" if count == 1 else f"{count} numbers"
                _refuse(shape, where, f"{shape.tag} {attribute}", f"is not {what}, finite and not negative", source)
        if shape.tag == "mesh" and shape.get("scale") is not None:
            count = len(shape.get("scale").split())
            _numbers(shape, "scale", 1 if count == 1 else 3, where, source)


def _numbers(
    element: etree._Element | None, attribute: str, count: int, where: str, source: str | Path
) -> list[float] | None:
    """The ``count`` finite numbers of ``element``'s ``attribute``, None when it is not there."""
    text = None if element is None else element.get(attribute)
    if text is None:
        return None
    values = _floats(text)
    if len(values) != count or not all(math.isfinite(v) for v in values):
        what = "a finite number" if count == 1 else "three finite numbers"
        _refuse(element, where, f"{element.tag} {attribute}", f"is not {what}", source)
    bound, unit = _BOUNDS.get(attribute, (math.inf, "")) if element.tag == "origin" else (math.inf, "")
    if any(abs(v) > bound for v in values):
        _refuse(element, where, f"{element.tag} {attribute}", f"is beyond +-{bound:g} {unit} {_UNIT_HINT}", source)
    return values


def _floats(text: str) -> list[float]:
    """The numbers of an attribute (NaN and inf included), [] when one is not a number."""
    try:
        return [float(v) for v in text.split()]
    except ValueError:
        return []


def _refuse(element: etree._Element, where: str, field: str, reason: str, source: str | Path) -> None:
    attribute = field.rsplit(" ", 1)[-1]
    text = str(element.get(attribute, ""))
    quoted = text if len(text) <= _QUOTED else text[:_QUOTED] + "..."
    raise InputError(f'{where}: {field}="{quoted}" {reason}', path=source, line=element.sourceline, field=field)
