"""The cells of a CSV file, a column at a time with numpy, and the one rule for a number in a cell.

Every CSV mdhcal reads (measurements, joint targets, working poses, planned poses) is cut here, by
:func:`read_csv`: UTF-8 with or without a byte-order mark; lines that start with ``#`` are comments (they
count for line numbers), blank lines are skipped; the first other line is the header, each later one a row.
A row is cut at its commas (a row with a double quote by the csv module's quoting rules), and each cell
loses its surrounding blanks. The cells stay bytes in one buffer, found a column at a time (first, end):
no Python object per cell.

A number cell (:meth:`CsvFile.numbers`) holds an ASCII decimal
``[+-](digits[.[digits]] | .digits)[(e|E)[+-]digits]``: no underscore (``1_0``), no digit of another script
(Arabic-Indic, full-width), no hex, ``nan`` or ``inf``. Each check marks the rows where it fails in a
:class:`Problems`, which raises the first bad cell in file order (line, then column), with the file, the line
and the column.
"""

from __future__ import annotations

import codecs
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._text import brief, decode_text, read_bytes
from ..exceptions import InputError
from ._decimal import parse_decimals
from ._scan import SCANNED, Cuts, cut_rows, find, first_non_blank, gather, line_bounds, split_special

Array = npt.NDArray[np.float64]
Index = npt.NDArray[np.intp]
Mask = npt.NDArray[np.bool_]

_HASH, _NEWLINE = ord("#"), ord("\n")
_NUMBER_RE = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NONFINITE_RE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)
_MAX_NUMBER = 64  # widest number column converted at once; a wider one is read one cell at a time
# Bytes of a column's cells converted at once (16,384 cells of 24 bytes): measured at 1M rows, slices of 100 kB
# spend 20 % more (numpy's overhead a call), slices of 1.6 MB 70 % more (their temporaries leave the cache).
_SLICE_BYTES = 400_000


