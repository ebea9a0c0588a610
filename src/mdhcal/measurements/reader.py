"""Reading a measurement CSV, with one error naming the file, line and column.

The file is cut into cells by :func:`._cells.read_csv` and read a column at a time with numpy, by the cell
rules every CSV of mdhcal follows; the first bad cell in file order is the error.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import BinaryIO

import numpy as np
import numpy.typing as npt

from .._text import as_path, brief, read_bytes
from ..exceptions import InputError
from ..model.loading import RobotModel
from ..model.mdh import MdhTable
from ..units import MM, SI_FACTORS
from ._cells import CsvFile, Problems, decode_cells, read_csv
from ._joints import read_joints
from ._layout import _Layout, parse_header
from ._units import (
    _FRAME_RE,
    _MAX_DISTANCE,
    _MIN_SIGMA,
    FRAMES,
    SET_NAMES,
)
from .comments import Comments, outliers_of, target_offsets_of
from .dataset import MeasurementSet, pose_id_problem
from .orientation import read_orientations
from .temperature import read_temperatures

Array = npt.NDArray[np.float64]
Mask = npt.NDArray[np.bool_]

_ID_ROWS = 1 << 16  # pose-id cells checked at once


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
    path = as_path(path, "path")
    if not isinstance(robot, (RobotModel, MdhTable)):
        raise InputError(f"expected a RobotModel (mdhcal.load_robot) or an MdhTable, got {type(robot).__name__}")
    table = robot if isinstance(robot, MdhTable) else robot.table
    if text is None:
        return _read([read_bytes(path)], table, path, comments=True)
    holder = [text.encode("utf-8")]
    return _read(holder, table, path, comments=True, sha256=hashlib.sha256(holder[0]).hexdigest())


def read_measurements(stream: BinaryIO, table: MdhTable, *, source: str | Path | None = None) -> MeasurementSet:
    """Read a measurement CSV from a binary stream (an open file, ``sys.stdin.buffer``) for the model ``table``.

    Args:
        stream: Read to its end; UTF-8, with or without a byte-order mark.
        table: The nominal model: its joint count and limits are checked.
        source: The file named in errors and kept as the set's ``source``; None for none.

    Returns:
        The set, as :func:`load_measurements` gives it but without the data of its comments.

    Raises:
        InputError: naming the source, the 1-based line and the column of the first problem.
    """
    path = None if source is None else Path(source)
    try:
        content = stream.read()
    except OSError as err:
        raise InputError(f"cannot read file: {err.strerror or err}", path=path) from err
    return _read([content.encode("utf-8") if isinstance(content, str) else content], table, path, comments=False)


def _read(
    holder: list[bytes], table: MdhTable, path: Path | None, *, comments: bool, sha256: str | None = None
) -> MeasurementSet:
    """The set of the file's bytes, the one item of ``holder`` (taken out, so that it is freed once cut).

    Args:
        comments: Take the sphere offsets and outliers of the file's comments (:mod:`.comments`).
    """
    cells = read_csv(holder.pop(), path)
    frame = _frame(cells)
    layout = parse_header(list(cells.header), cells.header_line, table, path)
    if not len(cells):
        raise InputError("no data rows after the header", path=path, line=cells.header_line)
    problems = Problems(cells)
    cells.check_counts(problems)
    q = read_joints(cells, problems, layout.joints, layout.joint_units, table)
    points = _points(cells, problems, layout)
    sigma = _sigma(cells, problems, layout, points)
    id_cells = _pose_ids(cells, problems, layout)
    sets = _sets(cells, problems, layout)
    payload = _optional(cells, problems, layout, "payload_kg")
    temperature = read_temperatures(cells, problems, table.n_joints)
    orientation = read_orientations(cells, problems, *layout.orientation) if layout.orientation else (None, None)
    comment_lines, n_rows = cells.comments, len(cells)
    del cells  # the file's bytes and cell offsets: freed before the set's Python objects are made
    if id_cells is None:
        pose_ids = tuple(str(i + 1) for i in range(n_rows))
    else:
        pose_ids = unique_pose_ids(id_cells, problems, layout.optional["pose"])
    problems.raise_first()
    offsets = _offsets(comment_lines, points.shape[1], path) if comments else None
    outliers, lines = outliers_of(comment_lines) if comments else (), problems.lines
    return MeasurementSet._checked(  # every field checked above, once
        q=q,
        points=points,
        pose_ids=pose_ids,
        sets=sets,
        payload_kg=payload if payload is not None else np.zeros(len(q)),
        temperature_c=temperature,
        sigma=sigma,
        frame=frame,
        source=path,
        lines=tuple(lines.tolist()),
        target_offsets=offsets,
        outliers=outliers,
        text_sha256=sha256,
        orientations=orientation[0],
        orientation_sigma=orientation[1],
    )


def _offsets(comments: Comments, n_spheres: int, path: Path | None) -> Array | None:
    """The sphere offsets of the ``# target_offset_mm:`` comment [m], shape (S, 3), one per sphere of the data."""
    found = target_offsets_of(comments, path)
    if found is None:
        return None
    offsets, line = found
    if len(offsets) != n_spheres:
        reason = f"the data have {n_spheres} spheres but the comment gives {len(offsets)} offsets"
        raise InputError(reason, path=path, line=line, field="target_offset_mm")
    return offsets


