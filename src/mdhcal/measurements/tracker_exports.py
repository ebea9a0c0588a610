"""The files laser trackers write: their columns found by name, their units read from the header.

A tracker's export is a CSV table whose header names each column with its unit, as
``X  [mm]``, ``Temperature  [°C]`` or ``Y (in)``, in UTF-8 or Latin-1, separated by commas,
semicolons or tabs (with a decimal comma where the separator is not a comma). A *preset*
names the columns of one software's layout; a *column map* (``x=X [mm],pose=Point ID``)
names them for any other, or overrides a preset.

Fields (the keys of a column map):

- ``pose``: the point's id (optional; the row number otherwise);
- ``x``, ``y``, ``z``: the measured position, a length (mm, m, um, in, ft);
- ``qw``, ``qx``, ``qy``, ``qz``: the probe's orientation quaternion, scalar first (6-DoF probes);
- ``temp``: temperature (C, F, K); ``pressure``: air pressure (hPa, mbar, kPa, Pa, mmHg, inHg);
  ``humidity``: relative humidity (%).

Values are returned in SI-free *file* units, the ones mdhcal's measurement CSV uses: mm, the
quaternion as given, degrees Celsius, hPa and percent, with the column names of that format.
"""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from .._text import read_bytes
from ..exceptions import InputError
from ..units import MM, MM_PER_M

# the measurement CSV column of each field, in the order it is written
OUTPUT_COLUMNS: dict[str, str] = {
    "x": "x_mm",
    "y": "y_mm",
    "z": "z_mm",
    "qw": "qw",
    "qx": "qx",
    "qy": "qy",
    "qz": "qz",
    "temp": "temp_c",
    "pressure": "pressure_hpa",
    "humidity": "humidity_pct",
}
FIELDS = ("pose", *OUTPUT_COLUMNS)

# The header names of each field in the layouts trackers' software writes (compared without case,
# blanks and the unit).
PRESETS: dict[str, dict[str, tuple[str, ...]]] = {
    # Leica Tracker Pilot / LT Controller exports (AT9xx, with a T-Mac or T-Probe for 6-DoF)
    "leica": {
        "pose": ("point id", "pointid", "point", "id", "name"),
        "x": ("x",),
        "y": ("y",),
        "z": ("z",),
        "qw": ("q0",),
        "qx": ("q1",),
        "qy": ("q2",),
        "qz": ("q3",),
        "temp": ("temperature", "temp", "air temperature"),
        "pressure": ("pressure", "air pressure"),
        "humidity": ("humidity", "relative humidity"),
    },
    # SpatialAnalyzer point and frame exports (Collection::Group::Target names)
    "spatialanalyzer": {
        "pose": ("point name", "target", "name", "point"),
        "x": ("x", "x value"),
        "y": ("y", "y value"),
        "z": ("z", "z value"),
        "qw": ("qw", "q0", "quaternion w"),
        "qx": ("qx", "q1", "quaternion x"),
        "qy": ("qy", "q2", "quaternion y"),
        "qz": ("qz", "q3", "quaternion z"),
        "temp": ("temperature", "temp"),
        "pressure": ("pressure",),
        "humidity": ("humidity",),
    },
}

# millimetres per unit of length (from mdhcal.units' metre factor)
_LENGTH_MM = {
    "mm": 1.0,
    "m": MM_PER_M,
    "cm": MM_PER_M / 100.0,
    "um": MM,
    "µm": MM,
    "μm": MM,
    "in": 0.0254 * MM_PER_M,
    "ft": 0.3048 * MM_PER_M,
}
_PRESSURE_HPA = {"hpa": 1.0, "mbar": 1.0, "kpa": 10.0, "pa": 0.01, "mmhg": 1.333224, "inhg": 33.863886}
_UNIT = re.compile(r"^(?P<name>.*?)\s*(?:\[(?P<b>[^\]]*)\]|\((?P<p>[^)]*)\))\s*$")
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