class Problems:
    """The first problem of a file in file order: checks add where they fail, :meth:`raise_first` raises it."""

    def __init__(self, table: CsvFile) -> None:
        self.path, self.header, self.lines = table.path, table.header, table.lines  # not the file's bytes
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
            name = field if field is not None else (self.header[column] if column >= 0 else None)
            self._first = (key, reason(key[0]), name)

    def raise_first(self) -> None:
        """Raise the first problem added, naming the file, its line and its column; nothing when none was."""
        if self._first is not None:
            (row, _), reason, field = self._first
            raise InputError(reason, path=self.path, line=int(self.lines[row]), field=field)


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
        cuts: Where each cell is in ``buffer`` (:meth:`bounds` of a column).
    """

    path: Path | None
    header_line: int
    header: tuple[str, ...]
    comments: tuple[tuple[int, str], ...]
    lines: Index
    counts: Index
    buffer: npt.NDArray[np.uint8]
    cuts: Cuts
    _bounds: dict[int, tuple[Index, Index]] = field(default_factory=dict, repr=False)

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

    def bounds(self, column: int) -> tuple[Index, Index]:
        """First and end offsets in :attr:`buffer` of the cells of ``column``, shape (M,) each; empty in a row
        with another cell count than the header's. The last column asked for is kept (its cells are read at once:
        one column's 8 bytes a row more would add to the peak of a million-row read, while the file is held)."""
        if column not in self._bounds:
            self._bounds.clear()  # before the new column's: not two held at once
            self._bounds[column] = self.cuts.bounds(self.buffer, column)
        return self._bounds[column]

    def lengths(self, column: int) -> Index:
        """The byte count of each cell of ``column``, shape (M,)."""
        first, end = self.bounds(column)
        return (end - first).astype(np.intp)

    def widest(self, column: int) -> int:
        """The byte count of the longest cell of ``column`` (0 for none)."""
        first, end = self.bounds(column)
        return int((end - first).max(initial=0))

    def cell(self, row: int, column: int) -> bytes:
        """The bytes of one cell."""
        first, end = self.bounds(column)
        return self.buffer[first[row] : end[row]].tobytes()

    def cell_text(self, row: int, column: int) -> str:
        """The text of one cell."""
        return self.cell(row, column).decode("utf-8")

    def _chunks(self, column: int, width: int) -> Iterator[tuple[slice, npt.NDArray[np.uint8], Index]]:
        """(rows, their cells as a (rows, width) byte matrix, their lengths): left-aligned, NUL after each cell.

        ``width`` is a multiple of 8: the padding is cleared a word of eight bytes at a time.
        """
        first, end = self.bounds(column)
        lengths, keep = end - first, _keep_masks(width)  # the offsets' type: 32 bits below 2 GiB
        step = 1 << max(9, (_SLICE_BYTES // width).bit_length() - 1)  # rows: a power of two
        for at in range(0, len(self), step):
            rows = slice(at, at + step)
            length = lengths[rows].astype(np.intp)
            chars = gather(self.buffer, first[rows], width)
            chars.view("<u8")[...] &= keep.take(length, axis=0)  # NUL outside each cell
            yield rows, chars, length

    def strings(self, column: int) -> npt.NDArray[np.bytes_]:
        """The cells of ``column`` as a bytes array, shape (M,)."""
        width = -(-max(1, self.widest(column)) // 8) * 8
        if width > 4096:  # a long text cell: one Python object each, the array would be too wide
            return np.array([self.cell(row, column) for row in range(len(self))], dtype=object)
        strings = np.zeros(len(self), dtype=f"S{width}")
        for rows, chars, _ in self._chunks(column, width):
            strings[rows] = chars.view(f"S{width}").ravel()
        return strings

    def texts(self, column: int) -> list[str]:
        """The cells of ``column`` as Python strings."""
        return decode_cells(self.strings(column))

    def empty(self, column: int) -> Mask:
        """Where the cells of ``column`` are empty, shape (M,)."""
        first, end = self.bounds(column)
        return first == end

    def numbers(self, column: int, problems: Problems, *, required: bool = True) -> tuple[Array, Mask]:
        """The cells of ``column`` read by the number rule: values (NaN where empty or bad), and where empty.

        A cell that breaks the rule, and an empty one when ``required``, is added to ``problems``.
        """
        empty = self.empty(column)
        if required:
            problems.add(empty, column, lambda row: "empty cell")
        width = -(-max(1, self.widest(column)) // 8) * 8
        values, ok = np.full(len(self), np.nan), np.zeros(len(self), dtype=bool)
        if width > _MAX_NUMBER:  # a long cell: the rule one cell at a time
            texts = [cell.decode("utf-8", "replace") for cell in self.strings(column).tolist()]
            ok = np.array([_NUMBER_RE.fullmatch(text) is not None for text in texts], dtype=bool) & ~empty
            values[ok] = [float(text) for text, good in zip(texts, ok, strict=True) if good]
        else:
            for rows, chars, length in self._chunks(column, width):
                values[rows], ok[rows] = parse_decimals(chars, length)
        ok &= np.isfinite(values)
        values[~ok] = np.nan
        if not ok.all():
            problems.add(~empty & ~ok, column, lambda row: _number_problem(self.cell(row, column)))
        return values, empty


@cache
def _keep_masks(width: int) -> npt.NDArray[np.uint64]:
    """For each cell length 0..width, the words (of eight bytes) that keep a cell's bytes of a row of ``width``
    bytes and clear the others (the last ``width - length``); shape (width + 1, K)."""
    keep = np.arange(width)[None, :] < np.arange(width + 1)[:, None]
    return np.ascontiguousarray(np.where(keep, np.uint8(0xFF), np.uint8(0))).view("<u8")


def decode_cells(strings: npt.NDArray[np.bytes_]) -> list[str]:
    """The cells of a bytes array (:meth:`CsvFile.strings`) as Python strings: one decoding of them all."""
    if strings.dtype == object or not len(strings):
        return [value.decode("utf-8") for value in strings.tolist()]
    width = strings.itemsize
    chars = np.full((len(strings), width + 1), _NEWLINE, dtype=np.uint8)  # a cell holds no line break
    chars[:, :width] = strings.view(np.uint8).reshape(len(strings), width)
    return chars[chars != 0].tobytes().decode("utf-8").split("\n")[:-1]  # a cell holds no NUL: NUL is padding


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
    if not content.isascii() or b"\0" in content:  # ASCII without NUL is UTF-8 text: no decoded copy to check it
        decode_text(content, path, encoding="utf-8-sig")
    skip = len(codecs.BOM_UTF8) if content.startswith(codecs.BOM_UTF8) else 0
    if len(content) == skip:  # nothing to scan (numpy cannot take from an empty view)
        raise InputError("the file is empty: no header row", path=path)
    if b"\r" in content.rstrip(b"\r") and b"\n" not in content:
        raise InputError(
            "the lines end in a carriage return alone (old Mac line ends): mdhcal reads lines that end in LF "
            "or CR LF (save the file with those)",
            path=path,
        )
    view = np.frombuffer(content, dtype=np.uint8, offset=skip)
    present = [bytes(value for value in group if content.find(value, skip) >= 0) for group in SCANNED]  # memchr
    breaks, *found = find(view, *present)
    starts, ends = line_bounds(view, breaks)
    lead = first_non_blank(view, starts, ends)
    blank = lead >= ends
    comment = ~blank & (view.take(np.minimum(lead, len(view) - 1), mode="clip") == _HASH)
    content_lines = np.flatnonzero(~blank & ~comment)
    comments = tuple(
        (int(k) + 1, bytes(view[starts[k] : ends[k]]).decode("utf-8").strip()) for k in np.flatnonzero(comment)
    )
    if not len(content_lines):
        raise InputError("no header row", path=path)
    head, rows = int(content_lines[0]), content_lines[1:]
    header = tuple(split_special(bytes(view[starts[head] : ends[head]]), path, head + 1))
    _check_separator(header, path, head + 1)
    buffer, cuts, counts = cut_rows(view, starts[rows], ends[rows], rows + 1, len(header), path, found)
    lines = (rows + 1).astype(breaks.dtype)  # 32 bits below 2 GiB (held with the file's bytes while it is read)
    return CsvFile(path, head + 1, header, comments, lines, counts, buffer, cuts)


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


__all__ = ["CsvFile", "Problems", "decode_cells", "read_csv"]
