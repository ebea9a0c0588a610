"""Writing a measurement set in the format the reader reads."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from .._file_kinds import FileKind
from .._output_file import write_output_file
from ..model.mdh import REVOLUTE, MdhTable
from ..units import DEG_PER_RAD, JOINT_UNITS, MM
from ._units import _AXES, _UNITS
from .dataset import MeasurementSet
from .orientation import QUATERNION_COLUMNS, matrix_to_quaternion


def save_measurements(
    ms: MeasurementSet,
    path: str | Path,
    joint_names_count: int | None = None,
    table: MdhTable | None = None,
    *,
    force: bool = False,
) -> None:
    """Write a set in the format :func:`load_measurements` reads.

    Floats are written at repr precision, so a reload reproduces the values to
    about 1e-15 relative (deg -> rad and mm -> m conversions). Columns: pose,
    set (if any row has one), q1_deg..qN_deg, x_mm, y_mm, z_mm (one sphere seen
    at every pose) or x1_mm, y1_mm, z1_mm, ... (otherwise), payload_kg (if any
    is non-zero), temp_c (or temp1_c..tempN_c per joint) and sigma_mm (if present), and a 6-DoF
    probe's qw, qx, qy, qz and sigma_deg (if the set has orientations; empty cells on
    position-only rows). A tracker-frame set
    gets a ``# frame: tracker`` comment on the first line.

    Args:
        ms: The set.
        path: The CSV file to write.
        joint_names_count: The model's joint count, when known: the set's q
            must have that many columns (a guard against the wrong model).
        table: The model, when known: prismatic joints are then written in mm.
        force: Replace a file mdhcal did not write. Measured data, a file of another kind of mdhcal's or
            of a set, and a symbolic link are never replaced (:func:`mdhcal._output_file.check_output_file`).

    Raises:
        OutputError: when ``path`` may not be replaced (it wrote through a link and over any file).
    """
    text = measurements_csv(ms, joint_names_count, table)
    write_output_file(path, text, kind=SAVED, force=force)


# What save_measurements writes: measured data, which no output replaces (recognised as such, not as this kind).
SAVED = FileKind("measurements", "measurements", "written by mdhcal.save_measurements", lambda head: False)


def measurements_csv(ms: MeasurementSet, joint_names_count: int | None = None, table: MdhTable | None = None) -> str:
    """The text :func:`save_measurements` writes (arguments as there)."""
    n = ms.n_joints
    if joint_names_count is not None and joint_names_count != n:
        raise ValueError(f"the set has {n} joint values per row, the model {joint_names_count}")
    joint_units = _joint_units(table, n)
    with_payload = bool(np.any(ms.payload_kg != 0.0))
    per_sphere = ms.sigma is not None and np.ndim(ms.sigma) == 2
    header = _header(ms, joint_units, with_payload, per_sphere)
    stream = io.StringIO(newline="")
    if ms.frame == "tracker":
        stream.write("# frame: tracker\n")
    writer = csv.writer(stream, lineterminator="\n")
    writer.writerow(header)
    orientation = _orientation_cells(ms)
    for i in range(len(ms)):
        row = [ms.pose_ids[i]] + ([ms.sets[i]] if "set" in header else [])
        q_file = ms.q[i] if table is None else table.to_controller_joints(ms.q[i])
        row += [repr(float(v / _UNITS[u])) for v, u in zip(q_file, joint_units)]
        for point in ms.points[i]:
            row += ["", "", ""] if np.isnan(point[0]) else [repr(float(v / MM)) for v in point]
        row += [repr(float(ms.payload_kg[i]))] * with_payload
        if ms.temperature_c is not None:
            row += [repr(float(v)) for v in np.atleast_1d(ms.temperature_c[i])]
        if per_sphere:
            row += ["" if not np.isfinite(v) else repr(float(v / MM)) for v in ms.sigma[i]]
        elif ms.sigma is not None:
            row.append(repr(float(ms.sigma[i] / MM)))
        writer.writerow(row + orientation[i])
    return stream.getvalue()


def _orientation_cells(ms: MeasurementSet) -> list[list[str]]:
    """The cells qw, qx, qy, qz, sigma_deg of each row (empty where position-only); [] per row without them."""
    if ms.orientations is None:
        return [[] for _ in range(len(ms))]
    out = []
    for rotation, sigma in zip(ms.orientations, ms.orientation_sigma, strict=True):
        if not np.isfinite(sigma):
            out.append([""] * (len(QUATERNION_COLUMNS) + 1))
            continue
        out.append([repr(float(v)) for v in matrix_to_quaternion(rotation)] + [repr(float(sigma * DEG_PER_RAD))])
    return out


def _joint_units(table: MdhTable | None, n: int) -> list[str]:
    """The file unit of each of the ``n`` joints (:attr:`MdhTable.joint_units`); ``deg`` for all without a table."""
    return list(table.joint_units) if table is not None else [JOINT_UNITS[REVOLUTE][0]] * n


def _header(ms: MeasurementSet, joint_units: list[str], with_payload: bool, per_sphere: bool) -> list[str]:
    """The column names: pose, set, joints, points (numbered when there are several spheres or gaps), the rest."""
    numbered = ms.n_targets > 1 or not bool(np.all(ms.visible))
    header = ["pose"] + (["set"] if any(ms.sets) else []) + [f"q{j + 1}_{u}" for j, u in enumerate(joint_units)]
    if numbered:
        header += [f"{axis}{s + 1}_mm" for s in range(ms.n_targets) for axis in _AXES]
    else:
        header += [f"{axis}_mm" for axis in _AXES]
    header += ["payload_kg"] * with_payload
    if ms.temperature_c is not None:
        per_joint = np.ndim(ms.temperature_c) == 2
        header += [f"temp{j + 1}_c" for j in range(ms.n_joints)] if per_joint else ["temp_c"]
    if per_sphere:
        header += [f"sigma{s + 1}_mm" for s in range(ms.n_targets)]
    elif ms.sigma is not None:
        header.append("sigma_mm")
    if ms.orientations is not None:
        header += [*QUATERNION_COLUMNS, "sigma_deg"]
    return header
