"""The reader's fast path: the data rows of a regular CSV file, parsed a column at a time with numpy.

The careful parser of :mod:`.reader` reads one row at a time into Python objects and names the first bad cell;
at a million rows that costs minutes and gigabytes. Most files are regular: ASCII, no quotes, no comments or blank
lines after the header, every row as many cells as the header. For those, :func:`find_body` says where the rows are
and :func:`read_rows` cuts them into cells with numpy, converts whole columns at once and checks them with the
careful parser's rules, giving the same values (the same IEEE operations on the same numbers).

The fast path never words an error. Whatever it doubts (an unusual byte, an empty or non-finite cell, a joint past
its limit, a duplicate id, ...) raises :class:`Doubt`, and the careful parser reads the file: it alone says what is
wrong, and where.
"""

from __future__ import annotations

import codecs
import csv
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..model.mdh import MdhTable
from ..units import MM, SI_FACTORS
from ._layout import _Layout
from ._units import _LIMIT_TOL, SET_NAMES

Array = npt.NDArray[np.float64]
Index = npt.NDArray[np.intp]

_CHUNK_ROWS = 1 << 15  # rows cut into cells at a time: bounds the scratch memory
_CHUNK_BYTES = 1 << 24  # bytes searched for line breaks at a time
_MAX_CELL = 64  # longest number the fast path converts (longer ones are read carefully)
_MAX_TEXT = 1024  # longest cell it cuts out (a pose id)
_NEWLINE, _COMMA, _CR = ord("\n"), ord(","), ord("\r")
# Bytes the careful parser treats specially in a data row: quotes, comments, control characters, non-ASCII.
_IRREGULAR = np.ones(256, dtype=bool)
_IRREGULAR[[*range(0x20, 0x7F), ord("\t"), _NEWLINE, _CR]] = False
_IRREGULAR[[ord('"'), ord("#")]] = True
_BLANK = np.zeros(256, dtype=bool)
_BLANK[[ord(" "), ord("\t")]] = True  # what str.strip() removes from a cell of printable ASCII and tabs
_NUMERIC = np.zeros(256, dtype=bool)
_NUMERIC[[0, *b"0123456789.+-eE"]] = True  # what the number pattern allows, and the padding NUL


class Doubt(Exception):
    """The fast path cannot vouch for the rows up to byte ``end``: the careful parser must read them."""

    def __init__(self, end: int) -> None:
        super().__init__(end)
        self.end = end


@dataclass(frozen=True)
class Body:
    """Where a regular file's header and data rows are (byte offsets into the file's content)."""

    text_start: int  # after the byte-order mark, if any
    header_end: int  # the end of the header line (its line break)
    starts: Index  # first byte of each data row, shape (M,)
    ends: Index  # end of each data row, line break and carriage return excluded, shape (M,)


def find_body(content: bytes) -> Body | None:
    """The header and the data rows of ``content``, or None when the file is not regular.

    Regular: the lines before the header decode as UTF-8; after it, only printable ASCII and tabs (no quotes, no
    ``#``), line breaks ``\\n`` or ``\\r\\n``, no line longer than the csv module's field limit, and one row or more.
    Blank lines after the header are not refused here: :func:`read_rows` finds them by their cell count.
    """
    text_start = len(codecs.BOM_UTF8) if content.startswith(codecs.BOM_UTF8) else 0
    header_end = _header_end(content, text_start)
    view = np.frombuffer(content, dtype=np.uint8)
    if header_end is None or not _regular(view, header_end):
        return None
    end = len(content)
    while end > header_end and content[end - 1] in b" \t\r\n":  # trailing blank lines are no rows
        end -= 1
    if end <= header_end + 1:
        return None
    breaks = _positions(view, header_end + 1, end, _NEWLINE)
    starts = np.concatenate(([header_end + 1], breaks + 1))
    ends = np.concatenate((breaks, [end]))
    ends -= view[np.maximum(ends - 1, 0)] == _CR
    if int(np.max(ends - starts)) >= csv.field_size_limit():
        return None
    return Body(text_start, header_end, starts, ends)


def _regular(view: npt.NDArray[np.uint8], start: int) -> bool:
    """No irregular byte from ``start`` on, and a line break after every carriage return."""
    for a in range(start, len(view), _CHUNK_BYTES):
        chunk = view[a : a + _CHUNK_BYTES]
        if _IRREGULAR[chunk].any():
            return False
        after = np.flatnonzero(chunk == _CR) + a + 1
        if len(after) and (after[-1] >= len(view) or np.any(view[after] != _NEWLINE)):
            return False
    return True


