"""Using an identification result: the SI Calibration and its records, its files, evaluation, update,
compensation of joint targets and of Cartesian targets and paths."""

from __future__ import annotations

from .calibration import Calibration
from .cartesian import CartesianOptions, CartesianResult, compensate_poses
from .compensation import (
    DEFAULT_MAX_CORRECTION,
    DEFAULT_MAX_PRISMATIC_CORRECTION,
    CompensationResult,
    solve_joint_commands,
)
from .evaluation import Evaluation, calibration_residuals, evaluate, nominal_calibration, representative_row
from .file_format.rigid import urdf_only_dict
from .files import CALIBRATION_FORMAT, check_calibration_set, export_calibration, load_calibration, save_calibration
from .orientation import OrientationScore, calibration_orientation_residuals, orientation_score
from .payloads import COMPENSATION_COLUMNS, Compensation, compensate, compensation_csv, corrected_joint_commands
from .pose_files import cartesian_csv
from .prediction import predicted_rmse
from .records import (
    Comparison,
    CrossValidationRecord,
    IdentificationRecord,
    ParameterCovariance,
    ParentRecord,
    Provenance,
    TrackerRegistration,
    ValidationRecord,
)
from .registration import Registration, register, spread_poses
from .rigid_equivalent import fit_rigid_equivalent
from .rigid_record import SAG_NOTE, JointRegion, RigidEquivalent, rigid_description, sag_note
from .status import RowStatus, StatusCode
from .update import carried_prior, changes_beyond_prior, check_prior_covariance, update_calibration, update_problem
from .urdf_choice import choose_urdf_model, updated_urdf_model, urdf_only_accuracy, with_urdf_model
from .urdf_export import export_urdf
from .urdf_only import evaluate_urdf_only

__all__ = [
    "Calibration",
    "OrientationScore",
    "calibration_orientation_residuals",
    "orientation_score",
    "CartesianOptions",
    "CartesianResult",
    "Compensation",
    "CompensationResult",
    "Evaluation",
    "JointRegion",
    "Registration",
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
    "register",
    "spread_poses",
    "export_calibration",
    "export_urdf",
    "fit_rigid_equivalent",
    "load_calibration",
    "predicted_rmse",
    "save_calibration",
    "solve_joint_commands",
    "update_calibration",
    # used by the later stages
    "CALIBRATION_FORMAT",
    "COMPENSATION_COLUMNS",
    "Comparison",
    "CrossValidationRecord",
    "DEFAULT_MAX_CORRECTION",
    "DEFAULT_MAX_PRISMATIC_CORRECTION",
    "ParentRecord",
    "SAG_NOTE",
    "calibration_residuals",
    "carried_prior",
    "changes_beyond_prior",
    "check_calibration_set",
    "check_prior_covariance",
    "compensation_csv",
    "evaluate_urdf_only",
    "nominal_calibration",
    "representative_row",
    "rigid_description",
    "sag_note",
    "update_problem",
    "updated_urdf_model",
    "urdf_only_accuracy",
    "urdf_only_dict",
    "with_urdf_model",
    "cartesian_csv",
]
