"""Measurement sets: controller joint values and laser-tracker points, CSV I/O.

The CSV file has one row per pose and a header row. Lines that start with
``#`` are comments wherever they are (they still count for line numbers);
blank lines are skipped. Columns, in any order:

- ``q1_deg`` .. ``qN_deg`` (required): joint values from the controller, N =
  the model's number of joints.
- ``x_mm, y_mm, z_mm`` (one target sphere) or ``x1_mm, y1_mm, z1_mm, x2_mm,
  ...`` (numbered spheres, required): measured sphere centres. The three cells
  of a numbered sphere may be left empty together (not seen at that pose).
- ``pose`` (id, default "1", "2", ...), ``set`` (``identification``,
  ``validation`` or empty), ``payload_kg``, ``temperature_c``, ``sigma_mm``
  (measurement std of the row, > 0): optional. When one of the numeric
  optional columns is present, every row must fill it.

A comment ``# frame: tracker`` or ``# frame: base`` says in which frame the
points are given (default base). Inside the package everything is SI (m, rad).
"""

from __future__ import annotations

import csv
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .exceptions import InputError
from .mdh import MdhTable

Array = npt.NDArray[np.float64]

FRAMES = ("base", "tracker")
SET_NAMES = ("identification", "validation")
OPTIONAL_COLUMNS = ("pose", "set", "payload_kg", "temperature_c", "sigma_mm")

_MM = 1e-3  # mm -> m
_DEG = np.pi / 180.0  # deg -> rad
_LIMIT_TOL = 1e-9  # [rad] slack on joint limits, for values written at the limit
_AXES = ("x", "y", "z")
_JOINT_RE = re.compile(r"q([1-9][0-9]*)_(deg|rad|mm|m)")
_POINT_RE = re.compile(r"([xyz])([1-9][0-9]*)?_(mm|m)")
_UNITS = {"deg": _DEG, "rad": 1.0, "mm": _MM, "m": 1.0}  # unit -> SI factor
_ANGULAR = ("deg", "rad")
_NUMBER_RE = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NONFINITE_RE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)
_FRAME_RE = re.compile(r"#\s*frame\s*:(.*)$", re.IGNORECASE)


def _empty() -> Array:
    return np.zeros(0)


def _read_only(values: npt.ArrayLike, shape: tuple[int, ...], name: str) -> Array:
    out = np.array(values, dtype=float)
    if out.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {out.shape}")
    out.setflags(write=False)
    return out


def pose_id_problem(pose_id: str) -> str | None:
    """Why ``pose_id`` cannot be a pose id (None when it can).

    Ids must be non-empty, without surrounding blanks or line breaks, and must
    not start with ``#`` (the line would read back as a comment).
    """
    if not pose_id:
        return "empty pose id"
    if pose_id != pose_id.strip() or "\n" in pose_id or "\r" in pose_id:
        return f"pose id {pose_id!r} has surrounding blanks or a line break"
    if pose_id.startswith("#"):
        return f"pose id {pose_id!r} starts with '#'"
    return None