def _frame(cells: CsvFile) -> str:
    """The frame the ``# frame:`` comments state (default base); two that contradict are an error."""
    frame, frame_line = "base", None
    for number, text in cells.comments:
        match = _FRAME_RE.match(text)
        if not match:
            continue
        value = match.group(1).strip().lower()
        if value not in FRAMES:
            reason = f"frame must be 'base' or 'tracker', got {brief(value)}"
            raise InputError(reason, path=cells.path, line=number, field="frame")
        if frame_line is not None and value != frame:
            reason = f"frame '{value}' contradicts frame '{frame}' of line {frame_line}"
            raise InputError(reason, path=cells.path, line=number, field="frame")
        frame, frame_line = value, number
    return frame


def _points(cells: CsvFile, problems: Problems, layout: _Layout) -> Array:
    """Measured sphere centres [m], NaN where not seen, shape (M, S, 3)."""
    m, names, unit = len(cells), layout.names, layout.point_unit
    factor = SI_FACTORS[unit]
    points = np.full((m, len(layout.spheres), 3), np.nan)
    seen = np.zeros(m, dtype=bool)
    for s, columns in enumerate(layout.spheres):
        none = np.zeros(m, dtype=bool)
        if layout.numbered:  # a numbered sphere is given whole or not at all
            empty = np.column_stack([cells.empty(k) for k in columns])
            none = np.all(empty, axis=1)
            partly, first_empty = np.any(empty, axis=1) & ~none, np.argmax(empty, axis=1)
            given = ", ".join(names[k] for k in columns)
            reason = f"sphere partly empty: give all of {given} or leave all three empty"
            for axis, k in enumerate(columns):
                problems.add(partly & (first_empty == axis), k, lambda row, reason=reason: reason)
        for axis, k in enumerate(columns):
            values = cells.numbers(k, problems, required=not layout.numbered)[0]
            values *= factor
            values[none] = np.nan
            points[:, s, axis] = values
            far = np.abs(values) > _MAX_DISTANCE  # NaN is not far

            def reason(row: int, values: Array = values) -> str:
                return f"{values[row] / factor:g} {unit} is more than {_MAX_DISTANCE:g} m away: not a tracker reading"

            problems.add(far, k, reason)
        seen |= ~none
    first = layout.spheres[0][0]
    problems.add(~seen, first, lambda row: "no sphere was measured at this pose (every sphere cell is empty)")
    return points


def _sigma(cells: CsvFile, problems: Problems, layout: _Layout, points: Array) -> Array | None:
    """sigma of each row (M,) or of each sphere (M, S) [m], NaN where a sphere was not seen; None when not given."""
    if layout.sphere_sigmas:
        sigma = np.full(points.shape[:2], np.nan)
        for s, k in enumerate(layout.sphere_sigmas):
            column, unseen = layout.names[k], np.all(np.isnan(points[:, s]), axis=1)
            problems.add(
                unseen & ~cells.empty(k), k, lambda row, s=s, c=column: f"sphere {s + 1} was not seen: leave {c} empty"
            )
            values, empty = cells.numbers(k, problems, required=False)
            problems.add(empty & ~unseen, k, lambda row: "empty cell")
            _check_sigma(values, ~unseen, k, problems)
            sigma[:, s] = np.where(unseen, np.nan, values * MM)
        return sigma
    if "sigma_mm" not in layout.optional:
        return None
    k = layout.optional["sigma_mm"]
    values, _ = cells.numbers(k, problems)
    _check_sigma(values, np.ones(len(values), dtype=bool), k, problems)
    return values * MM


def _check_sigma(values_mm: Array, where: Mask, column: int, problems: Problems) -> None:
    """A sigma [mm] not > 0, or so small that its weight overflows the least squares."""
    problems.add(where & (values_mm <= 0.0), column, lambda row: f"sigma must be > 0, got {values_mm[row]:g}")
    small = where & (values_mm > 0.0) & (values_mm * MM < _MIN_SIGMA)
    problems.add(small, column, lambda row: f"sigma must be at least {_MIN_SIGMA / MM:g} mm, got {values_mm[row]:g}")


