"""The jobs a user runs, end to end, each one function with one frozen options type.

The last stage before the command line: it composes the stages before it
(model, measurements, identification, calibration, analysis, simulation,
report) into the jobs ``mdhcal`` runs, so that a script does with
``import mdhcal`` whatever a command does. Values are SI; errors are
:class:`mdhcal.MdhcalError` subclasses that name data, never flags.

- :func:`calibrate` (``mdhcal identify``) returns a :class:`CalibrationRun`, whose
  :meth:`~CalibrationRun.save` writes the set of files;
- :func:`validate` (``mdhcal validate``) returns a :class:`Validation`;
- :func:`update` (``mdhcal update``) returns an :class:`UpdateRun`, whose
  :meth:`~UpdateRun.save` writes the set;
- :func:`demo` (``mdhcal demo``) writes the paper's experiment, simulated, as one set.
"""

from __future__ import annotations

from ._inputs import as_calibration
from .calibrating import LOSSES, METHODS, SELECTIONS, CalibrationOptions, calibrate
from .commands import Commands, CompensateOptions, compensate, load_targets
from .demonstration import DemoRun, demo
from .error_sensitivity import (
    SensitivityOptions,
    paper_claim_sentence,
    sensitivity,
    sensitivity_report_html,
    workspace_sensitivity,
)
from .planning import PlannedPoses, PlanOptions, plan_poses
from .reports import report_source, write_identification_report
from .run import OUTPUT_NAMES, CalibrationRun, corrected_urdf_text
from .selection import DEFAULT_FOLDS, DEFAULT_SEED, choice_record, choose_parameters, extrapolation_text
from .sets import prepare_set, replaced_notes, write_set
from .simulating import SimulateOptions, Simulation, simulate
from .trust import located, needs_tracker_frame, refuse_impossible_points, refuse_untrusted
from .update_run import UpdateOptions, UpdateRun, update
from .validating import ROWS, Validation, select_rows, validate
from .viewing import ViewOptions, view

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
    "Commands",
    "CompensateOptions",
    "DemoRun",
    "PlanOptions",
    "PlannedPoses",
    "SensitivityOptions",
    "SimulateOptions",
    "Simulation",
    "UpdateOptions",
    "UpdateRun",
    "Validation",
    "ViewOptions",
    "as_calibration",
    "calibrate",
    "choice_record",
    "choose_parameters",
    "compensate",
    "corrected_urdf_text",
    "demo",
    "extrapolation_text",
    "load_targets",
    "located",
    "needs_tracker_frame",
    "paper_claim_sentence",
    "plan_poses",
    "prepare_set",
    "refuse_impossible_points",
    "refuse_untrusted",
    "replaced_notes",
    "report_source",
    "select_rows",
    "sensitivity",
    "sensitivity_report_html",
    "simulate",
    "update",
    "validate",
    "view",
    "workspace_sensitivity",
    "write_identification_report",
    "write_set",
]
