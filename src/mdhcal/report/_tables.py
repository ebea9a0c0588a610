"""The report's tables as HTML: an escaped table, the text tables of :mod:`mdhcal.identification.metrics`, Table 8."""

from __future__ import annotations

import html
import re
from collections.abc import Callable

from ..analysis.sensitivity import Sensitivity, table8_rows
from ..analysis.table8 import ANGLE_UNIT, LENGTH_UNIT, compact_names
from ..identification.metrics import Metrics


def table(
    header: list[str], rows: list[list[str]], numeric: tuple[int, ...], classes: list[str] | None = None, cls: str = ""
) -> str:
    """Escaped table; the ``numeric`` columns are right-aligned; ``classes``: one per row ('' for none)."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = ""
    for r, row in enumerate(rows):
        row_cls = f' class="{classes[r]}"' if classes and classes[r] else ""
        cells = "".join(f"<td{' class=num' if k in numeric else ''}>{html.escape(c)}</td>" for k, c in enumerate(row))
        body += f"<tr{row_cls}>{cells}</tr>"
    table_cls = f' class="{cls}"' if cls else ""
    return f"<table{table_cls}><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def text_table(
    formatter: Callable[[Metrics, Metrics], str], before: Metrics, after: Metrics, numeric: tuple[int, ...], cls: str
) -> str:
    """A table of :mod:`mdhcal.identification.metrics` (``format_table6``/``7``, columns two spaces apart) as HTML."""
    try:
        text = formatter(before, after)
    except ValueError as err:  # Eq. (14) undefined: a statistic is 0 before calibration
        return f'<p class="note">{html.escape(str(err))}</p>'
    lines = [re.split(r"\s{2,}", line.strip()) for line in text.strip().splitlines()]
    if len({len(cells) for cells in lines}) != 1:
        return f"<pre>{html.escape(text)}</pre>"
    classes = ["total" if cells[0].startswith("Comprehensive") else "" for cells in lines[1:]]
    return table(lines[0], lines[1:], numeric=numeric, classes=classes, cls=cls)


def table8_html(sensitivity: Sensitivity) -> str:
    """Table 8 with numbers: error source, effect on position per unit error (one line per unit), reason."""
    body = ""
    for row in table8_rows(sensitivity):
        span = f' rowspan="{len(row.effect)}"' if len(row.effect) > 1 else ""
        mark = "" if row.in_paper else " *"
        for k, part in enumerate(row.effect):
            low, high = f"{part.rms_low_mm:.3f}", f"{part.rms_high_mm:.3f}"
            rms = high if low == high else f"{low}-{high}"
            names = html.escape(compact_names(part.names))
            effect = (
                f'<td class="num">{rms}</td><td class="num">{part.max_mm:.3f}</td>'
                f'<td class="nw">{html.escape(part.unit)}</td><td class="nw">{names}</td>'
            )
            head = f"<td{span}>{html.escape(row.source + mark)}</td>" if k == 0 else ""
            tail = f"<td{span}>{html.escape(row.reason)}</td>" if k == 0 else ""
            body += f"<tr>{head}{effect}{tail}</tr>"
    header = "".join(
        f"<th>{h}</th>" for h in ("Error source", "RMS (mm)", "Max (mm)", "Per unit error", "Parameters", "Reason")
    )
    note = (
        f"Effect on the measured point of a unit error: RMS and maximum over {sensitivity.n_poses} poses x "
        f"{sensitivity.n_targets} sphere(s), per {ANGLE_UNIT} (angles) or {LENGTH_UNIT} (lengths); a range "
        "spans the row's parameters. Reasons are the paper's; * not rated in the paper."
    )
    return (
        f'<table class="table8" id="table8"><thead><tr>{header}</tr></thead><tbody>{body}</tbody></table>'
        f'<p class="note">{html.escape(note)}</p>'
    )
