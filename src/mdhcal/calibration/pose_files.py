"""The CSV of compensated Cartesian targets: the poses to send, their joints, predicted residuals and status.

One row per programmed pose, in the file's order::

    pose,[payload_kg],x_mm,y_mm,z_mm,<roll_deg,pitch_deg,yaw_deg | qw,qx,qy,qz>,q1_deg..qN_deg,
    position_error_mm,orientation_error_deg,status

The pose columns are those of the programmed file (same names and orientation
convention; a quaternion keeps the sign of the programmed one) and hold the
pose to send, TCP in the work frame; the joints are controller values (the
model's controller map) in deg (mm for a prismatic joint). Rows whose status
is not ``ok`` have empty pose and joint cells, so that they cannot be sent by
mistake; the status says why.
"""

from __future__ import annotations

import numpy as np

from ..measurements.csv_columns import csv_text
from ..measurements.poses import ORIENTATIONS, POSITION_COLUMNS, TcpPoses, matrix_to_quaternion
from ..measurements.targets import controller_columns, file_units
from ..model.mdh import MdhTable
from ..model.rotations import matrices_to_rpy
from ..units import DEG_PER_RAD, MM_PER_M
from .cartesian import CartesianResult
from .payloads import COMPENSATION_COLUMNS, leading_cells


def pose_values(result: CartesianResult, poses: TcpPoses) -> np.ndarray:
    """The poses to send as the file's columns (mm, deg or quaternion), shape (N, 6 or 7)."""
    sent = result.poses_to_send
    position = sent[:, :3, 3] * MM_PER_M
    if poses.orientation == "rpy":
        return np.column_stack([position, matrices_to_rpy(sent[:, :3, :3]) * DEG_PER_RAD])
    return np.column_stack([position, matrix_to_quaternion(sent[:, :3, :3], like=poses.quaternions)])


def cartesian_csv(table: MdhTable, poses: TcpPoses, result: CartesianResult) -> str:
    """The text of the compensated-poses file; its header ends with the compensation columns.

    Args:
        table: The nominal model (joint types, controller map).
        poses: The programmed poses as read (ids, payloads, orientation convention).
        result: Their compensation, one row per pose.
    """
    units = file_units(table)
    header = ["pose"] + ["payload_kg"] * (poses.payload_kg is not None) + list(POSITION_COLUMNS)
    header += list(ORIENTATIONS[poses.orientation]) + [f"q{j + 1}_{u}" for j, u in enumerate(units)]
    header += list(COMPENSATION_COLUMNS)
    values = pose_values(result, poses)
    sent = [list(map(repr, values[:, i].tolist())) for i in range(values.shape[1])]
    sent += controller_columns(table, result.q, units)
    cells = leading_cells(poses.pose_ids, poses.payload_kg, sent, result.ok)
    cells += [[f"{v:.6g}" for v in (error * factor).tolist()] for error, factor in _errors(result)]
    cells.append(list(result.status_text))
    return csv_text(header, cells)


def _errors(result: CartesianResult) -> tuple[tuple[np.ndarray, float], ...]:
    """The predicted residuals and their file factors: position [m] to mm, orientation [rad] to deg."""
    return ((result.position_error, MM_PER_M), (result.orientation_error, DEG_PER_RAD))


__all__ = ["cartesian_csv", "pose_values"]
