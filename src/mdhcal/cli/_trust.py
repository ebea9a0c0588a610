"""The trust refusals in command-line words (the rules are :mod:`mdhcal.workflow.trust`'s).

Data that cannot be the arm's are always refused; a result that is not
trustworthy is refused unless ``--accept-untrusted`` is given: then it is
written with its problems in every output, and ``validate`` and
``compensate`` repeat them as a warning line when they read it.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator, Sequence

from ..exceptions import ImpossibleData, InputError, UntrustedResult
from ..identification import Finding
from ..measurements import MeasurementSet
from ..workflow import SavedCalibration, located, needs_tracker_frame, open_calibration
from ._stderr import one_line
from .flags._shared import ACCEPT_UNTRUSTED


@contextlib.contextmanager
def refusals(data: MeasurementSet, frame_option: bool = True) -> Iterator[None]:
    """Turn the library's trust refusals into the command line's one-line errors.

    ``frame_option``: the command has ``--frame`` (else the data file's ``# frame:`` comment is the way).
    """
    try:
        yield
    except ImpossibleData as err:
        raise InputError(f"nothing written: {_worded(err.findings[0], data, frame_option)}", path=data.source) from err
    except UntrustedResult as err:
        problems = err.findings
        others = f"; also {', '.join(p.code for p in problems[1:])}" if len(problems) > 1 else ""
        raise InputError(  # an InputError naming the data file: the line cap applies to the reason, not the path
            f"calibration not written, not trustworthy: {_worded(problems[0], data)}{others} "
            f"({ACCEPT_UNTRUSTED} writes it anyway, marked)",
            path=data.source,
        ) from err


def accepted_note(problems: Sequence[Finding]) -> str:
    """The note of a result written although not trustworthy."""
    return (
        f"{ACCEPT_UNTRUSTED}: writing a calibration that is not trustworthy "
        f"({', '.join(p.code for p in problems)}); every output says so"
    )


def _worded(finding: Finding, data: MeasurementSet, frame_option: bool = True) -> str:
    """The finding's message; for a frame with the way to say so."""
    if needs_tracker_frame(finding, data):
        return f"{finding.message} ({'--frame tracker' if frame_option else 'a # frame: tracker line in the data'})"
    if finding.details.get("drop") and frame_option:  # identify: its --select cv and --params can do it
        return f"{finding.message} (--select cv, --params=-NAME)"
    return located(finding, data)


def load_checked(path: str) -> SavedCalibration:
    """The calibration of a set (:func:`mdhcal.workflow.open_calibration`); a warning line when it was written
    although not trustworthy."""
    saved = open_calibration(path)
    if saved.untrusted:
        body = f"this calibration was written with {ACCEPT_UNTRUSTED}: " + "; ".join(saved.untrusted)
        print(one_line(f"mdhcal: warning: {path}: ", body), file=sys.stderr)
    return saved
