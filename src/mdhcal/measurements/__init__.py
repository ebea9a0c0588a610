"""Measurement sets: controller joint values and laser-tracker points, CSV I/O.

The CSV file has one row per pose and a header row. Lines that start with
``#`` are comments wherever they are (they still count for line numbers);
blank lines are skipped. Columns, in any order:

- ``q1_deg`` .. ``qN_deg`` (required): joint values from the controller, N =
  the model's number of joints.
- ``x_mm, y_mm, z_mm`` (one target sphere) or ``x1_mm, y1_mm, z1_mm, x2_mm,
  ...`` (numbered spheres, required): measured sphere centres. The three cells
  of a numbered sphere may be left empty together (not seen at that pose).
- ``pose`` (id, default "1", "2", ...), ``set`` (``identification``,
  ``validation`` or empty), ``payload_kg``, ``temperature_c``, ``sigma_mm``
  (measurement std of the row, > 0): optional. When one of the numeric
  optional columns is present, every row must fill it.
- ``qw, qx, qy, qz`` (scalar first) or ``roll_deg, pitch_deg, yaw_deg`` (URDF), and
  ``sigma_deg`` (optional): a 6-DoF probe's orientation (:mod:`.orientation`); a row
  may leave them empty (position-only); a ``# sigma_deg: S`` comment gives the sigma
  of every row.

A comment ``# frame: tracker`` or ``# frame: base`` says in which frame the
points are given (default base). Inside the package everything is SI (m, rad).
"""

from __future__ import annotations

from ._units import FRAMES, OPTIONAL_COLUMNS, SET_NAMES
from .comments import read_outliers_comment, read_target_offsets_comment
from .csv_columns import csv_text
from .dataset import MeasurementSet, pose_id_problem
from .joining import concatenate
from .poses import ORIENTATIONS, POSITION_COLUMNS, TcpPoses, load_poses, matrix_to_quaternion
from .reader import load_measurements, read_measurements
from .targets import (
    CARTESIAN_COLUMNS,
    Targets,
    controller_cells,
    controller_columns,
    file_units,
    load_targets,
    targets_csv,
)
from .tracker_exports import PRESETS, ExportTable, parse_column_map, read_export
from .tracker_import import JOINS, JointTable, TrackerImport, import_tracker, read_joint_file
from .writer import measurements_csv, save_measurements

__all__ = [
    "JOINS",
    "PRESETS",
    "ExportTable",
    "JointTable",
    "TrackerImport",
    "import_tracker",
    "parse_column_map",
    "read_export",
    "read_joint_file",
    "FRAMES",
    "OPTIONAL_COLUMNS",
    "SET_NAMES",
    "MeasurementSet",
    "concatenate",
    "TcpPoses",
    "load_measurements",
    "load_poses",
    "pose_id_problem",
    "read_measurements",
    "save_measurements",
    # used by the later stages
    "CARTESIAN_COLUMNS",
    "Targets",
    "controller_cells",
    "controller_columns",
    "csv_text",
    "file_units",
    "load_targets",
    "measurements_csv",
    "read_outliers_comment",
    "read_target_offsets_comment",
    "targets_csv",
    "ORIENTATIONS",
    "POSITION_COLUMNS",
    "matrix_to_quaternion",
]
