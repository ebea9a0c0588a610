"""A tracker export joined with the controller's joint file: mdhcal's measurement CSV.

The joints come from the robot controller, the points from the tracker, in two files. The
joint file is a CSV (mdhcal's rules: UTF-8, commas) or the first sheet of an ``.xlsx``
workbook; its header names the joint columns as the measurement CSV does (``q1_deg``,
``arm_1_joint_rad``, ...: they are copied as they are and checked when the result is read)
and, optionally, a ``pose`` column. Rows are joined one to one in order (``join="rows"``)
or by pose id (``join="id"``); a join that does not pair every row is refused.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from .._file_kinds import IMPORTED, IMPORTED_MARK
from .._output_file import write_output_file
from .._text import read_bytes
from ..exceptions import InputError
from ._cells import Problems, read_csv
from .tracker_exports import OUTPUT_COLUMNS, ExportTable, read_export

JOINS = ("auto", "rows", "id")
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


@dataclass(frozen=True)
class JointTable:
    """The controller's joint file: its joint column names, ids (or None) and cell texts per row."""

    path: Path
    names: tuple[str, ...]
    ids: tuple[str, ...] | None
    rows: tuple[tuple[str, ...], ...]
    lines: tuple[int, ...]


MARK = IMPORTED_MARK


@dataclass(frozen=True)
class TrackerImport:
    """A joined measurement table, ready to write as mdhcal's measurement CSV.

    Attributes:
        export: The tracker export as read.
        joints: The joint file as read.
        join: How the rows were paired: ``rows`` or ``id``.
        text: The measurement CSV (UTF-8 text), comments first.
    """

    export: ExportTable
    joints: JointTable
    join: str
    text: str

    @property
    def n_rows(self) -> int:
        return len(self.export.ids)

    def save(self, path: str | Path, *, force: bool = False) -> Path:
        """Write :attr:`text` to ``path``, atomically; never over an input, a link, or a file
        mdhcal import-tracker did not write (unless ``force``)."""
        return write_output_file(
            path, self.text, kind=IMPORTED, force=force, inputs=(self.export.path, self.joints.path)
        )


def read_joint_file(path: str | Path) -> JointTable:
    """The joint file: a CSV, or the first sheet of an ``.xlsx`` workbook.

    Raises:
        InputError: naming the file, line (or sheet row) and column: no joint column, a cell
            that is not a number, a duplicate pose id.
    """
    path = Path(path)
    if path.suffix.lower() in (".xlsx", ".xlsm"):
        header, body, lines = _sheet_rows(path)
    else:
        header, body, lines = _csv_rows(path)
    id_column = header.index("pose") if "pose" in header else None
    joint_columns = [k for k, name in enumerate(header) if k != id_column and name]
    if not joint_columns:
        raise InputError(
            "no joint columns (q1_deg, ... or <joint>_rad, ...)", path=path, line=lines[0] - 1 if lines else 1
        )
    for line, row in zip(lines, body):
        for k in joint_columns:
            cell = row[k].strip() if k < len(row) else ""
            if not _NUMBER.fullmatch(cell):
                raise InputError(f"not a number: '{cell[:40]}'", path=path, line=line, field=header[k])
    ids = None
    if id_column is not None:
        ids = tuple(row[id_column].strip() for row in body)
        _check_unique(ids, lines, path)
    rows = tuple(tuple(row[k].strip() for k in joint_columns) for row in body)
    return JointTable(path, tuple(header[k] for k in joint_columns), ids, rows, tuple(lines))


def import_tracker(
    export: str | Path,
    joints: str | Path,
    *,
    preset: str = "leica",
    columns: dict[str, str] | None = None,
    join: str = "auto",
) -> TrackerImport:
    """Join a tracker export and a joint file into mdhcal's measurement CSV (tracker frame).

    Args:
        export: The tracker's file (:func:`~mdhcal.measurements.tracker_exports.read_export`).
        joints: The controller's joint file (:func:`read_joint_file`).
        preset: The export's layout (``leica``, ``spatialanalyzer``).
        columns: {field: header} overriding the preset.
        join: ``rows`` (in order), ``id`` (by pose id, both files need one) or ``auto``
            (``id`` when both files have ids, else ``rows``).

    Raises:
        InputError: a bad join (different row counts, an unmatched or duplicate id), or a bad cell.
    """
    table = read_export(export, preset=preset, columns=columns)
    joint_table = read_joint_file(joints)
    if join not in JOINS:
        raise InputError(f"unknown join '{join}' (joins: {', '.join(JOINS)})", field="join")
    if join == "auto":
        join = "id" if joint_table.ids is not None and "pose" in table.columns else "rows"
    order = _pair(table, joint_table, join)
    return TrackerImport(table, joint_table, join, _csv_text(table, joint_table, order, join))


