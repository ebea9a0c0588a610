"""A CSV file's bytes cut into lines and cells with numpy: offsets, no Python object per line or cell.

The scans run over the bytes in slices of :data:`_SLICE`, so that no temporary is as large as the file;
offsets are 32-bit in a file below 2 GiB (:func:`offset_type`).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
from numpy.lib.stride_tricks import as_strided

from ..exceptions import InputError

Index = npt.NDArray[np.intp]
Bytes = npt.NDArray[np.uint8]
Mask = npt.NDArray[np.bool_]

_NEWLINE, _COMMA, _CR, _QUOTE = (ord(c) for c in '\n,\r"')
BLANKS = " \t\r\x0b\x0c"  # what a cell loses at its edges (not str.strip()'s: \x1c-\x1f, U+00A0, U+3000, ...)
BLANK = np.zeros(256, dtype=bool)
BLANK[[ord(c) for c in BLANKS]] = True
_SLICE = 1 << 20  # bytes scanned at once
SCANNED = (
    b"\n",
    b",",
    b'"\r',
    b" \t\x0b\x0c",
)  # what a file is scanned for: line breaks, commas, quoted rows, blanks


def offset_type(size: int) -> type[np.signedinteger]:
    """The integer type of offsets into ``size`` bytes: 32 bits below 2 GiB."""
    return np.int32 if size < 2**31 - 1 else np.int64


def find(view: Bytes, *groups: bytes) -> list[Index]:
    """For each group of byte values, the offsets of the bytes of ``view`` that are one of them, ascending.

    One pass over ``view``: each slice is compared with every group while it is in the cache.
    """
    kind, parts = offset_type(len(view)), [[] for _ in groups]
    for at in range(0, len(view), _SLICE):
        part = view[at : at + _SLICE]
        for found, values in zip(parts, groups, strict=True):
            if not values:  # a group none of whose bytes the file has
                continue
            hit = part == values[0]
            for value in values[1:]:
                hit |= part == value
            found.append(np.flatnonzero(hit).astype(kind) + kind(at))
    return [np.concatenate(found) if found else np.zeros(0, dtype=kind) for found in parts]


def line_bounds(view: Bytes, breaks: Index) -> tuple[Index, Index]:
    """First byte and end (line break and trailing carriage returns excluded) of each line, shape (L,) each.

    Args:
        view: The file's bytes.
        breaks: The offsets of its line breaks (:func:`find`).
    """
    kind = breaks.dtype.type
    starts = np.concatenate(([kind(0)], breaks + kind(1)))
    ends = np.concatenate((breaks, [kind(len(view))]))
    if len(view) and view[-1] == _NEWLINE:  # no empty last line after the final break
        starts, ends = starts[:-1], ends[:-1]
    while True:
        cr = (ends > starts) & (view.take(np.maximum(ends - 1, 0), mode="clip") == _CR)
        if not cr.any():
            return starts, ends
        ends = ends - cr


def first_non_blank(view: Bytes, starts: Index, ends: Index) -> Index:
    """Offset of each line's first byte that is not a blank (``ends`` for a blank line)."""
    lead = starts.copy()
    todo = np.flatnonzero((lead < ends) & BLANK[view.take(lead, mode="clip")])
    while len(todo):
        lead[todo] += 1
        todo = todo[(lead[todo] < ends[todo]) & BLANK[view.take(lead[todo], mode="clip")]]
    return lead


def split_special(line: bytes, path: Path | None, number: int) -> list[str]:
    """A line's cells by the csv module (quotes), blanks stripped (:data:`BLANKS`, as a plain row's)."""
    try:
        return [cell.strip(BLANKS) for cell in next(csv.reader([line.decode("utf-8")], strict=True))]
    except csv.Error as err:
        raise InputError(f"invalid CSV: {err}", path=path, line=number) from err


@dataclass(frozen=True, eq=False)
class Cuts:
    """Where the cells of the data rows are: a row's commas, or its cells cut by the csv module.

    Attributes:
        commas: Offset of each comma of a plain row from the row's first byte, shape (M, C - 1), in the
            smallest integer type that holds the longest row (a byte for most files); 0 in another row.
        plain: Where a row is cut at its commas (no quote, no carriage return, the header's cell count).
        starts, ends: Each row's first byte and end, shape (M,) each.
        quoted: (first, end) of each cell of a row with a quote or a carriage return (cut by the csv
            module, its cells appended to the buffer), by row; only rows with the header's cell count.
        n_columns: The header's cell count.
        blank_rows: The rows with a blank byte (a cell of theirs may need stripping), ascending.
    """

    commas: Index
    plain: npt.NDArray[np.bool_]
    starts: Index
    ends: Index
    quoted: dict[int, Index]
    n_columns: int
    blank_rows: Index

    def bounds(self, buffer: Bytes, column: int) -> tuple[Index, Index]:
        """First and end offsets of the cells of ``column`` in ``buffer``, blanks stripped, shape (M,) each.

        A row with another cell count than the header's has an empty cell (first == end == 0).
        """
        m, last = len(self.starts), self.n_columns - 1
        rows = slice(None) if self.plain.all() else np.flatnonzero(self.plain)
        start = self.starts[rows]
        first, end = (
            np.zeros(m, dtype=self.starts.dtype),
            np.zeros(m, dtype=self.starts.dtype),
        )
        first[rows] = start if column == 0 else start + self.commas[rows, column - 1] + 1
        end[rows] = self.ends[rows] if column == last else start + self.commas[rows, column]
        for row, cells in self.quoted.items():
            first[row], end[row] = cells[column]
        rows = np.union1d(
            self.blank_rows,
            np.fromiter(self.quoted, dtype=np.intp, count=len(self.quoted)),
        )
        if len(rows):  # only a row with a blank byte has a cell to strip (a quoted one: its cells' own bytes)
            some_first, some_end = first[rows], end[rows]
            _strip(buffer, some_first, some_end)
            first[rows], end[rows] = some_first, some_end
        return first, end


