"""mdhcal: kinematic calibration of heavy-load industrial robots.

The data flow is the folder layout, one stage per subpackage; each stage
imports only from the stages before it::

    model -> measurements -> identification -> calibration -> analysis
          -> simulation -> report -> workflow -> cli

This module re-exports the names a script needs; everything else lives in its
stage (``mdhcal.model``, ``mdhcal.identification``, ...).
"""

from __future__ import annotations

from ._version import __version__
from .exceptions import CompensationError, IdentificationError, InputError, MdhcalError, ModelError
from .exceptions import UntrustedResult
from .model import MdhLink, MdhRobot, MdhTable, Robot, extract_mdh, load_mdh_yaml, save_mdh_yaml, table_to_urdf
from .model.loading import load_robot
from .resources import default_model_path, load_default_table
from .measurements import MeasurementSet, load_measurements, save_measurements
from .identification import IdentificationResult, ParameterSet, build_identification_problem, compute_metrics, identify
from .calibration import Calibration, corrected_joint_commands, evaluate, export_calibration, load_calibration
from .calibration import export_urdf, update_calibration
from .workflow import CalibrationOptions, CalibrationRun, calibrate, validate

# the jobs: compensate, view, plan, simulate, update, demo (their options: mdhcal.workflow)
from .workflow import (
    compensate,
    demo,
    load_targets,
    plan_poses,
    sensitivity,
    simulate,
    update,
    view,
)

__all__ = [
    # the jobs (api-jobs)
    "compensate",
    "demo",
    "load_targets",
    "plan_poses",
    "sensitivity",
    "simulate",
    "update",
    "view",
    # the stages
    "Calibration",
    "CalibrationOptions",
    "CalibrationRun",
    "CompensationError",
    "IdentificationError",
    "IdentificationResult",
    "InputError",
    "MdhLink",
    "MdhRobot",
    "MdhTable",
    "MdhcalError",
    "MeasurementSet",
    "ModelError",
    "ParameterSet",
    "Robot",
    "UntrustedResult",
    "build_identification_problem",
    "calibrate",
    "compute_metrics",
    "corrected_joint_commands",
    "default_model_path",
    "evaluate",
    "export_calibration",
    "export_urdf",
    "extract_mdh",
    "identify",
    "load_calibration",
    "load_default_table",
    "load_mdh_yaml",
    "load_measurements",
    "load_robot",
    "save_mdh_yaml",
    "save_measurements",
    "table_to_urdf",
    "update_calibration",
    "validate",
    "__version__",
]
