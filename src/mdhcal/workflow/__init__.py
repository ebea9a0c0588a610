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

import importlib
from typing import Any

# Each name of ``__all__`` and its module (``module:name`` where it is exported under another name),
# imported on first use: a command loads its own job's modules, not every job's.
_HOMES = {
    "as_calibration": "_inputs",
    "LOSSES": "calibrating",
    "METHODS": "calibrating",
    "SELECTIONS": "calibrating",
    "CalibrationOptions": "calibrating",
    "calibrate": "calibrating",
    "COMMANDS_WRITER": "commands:WRITER",
    "Commands": "commands",
    "CompensateOptions": "commands",
    "compensate": "commands",
    "is_commands_file": "commands",
    "load_targets": "commands",
    "DemoRun": "demonstration",
    "demo": "demonstration",
    "DEFAULT_POSES": "error_sensitivity",
    "DEMO_TARGET_OFFSET_MM": "error_sensitivity",
    "SensitivityOptions": "error_sensitivity",
    "paper_claim_sentence": "error_sensitivity",
    "sensitivity": "error_sensitivity",
    "sensitivity_report_html": "error_sensitivity",
    "sensitivity_text": "error_sensitivity",
    "workspace_sensitivity": "error_sensitivity",
    "EXAMPLE_FILES": "example",
    "ExampleFile": "example",
    "write_example": "example",
    "CRITERIA": "planning",
    "PLANNED_MARK": "planning",
    "PlannedPoses": "planning",
    "PlanOptions": "planning",
    "is_plan_file": "planning",
    "plan_poses": "planning",
    "report_source": "reports",
    "write_identification_report": "reports",
    "OUTPUT_NAMES": "run",
    "CalibrationRun": "run",
    "corrected_urdf_text": "run",
    "DEFAULT_FOLDS": "selection",
    "DEFAULT_SEED": "selection",
    "choice_record": "selection",
    "choose_parameters": "selection",
    "extrapolation_text": "selection",
    "prepare_set": "sets",
    "replaced_notes": "sets",
    "write_set": "sets",
    "DEFAULT_SPHERE_OFFSETS_MM": "simulating",
    "DEMO_NOISE_MM": "simulating",
    "DEMO_POSES": "simulating",
    "TRACKER_TILT_DEG": "simulating",
    "TRACKER_YAW_DEG": "simulating",
    "SimulateOptions": "simulating",
    "Simulation": "simulating",
    "is_simulated": "simulating",
    "simulate": "simulating",
    "tracker_pose": "simulating",
    "write_true_errors": "simulating",
    "located": "trust",
    "needs_tracker_frame": "trust",
    "refuse_impossible_points": "trust",
    "refuse_untrusted": "trust",
    "UpdateOptions": "update_run",
    "UpdateRun": "update_run",
    "update": "update_run",
    "update_report_html": "update_run",
    "changes": "updating",
    "check_fit": "updating",
    "compare": "updating",
    "drift": "updating",
    "largest": "updating",
    "ROWS": "validating",
    "Registration": "validating",
    "Validation": "validating",
    "register": "validating",
    "select_rows": "validating",
    "validate": "validating",
    "SCENE_WRITER": "viewing:WRITER",
    "ViewOptions": "viewing",
    "nominal_view": "viewing",
    "view": "viewing",
}


def __getattr__(name: str) -> Any:
    """A name of ``__all__``, imported from its module on first use."""
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    module, _, attribute = home.partition(":")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), attribute or name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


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
    "nominal_view",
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
    "sensitivity_text",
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
