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

from .._lazy import lazy_names

# Each exported name and its module, imported on first use (PEP 562): a command loads the modules it
# needs, not the whole stage (issue 24: identify on 50 poses at most 3x `import pinocchio`).
_HOMES = {
    "FRAMES": "_units",
    "OPTIONAL_COLUMNS": "_units",
    "SET_NAMES": "_units",
    "read_outliers_comment": "comments",
    "read_target_offsets_comment": "comments",
    "csv_text": "csv_columns",
    "MeasurementSet": "dataset",
    "pose_id_problem": "dataset",
    "concatenate": "joining",
    "ORIENTATIONS": "poses",
    "POSITION_COLUMNS": "poses",
    "TcpPoses": "poses",
    "load_poses": "poses",
    "matrix_to_quaternion": "poses",
    "load_measurements": "reader",
    "read_measurements": "reader",
    "CARTESIAN_COLUMNS": "targets",
    "Targets": "targets",
    "controller_cells": "targets",
    "controller_columns": "targets",
    "file_units": "targets",
    "load_targets": "targets",
    "targets_csv": "targets",
    "PRESETS": "tracker_exports",
    "ExportTable": "tracker_exports",
    "parse_column_map": "tracker_exports",
    "read_export": "tracker_exports",
    "JOINS": "tracker_import",
    "JointTable": "tracker_import",
    "TrackerImport": "tracker_import",
    "import_tracker": "tracker_import",
    "read_joint_file": "tracker_import",
    "measurements_csv": "writer",
    "save_measurements": "writer",
}

__getattr__, __dir__ = lazy_names(__name__, _HOMES, globals())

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
