"""Reading a measurement CSV, with one error naming the file, line and column.

Regular files are read a column at a time (:mod:`._fast_rows`); the row-by-row
parser here reads the others, reads whatever the fast path doubts, and words
every error, so both paths give the same set and the same first error.
"""

from __future__ import annotations

import csv
import hashlib
import io
from dataclasses import replace
from pathlib import Path
from typing import BinaryIO

import numpy as np
import numpy.typing as npt

from .._text import decode_text
from ..exceptions import InputError
from ..model.loading import RobotModel
from ..model.mdh import MdhTable
from ..units import MM
from ._fast_rows import Doubt, find_body, read_rows
from ._layout import _Layout, parse_header
from ._units import (
    _FRAME_RE,
    _LIMIT_TOL,
    _MAX_DISTANCE,
    _MIN_SIGMA,
    _NONFINITE_RE,
    _NUMBER_RE,
    _UNITS,
    FRAMES,
    SET_NAMES,
)
from .comments import read_outliers_comment, read_target_offsets_comment
from .dataset import MeasurementSet, pose_id_problem

Array = npt.NDArray[np.float64]


def load_measurements(path: str | Path, robot: RobotModel | MdhTable, *, text: str | None = None) -> MeasurementSet:
    """Read a measurement CSV for a model: :func:`read_measurements` of the open file, and its data comments.

    Args:
        path: The CSV file (format in the module docstring); with ``text``, only its name
            (errors and :attr:`MeasurementSet.source` name it), e.g. ``<stdin>``.
        robot: The nominal model (a :class:`~mdhcal.model.loading.RobotModel` or its
            :class:`~mdhcal.model.mdh.MdhTable`): its joint count and limits are checked.
        text: The file's text, already read (standard input); default: read ``path``.

    Returns:
        The set, rows in file order, SI units, with the sphere offsets of its
        ``# target_offset_mm:`` comment and the poses of its ``# outliers:`` comment.

    Raises:
        InputError: naming the file, the 1-based line and the column of the
            first problem (a target-offset comment whose spheres are not the data's too).
    """
    path = Path(path)
    table = robot if isinstance(robot, MdhTable) else robot.table
    if text is not None:
        data = read_measurements(io.BytesIO(text.encode("utf-8")), table, source=path)
        sha256 = hashlib.sha256(text.encode("utf-8")).hexdigest()
    else:
        try:
            stream = path.open("rb")
        except OSError as err:
            raise InputError(f"cannot read file: {err.strerror or err}", path=path) from err
        with stream:
            data, sha256 = read_measurements(stream, table, source=path), None
    return _with_comments(data, path, text, sha256)


def _with_comments(data: MeasurementSet, path: Path, text: str | None, sha256: str | None) -> MeasurementSet:
    """The set with the data its comments carry (:mod:`.comments`) and the text's hash."""
    found = read_target_offsets_comment(path, text)
    offsets = None
    if found is not None:
        offsets, line = found
        if len(offsets) != data.n_targets:
            reason = f"the data have {data.n_targets} spheres but the comment gives {len(offsets)} offsets"
            raise InputError(reason, path=path, line=line, field="target_offset_mm")
    outliers = read_outliers_comment(path, text)
    return replace(data, target_offsets=offsets, outliers=outliers, text_sha256=sha256)


def read_measurements(
    stream: BinaryIO, table: MdhTable, *, source: str | Path | None = None, fast: bool = True
) -> MeasurementSet:
    """Read a measurement CSV from a binary stream (an open file, ``sys.stdin.buffer``) for the model ``table``.

    A regular file (ASCII rows, no quotes, no comments after the header: :mod:`._fast_rows`) is read a
    column at a time with numpy; any other file, and any rows the fast path doubts, row by row. Both give
    the same set, and the row-by-row parser words every error.

    Args:
        stream: Read to its end; UTF-8, with or without a byte-order mark.
        table: The nominal model: its joint count and limits are checked.
        source: The file named in errors and kept as the set's ``source``; None for none.
        fast: False reads row by row only (the reference the fast path is tested against).

    Raises:
        InputError: naming the source, the 1-based line and the column of the first problem.
    """
    path = None if source is None else Path(source)
    try:
        content = stream.read()
    except OSError as err:
        raise InputError(f"cannot read file: {err.strerror or err}", path=path) from err
    content = content.encode("utf-8") if isinstance(content, str) else content
    body = find_body(content) if fast else None
    if body is None:
        return _careful(content, table, path)
    # Nothing in the regular rows can fail before the header does, so these raise what the careful parser would.
    header_line, header, _, frame = _scan(content[body.text_start : body.header_end].decode("utf-8"), path)
    layout = parse_header(header, header_line, table, path)
    try:
        rows = read_rows(content, body, layout, table)
    except Doubt as doubt:
        _careful(content[: doubt.end], table, path)  # raises the first problem if it lies in the doubted rows
        return _careful(content, table, path)
    fields = rows.fields(header_line)
    if _implausible(fields):  # a reading beyond the tracker's range or a sigma too small: the careful parser words it
        return _careful(content, table, path)
    del content  # the file's bytes go before the ids become strings and the set copies the arrays
    return MeasurementSet(**fields, frame=frame, source=path)