@dataclass(frozen=True)
class ExportTable:
    """A tracker export, read: one entry per field found, values in the measurement CSV's units.

    Attributes:
        path: The export file.
        columns: For each field found, the header cell it came from.
        ids: The pose id of each row (from the ``pose`` column, or ``row<k>``), shape (M,).
        values: For each field found (not ``pose``), its values in mm, degC, hPa or %, per row.
        lines: The file line of each row (1-based), shape (M,).
        encoding: ``utf-8`` or ``latin-1``, as the file was decoded.
    """

    path: Path
    columns: dict[str, str]
    ids: tuple[str, ...]
    values: dict[str, tuple[float | None, ...]]
    lines: tuple[int, ...]
    encoding: str


def parse_column_map(text: str) -> dict[str, str]:
    """``x=X [mm],pose=Point ID`` as {field: header}; an unknown field is an InputError."""
    found: dict[str, str] = {}
    for item in filter(None, (part.strip() for part in text.split(","))):
        field, sep, header = item.partition("=")
        field = field.strip().lower()
        if not sep or not header.strip():
            raise InputError(f"'{item}' is not FIELD=HEADER", field="column map")
        if field not in FIELDS:
            raise InputError(f"unknown field '{field}' (fields: {', '.join(FIELDS)})", field="column map")
        found[field] = header.strip()
    return found


def read_export(path: str | Path, *, preset: str = "leica", columns: Mapping[str, str] | None = None) -> ExportTable:
    """Read a tracker export.

    Args:
        path: The export file (CSV-like, separated by ``,``, ``;`` or tabs).
        preset: A key of :data:`PRESETS`, whose names find the columns.
        columns: {field: header} that override the preset (:func:`parse_column_map`).

    Raises:
        InputError: naming the file, line and column: no position columns, a unit that is not
            one of its kind, a cell that is not a number, a missing quaternion component.
    """
    path = Path(path)
    if preset not in PRESETS:
        raise InputError(f"unknown tracker preset '{preset}' (presets: {', '.join(PRESETS)})", field="preset")
    text, encoding = _decode(read_bytes(path))
    rows, delimiter = _rows(text)
    if not rows:
        raise InputError("no header row: the file is empty", path=path)
    header_line, header = rows[0]
    found = _find_columns(header, PRESETS[preset], dict(columns or {}), path, header_line)
    for group in (("x", "y", "z"), ("qw", "qx", "qy", "qz")):
        present = [f for f in group if f in found]
        if present and len(present) < len(group) or (group[0] == "x" and not present):
            missing = next(f for f in group if f not in found)
            reason = f"no column for '{missing}' (columns: {', '.join(h for h in header if h)})"
            raise InputError(reason, path=path, line=header_line, field=missing)
    decimal_comma = delimiter != ","
    values: dict[str, list[float | None]] = {f: [] for f in found if f != "pose"}
    ids, lines = [], []
    for line, cells in rows[1:]:
        cells = cells + [""] * (len(header) - len(cells))
        for field, k in found.items():
            if field != "pose":
                values[field].append(_value(cells[k], field, header[k], decimal_comma, path, line))
        ids.append(cells[found["pose"]].strip() if "pose" in found else f"row{len(ids) + 1}")
        lines.append(line)
    return ExportTable(
        path,
        {f: header[k] for f, k in found.items()},
        tuple(ids),
        {f: tuple(v) for f, v in values.items()},
        tuple(lines),
        encoding,
    )


def _decode(data: bytes) -> tuple[str, str]:
    """UTF-8 (with or without a byte-order mark), else Latin-1, as trackers' software on Windows writes."""
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        return data.decode("utf-16"), "utf-16"
    try:
        return data.decode("utf-8-sig"), "utf-8"
    except UnicodeDecodeError:
        return data.decode("latin-1"), "latin-1"