@dataclass(frozen=True, eq=False)
class MeasurementSet:
    """Joint values and measured target-sphere centres, one row per pose.

    Rows keep the order of the file. Arrays are read-only. Equality is
    identity (compare the fields to compare two sets).

    Attributes:
        q: Joint values from the controller [rad], shape (M, N).
        points: Measured sphere centres [m], shape (M, S, 3); NaN where a
            sphere was not seen. A (M, 3) array is taken as S = 1.
        pose_ids: Pose id of each row; default "1", "2", ...
        sets: ``identification``, ``validation`` or '' for each row; default ''.
        payload_kg: Payload of each row [kg], shape (M,); default zeros.
        temperature_c: Temperature of each row [deg C], shape (M,), or None.
        sigma: Measurement std of each row [m], shape (M,), or None.
        frame: ``base`` or ``tracker``: the frame the points are given in.
        source: The file the set was read from, or None.
        lines: 1-based file line of each row; () when not read from a file.
    """

    q: Array
    points: Array
    pose_ids: tuple[str, ...] = ()
    sets: tuple[str, ...] = ()
    payload_kg: Array = field(default_factory=_empty)
    temperature_c: Array | None = None
    sigma: Array | None = None
    frame: str = "base"
    source: Path | None = None
    lines: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        q = np.array(self.q, dtype=float)
        if q.ndim != 2:
            raise ValueError(f"q: expected shape (M, N), got {q.shape}")
        m = len(q)
        points = np.array(self.points, dtype=float)
        if points.ndim == 2:
            points = points[:, None, :]
        if points.ndim != 3 or points.shape[0] != m or points.shape[1] < 1 or points.shape[2] != 3:
            raise ValueError(f"points: expected shape ({m}, S, 3), got {np.shape(self.points)}")
        if not np.all(np.isfinite(q)):
            raise ValueError("q: joint values must be finite")
        seen = np.isfinite(points)
        if np.any(seen.any(axis=2) != seen.all(axis=2)) or np.any(np.isinf(points)):
            raise ValueError("points: each sphere's x, y, z must be all finite or all NaN")
        self._set("q", _read_only(q, q.shape, "q"))
        self._set("points", _read_only(points, points.shape, "points"))
        self._check_ids(m)
        payload = np.zeros(m) if np.size(self.payload_kg) == 0 and m > 0 else self.payload_kg
        payload = _read_only(payload, (m,), "payload_kg")
        if not np.all(np.isfinite(payload)) or np.any(payload < 0.0):
            raise ValueError("payload_kg must be finite and >= 0")
        self._set("payload_kg", payload)
        if self.temperature_c is not None:
            temperature = _read_only(self.temperature_c, (m,), "temperature_c")
            if not np.all(np.isfinite(temperature)):
                raise ValueError("temperature_c must be finite")
            self._set("temperature_c", temperature)
        if self.sigma is not None:
            sigma = _read_only(self.sigma, (m,), "sigma")
            if not np.all(np.isfinite(sigma) & (sigma > 0.0)):
                raise ValueError("sigma must be finite and > 0")
            self._set("sigma", sigma)
        if self.frame not in FRAMES:
            raise ValueError(f"frame must be one of {FRAMES}, got {self.frame!r}")
        self._set("source", None if self.source is None else Path(self.source))
        self._set("lines", tuple(int(n) for n in self.lines))
        if self.lines and len(self.lines) != m:
            raise ValueError(f"lines: expected {m} line numbers or none, got {len(self.lines)}")

    def _set(self, name: str, value: object) -> None:
        object.__setattr__(self, name, value)

    def _check_ids(self, m: int) -> None:
        ids = tuple(self.pose_ids) or tuple(str(i + 1) for i in range(m))
        sets = tuple(self.sets) or ("",) * m
        if len(ids) != m or len(sets) != m:
            raise ValueError(f"expected {m} pose ids and sets, got {len(ids)} and {len(sets)}")
        for pose_id in ids:
            problem = pose_id_problem(pose_id) if isinstance(pose_id, str) else "pose ids must be strings"
            if problem:
                raise ValueError(problem)
        if len(set(ids)) != m:
            raise ValueError(f"duplicate pose ids: {sorted({i for i in ids if ids.count(i) > 1})}")
        bad = sorted({s for s in sets if s not in ("", *SET_NAMES)})
        if bad:
            raise ValueError(f"sets must be '', 'identification' or 'validation', got {bad}")
        self._set("pose_ids", ids)
        self._set("sets", sets)

    # --- views --------------------------------------------------------------

    def __len__(self) -> int:
        return len(self.q)

    @property
    def n_joints(self) -> int:
        return int(self.q.shape[1])

    @property
    def n_targets(self) -> int:
        """Number of target spheres S."""
        return int(self.points.shape[1])

    @property
    def visible(self) -> npt.NDArray[np.bool_]:
        """True where a sphere was seen, shape (M, S)."""
        return ~np.isnan(self.points[:, :, 0])

    def single_point(self) -> Array:
        """The points of a one-sphere set [m], shape (M, 3) (NaN rows where not seen)."""
        if self.n_targets != 1:
            raise ValueError(f"the set has {self.n_targets} target spheres, not one")
        return self.points[:, 0, :]

    def row_label(self, index: int) -> str:
        """``pose 'P001' (file.csv line 5)``: where row ``index`` comes from, for messages."""
        label = f"pose {self.pose_ids[index]!r}"
        if self.lines:
            where = f"{self.source} line {self.lines[index]}" if self.source else f"line {self.lines[index]}"
            label += f" ({where})"
        return label

    def subset(self, indices_or_mask: npt.ArrayLike) -> MeasurementSet:
        """The rows selected by a boolean mask (M,) or by integer indices.

        Rows keep this set's order whatever the order of the indices.

        Raises:
            ValueError: on a mask of the wrong length or repeated indices.
            IndexError: on an index out of range.
        """
        selector = np.asarray(indices_or_mask)
        m = len(self)
        if selector.dtype == bool:
            if selector.shape != (m,):
                raise ValueError(f"mask: expected shape ({m},), got {selector.shape}")
            rows = np.flatnonzero(selector)
        else:
            if selector.size and not np.issubdtype(selector.dtype, np.integer):
                raise ValueError(f"indices must be integers or a boolean mask, got dtype {selector.dtype}")
            index = selector.astype(int).reshape(-1)
            if np.any((index < -m) | (index >= m)):
                raise IndexError(f"row index out of range for {m} rows")
            index = np.where(index < 0, index + m, index)
            if len(np.unique(index)) != len(index):
                raise ValueError("repeated row indices")
            rows = np.sort(index)
        return MeasurementSet(
            q=self.q[rows],
            points=self.points[rows],
            pose_ids=tuple(self.pose_ids[i] for i in rows),
            sets=tuple(self.sets[i] for i in rows),
            payload_kg=self.payload_kg[rows],
            temperature_c=None if self.temperature_c is None else self.temperature_c[rows],
            sigma=None if self.sigma is None else self.sigma[rows],
            frame=self.frame,
            source=self.source,
            lines=tuple(self.lines[i] for i in rows) if self.lines else (),
        )

    def split(self) -> tuple[MeasurementSet, MeasurementSet]:
        """(identification, validation) rows; rows whose set is '' are identification."""
        validation = np.array([s == "validation" for s in self.sets], dtype=bool)
        return self.subset(~validation), self.subset(validation)


