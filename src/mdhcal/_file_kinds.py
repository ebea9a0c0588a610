"""What an existing file is, read from its own first lines: the rule of which file an output may replace.

Every file mdhcal writes says what it is near its top: a calibration its
``format:`` line, simulated data, a plan and true errors their first comment,
corrected commands their header row, a URDF, a report and a scene their run
comment (:mod:`mdhcal._runs`) and their root element or title, a set's
manifest its ``format:`` line. :func:`kind_of` names the kind of a file from
those lines alone, whatever its name and wherever it lies; a CSV of tracker
points without any of these marks is measured data.

A single-file output (:func:`mdhcal._output_file.check_output_file`) replaces
only a file of its own kind; a file of another kind of mdhcal's, and measured
data, never; a file mdhcal did not write only on request (``force``).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ._runs import run_id_of_text

HEAD_BYTES = 16384
# The last columns of corrected commands (mdhcal.calibration.payloads.COMPENSATION_COLUMNS; a test ties them).
COMMANDS_COLUMNS = ("position_error_mm", "orientation_error_deg", "status")
SIMULATED_MARK = "# simulated by mdhcal"
PLANNED_MARK = "planned by mdhcal"
TRUE_ERRORS_MARK = "# True MD-H errors"
IMPORTED_MARK = "# converted by mdhcal import-tracker"
SCENE_MARK = "<!-- mdhcal scene: the 3-D scene of a calibration -->"
_POINT = re.compile(r"(?P<axis>[xyz])[0-9]*_(?:mm|m)")
_ORIENTATION = re.compile(r"(?:roll|pitch|yaw)_(?:deg|rad)|q[wxyz]")
_JOINT = re.compile(r"q[0-9]+_(?:deg|rad|mm|m)")


@dataclass(frozen=True)
class FileKind:
    """A kind of file, recognised from its first lines.

    Attributes:
        name: Short name: ``scene``.
        description: What the file is, as a message says it: ``an mdhcal 3-D scene``.
        writer: How the refusal of a file mdhcal did not write names this kind's writer: ``written by mdhcal view``.
        recognise: Whether the first :data:`HEAD_BYTES` of a file (decoded, BOM removed) are of this kind.
    """

    name: str
    description: str
    writer: str
    recognise: Callable[[str], bool]


def _first_line(head: str) -> str:
    return head.split("\n", 1)[0].strip()


def _header_row(head: str) -> list[str]:
    """The first line that is not a comment or empty, split at commas."""
    for line in head.splitlines():
        if line.strip() and not line.lstrip().startswith("#"):
            return [cell.strip() for cell in line.split(",")]
    return []


def _marked(head: str) -> bool:
    return run_id_of_text(head) is not None


def _is_scene(head: str) -> bool:
    """A scene's mark after its run comment (mdhcal 0.4.0: its run comment and meshcat's title)."""
    return _marked(head) and (SCENE_MARK in head or "<title>MeshCat</title>" in head)


def _is_commands(head: str) -> bool:
    header = _first_line(head).split(",")
    return header[:1] == ["pose"] and tuple(header[-len(COMMANDS_COLUMNS) :]) == COMMANDS_COLUMNS


def _is_measured(head: str) -> bool:
    """A CSV header with x, y and z point columns and joint columns or no orientation (a TCP pose file has one);
    no mdhcal mark (those are recognised first)."""
    cells = [cell.lower() for cell in _header_row(head)]
    axes = {m["axis"] for cell in cells if (m := _POINT.fullmatch(cell))}
    posed = any(_ORIENTATION.fullmatch(cell) for cell in cells)
    return axes == {"x", "y", "z"} and (not posed or any(_JOINT.fullmatch(cell) for cell in cells))


MANIFEST = FileKind(
    "manifest",
    "the manifest",
    "written by mdhcal",
    lambda head: re.search(r"^format:\s*mdhcal-set/", head, re.M) is not None,
)
CALIBRATION = FileKind(
    "calibration",
    "an mdhcal calibration",
    "written by mdhcal identify",
    lambda head: re.search(r"^format:\s*mdhcal-calibration/", head, re.M) is not None,
)
TRUE_ERRORS = FileKind(
    "true errors",
    "the true errors of an mdhcal demo",
    "written by mdhcal demo",
    lambda head: head.startswith(TRUE_ERRORS_MARK),
)
MDH_TABLE = FileKind(
    "MD-H table",
    "an MD-H table written by mdhcal",
    "written by mdhcal",
    lambda head: _marked(head) and re.search(r"^links:", head, re.M) is not None,
)
IMPORTED = FileKind(
    "imported data",
    "tracker data converted by mdhcal import-tracker",
    "written by mdhcal import-tracker",
    lambda head: head.startswith(IMPORTED_MARK),
)
SIMULATED = FileKind("simulated data", "simulated data", "simulated by mdhcal", lambda h: h.startswith(SIMULATED_MARK))
PLAN = FileKind("plan", "a pose plan", PLANNED_MARK, lambda h: PLANNED_MARK in _first_line(h))
COMMANDS = FileKind("commands", "corrected commands", "written by mdhcal compensate", _is_commands)
SCENE = FileKind("scene", "an mdhcal 3-D scene", "written by mdhcal view", _is_scene)
URDF = FileKind(
    "URDF",
    "a URDF written by mdhcal",
    "written by mdhcal",
    lambda head: _marked(head) and re.search(r"<robot[\s>]", head) is not None,
)
REPORT = FileKind(
    "report", "an mdhcal report", "written by mdhcal", lambda head: _marked(head) and "<html" in head.lower()
)
OTHER = FileKind("mdhcal file", "a file written by mdhcal", "written by mdhcal", _marked)
MEASURED = FileKind("measured data", "measured data (a CSV of tracker points)", "measured", _is_measured)

# In the order they are tried: the first that recognises a file names it.
KINDS = (
    MANIFEST,
    CALIBRATION,
    TRUE_ERRORS,
    MDH_TABLE,
    IMPORTED,
    SIMULATED,
    PLAN,
    COMMANDS,
    SCENE,
    URDF,
    REPORT,
    OTHER,
    MEASURED,
)


def read_head(path: str | Path) -> str | None:
    """The first :data:`HEAD_BYTES` of a file as text (undecodable bytes replaced, BOM removed); None if unreadable."""
    try:
        with Path(path).open("rb") as stream:
            data = stream.read(HEAD_BYTES)
    except OSError:
        return None
    return data.decode("utf-8", errors="replace").lstrip("\ufeff").replace("\r\n", "\n")


def kind_of(path: str | Path) -> FileKind | None:
    """The kind of an existing file (the first of :data:`KINDS` that recognises it); None: none of them."""
    head = read_head(path)
    if head is None:
        return None
    return next((kind for kind in KINDS if kind.recognise(head)), None)


__all__ = [
    "CALIBRATION",
    "COMMANDS",
    "COMMANDS_COLUMNS",
    "IMPORTED",
    "IMPORTED_MARK",
    "KINDS",
    "MANIFEST",
    "MDH_TABLE",
    "MEASURED",
    "OTHER",
    "PLAN",
    "PLANNED_MARK",
    "REPORT",
    "SCENE",
    "SCENE_MARK",
    "SIMULATED",
    "SIMULATED_MARK",
    "TRUE_ERRORS",
    "URDF",
    "FileKind",
    "kind_of",
    "read_head",
]