def _rows(text: str) -> tuple[list[tuple[int, list[str]]], str]:
    """The non-blank, non-comment lines as (line number, cells), and the separator found on the header."""
    lines = text.splitlines()
    numbered = [(k, line) for k, line in enumerate(lines, start=1) if line.strip() and not line.startswith("#")]
    if not numbered:
        return [], ","
    head = numbered[0][1]
    delimiter = max((";", "\t", ","), key=head.count) if any(c in head for c in ";\t,") else ","
    rows = []
    for number, line in numbered:
        cells = next(csv.reader(io.StringIO(line), delimiter=delimiter))
        rows.append((number, [c.strip() for c in cells]))
    return rows, delimiter


def _key(header: str) -> tuple[str, str | None]:
    """(name without case, blanks or unit, unit or None) of a header cell."""
    match = _UNIT.match(header.strip())
    name, unit = (match.group("name"), match.group("b") or match.group("p")) if match else (header, None)
    return re.sub(r"\s+", " ", name.strip().lower()), (unit.strip() if unit else None)


def _find_columns(header: list[str], names, given: dict[str, str], path: Path, line: int) -> dict[str, int]:
    keys = [_key(h)[0] for h in header]
    found: dict[str, int] = {}
    for field, wanted in given.items():
        exact = [k for k, h in enumerate(header) if h == wanted or keys[k] == _key(wanted)[0]]
        if not exact:
            reason = f"the column map names '{wanted}', which is not a column (columns: {', '.join(header)})"
            raise InputError(reason, path=path, line=line, field=field)
        found[field] = exact[0]
    for field, options in names.items():
        if field in found:
            continue
        hit = next((k for option in options for k, key in enumerate(keys) if key == option), None)
        if hit is not None and hit not in found.values():
            found[field] = hit
    return found


def _value(cell: str, field: str, header: str, decimal_comma: bool, path: Path, line: int) -> float | None:
    """A cell in the measurement CSV's unit; None for an empty optional cell."""
    text = cell.strip()
    if decimal_comma and text.count(",") == 1 and "." not in text:
        text = text.replace(",", ".")
    if not text:
        if field in ("x", "y", "z"):
            raise InputError("empty position cell", path=path, line=line, field=header)
        return None
    if not _NUMBER.fullmatch(text):
        raise InputError(f"not a number: '{cell[:40]}'", path=path, line=line, field=header)
    return _convert(float(text), field, _key(header)[1], path, line, header)


def _convert(value: float, field: str, unit: str | None, path: Path, line: int, header: str) -> float:
    u = (unit or "").replace(" ", "").lower()
    if field in ("x", "y", "z"):
        if u not in _LENGTH_MM and u:
            raise InputError(
                f"unit '{unit}' is not a length (mm, m, cm, um, in, ft)", path=path, line=line, field=header
            )
        return value * _LENGTH_MM.get(u, 1.0)
    if field == "temp":
        if u in ("", "c", "°c", "degc", "deg c", "celsius"):
            return value
        if u in ("f", "°f", "degf"):
            return (value - 32.0) * 5.0 / 9.0
        if u == "k":
            return value - 273.15
        raise InputError(f"unit '{unit}' is not a temperature (°C, °F, K)", path=path, line=line, field=header)
    if field == "pressure":
        if u and u not in _PRESSURE_HPA:
            reason = f"unit '{unit}' is not a pressure (hPa, mbar, kPa, Pa, mmHg, inHg)"
            raise InputError(reason, path=path, line=line, field=header)
        return value * _PRESSURE_HPA.get(u, 1.0)
    if field == "humidity" and u not in ("", "%", "%rh", "rh"):
        raise InputError(f"unit '{unit}' is not a relative humidity (%)", path=path, line=line, field=header)
    return value


__all__ = ["FIELDS", "OUTPUT_COLUMNS", "PRESETS", "ExportTable", "parse_column_map", "read_export"]