# --- reading ------------------------------------------------------------------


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


def load_measurements(path: str | Path, table: MdhTable) -> MeasurementSet:
    """Read a measurement CSV for the model ``table``.

    Args:
        path: The CSV file (format in the module docstring).
        table: The nominal model: its joint count and limits are checked.

    Returns:
        The set, rows in file order, SI units.

    Raises:
        InputError: naming the file, the 1-based line and the column of the
            first problem.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as err:
        raise InputError(f"cannot read file: {err.strerror}", path=path) from err
    header_line, header, rows, frame = _scan(text, path)
    layout = _parse_header(header, header_line, table, path)
    if not rows:
        raise InputError("no data rows after the header", path=path, line=header_line)
    parser = _RowParser(layout, table, path)
    for line, cells in rows:
        parser.add(line, cells)
    return parser.result(frame)


def _scan(text: str, path: Path) -> tuple[int, list[str], list[tuple[int, list[str]]], str]:
    """Header line and cells, data rows with their line numbers, and the frame."""
    header_line, header = 0, None
    rows: list[tuple[int, list[str]]] = []
    frame, frame_line = "base", None
    for number, raw in enumerate(text.split("\n"), start=1):
        line = raw.rstrip("\r")
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            match = _FRAME_RE.match(stripped)
            if match:
                value = match.group(1).strip().lower()
                if value not in FRAMES:
                    reason = f"frame must be 'base' or 'tracker', got {value!r}"
                    raise InputError(reason, path=path, line=number, field="frame")
                if frame_line is not None and value != frame:
                    reason = f"frame '{value}' contradicts frame '{frame}' of line {frame_line}"
                    raise InputError(reason, path=path, line=number, field="frame")
                frame, frame_line = value, number
            continue
        try:
            cells = [cell.strip() for cell in next(csv.reader([line], strict=True))]
        except csv.Error as err:
            raise InputError(f"invalid CSV: {err}", path=path, line=number) from err
        if header is None:
            header_line, header = number, cells
        else:
            rows.append((number, cells))
    if header is None:
        raise InputError("no header row", path=path)
    return header_line, header, rows, frame


def _joint_column(name: str, table: MdhTable) -> tuple[int, str] | None:
    """(1-based joint, unit) of a joint column: ``q3_deg``, ``q1_m`` or ``<joint name>_rad``."""
    match = _JOINT_RE.fullmatch(name)
    if match:
        return int(match.group(1)), match.group(2)
    for j, joint in enumerate(table.joint_names, start=1):
        for unit in _UNITS:
            if name == f"{joint}_{unit}":
                return j, unit
    return None


def _parse_header(names: list[str], line: int, table: MdhTable, path: Path) -> _Layout:
    def fail(reason: str, column: str | None) -> InputError:
        return InputError(reason, path=path, line=line, field=column)

    n_joints = table.n_joints
    position: dict[str, int] = {}
    joints: dict[int, tuple[int, str]] = {}
    plain: dict[str, int] = {}
    numbered: dict[tuple[str, int], int] = {}
    point_units: set[str] = set()
    for k, name in enumerate(names):
        if not name:
            raise fail(f"empty column name (column {k + 1})", None)
        if name in position:
            raise fail(f"duplicate column (columns {position[name] + 1} and {k + 1})", name)
        position[name] = k
        joint, point = _joint_column(name, table), _POINT_RE.fullmatch(name)
        if joint:
            if joint[0] in joints:
                raise fail(f"joint {joint[0]} has two columns: {names[joints[joint[0]][0]]} and {name}", name)
            joints[joint[0]] = (k, joint[1])
            _check_joint_unit(table, joint, fail, name)
        elif point:
            point_units.add(point.group(3))
            if point.group(2) is None:
                plain[point.group(1)] = k
            else:
                numbered[(point.group(1), int(point.group(2)))] = k
        elif name not in OPTIONAL_COLUMNS:
            known = (
                f"{', '.join(OPTIONAL_COLUMNS)}, q1_deg..q{n_joints}_deg (or _rad, or named after the joints: "
                f"{table.joint_names[0]}_deg, ...), x_mm, y_mm, z_mm (or _m) or x1_mm, y1_mm, ..."
            )
            raise fail(f"unknown column (known: {known})", name)
    if len(point_units) > 1:
        raise fail("sphere columns mix units: use _mm or _m for all of them", None)
    extra = sorted(i for i in joints if i > n_joints)
    if extra:
        listed = ", ".join(names[joints[i][0]] for i in extra)
        raise fail(f"more joint columns than the model's {n_joints} joints: {listed}", names[joints[extra[0]][0]])
    missing = [i for i in range(1, n_joints + 1) if i not in joints]
    if missing:
        listed = ", ".join(f"q{i}_deg" for i in missing)
        reason = f"missing joint columns {listed}: the model has {n_joints} joints, the file {len(joints)}"
        raise fail(reason, f"q{missing[0]}_deg")
    spheres = _sphere_columns(plain, numbered, fail, point_units.pop() if point_units else "mm")
    optional = {name: position[name] for name in OPTIONAL_COLUMNS if name in position}
    joint_columns = tuple(joints[i][0] for i in range(1, n_joints + 1))
    units = tuple(joints[i][1] for i in range(1, n_joints + 1))
    point_unit = _POINT_RE.fullmatch(names[spheres[0][0]]).group(3)
    return _Layout(tuple(names), joint_columns, spheres, units, point_unit, bool(numbered), optional)


def _check_joint_unit(table: MdhTable, joint: tuple[int, str], fail, name: str) -> None:
    index, unit = joint
    if index > table.n_joints:
        return
    prismatic = getattr(table.links[index - 1], "joint_type", "revolute") == "prismatic"
    if prismatic == (unit in _ANGULAR):
        kind = "prismatic (use _m or _mm)" if prismatic else "revolute (use _deg or _rad)"
        raise fail(f"joint {index} ({table.joint_names[index - 1]}) is {kind}", name)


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


def _number(cell: str, path: Path, line: int, column: str) -> float:
    """A finite number from a cell, or an InputError."""
    if not cell:
        raise InputError("empty cell", path=path, line=line, field=column)
    if _NONFINITE_RE.fullmatch(cell):
        raise InputError(f"value is not finite: {cell!r}", path=path, line=line, field=column)
    if not _NUMBER_RE.fullmatch(cell):
        raise InputError(f"not a number: {cell!r}", path=path, line=line, field=column)
    value = float(cell)
    if not np.isfinite(value):
        raise InputError(f"value is not finite: {cell!r}", path=path, line=line, field=column)
    return value


class _RowParser:
    """Checks and collects data rows, one at a time."""

    def __init__(self, layout: _Layout, table: MdhTable, path: Path) -> None:
        self.layout, self.table, self.path = layout, table, path
        self.q: list[list[float]] = []
        self.points: list[list[list[float]]] = []
        self.ids: list[str] = []
        self.id_lines: dict[str, int] = {}
        self.sets: list[str] = []
        self.numbers: dict[str, list[float]] = {"payload_kg": [], "temperature_c": [], "sigma_mm": []}
        self.lines: list[int] = []

    def _fail(self, reason: str, line: int, column: str | None) -> InputError:
        return InputError(reason, path=self.path, line=line, field=column)

    def add(self, line: int, cells: list[str]) -> None:
        names = self.layout.names
        if len(cells) != len(names):
            column = names[len(cells)] if len(cells) < len(names) else None
            raise self._fail(f"expected {len(names)} cells as in the header, got {len(cells)}", line, column)
        self.q.append(self._joints(line, cells))
        self.points.append([self._sphere(line, cells, columns) for columns in self.layout.spheres])
        self.ids.append(self._pose_id(line, cells))
        self.sets.append(self._set_name(line, cells))
        for name, values in self.numbers.items():
            if name in self.layout.optional:
                values.append(self._optional_number(line, cells, name))
        self.lines.append(line)

    def _joints(self, line: int, cells: list[str]) -> list[float]:
        raw = []
        for j, k in enumerate(self.layout.joints):
            column, unit = self.layout.names[k], self.layout.joint_units[j]
            raw.append(_number(cells[k], self.path, line, column) * _UNITS[unit])
        model = self.table.to_model_joints(np.array(raw))  # the model file's controller map
        values = []
        for j, k in enumerate(self.layout.joints):
            column, unit = self.layout.names[k], self.layout.joint_units[j]
            value = float(model[j])
            given = value / _UNITS[unit]
            link = self.table.links[j]
            if self.table.controller_map is not None:
                column = f"{column} (model value after the controller map)"
            if value < link.q_min - _LIMIT_TOL:
                reason = f"{given:g} {unit} is below the lower limit {link.q_min / _UNITS[unit]:g} {unit} of {link.joint_name}"
                raise self._fail(reason, line, column)
            if value > link.q_max + _LIMIT_TOL:
                reason = f"{given:g} {unit} is above the upper limit {link.q_max / _UNITS[unit]:g} {unit} of {link.joint_name}"
                raise self._fail(reason, line, column)
            values.append(value)
        return values

    def _sphere(self, line: int, cells: list[str], columns: tuple[int, int, int]) -> list[float]:
        texts = [cells[k] for k in columns]
        if self.layout.numbered and not any(texts):
            return [np.nan, np.nan, np.nan]
        if self.layout.numbered and not all(texts):
            empty = self.layout.names[columns[texts.index("")]]
            given = ", ".join(self.layout.names[k] for k in columns)
            raise self._fail(f"sphere partly empty: give all of {given} or leave all three empty", line, empty)
        names = self.layout.names
        factor = _UNITS[self.layout.point_unit]
        return [_number(text, self.path, line, names[k]) * factor for text, k in zip(texts, columns, strict=True)]

    def _pose_id(self, line: int, cells: list[str]) -> str:
        if "pose" not in self.layout.optional:
            return str(len(self.ids) + 1)
        pose_id = cells[self.layout.optional["pose"]]
        problem = pose_id_problem(pose_id)
        if problem:
            raise self._fail(problem, line, "pose")
        if pose_id in self.id_lines:
            raise self._fail(f"duplicate pose id {pose_id!r} (first on line {self.id_lines[pose_id]})", line, "pose")
        self.id_lines[pose_id] = line
        return pose_id

    def _set_name(self, line: int, cells: list[str]) -> str:
        if "set" not in self.layout.optional:
            return ""
        value = cells[self.layout.optional["set"]]
        if value not in ("", *SET_NAMES):
            raise self._fail(f"set must be 'identification', 'validation' or empty, got {value!r}", line, "set")
        return value

    def _optional_number(self, line: int, cells: list[str], name: str) -> float:
        value = _number(cells[self.layout.optional[name]], self.path, line, name)
        if name == "payload_kg" and value < 0.0:
            raise self._fail(f"payload must be >= 0, got {value:g}", line, name)
        if name == "sigma_mm" and value <= 0.0:
            raise self._fail(f"sigma must be > 0, got {value:g}", line, name)
        return value

    def result(self, frame: str) -> MeasurementSet:
        m, optional = len(self.q), self.layout.optional
        return MeasurementSet(
            q=np.array(self.q).reshape(m, -1),
            points=np.array(self.points).reshape(m, -1, 3),
            pose_ids=tuple(self.ids),
            sets=tuple(self.sets),
            payload_kg=np.array(self.numbers["payload_kg"]) if "payload_kg" in optional else np.zeros(m),
            temperature_c=np.array(self.numbers["temperature_c"]) if "temperature_c" in optional else None,
            sigma=np.array(self.numbers["sigma_mm"]) * _MM if "sigma_mm" in optional else None,
            frame=frame,
            source=self.path,
            lines=tuple(self.lines),
        )


# --- writing ------------------------------------------------------------------


def save_measurements(
    ms: MeasurementSet, path: str | Path, joint_names_count: int | None = None, table: MdhTable | None = None
) -> None:
    """Write a set in the format :func:`load_measurements` reads.

    Floats are written at repr precision, so a reload reproduces the values to
    about 1e-15 relative (deg -> rad and mm -> m conversions). Columns: pose,
    set (if any row has one), q1_deg..qN_deg, x_mm, y_mm, z_mm (one sphere seen
    at every pose) or x1_mm, y1_mm, z1_mm, ... (otherwise), payload_kg (if any
    is non-zero), temperature_c and sigma_mm (if present). A tracker-frame set
    gets a ``# frame: tracker`` comment on the first line.

    Args:
        ms: The set.
        path: The CSV file to write.
        joint_names_count: The model's joint count, when known: the set's q
            must have that many columns (a guard against the wrong model).
        table: The model, when known: prismatic joints are then written in mm.
    """
    n = ms.n_joints
    if joint_names_count is not None and joint_names_count != n:
        raise ValueError(f"the set has {n} joint values per row, the model {joint_names_count}")
    numbered = ms.n_targets > 1 or not bool(np.all(ms.visible))
    prismatic = [
        table is not None and getattr(link, "joint_type", "revolute") == "prismatic"
        for link in (table.links if table is not None else [None] * n)
    ]
    joint_units = ["mm" if p else "deg" for p in prismatic]
    header = ["pose"] + (["set"] if any(ms.sets) else []) + [f"q{j + 1}_{u}" for j, u in enumerate(joint_units)]
    if numbered:
        header += [f"{axis}{s + 1}_mm" for s in range(ms.n_targets) for axis in _AXES]
    else:
        header += [f"{axis}_mm" for axis in _AXES]
    with_payload = bool(np.any(ms.payload_kg != 0.0))
    header += ["payload_kg"] * with_payload
    header += ["temperature_c"] * (ms.temperature_c is not None) + ["sigma_mm"] * (ms.sigma is not None)
    path = Path(path)
    with path.open("w", encoding="utf-8", newline="") as stream:
        if ms.frame == "tracker":
            stream.write("# frame: tracker\n")
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(header)
        for i in range(len(ms)):
            row = [ms.pose_ids[i]] + ([ms.sets[i]] if "set" in header else [])
            q_file = ms.q[i] if table is None else table.to_controller_joints(ms.q[i])
            row += [repr(float(v / _UNITS[u])) for v, u in zip(q_file, joint_units)]
            for point in ms.points[i]:
                row += ["", "", ""] if np.isnan(point[0]) else [repr(float(v / _MM)) for v in point]
            row += [repr(float(ms.payload_kg[i]))] * with_payload
            if ms.temperature_c is not None:
                row.append(repr(float(ms.temperature_c[i])))
            if ms.sigma is not None:
                row.append(repr(float(ms.sigma[i] / _MM)))
            writer.writerow(row)


__all__ = [
    "FRAMES",
    "OPTIONAL_COLUMNS",
    "SET_NAMES",
    "MeasurementSet",
    "load_measurements",
    "pose_id_problem",
    "save_measurements",
]