def _header_end(content: bytes, pos: int) -> int | None:
    """Offset of the line break after the header (the first line neither blank nor a comment)."""
    while pos < len(content):
        end = content.find(b"\n", pos)
        end = len(content) if end < 0 else end
        try:
            stripped = content[pos:end].decode("utf-8").rstrip("\r").strip()
        except UnicodeDecodeError:
            return None
        if stripped and not stripped.startswith("#"):
            return end
        pos = end + 1
    return None


def _positions(view: npt.NDArray[np.uint8], start: int, end: int, byte: int) -> Index:
    """Offsets of ``byte`` in ``view[start:end]``, searched a chunk at a time."""
    found = [np.flatnonzero(view[a : min(a + _CHUNK_BYTES, end)] == byte) + a for a in range(start, end, _CHUNK_BYTES)]
    return np.concatenate(found) if found else np.zeros(0, dtype=np.intp)


def read_rows(content: bytes, body: Body, layout: _Layout, table: MdhTable) -> Rows:
    """The data rows, checked; :meth:`Rows.fields` makes them keyword arguments of :class:`MeasurementSet`.

    Raises:
        Doubt: at the first chunk of rows with something the careful parser must look at.
    """
    view = np.frombuffer(content, dtype=np.uint8)
    m = len(body.starts)
    rows = Rows(layout, m)
    for r0 in range(0, m, _CHUNK_ROWS):
        r1 = min(r0 + _CHUNK_ROWS, m)
        try:
            rows.fill(slice(r0, r1), _Cells(view, body.starts[r0:r1], body.ends[r0:r1], len(layout.names)), table)
        except (_Reject, ValueError):  # ValueError: a cell numpy cannot convert
            raise Doubt(int(body.starts[r1]) if r1 < m else len(content)) from None
    if rows.ids and len(np.unique(np.concatenate(rows.ids))) != m:  # a duplicate pose id somewhere
        raise Doubt(len(content))
    return rows


class _Reject(Exception):
    """A check of the careful parser failed, or might: the chunk is doubted."""


def _require(condition: bool | np.bool_) -> None:
    if not condition:
        raise _Reject


class _Cells:
    """The cells of a chunk of R rows: first and end byte of each, blanks stripped, shape (R, C) each."""

    def __init__(self, view: npt.NDArray[np.uint8], starts: Index, ends: Index, n_columns: int) -> None:
        commas = _positions(view, int(starts[0]), int(ends[-1]), _COMMA)
        per_row = np.searchsorted(commas, ends) - np.searchsorted(commas, starts)
        _require(np.all(per_row == n_columns - 1))  # also refuses blank lines
        commas = commas.reshape(len(starts), n_columns - 1)
        self.view = view
        self.first = np.column_stack((starts, commas + 1))
        self.end = np.column_stack((commas, ends))
        for _ in range(_MAX_CELL):  # strip blanks (each pass removes one from either side)
            lead = (self.first < self.end) & _BLANK[view.take(self.first, mode="clip")]
            trail = (self.first < self.end) & _BLANK[view.take(self.end - 1, mode="clip")]
            if not (lead.any() or trail.any()):
                break
            self.first += lead
            self.end -= trail & (self.first < self.end)
        else:
            raise _Reject

    def strings(self, column: int) -> npt.NDArray[np.bytes_]:
        """The cells of ``column`` as a bytes array, shape (R,)."""
        first, length = self.first[:, column], self.end[:, column] - self.first[:, column]
        width = max(1, int(length.max()))
        _require(width <= _MAX_TEXT)
        offsets = np.arange(width)
        inside = offsets < length[:, None]
        chars = np.where(inside, self.view.take(first[:, None] + offsets, mode="clip"), 0).astype(np.uint8)
        return chars.view(f"S{width}").ravel()  # a bytes array drops the padding NULs (no cell holds one)

    def numbers(self, column: int) -> tuple[Array, npt.NDArray[np.bool_]]:
        """The cells of ``column`` as numbers (NaN where empty) and where they are empty, shape (R,) each."""
        strings = self.strings(column)
        _require(strings.itemsize <= _MAX_CELL)
        chars = strings.view(np.uint8).reshape(len(strings), -1)
        _require(np.all(_NUMERIC[chars]))  # digits, point, signs, exponent: the number pattern's alphabet
        empty = chars[:, 0] == 0
        strings[empty] = b"0"
        values = strings.astype(float)  # as float(): the same grammar on that alphabet, the same rounding
        values[empty] = np.nan
        _require(np.all(np.isfinite(values[~empty])))
        return values, empty


