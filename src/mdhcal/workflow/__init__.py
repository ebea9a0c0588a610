"""The jobs a user runs, end to end, each one function with one frozen options type.

The last stage before the command line: it composes the stages before it
(model, measurements, identification, calibration, analysis, simulation,
report) into the jobs ``mdhcal`` runs, so that a script does with
``import mdhcal`` whatever a command does. Values are SI; errors are
:class:`mdhcal.MdhcalError` subclasses that name data, never flags.

- :func:`calibrate` (``mdhcal identify``) returns a :class:`CalibrationRun`, whose
  :meth:`~CalibrationRun.save` writes the set of files;
- :func:`validate` (``mdhcal validate``) returns a :class:`Validation`.
"""

from __future__ import annotations

from ._inputs import as_calibration
from .calibrating import LOSSES, METHODS, SELECTIONS, CalibrationOptions, calibrate
from .reports import (
    paper_claim_sentence,
    report_source,
    sensitivity_report_html,
    workspace_sensitivity,
    write_identification_report,
)
from .run import OUTPUT_NAMES, CalibrationRun, corrected_urdf_text
from .selection import DEFAULT_FOLDS, DEFAULT_SEED, choice_record, choose_parameters, extrapolation_text
from .sets import prepare_set, replaced_notes, write_set
from .trust import located, needs_tracker_frame, refuse_impossible_points, refuse_untrusted
from .validating import ROWS, Validation, select_rows, validate

__all__ = [
    "DEFAULT_FOLDS",
    "DEFAULT_SEED",
    "LOSSES",
    "METHODS",
    "OUTPUT_NAMES",
    "ROWS",
    "SELECTIONS",
    "CalibrationOptions",
    "CalibrationRun",
    "Validation",
    "as_calibration",
    "calibrate",
    "choice_record",
    "choose_parameters",
    "corrected_urdf_text",
    "extrapolation_text",
    "located",
    "needs_tracker_frame",
    "paper_claim_sentence",
    "prepare_set",
    "refuse_impossible_points",
    "refuse_untrusted",
    "replaced_notes",
    "report_source",
    "select_rows",
    "sensitivity_report_html",
    "validate",
    "workspace_sensitivity",
    "write_identification_report",
    "write_set",
]