def cut_rows(
    view: Bytes,
    starts: Index,
    ends: Index,
    lines: Index,
    n_columns: int,
    path: Path | None,
    found: list[Index],
) -> tuple[Bytes, Cuts, Index]:
    """The data cells: buffer, where its cells are, and the cell count of each row (M,).

    A row with a quote or a carriage return inside is cut by the csv module; its cells are appended to the
    buffer. The others are cut at their commas.

    Args:
        found: The offsets (:func:`find`) of the file's commas, of its quotes and carriage returns, and of
            its blanks (:data:`SCANNED`).
    """
    commas, specials, blanks = found
    row_commas = np.searchsorted(commas, starts).astype(commas.dtype)
    counts = (np.searchsorted(commas, ends) - row_commas + 1).astype(commas.dtype)  # 32 bits below 2 GiB
    special, blank_rows = (
        _rows_with(specials, starts, ends),
        _rows_with(blanks, starts, ends),
    )
    extra: list[bytes] = []
    quoted: dict[int, Index] = {}
    offset = len(view)
    for r in special.tolist():
        cells = split_special(bytes(view[starts[r] : ends[r]]), path, int(lines[r]))
        bounds = []
        for cell in cells:
            raw = cell.encode("utf-8")
            bounds.append((offset, offset + len(raw)))
            extra.append(raw)
            offset += len(raw)
        if len(cells) == n_columns:
            quoted[r] = np.array(bounds)
        counts[r] = len(cells)
    buffer = np.concatenate((view, np.frombuffer(b"".join(extra), dtype=np.uint8))) if extra else view
    plain = counts == n_columns
    plain[special] = False
    kind = offset_type(len(buffer))
    cuts = Cuts(
        _row_commas(commas, row_commas, starts, ends, plain, n_columns),
        plain,
        starts.astype(kind),
        ends.astype(kind),
        quoted,
        n_columns,
        blank_rows,
    )
    return buffer, cuts, counts


def _row_commas(commas: Index, at: Index, starts: Index, ends: Index, plain: Mask, n_columns: int) -> Index:
    """The commas of each plain row as offsets from its first byte, shape (M, C - 1) (:attr:`Cuts.commas`)."""
    longest = int((ends - starts).max(initial=0))
    kind = np.uint8 if longest < 2**8 else np.uint16 if longest < 2**16 else offset_type(longest)
    offsets = np.zeros((len(starts), max(n_columns - 1, 0)), dtype=kind)
    rows = slice(None) if plain.all() else np.flatnonzero(plain)
    at, start = at[rows], starts[rows]
    for k in range(n_columns - 1):  # a plain row has its C - 1 commas in a run from its first
        offsets[rows, k] = commas[at + k] - start
    return offsets


def _rows_with(found: Index, starts: Index, ends: Index) -> Index:
    """The rows (of first bytes ``starts`` and ends ``ends``) with a byte at one of the offsets ``found``."""
    if not len(found) or not len(starts):
        return np.zeros(0, dtype=np.intp)
    row_of = np.searchsorted(starts, found, side="right") - 1
    inside = (row_of >= 0) & (found < ends[np.maximum(row_of, 0)])
    return np.unique(row_of[inside])


def _strip(buffer: Bytes, first: Index, end: Index) -> None:
    """Move ``first`` and ``end`` (of one column) past the blanks at either side of each cell, in place."""
    todo = np.flatnonzero((first < end) & BLANK[buffer.take(first, mode="clip")])
    while len(todo):
        first[todo] += 1
        todo = todo[(first[todo] < end[todo]) & BLANK[buffer.take(first[todo], mode="clip")]]
    todo = np.flatnonzero((first < end) & BLANK[buffer.take(end - 1, mode="clip")])
    while len(todo):
        end[todo] -= 1
        todo = todo[(first[todo] < end[todo]) & BLANK[buffer.take(end[todo] - 1, mode="clip")]]


def gather(buffer: Bytes, offsets: Index, width: int) -> Bytes:
    """The ``width`` bytes of ``buffer`` from each offset, shape (M, width); bytes outside the buffer are NUL."""
    size = len(buffer)
    if size < width:  # a tiny buffer: every row by the index
        index = offsets[:, None].astype(np.intp) + np.arange(width)
        return np.where((index >= 0) & (index < size), buffer.take(index, mode="clip"), 0).astype(np.uint8)
    windows = as_strided(buffer, shape=(size - width + 1, width), strides=(1, 1), writeable=False)
    chars = windows[np.clip(offsets, 0, size - width)]  # one copy of `width` bytes a row: the windows are a view
    outside = np.flatnonzero((offsets < 0) | (offsets > size - width))  # a cell at either end of the buffer
    if len(outside):
        index = offsets[outside][:, None].astype(np.intp) + np.arange(width)
        chars[outside] = np.where((index >= 0) & (index < size), buffer.take(index, mode="clip"), 0)
    return chars


__all__ = [
    "BLANK",
    "BLANKS",
    "Cuts",
    "cut_rows",
    "find",
    "first_non_blank",
    "gather",
    "line_bounds",
    "offset_type",
    "split_special",
]
