"""Which column of a measurement CSV holds what: the header's reading, shared by both row parsers."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..exceptions import InputError
from ..model.mdh import MdhTable
from ..units import JOINT_UNITS
from ._units import _AXES, _JOINT_RE, _POINT_RE, _SIGMA_RE, _UNITS, ENVIRONMENT_COLUMNS, OPTIONAL_COLUMNS
from .orientation import ORIENTATION_COLUMNS, orientation_layout
from .temperature import is_temperature_column


@dataclass(frozen=True)
class _Layout:
    """Which column holds what."""

    names: tuple[str, ...]
    joints: tuple[int, ...]  # column of q1..qN
    spheres: tuple[tuple[int, int, int], ...]  # columns of x, y, z of each sphere
    joint_units: tuple[str, ...]  # unit of each joint column
    point_unit: str  # unit of the sphere columns
    numbered: bool
    optional: dict[str, int]
    sphere_sigmas: tuple[int, ...] = ()  # columns sigma1_mm..sigmaS_mm, if given
    orientation: tuple[str, tuple[int, ...], int | None] | None = None  # (kind, columns, sigma_deg column)


def joint_column(name: str, table: MdhTable) -> tuple[int, str] | None:
    """(1-based joint, unit) of a joint column: ``q3_deg``, ``q1_m`` or ``<joint name>_rad``."""
    match = _JOINT_RE.fullmatch(name)
    if match:
        return int(match.group(1)), match.group(2)
    for j, joint in enumerate(table.joint_names, start=1):
        for unit in _UNITS:
            if name == f"{joint}_{unit}":
                return j, unit
    return None


def parse_header(names: list[str], line: int, table: MdhTable, path: Path | None) -> _Layout:
    """The layout of the header cells ``names`` (on file ``line``) for ``table``, or an InputError naming the column."""

    def fail(reason: str, column: str | None) -> InputError:
        return InputError(reason, path=path, line=line, field=column)

    n_joints = table.n_joints
    position: dict[str, int] = {}
    joints: dict[int, tuple[int, str]] = {}
    plain: dict[str, int] = {}
    numbered: dict[tuple[str, int], int] = {}
    point_units: set[str] = set()
    sigmas: dict[int, int] = {}
    for k, name in enumerate(names):
        if not name:
            raise fail(f"empty column name (column {k + 1})", None)
        if name in position:
            raise fail(f"duplicate column (columns {position[name] + 1} and {k + 1})", name)
        position[name] = k
        joint, point = joint_column(name, table), _POINT_RE.fullmatch(name)
        if joint:
            if joint[0] in joints:
                raise fail(f"joint {joint[0]} has two columns: {names[joints[joint[0]][0]]} and {name}", name)
            joints[joint[0]] = (k, joint[1])
            check_joint_unit(table, joint, fail, name)
        elif point:
            point_units.add(point.group(3))
            if point.group(2) is None:
                plain[point.group(1)] = k
            else:
                numbered[(point.group(1), int(point.group(2)))] = k
        elif _SIGMA_RE.fullmatch(name):
            sigmas[int(_SIGMA_RE.fullmatch(name).group(1))] = k
        elif name in ENVIRONMENT_COLUMNS:
            continue
        elif name not in OPTIONAL_COLUMNS and name not in ORIENTATION_COLUMNS and not is_temperature_column(name):
            known = _known_columns(table)
            raise fail(f"unknown column (known: {known})", name)
    if len(point_units) > 1:
        raise fail("sphere columns mix units: use _mm or _m for all of them", None)
    extra = sorted(i for i in joints if i > n_joints)
    if extra:
        listed = ", ".join(names[joints[i][0]] for i in extra)
        raise fail(f"more joint columns than the model's {n_joints} joints: {listed}", names[joints[extra[0]][0]])
    missing = [i for i in range(1, n_joints + 1) if i not in joints]
    if missing:
        listed = ", ".join(f"q{i}_{table.links[i - 1].unit}" for i in missing)
        reason = f"missing joint columns {listed}: the model has {n_joints} joints, the file {len(joints)}"
        raise fail(reason, f"q{missing[0]}_{table.links[missing[0] - 1].unit}")
    spheres = _sphere_columns(plain, numbered, fail, point_units.pop() if point_units else "mm")
    optional = {name: position[name] for name in OPTIONAL_COLUMNS if name in position}
    sphere_sigmas = _sigma_columns(sigmas, len(spheres), "sigma_mm" in optional, fail)
    joint_columns = tuple(joints[i][0] for i in range(1, n_joints + 1))
    units = tuple(joints[i][1] for i in range(1, n_joints + 1))
    point_unit = _POINT_RE.fullmatch(names[spheres[0][0]]).group(3)
    turned = orientation_layout(position, bool(numbered), fail)
    return _Layout(
        tuple(names), joint_columns, spheres, units, point_unit, bool(numbered), optional, sphere_sigmas, turned
    )


def _known_columns(table: MdhTable) -> str:
    """The columns a measurement file may have, for the unknown-column error."""
    n = table.n_joints
    return (
        f"q1_deg..q{n}_deg (or _rad, {table.joint_names[0]}_deg), x_mm, y_mm, z_mm (or _m, x1_mm..), "
        f"{', '.join(OPTIONAL_COLUMNS)}, temp1_c.., qw..qz, roll_deg..yaw_deg, sigma_deg, "
        f"{', '.join(ENVIRONMENT_COLUMNS)}"
    )


def _sigma_columns(sigmas: dict[int, int], n_spheres: int, per_row: bool, fail) -> tuple[int, ...]:
    """Columns sigma1_mm..sigmaS_mm: all spheres or none, and not beside sigma_mm."""
    if not sigmas:
        return ()
    if per_row:
        raise fail("give sigma_mm (one per row) or sigma1_mm, sigma2_mm, ... (one per sphere), not both", "sigma_mm")
    wanted = set(range(1, n_spheres + 1))
    if set(sigmas) != wanted:
        odd = sorted(set(sigmas) ^ wanted)[0]
        reason = f"per-sphere sigma columns must be sigma1_mm..sigma{n_spheres}_mm, one per sphere"
        raise fail(reason, f"sigma{odd}_mm")
    return tuple(sigmas[s] for s in range(1, n_spheres + 1))


def check_joint_unit(table: MdhTable, joint: tuple[int, str], fail, name: str) -> None:
    index, unit = joint
    if index > table.n_joints:
        return
    link = table.links[index - 1]
    if not link.takes_unit(unit):
        units = " or ".join(f"_{u}" for u in JOINT_UNITS[link.joint_type])
        raise fail(f"joint {index} ({link.joint_name}) is {link.joint_type} (use {units})", name)


def _sphere_columns(
    plain: dict[str, int],
    numbered: dict[tuple[str, int], int],
    fail: Callable[[str, str | None], InputError],
    unit: str = "mm",
) -> tuple[tuple[int, int, int], ...]:
    """Columns of x, y, z of each sphere, checked complete."""
    if plain and numbered:
        index, axis = min((index, axis) for axis, index in numbered)
        raise fail("x_mm, y_mm, z_mm and numbered sphere columns cannot be mixed", f"{axis}{index}_mm")
    if not numbered:
        for axis in _AXES:
            if axis not in plain:
                raise fail("missing required column", f"{axis}_{unit}")
        return ((plain["x"], plain["y"], plain["z"]),)
    n_spheres = max(index for _, index in numbered)
    for index in range(1, n_spheres + 1):
        for axis in _AXES:
            if (axis, index) not in numbered:
                reason = f"missing required column (sphere columns run x1_{unit}..z{n_spheres}_{unit})"
                raise fail(reason, f"{axis}{index}_{unit}")
    return tuple(tuple(numbered[(axis, s)] for axis in _AXES) for s in range(1, n_spheres + 1))