def _pair(table: ExportTable, joints: JointTable, join: str) -> list[int]:
    """For each export row, the joint row it pairs with."""
    if join == "rows":
        if len(joints.rows) != len(table.ids):
            reason = (
                f"has {len(joints.rows)} joint rows and {table.path.name} has {len(table.ids)} measured rows: "
                "a row-by-row join needs as many (or join by pose id)"
            )
            raise InputError(reason, path=joints.path)
        if joints.ids is not None and "pose" in table.columns:
            differ = next((k for k, pair in enumerate(zip(table.ids, joints.ids)) if pair[0] != pair[1]), None)
            if differ is not None:
                reason = (
                    f"row {differ + 1} is pose '{joints.ids[differ][:40]}' here and '{table.ids[differ][:40]}' in "
                    f"{table.path.name}: the files are not in the same order (join by pose id)"
                )
                raise InputError(reason, path=joints.path, line=joints.lines[differ], field="pose")
        return list(range(len(table.ids)))
    if joints.ids is None or "pose" not in table.columns:
        which = joints.path if joints.ids is None else table.path
        raise InputError("has no pose id column: a join by id needs one in both files", path=which)
    _check_unique(table.ids, table.lines, table.path)
    where = {pose: k for k, pose in enumerate(joints.ids)}
    unmatched = [(line, pose) for line, pose in zip(table.lines, table.ids) if pose not in where]
    if unmatched:
        line, pose = unmatched[0]
        reason = f"pose '{pose[:40]}' has no row in {joints.path.name} ({len(unmatched)} unmatched ids)"
        raise InputError(reason, path=table.path, line=line, field=table.columns["pose"])
    unused = sorted(set(where) - set(table.ids), key=where.get)
    if unused:
        reason = f"pose '{unused[0][:40]}' was not measured in {table.path.name} ({len(unused)} joint rows unused)"
        raise InputError(reason, path=joints.path, line=joints.lines[where[unused[0]]], field="pose")
    return [where[pose] for pose in table.ids]


def _csv_text(table: ExportTable, joints: JointTable, order: list[int], join: str) -> str:
    fields = [f for f in OUTPUT_COLUMNS if f in table.values]
    header = ["pose", *joints.names, *(OUTPUT_COLUMNS[f] for f in fields)]
    out = [
        f"{MARK} from {table.path.name} ({table.encoding}) and {joints.path.name}, "
        f"joined by {'pose id' if join == 'id' else 'row order'}",
        "# columns: " + ", ".join(f"{OUTPUT_COLUMNS[f]} <- {table.columns[f]}" for f in fields),
        "# frame: tracker",
        ",".join(header),
    ]
    for k, pose in enumerate(table.ids):
        values = ["" if table.values[f][k] is None else repr(float(table.values[f][k])) for f in fields]
        out.append(",".join([_cell(pose), *joints.rows[order[k]], *values]))
    return "\n".join(out) + "\n"


def _cell(text: str) -> str:
    """A CSV cell: quoted when it holds a comma or a quote."""
    return '"' + text.replace('"', '""') + '"' if any(c in text for c in ',"\n') else text


def _check_unique(ids: tuple[str, ...], lines, path: Path) -> None:
    seen: dict[str, int] = {}
    for line, pose in zip(lines, ids):
        if not pose:
            raise InputError("empty pose id", path=path, line=line, field="pose")
        if pose in seen:
            raise InputError(f"duplicate pose id '{pose[:40]}' (first on line {seen[pose]})", path=path, line=line)
        seen[pose] = line


def _csv_rows(path: Path) -> tuple[list[str], list[list[str]], list[int]]:
    """A joint CSV by mdhcal's one cell rule, as (header, rows of cell texts, file lines)."""
    table = read_csv(read_bytes(path), path)
    problems = Problems(table)
    table.check_counts(problems)
    problems.raise_first()
    columns = [table.texts(c) for c in range(len(table.header))]
    body = [list(cells) for cells in zip(*columns)] if columns else []
    return list(table.header), body, [int(v) for v in table.lines]


def _sheet_rows(path: Path) -> tuple[list[str], list[list[str]], list[int]]:
    """The first sheet of a workbook as (header, rows of cell texts, sheet row numbers)."""
    import openpyxl

    try:
        book = openpyxl.load_workbook(path, read_only=True, data_only=True)
    except Exception as err:  # openpyxl raises zipfile, KeyError and its own errors for a broken file
        raise InputError(f"is not a readable .xlsx workbook ({type(err).__name__})", path=path) from err
    try:
        rows = [
            (k, ["" if v is None else (repr(float(v)) if isinstance(v, int | float) else str(v)) for v in row])
            for k, row in enumerate(book.worksheets[0].iter_rows(values_only=True), start=1)
            if any(v is not None and str(v).strip() for v in row)
        ]
    finally:
        book.close()
    if not rows:
        raise InputError("the first sheet is empty", path=path)
    header = [c.strip() for c in rows[0][1]]
    width = len(header)
    body = [(cells + [""] * width)[:width] for _, cells in rows[1:]]
    return header, body, [k for k, _ in rows[1:]]


__all__ = ["JOINS", "MARK", "JointTable", "TrackerImport", "import_tracker", "read_joint_file"]
