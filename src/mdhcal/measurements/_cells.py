"""The cells of a CSV file, a column at a time with numpy, and the one rule for a number in a cell.

Every CSV mdhcal reads (measurements, joint targets, working poses, planned poses) is cut here, by
:func:`read_csv`: UTF-8 with or without a byte-order mark; lines that start with ``#`` are comments (they
count for line numbers), blank lines are skipped; the first other line is the header, each later one a row.
A row is cut at its commas (a row with a double quote by the csv module's quoting rules), and each cell
loses its surrounding blanks. The cells stay bytes in one buffer, as (first, end) offsets, shape (M, C):
no Python object per cell.

A number cell (:meth:`CsvFile.numbers`) holds an ASCII decimal ``[+-]digits[.digits][(e|E)[+-]digits]``:
no underscore (``1_0``), no digit of another script (Arabic-Indic, full-width), no hex, ``nan`` or
``inf``. Each check marks the rows where it fails in a :class:`Problems`, which raises the first bad cell
in file order (line, then column), with the file, the line and the column.
"""

from __future__ import annotations

import codecs
import csv
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._text import brief, decode_text, read_bytes
from ..exceptions import InputError

Array = npt.NDArray[np.float64]
Index = npt.NDArray[np.intp]
Mask = npt.NDArray[np.bool_]

_NEWLINE, _COMMA, _CR, _HASH, _QUOTE = (ord(c) for c in '\n,\r#"')
_BLANK = np.zeros(256, dtype=bool)
_BLANK[[ord(c) for c in " \t\r\x0b\x0c"]] = True  # what strip() removes from an ASCII cell
_NUMERIC = np.zeros(256, dtype=bool)
_NUMERIC[[0, *b"0123456789.+-eE"]] = True  # the alphabet of the number rule, and the padding NUL
_NUMBER_RE = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NONFINITE_RE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)
_MAX_NUMBER = 64  # widest number column converted at once; a wider one is read one cell at a time


class Problems:
    """The first problem of a file in file order: checks add where they fail, :meth:`raise_first` raises it."""

    def __init__(self, table: CsvFile) -> None:
        self.table = table
        self._first: tuple[tuple[int, int], str, str | None] | None = None

    def add(self, bad: Mask, column: int, reason: Callable[[int], str], field: str | None = None) -> None:
        """Rows where a check fails, in ``column`` (the order within a line; -1 before every cell).

        Args:
            bad: Shape (M,), True where the check fails.
            column: 0-based column of the cell, or -1 for a row-level problem.
            reason: The message for the first failing row (its 0-based index).
            field: What the error names; default the column's header cell.
        """
        rows = np.flatnonzero(bad)
        if not len(rows):
            return
        key = (int(rows[0]), column)
        if self._first is None or key < self._first[0]:
            name = field if field is not None else (self.table.header[column] if column >= 0 else None)
            self._first = (key, reason(key[0]), name)

    def raise_first(self) -> None:
        """Raise the first problem added, naming the file, its line and its column; nothing when none was."""
        if self._first is not None:
            (row, _), reason, field = self._first
            raise InputError(reason, path=self.table.path, line=int(self.table.lines[row]), field=field)