class Rows:
    """The arrays being filled, a chunk of rows at a time, with the careful parser's checks and arithmetic."""

    def __init__(self, layout: _Layout, m: int) -> None:
        self.layout = layout
        n, s = len(layout.joints), len(layout.spheres)
        self.q = np.empty((m, n))
        self.points = np.empty((m, s, 3))
        self.sphere_sigma = np.empty((m, s)) if layout.sphere_sigmas else None
        optional = ("payload_kg", "temperature_c", "sigma_mm")
        self.numbers = {name: np.empty(m) for name in optional if name in layout.optional}
        self.ids: list[npt.NDArray[np.bytes_]] = []  # bytes arrays: Python strings only once the file's bytes are gone
        self.sets: list[npt.NDArray[np.bytes_]] = []

    def fill(self, rows: slice, cells: _Cells, table: MdhTable) -> None:
        self._joints(rows, cells, table)
        self._spheres(rows, cells)
        optional = self.layout.optional
        for name, values in self.numbers.items():
            number, empty = cells.numbers(optional[name])
            _require(not empty.any())
            _require(not (name == "payload_kg" and np.any(number < 0.0)))
            _require(not (name == "sigma_mm" and np.any(number <= 0.0)))
            values[rows] = number
        if "pose" in optional:
            ids = cells.strings(optional["pose"])
            _require(np.all(ids != b""))
            self.ids.append(ids)
        if "set" in optional:
            sets = cells.strings(optional["set"])
            _require(np.all(np.isin(sets, [b"", *(name.encode() for name in SET_NAMES)])))
            self.sets.append(sets)

    def _joints(self, rows: slice, cells: _Cells, table: MdhTable) -> None:
        raw = np.empty((rows.stop - rows.start, len(self.layout.joints)))
        for j, (k, unit) in enumerate(zip(self.layout.joints, self.layout.joint_units, strict=True)):
            values, empty = cells.numbers(k)
            _require(not empty.any())
            raw[:, j] = values * SI_FACTORS[unit]
        if table.controller_map is None:
            model = raw
        else:  # one row at a time, as the careful parser maps them: the same rounding
            model = np.array([table.to_model_joints(row) for row in raw]).reshape(raw.shape)
        for j, link in enumerate(table.links):
            _require(not np.any(model[:, j] < link.q_min - _LIMIT_TOL))
            _require(not np.any(model[:, j] > link.q_max + _LIMIT_TOL))
        self.q[rows] = model

    def _spheres(self, rows: slice, cells: _Cells) -> None:
        layout = self.layout
        factor = SI_FACTORS[layout.point_unit]
        for s, columns in enumerate(layout.spheres):
            read = [cells.numbers(k) for k in columns]
            empty = read[0][1]
            _require(all(np.array_equal(e, empty) for _, e in read))  # a sphere is given whole or not at all
            _require(layout.numbered or not empty.any())
            for axis, (values, _) in enumerate(read):
                self.points[rows, s, axis] = values * factor
            if self.sphere_sigma is not None:
                sigma, no_sigma = cells.numbers(layout.sphere_sigmas[s])
                _require(np.array_equal(no_sigma, empty) and np.all(sigma[~empty] > 0.0))
                self.sphere_sigma[rows, s] = sigma * MM
        _require(not np.any(np.all(np.isnan(self.points[rows, :, 0]), axis=1)))  # some sphere seen at each pose

    def fields(self, header_line: int) -> dict:
        """Keyword arguments of :class:`MeasurementSet`, all but frame and source (the header on ``header_line``)."""
        m = len(self.q)
        sigma = self.sphere_sigma
        if sigma is None and "sigma_mm" in self.numbers:
            sigma = self.numbers["sigma_mm"] * MM
        ids = tuple(np.concatenate(self.ids).astype(str).tolist()) if self.ids else tuple(str(i + 1) for i in range(m))
        sets = ("",) * m
        if self.sets:  # one string object per set name, as many references as rows
            names, which = np.unique(np.concatenate(self.sets), return_inverse=True)
            sets = tuple(np.array([name.decode() for name in names], dtype=object)[which].tolist())
        return {
            "q": self.q,
            "points": self.points,
            "pose_ids": ids,
            "sets": sets,
            "payload_kg": self.numbers.get("payload_kg", np.zeros(m)),
            "temperature_c": self.numbers.get("temperature_c"),
            "sigma": sigma,
            "lines": tuple(range(header_line + 1, header_line + 1 + m)),
        }
