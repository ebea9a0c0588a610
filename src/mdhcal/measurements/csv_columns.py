"""CSV text built column by column: what ``csv.writer(lineterminator="\\n")`` writes, linear in the rows.

``csv.writer.writerows`` judges every cell for quoting, one row at a time; a file of 100,000 rows and
20 columns spends most of its writing time there. Here a column none of whose cells holds a comma, a
quote or a line break is joined as it is (one test per column); only the cells that hold one go
through the csv module, so the quoting is its own.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence

_SPECIAL = (",", '"', "\r", "\n")


def csv_text(header: Sequence[str], columns: Sequence[Sequence[str]]) -> str:
    """The header row and the rows whose cells are ``columns`` (one sequence of str per column).

    Args:
        header: The column names.
        columns: Cells, column by column; all of one length (the rows).

    Returns:
        Exactly what ``csv.writer(stream, lineterminator="\\n")`` writes for the header and the rows.

    Raises:
        ValueError: when the columns differ in length or do not match the header.
    """
    if len(columns) != len(header) or len({len(column) for column in columns}) > 1:
        raise ValueError(f"expected {len(header)} columns of one length, got {[len(c) for c in columns]}")
    if len(header) < 2:  # a row of one empty cell is written '""': leave that to the csv module
        stream = io.StringIO(newline="")
        csv.writer(stream, lineterminator="\n").writerows([header, *zip(*columns, strict=True)])
        return stream.getvalue()
    rows = zip(*(_quoted(column) for column in columns), strict=True)
    lines = [_row(header), *map(",".join, rows)]
    return "\n".join(lines) + "\n"


def _quoted(column: Sequence[str]) -> Sequence[str]:
    """The cells of a column as the csv module writes them (most columns: as they are)."""
    joined = "".join(column)
    if not any(special in joined for special in _SPECIAL):
        return column
    return [_row([cell]) if any(special in cell for special in _SPECIAL) else cell for cell in column]


def _row(cells: Sequence[str]) -> str:
    """One row as the csv module writes it, without its line terminator."""
    stream = io.StringIO(newline="")
    csv.writer(stream, lineterminator="\n").writerow(cells)
    return stream.getvalue()[:-1]
