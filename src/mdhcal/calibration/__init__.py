"""Using an identification result: the SI Calibration and its records, its files, evaluation, update,
compensation of joint targets and of Cartesian targets and paths."""

from __future__ import annotations

from .calibration import Calibration
from .cartesian import CartesianOptions, CartesianResult, compensate_poses
from .compensation import CompensationResult, solve_joint_commands
from .evaluation import Evaluation, evaluate
from .files import export_calibration, load_calibration, save_calibration
from .payloads import Compensation, compensate, corrected_joint_commands
from .prediction import predicted_rmse
from .records import IdentificationRecord, ParameterCovariance, Provenance, TrackerRegistration, ValidationRecord
from .rigid_equivalent import fit_rigid_equivalent
from .rigid_record import JointRegion, RigidEquivalent
from .status import RowStatus, StatusCode
from .update import update_calibration
from .urdf_choice import choose_urdf_model
from .urdf_export import export_urdf

__all__ = [
    "Calibration",
    "CartesianOptions",
    "CartesianResult",
    "Compensation",
    "CompensationResult",
    "Evaluation",
    "JointRegion",
    "RigidEquivalent",
    "IdentificationRecord",
    "ParameterCovariance",
    "Provenance",
    "TrackerRegistration",
    "ValidationRecord",
    "RowStatus",
    "StatusCode",
    "choose_urdf_model",
    "compensate",
    "compensate_poses",
    "corrected_joint_commands",
    "evaluate",
    "export_calibration",
    "export_urdf",
    "fit_rigid_equivalent",
    "load_calibration",
    "predicted_rmse",
    "save_calibration",
    "solve_joint_commands",
    "update_calibration",
]