@dataclass(frozen=True, eq=False)
class CsvFile:
    """A CSV file cut into cells.

    Attributes:
        path: The file named in errors, or None.
        header_line: 1-based line of the header.
        header: The header cells, blanks stripped.
        comments: (1-based line, text) of each comment line, the text stripped.
        lines: 1-based line of each data row, shape (M,).
        counts: The number of cells in each row, shape (M,).
        buffer: The cells' bytes.
        first, end: Offsets of each cell in ``buffer``, shape (M, C); empty in a row with another count.
    """

    path: Path | None
    header_line: int
    header: tuple[str, ...]
    comments: tuple[tuple[int, str], ...]
    lines: Index
    counts: Index
    buffer: npt.NDArray[np.uint8]
    first: Index
    end: Index

    def __len__(self) -> int:
        return len(self.lines)

    def check_counts(self, problems: Problems) -> None:
        """A row with another cell count than the header: before any cell of that row."""
        n = len(self.header)
        bad = self.counts != n
        if bad.any():
            count = int(self.counts[int(np.argmax(bad))])
            field = self.header[count] if count < n else None
            problems.add(bad, -1, lambda row: f"expected {n} cells as in the header, got {self.counts[row]}", field)

    def strings(self, column: int) -> npt.NDArray[np.bytes_]:
        """The cells of ``column`` as a bytes array, shape (M,)."""
        first, length = self.first[:, column], self.end[:, column] - self.first[:, column]
        width = max(1, int(length.max(initial=0)))
        if width > 4096:  # a long text cell: one Python object each, the array would be too wide
            return np.array([bytes(self.buffer[a:b]) for a, b in zip(first, first + length, strict=True)], dtype=object)
        offsets = np.arange(width)
        inside = offsets < length[:, None]
        chars = np.where(inside, self.buffer.take(first[:, None] + offsets, mode="clip"), 0).astype(np.uint8)
        return chars.view(f"S{width}").ravel()

    def texts(self, column: int) -> list[str]:
        """The cells of ``column`` as Python strings."""
        return [value.decode("utf-8") for value in self.strings(column).tolist()]

    def empty(self, column: int) -> Mask:
        """Where the cells of ``column`` are empty, shape (M,)."""
        return self.end[:, column] == self.first[:, column]

    def numbers(self, column: int, problems: Problems, *, required: bool = True) -> tuple[Array, Mask]:
        """The cells of ``column`` read by the number rule: values (NaN where empty or bad), and where empty.

        A cell that breaks the rule, and an empty one when ``required``, is added to ``problems``.
        """
        empty = self.empty(column)
        if required:
            problems.add(empty, column, lambda row: "empty cell")
        strings = self.strings(column)
        values = np.full(len(strings), np.nan)
        if strings.dtype == object or strings.itemsize > _MAX_NUMBER:  # a long cell: the rule one cell at a time
            texts = [cell.decode("utf-8", "replace") for cell in strings.tolist()]
            ok = np.array([_NUMBER_RE.fullmatch(text) is not None for text in texts], dtype=bool) & ~empty
            values[ok] = [float(text) for text, good in zip(texts, ok, strict=True) if good]
        else:
            chars = strings.view(np.uint8).reshape(len(strings), -1)
            ok = np.all(_NUMERIC[chars], axis=1) & ~empty
            try:
                values[ok] = strings[ok].astype(float)  # float()'s grammar on the rule's alphabet, float()'s rounding
            except ValueError:  # a cell like '1.0.1' or '+-1': find them one by one
                ok &= np.array([_NUMBER_RE.fullmatch(s.decode("ascii", "replace")) is not None for s in strings])
                values[ok] = strings[ok].astype(float)
        finite = np.isfinite(values)
        bad = ~empty & ~finite
        if bad.any():
            problems.add(bad, column, lambda row: _number_problem(strings[row]))
        return np.where(finite, values, np.nan), empty


def _number_problem(cell: bytes) -> str:
    """Why ``cell`` (not empty) breaks the number rule."""
    text = cell.decode("utf-8", "replace")
    if _NONFINITE_RE.fullmatch(text) or _NUMBER_RE.fullmatch(text):  # 1e999 is a number, but not a finite one
        return f"value is not finite: {brief(text)}"
    return f"not a number: {brief(text)}"


def read_csv_file(path: Path, text: str | None = None) -> CsvFile:
    """:func:`read_csv` of the file ``path``, or of ``text`` (standard input) with ``path`` only naming it.

    Raises:
        InputError: when the file cannot be read, or as :func:`read_csv`.
    """
    if text is not None:
        return read_csv(text.encode("utf-8"), path)
    return read_csv(read_bytes(path), path)


def read_csv(content: bytes, path: Path | None) -> CsvFile:
    """Cut a CSV file's bytes into its header, comments and data cells (rules in the module docstring).

    Raises:
        InputError: the file is not UTF-8, has no header row, or a quoted row breaks the csv module's rules.
    """
    text = decode_text(content, path, encoding="utf-8-sig")  # the check that it is UTF-8
    data = content[len(codecs.BOM_UTF8) :] if content.startswith(codecs.BOM_UTF8) else content
    if b"\r" in data.rstrip(b"\r") and b"\n" not in data:
        raise InputError(
            "the lines end in a carriage return alone (old Mac line ends): mdhcal reads lines that end in LF "
            "or CR LF (save the file with those)",
            path=path,
        )
    view = np.frombuffer(data, dtype=np.uint8)
    starts, ends = _line_bounds(view)
    lead = _first_non_blank(view, starts, ends)
    blank = lead >= ends
    comment = ~blank & (view.take(np.minimum(lead, len(view) - 1), mode="clip") == _HASH)
    content_lines = np.flatnonzero(~blank & ~comment)
    comments = tuple(
        (int(k) + 1, bytes(view[starts[k] : ends[k]]).decode("utf-8").strip()) for k in np.flatnonzero(comment)
    )
    if not len(content_lines):
        raise InputError("no header row", path=path)
    head, rows = int(content_lines[0]), content_lines[1:]
    header = tuple(_split_special(bytes(view[starts[head] : ends[head]]), path, head + 1))
    _check_separator(header, path, head + 1)
    del text
    buffer, first, end, counts = _cut_rows(view, starts[rows], ends[rows], rows + 1, len(header), path)
    return CsvFile(path, head + 1, header, comments, rows + 1, counts, buffer, first, end)


def _check_separator(header: tuple[str, ...], path: Path | None, line: int) -> None:
    """Refuse a header of one cell that another separator (';', a tab, '|') cuts into several: not one column.

    Raises:
        InputError: naming the separator the file seems to use.
    """
    if len(header) != 1:
        return
    for separator, name in ((";", "';'"), ("\t", "tabs"), ("|", "'|'")):
        if len([cell for cell in header[0].split(separator) if cell.strip()]) > 1:
            raise InputError(
                f"the file seems separated by {name}: mdhcal reads commas (save it as comma-separated values)",
                path=path,
                line=line,
            )


