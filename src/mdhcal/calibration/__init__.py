"""Using an identification result: the Calibration, its files, evaluation, online update, compensation."""

from __future__ import annotations

from .compensation import CompensationResult, corrected_joint_commands
from .evaluation import Evaluation, evaluate
from .files import Calibration, export_calibration, load_calibration, save_calibration
from .payloads import Compensation, compensate
from .status import RowStatus, StatusCode
from .update import update_calibration

__all__ = [
    "Calibration",
    "Compensation",
    "CompensationResult",
    "Evaluation",
    "RowStatus",
    "StatusCode",
    "compensate",
    "corrected_joint_commands",
    "evaluate",
    "export_calibration",
    "load_calibration",
    "save_calibration",
    "update_calibration",
]