def _implausible(fields: dict) -> bool:
    """Whether the fast path read a coordinate beyond :data:`_MAX_DISTANCE` or a sigma below :data:`_MIN_SIGMA`."""
    if bool(np.any(np.abs(np.asarray(fields["points"], dtype=float)) > _MAX_DISTANCE)):  # NaN (not seen) is False
        return True
    sigma = fields.get("sigma")
    return sigma is not None and bool(np.any(np.asarray(sigma, dtype=float) < _MIN_SIGMA))


def _careful(content: bytes, table: MdhTable, path: Path | None) -> MeasurementSet:
    """The row-by-row parser: every cell a Python object, every error worded."""
    text = decode_text(content, path, encoding="utf-8-sig")
    header_line, header, rows, frame = _scan(text, path)
    layout = parse_header(header, header_line, table, path)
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


def _sigma_problem(value_mm: float) -> str | None:
    """Why ``value_mm`` cannot be a sigma [mm]: not > 0, or so small that its weight overflows."""
    if value_mm <= 0.0:
        return f"sigma must be > 0, got {value_mm:g}"
    if value_mm * MM < _MIN_SIGMA:
        return f"sigma must be at least {_MIN_SIGMA / MM:g} mm, got {value_mm:g}"
    return None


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
        self.sphere_sigma: list[list[float]] = []
        self.lines: list[int] = []

    def _fail(self, reason: str, line: int, column: str | None) -> InputError:
        return InputError(reason, path=self.path, line=line, field=column)

    def add(self, line: int, cells: list[str]) -> None:
        names = self.layout.names
        if len(cells) != len(names):
            column = names[len(cells)] if len(cells) < len(names) else None
            raise self._fail(f"expected {len(names)} cells as in the header, got {len(cells)}", line, column)
        self.q.append(self._joints(line, cells))
        points = [self._sphere(line, cells, columns) for columns in self.layout.spheres]
        if all(np.isnan(p[0]) for p in points):
            first = self.layout.names[self.layout.spheres[0][0]]
            raise self._fail("no sphere was measured at this pose (every sphere cell is empty)", line, first)
        self.points.append(points)
        if self.layout.sphere_sigmas:
            self.sphere_sigma.append(self._sphere_sigmas(line, cells, points))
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
                limit = link.q_min / _UNITS[unit]
                reason = f"{given:g} {unit} is below the lower limit {limit:g} {unit} of {link.joint_name}"
                raise self._fail(reason, line, column)
            if value > link.q_max + _LIMIT_TOL:
                limit = link.q_max / _UNITS[unit]
                reason = f"{given:g} {unit} is above the upper limit {limit:g} {unit} of {link.joint_name}"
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
        names, unit = self.layout.names, self.layout.point_unit
        point = [
            _number(text, self.path, line, names[k]) * _UNITS[unit] for text, k in zip(texts, columns, strict=True)
        ]
        for value, k in zip(point, columns, strict=True):
            if abs(value) > _MAX_DISTANCE:
                reason = f"{value / _UNITS[unit]:g} {unit} is more than {_MAX_DISTANCE:g} m away: not a tracker reading"
                raise self._fail(reason, line, names[k])
        return point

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

    def _sphere_sigmas(self, line: int, cells: list[str], points: list[list[float]]) -> list[float]:
        """sigma<s>_mm of each sphere [m]: required where the sphere was seen, empty where not."""
        out = []
        for s, (k, point) in enumerate(zip(self.layout.sphere_sigmas, points), start=1):
            column = self.layout.names[k]
            if np.isnan(point[0]):
                if cells[k]:
                    raise self._fail(f"sphere {s} was not seen: leave {column} empty", line, column)
                out.append(np.nan)
                continue
            value = _number(cells[k], self.path, line, column)
            if _sigma_problem(value):
                raise self._fail(_sigma_problem(value), line, column)
            out.append(value * MM)
        return out

    def _optional_number(self, line: int, cells: list[str], name: str) -> float:
        value = _number(cells[self.layout.optional[name]], self.path, line, name)
        if name == "payload_kg" and value < 0.0:
            raise self._fail(f"payload must be >= 0, got {value:g}", line, name)
        if name == "sigma_mm" and _sigma_problem(value):
            raise self._fail(_sigma_problem(value), line, name)
        return value

    def _sigma(self, m: int) -> Array | None:
        if self.layout.sphere_sigmas:
            return np.array(self.sphere_sigma).reshape(m, -1)
        if "sigma_mm" in self.layout.optional:
            return np.array(self.numbers["sigma_mm"]) * MM
        return None

    def result(self, frame: str) -> MeasurementSet:
        m, optional = len(self.q), self.layout.optional
        return MeasurementSet(
            q=np.array(self.q).reshape(m, -1),
            points=np.array(self.points).reshape(m, -1, 3),
            pose_ids=tuple(self.ids),
            sets=tuple(self.sets),
            payload_kg=np.array(self.numbers["payload_kg"]) if "payload_kg" in optional else np.zeros(m),
            temperature_c=np.array(self.numbers["temperature_c"]) if "temperature_c" in optional else None,
            sigma=self._sigma(m),
            frame=frame,
            source=self.path,
            lines=tuple(self.lines),
        )