def _pose_ids(cells: CsvFile, problems: Problems, layout: _Layout) -> npt.NDArray[np.bytes_] | None:
    """The cells of the ``pose`` column, each a valid id (:func:`pose_id_cells`); None without the column."""
    return pose_id_cells(cells, problems, layout.optional["pose"]) if "pose" in layout.optional else None


def pose_id_column(cells: CsvFile, problems: Problems, k: int) -> tuple[str, ...]:
    """The pose ids of column ``k``: each valid (:func:`pose_id_problem`) and unique, or a problem added."""
    return unique_pose_ids(pose_id_cells(cells, problems, k), problems, k)


def pose_id_cells(cells: CsvFile, problems: Problems, k: int) -> npt.NDArray[np.bytes_]:
    """The cells of column ``k`` as bytes, shape (M,); a problem added for each that is no valid pose id."""
    strings = cells.strings(k)
    if strings.dtype == object:
        doubtful = np.ones(len(strings), dtype=bool)
    else:  # what pose_id_problem may refuse: empty, '#' first, a control, blank or non-ASCII byte
        chars = strings.view(np.uint8).reshape(len(strings), -1)
        doubtful = (chars[:, 0] == 0) | (chars[:, 0] == ord("#"))  # NUL: the padding of a shorter cell
        for at in range(0, len(chars), _ID_ROWS):  # a block of rows: (rows, width) temporaries, not (M, width)
            block = chars[at : at + _ID_ROWS]
            doubtful[at : at + _ID_ROWS] |= np.any((block >= 0x80) | ((block > 0) & (block < 0x21)), axis=1)
    rows = np.flatnonzero(doubtful).tolist()
    odd = {row: pose_id_problem(text) for row, text in zip(rows, decode_cells(strings[rows]), strict=True)}
    bad = np.zeros(len(strings), dtype=bool)
    bad[[row for row, problem in odd.items() if problem]] = True
    problems.add(bad, k, lambda row: odd[row], "pose")
    return strings


def unique_pose_ids(strings: npt.NDArray[np.bytes_], problems: Problems, k: int) -> tuple[str, ...]:
    """The pose ids of the cells ``strings`` (of column ``k``), a problem added for each repeated one."""
    ids = decode_cells(strings)
    ascending = strings.dtype != object and bool(np.all(strings[1:] > strings[:-1]))  # then each one differs
    if not ascending and len(set(ids)) < len(ids):  # a duplicate: where each id is first, to name its line
        keys = np.array(ids, dtype=object) if strings.dtype == object else strings
        _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
        first_row = first[inverse.reshape(-1)]

        def reason(row: int) -> str:
            return f"duplicate pose id {brief(ids[row])} (first on line {problems.lines[first_row[row]]})"

        problems.add(first_row != np.arange(len(ids)), k, reason, "pose")
    return tuple(ids)


def _sets(cells: CsvFile, problems: Problems, layout: _Layout) -> tuple[str, ...]:
    if "set" not in layout.optional:
        return ("",) * len(cells)
    k = layout.optional["set"]
    strings = cells.strings(k)
    names = ("", *SET_NAMES)
    which = np.full(len(strings), -1)
    for index, name in enumerate(names):
        which[strings == name.encode("ascii")] = index
    problems.add(
        which < 0,
        k,
        lambda row: f"set must be 'identification', 'validation' or empty, got {brief(cells.cell_text(row, k))}",
        "set",
    )
    return tuple(np.array(names, dtype=object)[which].tolist())  # one string object per set name


def _optional(cells: CsvFile, problems: Problems, layout: _Layout, name: str) -> Array | None:
    """A numeric optional column, every row filled; payload_kg >= 0."""
    if name not in layout.optional:
        return None
    k = layout.optional[name]
    values, _ = cells.numbers(k, problems)
    if name == "payload_kg":
        check_payload(values, k, problems)
    return values


def header_pose_ids(cells: CsvFile, problems: Problems) -> tuple[str, ...]:
    """The ``pose`` column of a file read by header name (targets, TCP poses); default "1", "2", ..."""
    if "pose" not in cells.header:
        return tuple(str(i + 1) for i in range(len(cells)))
    return pose_id_column(cells, problems, cells.header.index("pose"))


def header_payload(cells: CsvFile, problems: Problems) -> Array | None:
    """The ``payload_kg`` column of a file read by header name, every row filled and >= 0; None without it."""
    if "payload_kg" not in cells.header:
        return None
    k = cells.header.index("payload_kg")
    values = cells.numbers(k, problems)[0]
    check_payload(values, k, problems)
    return values


def check_payload(values: Array, column: int, problems: Problems) -> None:
    """A payload below 0 kg."""
    problems.add(values < 0.0, column, lambda row: f"payload must be >= 0, got {values[row]:g}", "payload_kg")
