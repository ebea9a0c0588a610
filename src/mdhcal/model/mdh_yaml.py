"""MD-H tables in YAML: mm and deg, the unit in every key (``d_mm``, ``alpha_deg``).

Errors name the file, the line and the key of the first bad entry. Values outside
physical ranges are refused: lengths (d, a, centres of mass, base and tool
offsets, prismatic limits) beyond 100 m, offsets, twists, beta and roll-pitch-yaw
beyond 360 deg, revolute limits beyond ten turns, negative effort, velocity or
radius, a non-positive mass or one above 100 t, inertia moments that are negative or break the
triangle inequality, and limits whose minimum is not below the maximum.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from .._text import brief
from .._yaml import dump_yaml, get_number, get_vector, line_of, read_yaml
from ..exceptions import InputError
from ..units import DEG, DEG_PER_RAD, MM, MM_PER_M
from .mdh import (
    DEFAULT_EFFORT,
    JOINT_TYPES,
    PRISMATIC,
    REVOLUTE,
    Array,
    ErrorLimits,
    LinkInertia,
    MdhLink,
    MdhTable,
)
from .rotations import matrix_to_rpy, rpy_to_matrix
from .urdf_layout import FLANGE_JOINT, POINT_JOINT

_LINK_KEYS = {
    "joint",
    "joint_type",
    "theta_offset_deg",
    "d_mm",
    "a_mm",
    "alpha_deg",
    "beta_deg",
    "q_min_deg",
    "q_max_deg",
    "continuous",
    "q_min_mm",
    "q_max_mm",
    "effort_nm",
    "effort_n",
    "velocity_deg_s",
    "velocity_mm_s",
    "mass_kg",
    "com_mm",
    "inertia_kg_m2",
    "radius_mm",
}
# Keys whose unit depends on the joint type: (revolute key, prismatic key).
_TYPED_KEYS = (
    ("q_min_deg", "q_min_mm"),
    ("q_max_deg", "q_max_mm"),
    ("effort_nm", "effort_n"),
    ("velocity_deg_s", "velocity_mm_s"),
)
_TRANSFORM_KEYS = {"xyz_mm", "rpy_deg"}
# Physical ranges a value is refused outside of (in the file's units).
LENGTH_RANGE_MM = (-1e5, 1e5)  # 100 m: lengths, offsets, prismatic limits, centres of mass
ANGLE_RANGE_DEG = (-360.0, 360.0)  # offsets, twists, beta, roll-pitch-yaw
LIMIT_RANGE_DEG = (-3600.0, 3600.0)  # revolute joint limits: ten turns
POSITIVE = (0.0, float("inf"))  # effort, velocity, radius
MASS_LIMIT_KG = 1e5  # [kg] 100 t: far above any link of a robot arm
INERTIA_RANGE = (-1e6, 1e6)  # [kg m^2] finite, far above a 100 t link's
_TABLE_KEYS = ("name", "base", "tool", "controller_map", "error_limits", "links")
_LIMIT_KEYS = {"length_mm": MM, "angle_deg": DEG, "joint_zero_deg": DEG}  # error_limits: key -> SI factor


def load_mdh_yaml(path: str | Path) -> MdhTable:
    """Read an MD-H table from YAML (mm and deg, unit in each key).

    Raises:
        InputError: naming the file, line and key of the first bad entry.
    """
    path = Path(path)
    return mdh_from_dict(read_yaml(path), path=path, default_name=path.stem.split(".")[0])


def mdh_from_dict(data: object, path: Path | None = None, default_name: str = "robot") -> MdhTable:
    """The table from its YAML form (:func:`mdh_to_dict`), checked.

    Args:
        data: Mapping with ``name``, ``links`` and optional ``base`` / ``tool``.
        path: File the data came from, for error messages.
        default_name: Name when ``data`` has none.

    Raises:
        InputError: naming the file, line and key of the first bad entry.
    """
    if not isinstance(data, dict):
        raise InputError("expected a mapping with 'name' and 'links'", path=path, line=1)
    links_data = data.get("links")
    if not isinstance(links_data, list) or not links_data:
        raise InputError("expected a non-empty list of links", path=path, line=line_of(data, "links"), field="links")
    unknown = [key for key in data if key not in _TABLE_KEYS]
    if unknown:
        reason = f"unknown key (known: {', '.join(_TABLE_KEYS)})"
        raise InputError(reason, path=path, line=line_of(data, str(unknown[0])), field=str(unknown[0]))
    links = tuple(_link_from_dict(entry, i, path) for i, entry in enumerate(links_data))
    _check_joint_names(links, links_data, path)
    name = _printable(data, "name", path, default_name)
    fixed = {key: _transform_from_dict(data, key, path) for key in ("base", "tool") if data.get(key) is not None}
    try:
        table = MdhTable(links=links, name=name, **fixed)
    except ValueError as err:
        raise InputError(str(err), path=path, line=line_of(data, "links"), field="joint") from err
    if data.get("controller_map") is not None:
        from .joints import joint_map_from_yaml

        mapping = joint_map_from_yaml(data["controller_map"], table.display_factors, path, data)
        table = replace(table, controller_map=mapping)
    if data.get("error_limits") is not None:
        table = replace(table, error_limits=_error_limits(data, path))
    return table


def _error_limits(data: dict, path: Path | None) -> ErrorLimits:
    """``error_limits: {length_mm, angle_deg, joint_zero_deg}``: each positive, any may be left out."""
    entry = data["error_limits"]
    if not isinstance(entry, dict):
        reason = f"expected a mapping with {', '.join(_LIMIT_KEYS)}"
        raise InputError(reason, path=path, line=line_of(data, "error_limits"), field="error_limits")
    unknown = sorted(str(key) for key in entry if key not in _LIMIT_KEYS)
    if unknown:
        reason = f"unknown key in error_limits (known: {', '.join(_LIMIT_KEYS)})"
        raise InputError(reason, path=path, line=line_of(entry, unknown[0]), field=unknown[0])
    values = {}
    for key, factor in _LIMIT_KEYS.items():
        if entry.get(key) is None:
            continue
        value = get_number(entry, key, path=path, bounds=POSITIVE)
        if not 0 < value < np.inf:
            raise InputError("must be positive and finite", path=path, line=line_of(entry, key), field=key)
        values[key.rsplit("_", 1)[0]] = value * factor
    return ErrorLimits(**values)


def _check_joint_names(links: tuple[MdhLink, ...], entries: list, path: Path | None) -> None:
    """Each joint its own name, none of those the URDF adds (``flange_joint``, ``smr_joint``)."""
    first: dict[str, int | None] = {}
    for link, entry in zip(links, entries, strict=True):
        line = line_of(entry, "joint")
        if link.joint_name in (FLANGE_JOINT, POINT_JOINT):
            reason = f"joint name {brief(link.joint_name)} is reserved for a frame the URDF adds"
            raise InputError(reason, path=path, line=line, field="joint")
        if link.joint_name in first:
            where = "" if first[link.joint_name] is None else f" (first on line {first[link.joint_name]})"
            reason = f"joint name {brief(link.joint_name)} is used twice{where}: each joint needs its own name"
            raise InputError(reason, path=path, line=line, field="joint")
        first[link.joint_name] = line


def _printable(entry: dict, key: str, path: Path | None, default: str) -> str:
    """``entry[key]`` as printable text (a URDF name; a number is its digits), or ``default`` when empty."""
    name = entry.get(key)
    if name is None or name == "":
        return default
    if isinstance(name, bool) or not isinstance(name, (str, int)) or not str(name).isprintable():
        reason = f"expected printable text, got {brief(name)}"
        raise InputError(reason, path=path, line=line_of(entry, key), field=key)
    return str(name)


def _transform_from_dict(data: dict, key: str, path: Path | None) -> Array:
    """``{xyz_mm: [x, y, z], rpy_deg: [roll, pitch, yaw]}`` -> 4x4 [m]."""
    entry = data[key]
    if not isinstance(entry, dict):
        raise InputError("expected a mapping with xyz_mm and rpy_deg", path=path, line=line_of(data, key), field=key)
    unknown = sorted(set(entry) - _TRANSFORM_KEYS)
    if unknown:
        reason = f"unknown key in {key} (known: {', '.join(sorted(_TRANSFORM_KEYS))})"
        raise InputError(reason, path=path, line=line_of(entry, unknown[0]), field=unknown[0])
    transform = np.eye(4)
    xyz = get_vector(entry, "xyz_mm", 3, path=path, default=[0.0] * 3, bounds=LENGTH_RANGE_MM)
    rpy = get_vector(entry, "rpy_deg", 3, path=path, default=[0.0] * 3, bounds=ANGLE_RANGE_DEG)
    transform[:3, 3] = np.array(xyz) * MM
    transform[:3, :3] = rpy_to_matrix(np.array(rpy) * DEG)
    return transform


def _transform_to_dict(transform: Array) -> dict[str, list[float]]:
    return {
        "xyz_mm": [float(v * MM_PER_M) for v in transform[:3, 3]],
        "rpy_deg": [float(v * DEG_PER_RAD) for v in matrix_to_rpy(transform[:3, :3])],
    }


def _link_from_dict(entry: object, index: int, path: Path | None) -> MdhLink:
    joint_type = _link_joint_type(entry, index, path)
    prismatic = joint_type == PRISMATIC

    def num(key: str, default: float | None = None, bounds: tuple[float, float] = LENGTH_RANGE_MM) -> float:
        return get_number(entry, key, path=path, default=default, bounds=bounds)

    beta = None if entry.get("beta_deg") is None else num("beta_deg", bounds=ANGLE_RANGE_DEG) * DEG
    if prismatic:
        q_min_key, q_max_key = "q_min_mm", "q_max_mm"
        q_min, q_max = num(q_min_key) * MM, num(q_max_key) * MM
        effort, velocity = num("effort_n", DEFAULT_EFFORT, POSITIVE), num("velocity_mm_s", 250.0, POSITIVE) * MM
    else:
        q_min_key, q_max_key = "q_min_deg", "q_max_deg"
        if _continuous(entry, path):
            q_min, q_max = -np.inf, np.inf
        else:
            q_min, q_max = num(q_min_key, -180.0, LIMIT_RANGE_DEG) * DEG, num(q_max_key, 180.0, LIMIT_RANGE_DEG) * DEG
        effort, velocity = num("effort_nm", DEFAULT_EFFORT, POSITIVE), num("velocity_deg_s", 120.0, POSITIVE) * DEG
    if q_min >= q_max:
        raise InputError(
            f"{q_min_key} must be below {q_max_key}", path=path, line=line_of(entry, q_min_key), field=q_min_key
        )
    inertia = _link_inertia(entry, path)
    return MdhLink(
        theta_offset=num("theta_offset_deg", bounds=ANGLE_RANGE_DEG) * DEG,
        d=num("d_mm") * MM,
        a=num("a_mm") * MM,
        alpha=num("alpha_deg", bounds=ANGLE_RANGE_DEG) * DEG,
        beta=beta,
        joint_name=_printable(entry, "joint", path, f"joint_{index + 1}"),
        q_min=q_min,
        q_max=q_max,
        effort=effort,
        velocity=velocity,
        inertia=inertia,
        radius=num("radius_mm", 50.0, (0.0, LENGTH_RANGE_MM[1])) * MM,
        joint_type=joint_type,
    )


def _continuous(entry: dict, path: Path | None) -> bool:
    """``continuous: true``: a revolute joint without limits (then it has no q_min_deg, q_max_deg)."""
    value = entry.get("continuous")
    if value is None or value is False:
        return False
    if value is not True:
        reason = f"expected true or false, got {brief(value)}"
        raise InputError(reason, path=path, line=line_of(entry, "continuous"), field="continuous")
    for key in ("q_min_deg", "q_max_deg"):
        if entry.get(key) is not None:
            reason = f"a continuous joint has no limits: remove {key} or 'continuous: true'"
            raise InputError(reason, path=path, line=line_of(entry, key), field=key)
    return True


def _link_joint_type(entry: object, index: int, path: Path | None) -> str:
    """The link's ``joint_type``, after checking that ``entry`` is a mapping of known keys in that type's units."""
    if not isinstance(entry, dict):
        raise InputError(f"link {index + 1} is not a mapping", path=path)
    unknown = sorted(set(entry) - _LINK_KEYS)
    if unknown:
        raise InputError(
            f"unknown key in link {index + 1} (known: {', '.join(sorted(_LINK_KEYS))})",
            path=path,
            line=line_of(entry, unknown[0]),
            field=unknown[0],
        )
    joint_type = str(entry.get("joint_type") or REVOLUTE)
    if joint_type not in JOINT_TYPES:
        reason = f"joint_type must be one of {', '.join(JOINT_TYPES)}, got {brief(joint_type)}"
        raise InputError(reason, path=path, line=line_of(entry, "joint_type"), field="joint_type")
    prismatic = joint_type == PRISMATIC
    if prismatic and entry.get("continuous") is not None:
        reason = "only a revolute joint can be continuous"
        raise InputError(reason, path=path, line=line_of(entry, "continuous"), field="continuous")
    for revolute_key, prismatic_key in _TYPED_KEYS:
        wrong, right = (revolute_key, prismatic_key) if prismatic else (prismatic_key, revolute_key)
        if entry.get(wrong) is not None:
            reason = f"a {joint_type} joint takes '{right}', not '{wrong}'"
            raise InputError(reason, path=path, line=line_of(entry, wrong), field=wrong)
    return joint_type


def _link_inertia(entry: dict, path: Path | None) -> LinkInertia | None:
    """The link's mass, centre of mass [m] and inertia tensor, or None without ``mass_kg``."""
    if entry.get("mass_kg") is None:
        return None
    mass = get_number(entry, "mass_kg", path=path)
    if not 0 < mass <= MASS_LIMIT_KG:
        reason = f"mass must be positive and at most {MASS_LIMIT_KG:g} kg (a link of the heaviest arm)"
        raise InputError(reason, path=path, line=line_of(entry, "mass_kg"), field="mass_kg")
    com = get_vector(entry, "com_mm", 3, path=path, default=[0.0, 0.0, 0.0], bounds=LENGTH_RANGE_MM)
    tensor = get_vector(entry, "inertia_kg_m2", 6, path=path, default=[0.0] * 6, bounds=INERTIA_RANGE)
    moments = sorted(tensor[:3])
    if moments[0] < 0 or moments[2] > moments[0] + moments[1] * (1 + 1e-9):
        reason = "the moments ixx, iyy, izz must not be negative and each at most the sum of the other two"
        raise InputError(reason, path=path, line=line_of(entry, "inertia_kg_m2"), field="inertia_kg_m2")
    return LinkInertia(mass=mass, com=tuple(c * MM for c in com), inertia=tuple(tensor))


