"""Refusing what cannot be trusted, before any file is written (findings of :mod:`mdhcal.identification.trust`).

Data that cannot be the arm's (another unit, another frame, a bad row) are
always refused (:class:`~mdhcal.exceptions.ImpossibleData`). A result that is
not trustworthy (rank far below the model's, no convergence, residuals far
above sigma) is refused (:class:`~mdhcal.exceptions.UntrustedResult`) unless
it is accepted: then it is written with its problems in every output.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..exceptions import ImpossibleData, UntrustedResult
from ..identification.problem import IdentificationProblem
from ..identification.trust import BAD_ROW, FRAME, Finding, check_points
from ..measurements import MeasurementSet


def refuse_impossible_points(problem: IdentificationProblem, data: MeasurementSet) -> None:
    """Raise when the measured points cannot be this arm's (units, frame, a bad row).

    Raises:
        ImpossibleData: naming the data file, with the findings.
    """
    findings = check_points(problem)
    if findings:
        raise ImpossibleData(located(findings[0], data), findings=findings, path=data.source)


def refuse_untrusted(problems: Sequence[Finding], data: MeasurementSet, result: object = None) -> None:
    """Raise for a result with ``problems``.

    Raises:
        UntrustedResult: with the first problem (and the codes of the others) and every finding.
    """
    if not problems:
        return
    others = f"; also {', '.join(p.code for p in problems[1:])}" if len(problems) > 1 else ""
    where = f"{data.source}: " if data.source else ""
    reason = f"{where}not trustworthy: {located(problems[0], data)}{others}"
    raise UntrustedResult(reason, findings=tuple(problems), result=result, path=data.source)


def located(finding: Finding, data: MeasurementSet) -> str:
    """The finding's message; for a bad row of a file with the file line of its pose."""
    index = finding.details.get("index")
    if finding.code == BAD_ROW and index is not None and data.lines and data.source:
        return f"{finding.message} (line {data.lines[index]})"
    return finding.message


def needs_tracker_frame(finding: Finding, data: MeasurementSet) -> bool:
    """Whether the finding says base-frame data are likely the tracker's (the way out: say so)."""
    return finding.code == FRAME and data.frame == "base"
