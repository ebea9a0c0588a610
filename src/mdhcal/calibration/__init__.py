"""Using an identification result: the SI Calibration and its records, its files, evaluation, update,
compensation of joint targets and of Cartesian targets and paths."""

from __future__ import annotations

from .calibration import Calibration
from .cartesian import CartesianOptions, CartesianResult, compensate_poses
from .compensation import CompensationResult, corrected_joint_commands
from .evaluation import Evaluation, evaluate
from .files import export_calibration, load_calibration, save_calibration
from .payloads import Compensation, compensate
from .prediction import predicted_rmse
from .records import IdentificationRecord, ParameterCovariance, Provenance, TrackerRegistration, ValidationRecord
from .status import RowStatus, StatusCode
from .update import update_calibration

__all__ = [
    "Calibration",
    "CartesianOptions",
    "CartesianResult",
    "Compensation",
    "CompensationResult",
    "Evaluation",
    "IdentificationRecord",
    "ParameterCovariance",
    "Provenance",
    "TrackerRegistration",
    "ValidationRecord",
    "RowStatus",
    "StatusCode",
    "compensate",
    "compensate_poses",
    "corrected_joint_commands",
    "evaluate",
    "export_calibration",
    "load_calibration",
    "predicted_rmse",
    "save_calibration",
    "update_calibration",
]
