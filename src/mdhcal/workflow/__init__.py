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
from .commands import WRITER as COMMANDS_WRITER
from .commands import Commands, CompensateOptions, compensate, is_commands_file, load_targets
from .demonstration import DemoRun, demo
from .error_sensitivity import (
    DEFAULT_POSES,
    DEMO_TARGET_OFFSET_MM,
    SensitivityOptions,
    paper_claim_sentence,
    sensitivity,
    sensitivity_report_html,
    workspace_sensitivity,
)
from .example import EXAMPLE_FILES, ExampleFile, write_example
from .planning import CRITERIA, PLANNED_MARK, PlannedPoses, PlanOptions, is_plan_file, plan_poses
from .reports import report_source, write_identification_report
from .run import OUTPUT_NAMES, CalibrationRun, corrected_urdf_text
from .selection import DEFAULT_FOLDS, DEFAULT_SEED, choice_record, choose_parameters, extrapolation_text
from .sets import prepare_set, replaced_notes, write_set
from .simulating import (
    DEFAULT_SPHERE_OFFSETS_MM,
    DEMO_NOISE_MM,
    DEMO_POSES,
    TRACKER_TILT_DEG,
    TRACKER_YAW_DEG,
    SimulateOptions,
    Simulation,
    is_simulated,
    simulate,
    tracker_pose,
    write_true_errors,
)
from .trust import located, needs_tracker_frame, refuse_impossible_points, refuse_untrusted
from .update_run import UpdateOptions, UpdateRun, update, update_report_html
from .updating import changes, check_fit, compare, drift, largest
from .validating import ROWS, Registration, Validation, register, select_rows, validate
from .viewing import WRITER as SCENE_WRITER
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
    "EXAMPLE_FILES",
    "ExampleFile",
    "PlanOptions",
    "PlannedPoses",
    "SensitivityOptions",
    "SimulateOptions",
    "Simulation",
    "UpdateOptions",
    "UpdateRun",
    "Registration",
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
    "register",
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
    # used by the later stages
    "COMMANDS_WRITER",
    "SCENE_WRITER",
    "CRITERIA",
    "DEFAULT_POSES",
    "DEFAULT_SPHERE_OFFSETS_MM",
    "DEMO_NOISE_MM",
    "DEMO_POSES",
    "DEMO_TARGET_OFFSET_MM",
    "PLANNED_MARK",
    "TRACKER_TILT_DEG",
    "TRACKER_YAW_DEG",
    "changes",
    "check_fit",
    "compare",
    "drift",
    "is_commands_file",
    "is_plan_file",
    "is_simulated",
    "largest",
    "tracker_pose",
    "update_report_html",
    "write_true_errors",
    "write_example",
]