def _line_bounds(view: npt.NDArray[np.uint8]) -> tuple[Index, Index]:
    """First byte and end (line break and trailing carriage returns excluded) of each line, shape (L,) each."""
    breaks = np.flatnonzero(view == _NEWLINE)
    starts = np.concatenate(([0], breaks + 1))
    ends = np.concatenate((breaks, [len(view)]))
    if len(view) and view[-1] == _NEWLINE:  # no empty last line after the final break
        starts, ends = starts[:-1], ends[:-1]
    while True:
        cr = (ends > starts) & (view.take(np.maximum(ends - 1, 0), mode="clip") == _CR)
        if not cr.any():
            return starts, ends
        ends = ends - cr


def _first_non_blank(view: npt.NDArray[np.uint8], starts: Index, ends: Index) -> Index:
    """Offset of each line's first byte that is not a blank (``ends`` for a blank line)."""
    lead = starts.copy()
    todo = np.flatnonzero((lead < ends) & _BLANK[view.take(lead, mode="clip")])
    while len(todo):
        lead[todo] += 1
        todo = todo[(lead[todo] < ends[todo]) & _BLANK[view.take(lead[todo], mode="clip")]]
    return lead


def _split_special(line: bytes, path: Path | None, number: int) -> list[str]:
    """A line's cells by the csv module (quotes), blanks stripped."""
    try:
        return [cell.strip() for cell in next(csv.reader([line.decode("utf-8")], strict=True))]
    except csv.Error as err:
        raise InputError(f"invalid CSV: {err}", path=path, line=number) from err


def _cut_rows(
    view: npt.NDArray[np.uint8], starts: Index, ends: Index, lines: Index, n_columns: int, path: Path | None
) -> tuple[npt.NDArray[np.uint8], Index, Index, Index]:
    """The data cells: buffer, first and end offsets (M, C), and the cell count of each row (M,).

    A row with a quote or a carriage return inside is cut by the csv module; its cells are appended to the
    buffer. The others are cut at their commas. Cells lose their blanks.
    """
    m = len(starts)
    commas = np.flatnonzero(view == _COMMA)
    counts = np.searchsorted(commas, ends) - np.searchsorted(commas, starts) + 1
    special_bytes = np.flatnonzero((view == _QUOTE) | (view == _CR))
    row_of = np.searchsorted(starts, special_bytes, side="right") - 1
    inside = (row_of >= 0) & (special_bytes < ends[np.maximum(row_of, 0)])
    special = np.unique(row_of[inside])
    extra: list[bytes] = []
    extra_cells: dict[int, list[tuple[int, int]]] = {}
    offset = len(view)
    for r in special.tolist():
        cells = _split_special(bytes(view[starts[r] : ends[r]]), path, int(lines[r]))
        bounds = []
        for cell in cells:
            raw = cell.encode("utf-8")
            bounds.append((offset, offset + len(raw)))
            extra.append(raw)
            offset += len(raw)
        extra_cells[r] = bounds
        counts[r] = len(cells)
    buffer = np.concatenate((view, np.frombuffer(b"".join(extra), dtype=np.uint8))) if extra else view
    first = np.zeros((m, n_columns), dtype=np.intp)
    end = np.zeros((m, n_columns), dtype=np.intp)
    plain = counts == n_columns
    plain[special] = False
    rows = np.flatnonzero(plain)
    if len(rows) and n_columns > 1:
        at = np.searchsorted(commas, starts[rows])
        row_commas = commas[at[:, None] + np.arange(n_columns - 1)]
        first[rows] = np.column_stack((starts[rows], row_commas + 1))
        end[rows] = np.column_stack((row_commas, ends[rows]))
    elif len(rows):
        first[rows, 0], end[rows, 0] = starts[rows], ends[rows]
    for r, bounds in extra_cells.items():
        if len(bounds) == n_columns:
            first[r], end[r] = np.array(bounds).T
    _strip(buffer, first, end)
    return buffer, first, end, counts


def _strip(buffer: npt.NDArray[np.uint8], first: Index, end: Index) -> None:
    """Move ``first`` and ``end`` past the blanks at either side of each cell, in place."""
    flat_first, flat_end = first.reshape(-1), end.reshape(-1)
    todo = np.flatnonzero((flat_first < flat_end) & _BLANK[buffer.take(flat_first, mode="clip")])
    while len(todo):
        flat_first[todo] += 1
        todo = todo[(flat_first[todo] < flat_end[todo]) & _BLANK[buffer.take(flat_first[todo], mode="clip")]]
    todo = np.flatnonzero((flat_first < flat_end) & _BLANK[buffer.take(flat_end - 1, mode="clip")])
    while len(todo):
        flat_end[todo] -= 1
        todo = todo[(flat_first[todo] < flat_end[todo]) & _BLANK[buffer.take(flat_end[todo] - 1, mode="clip")]]


__all__ = ["CsvFile", "Problems", "read_csv"]
