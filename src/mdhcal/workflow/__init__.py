"""The command line's jobs as plain functions: model, data, identify, update, validate, compensate, plan.

Each function takes and returns package objects (SI units inside, mm and deg
only where an option or a file says so) and raises
:class:`~mdhcal.exceptions.MdhcalError` on bad input; :mod:`mdhcal.cli` only
parses arguments and prints. The demo and the command line run the same code:
``mdhcal demo`` is ``mdhcal simulate --split`` followed by ``mdhcal identify``.

One module per job, in the order of the data flow::

    model -> files -> evaluation -> analysis -> identification -> updating
          -> simulation (and the demo) -> compensation
"""

from __future__ import annotations

from ..targets import CARTESIAN_COLUMNS, Targets, load_targets, write_compensation, write_targets
from .analysis import PlanOutcome, paper_claim_sentence, run_plan, sample_workspace, workspace_sensitivity
from .compensation import Compensation, compensate
from .evaluation import (
    Evaluation,
    calibration_residuals,
    evaluate,
    nominal_calibration,
    representative_row,
    scene_points,
    scene_robots,
    write_scene,
)
from .files import (
    SIMULATED_MARK,
    concatenate,
    guard_outputs,
    make_output_dir,
    read_outliers_comment,
    read_target_offsets_comment,
    resolve_target_offsets,
    select_rows,
    write_simulated,
)
from .identification import IdentifyOutcome, check_joints, run_identification, write_identification_report
from .model import (
    Model,
    OptionError,
    load_errors,
    load_model,
    parameter_from_option,
    parameter_groups,
    select_parameters,
)
from .simulation import (
    DEFAULT_SPHERE_OFFSETS_MM,
    DEMO_NOISE_MM,
    DEMO_POSES,
    DEMO_TARGET_OFFSET_MM,
    TRACKER_TILT_DEG,
    TRACKER_YAW_DEG,
    DemoOutcome,
    Simulation,
    run_demo,
    simulate_data,
    tracker_pose,
    transform_text,
    write_true_errors,
)
from .updating import Comparison, UpdateOutcome, compare, run_update

__all__ = [
    "CARTESIAN_COLUMNS",
    "DEFAULT_SPHERE_OFFSETS_MM",
    "DEMO_NOISE_MM",
    "DEMO_POSES",
    "DEMO_TARGET_OFFSET_MM",
    "SIMULATED_MARK",
    "TRACKER_TILT_DEG",
    "TRACKER_YAW_DEG",
    "Comparison",
    "Compensation",
    "DemoOutcome",
    "Evaluation",
    "IdentifyOutcome",
    "Model",
    "OptionError",
    "PlanOutcome",
    "Simulation",
    "Targets",
    "UpdateOutcome",
    "calibration_residuals",
    "check_joints",
    "compare",
    "compensate",
    "concatenate",
    "evaluate",
    "guard_outputs",
    "load_errors",
    "load_model",
    "load_targets",
    "make_output_dir",
    "nominal_calibration",
    "paper_claim_sentence",
    "parameter_from_option",
    "parameter_groups",
    "read_outliers_comment",
    "read_target_offsets_comment",
    "representative_row",
    "resolve_target_offsets",
    "run_demo",
    "run_identification",
    "run_plan",
    "run_update",
    "sample_workspace",
    "scene_points",
    "scene_robots",
    "select_parameters",
    "select_rows",
    "simulate_data",
    "tracker_pose",
    "transform_text",
    "workspace_sensitivity",
    "write_compensation",
    "write_identification_report",
    "write_scene",
    "write_simulated",
    "write_targets",
    "write_true_errors",
]