def mdh_to_dict(table: MdhTable) -> dict:
    """The YAML form of a table (mm, deg), as plain Python data.

    ``base`` and ``tool`` appear only when they are not the identity, and
    ``joint_type`` only for prismatic links, whose limits are in mm (``q_min_mm``,
    ``q_max_mm``), effort in N (``effort_n``) and velocity in mm/s. A revolute
    joint without limits has ``continuous: true`` instead of ``q_min_deg`` and ``q_max_deg``.
    """
    links = []
    for link in table.links:
        entry: dict[str, object] = {"joint": link.joint_name}
        if link.is_prismatic:
            entry["joint_type"] = link.joint_type
        entry.update(
            {
                "theta_offset_deg": float(link.theta_offset * DEG_PER_RAD),
                "d_mm": float(link.d * MM_PER_M),
                "a_mm": float(link.a * MM_PER_M),
                "alpha_deg": float(link.alpha * DEG_PER_RAD),
                "beta_deg": None if link.beta is None else float(link.beta * DEG_PER_RAD),
            }
        )
        if link.is_prismatic:
            entry["q_min_mm"] = float(link.q_min * MM_PER_M)
            entry["q_max_mm"] = float(link.q_max * MM_PER_M)
            entry["effort_n"] = float(link.effort)
            entry["velocity_mm_s"] = float(link.velocity * MM_PER_M)
        elif link.is_continuous:
            entry["continuous"] = True
            entry["effort_nm"] = float(link.effort)
            entry["velocity_deg_s"] = float(link.velocity * DEG_PER_RAD)
        else:
            entry["q_min_deg"] = float(link.q_min * DEG_PER_RAD)
            entry["q_max_deg"] = float(link.q_max * DEG_PER_RAD)
            entry["effort_nm"] = float(link.effort)
            entry["velocity_deg_s"] = float(link.velocity * DEG_PER_RAD)
        entry["radius_mm"] = float(link.radius * MM_PER_M)
        if link.inertia is not None:
            entry["mass_kg"] = float(link.inertia.mass)
            entry["com_mm"] = [float(c * MM_PER_M) for c in link.inertia.com]
            entry["inertia_kg_m2"] = [float(v) for v in link.inertia.inertia]
        links.append(entry)
    out: dict[str, object] = {"name": table.name}
    if table.has_base:
        out["base"] = _transform_to_dict(table.transform_frame0_to_base)
    if table.has_tool:
        out["tool"] = _transform_to_dict(table.transform_flange_to_frame_n)
    if table.controller_map is not None and not table.controller_map.is_identity:
        from .joints import joint_map_to_yaml

        out["controller_map"] = joint_map_to_yaml(table.controller_map, table.display_factors)
    if table.error_limits is not None:
        limits = {"length_mm": table.error_limits.length, "angle_deg": table.error_limits.angle}
        limits["joint_zero_deg"] = table.error_limits.joint_zero
        out["error_limits"] = {
            key: float(value / _LIMIT_KEYS[key]) for key, value in limits.items() if value is not None
        }
    out["links"] = links
    return out


def save_mdh_yaml(table: MdhTable, path: str | Path, header: str = "", *, force: bool = False) -> None:
    """Write a table as YAML that :func:`load_mdh_yaml` reads back exactly, as one new file (atomically).

    Never through a symbolic link, into a set's folder, or over another kind of file; over a file mdhcal did
    not write (a table without a run comment too) only with ``force`` (:func:`mdhcal._output_file.check_output_file`).

    Raises:
        OutputError: when ``path`` may not be replaced (it wrote through a link and over any file).
    """
    from .._file_kinds import MDH_TABLE
    from .._output_file import write_output_file

    write_output_file(path, mdh_yaml_text(table, header), kind=MDH_TABLE, force=force)


def mdh_yaml_text(table: MdhTable, header: str = "") -> str:
    """The text :func:`save_mdh_yaml` writes."""
    return dump_yaml(mdh_to_dict(table), header=_comment_block(header or table.comment))


def _comment_block(text: str) -> str:
    if not text:
        return ""
    return "".join(f"# {line}".rstrip() + "\n" for line in text.strip().splitlines())
