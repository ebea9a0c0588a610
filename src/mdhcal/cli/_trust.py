"""Refusing what cannot be trusted (mdhcal.identification.trust): one error line, before any file is written.

Data that cannot be the arm's (another unit, another frame, a bad row) are
always refused. A result that is not trustworthy (rank far below the model's,
no convergence, residuals far above sigma, or an update that moved a parameter
far beyond its prior) is refused unless ``--accept-untrusted`` is given: then
it is written with its problems in every output (calibration.yaml's
``warnings``, the report's verdict, the WARNING lines and the JSON), and
``validate`` and ``compensate`` repeat them as a warning line when they read it.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from ..calibration.calibration import Calibration
from ..exceptions import InputError
from ..identification.problem import IdentificationProblem
from ..identification.trust import BAD_ROW, FRAME, Finding, check_points
from ..measurements import MeasurementSet
from ._stderr import one_line

ACCEPT_UNTRUSTED = "--accept-untrusted"


def add_accept_untrusted(p: argparse.ArgumentParser, what: str) -> None:
    """``--accept-untrusted``: write a result that is not trustworthy, marked as such."""
    p.add_argument(
        ACCEPT_UNTRUSTED,
        action="store_true",
        help=f"write the calibration even when it is not trustworthy ({what}); its problems are then "
        "recorded in calibration.yaml, the report, the printed WARNING lines and the JSON",
    )


def refuse_impossible_points(problem: IdentificationProblem, data: MeasurementSet, frame_option: bool = True) -> None:
    """Raise when the measured points cannot be this arm's (units, frame, a bad row).

    ``frame_option``: the command has ``--frame`` (else the data file's ``# frame:`` comment is the way).

    Raises:
        IdentificationError: one line naming the data file and what is likely wrong.
    """
    findings = check_points(problem)
    if findings:
        raise InputError(f"nothing written: {located(findings[0], data, frame_option)}", path=data.source)


def refuse_untrusted(problems: Sequence[Finding], data: MeasurementSet, accept: bool, notes: list[str]) -> None:
    """Raise for a result with ``problems`` unless ``accept``; then add a note.

    Raises:
        IdentificationError: one line with the first problem (and the codes of the others).
    """
    if not problems:
        return
    if accept:
        notes.append(
            f"{ACCEPT_UNTRUSTED}: writing a calibration that is not trustworthy "
            f"({', '.join(p.code for p in problems)}); every output says so"
        )
        return
    others = f"; also {', '.join(p.code for p in problems[1:])}" if len(problems) > 1 else ""
    raise InputError(  # an InputError naming the data file: the line cap applies to the reason, not the path
        f"calibration not written, not trustworthy: {located(problems[0], data)}{others} "
        f"({ACCEPT_UNTRUSTED} writes it anyway, marked)",
        path=data.source,
    )


def located(finding: Finding, data: MeasurementSet, frame_option: bool = True) -> str:
    """The finding's message; for a bad row with the file line of its pose, for a frame with the way to say so."""
    index = finding.details.get("index")
    if finding.code == BAD_ROW and index is not None and data.lines:
        return f"{finding.message} (line {data.lines[index]})"
    if finding.code == FRAME and data.frame == "base":
        return f"{finding.message} ({'--frame tracker' if frame_option else 'a # frame: tracker line in the data'})"
    return finding.message


def warn_untrusted_calibration(calibration: Calibration, path: str | Path) -> None:
    """One warning line on stderr when ``calibration`` was written although not trustworthy (its ``warnings``)."""
    record = calibration.identification
    if record is None or not record.warnings:
        return
    body = f"this calibration was written with {ACCEPT_UNTRUSTED}: " + "; ".join(record.warnings)
    print(one_line(f"mdhcal: warning: {path}: ", body), file=sys.stderr)
