"""TCP pose CSV files: the Cartesian program to compensate (position, orientation, optional joint guess).

A pose file follows the conventions of the other CSV files of
:mod:`mdhcal.measurements`: lines that start with ``#`` are comments (counted
for line numbers), blank lines are skipped, one header row, then one row per
pose. Columns, in any order:

- ``x_mm``, ``y_mm``, ``z_mm`` (required): the TCP position in the work-object frame;
- the orientation (required), one of two conventions, named by the columns:
  ``roll_deg``, ``pitch_deg``, ``yaw_deg`` (URDF fixed-axis rpy,
  ``R = Rz(yaw) Ry(pitch) Rx(roll)``), or ``qw``, ``qx``, ``qy``, ``qz`` (a unit
  quaternion, normalised when within 5e-4 of unit length);
- ``pose`` (id, default "1", "2", ...) and ``payload_kg`` (>= 0): optional;
- ``q1_deg`` .. ``qN_deg`` (optional, all joints or none; ``_rad``, ``_mm``,
  ``_m`` or the joint's name as in a measurement file): a joint guess that
  selects the solution branch, as a controller's configuration does. A row may
  leave all its joint cells empty (no guess: the previous row's solution is
  used), not some of them.

Every bad cell is one :class:`~mdhcal.exceptions.InputError` naming the file,
the line and the column.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from ..exceptions import InputError
from ..model.mdh import MdhTable
from ..model.rotations import rpy_to_matrices
from ..units import DEG, MAX_DISTANCE, MM, MM_PER_M
from ._cells import CsvFile, Problems, read_csv_file
from ._joints import check_turns
from ._layout import joint_column
from ._units import _UNITS
from .orientation import (
    QUATERNION_COLUMNS,
    QUATERNION_NORM_TOLERANCE,
    RPY_COLUMNS,
    matrix_to_quaternion,
    quaternion_to_matrix,
)
from .reader import header_payload, header_pose_ids
from .temperature import is_temperature_column, read_temperatures

Array = npt.NDArray[np.float64]

POSITION_COLUMNS = ("x_mm", "y_mm", "z_mm")
ORIENTATIONS = {"rpy": RPY_COLUMNS, "quaternion": QUATERNION_COLUMNS}
IDENTITY_QUATERNION = np.array([1.0, 0.0, 0.0, 0.0])  # (qw, qx, qy, qz)


@dataclass(frozen=True, eq=False)
class TcpPoses:
    """TCP poses read from a CSV file, in the work-object frame, SI.

    Attributes:
        poses: TCP poses in the work-object frame [m], shape (N, 4, 4).
        orientation: ``rpy`` or ``quaternion``: the file's convention (the output keeps it).
        pose_ids: One per row.
        payload_kg: Per row [kg], shape (N,), or None without the column.
        q_guess: Model joint guesses [rad or m], shape (N, n), NaN rows without a guess; None without the columns.
        lines: 1-based file line of each row.
        quaternions: The file's quaternions (w, x, y, z), shape (N, 4), or None (rpy files): the output
            keeps each row's sign.
        temperature_c: Per row [deg C], shape (N,) (``temp_c``) or (N, n) (``temp<j>_c``), or None
            (:mod:`.temperature`).
    """

    poses: Array
    orientation: str
    pose_ids: tuple[str, ...]
    payload_kg: Array | None
    q_guess: Array | None
    lines: tuple[int, ...]
    quaternions: Array | None = None
    temperature_c: Array | None = None


def load_poses(path: str | Path, table: MdhTable, *, text: str | None = None) -> TcpPoses:
    """Read TCP poses: ``x_mm, y_mm, z_mm``, rpy or quaternion, optional ``pose``, ``payload_kg``, joint guess.

    The cells are read by the one CSV rule of every mdhcal file (:mod:`._cells`), a column at a time.

    Args:
        path: The CSV file; with ``text``, only its name (errors name it), e.g. ``<stdin>``.
        table: The model (number of joints, joint names and units, controller map).
        text: The file's text, already read (standard input); default: read ``path``.

    Raises:
        InputError: naming the file, line and column of the first problem.
    """
    path = Path(path)
    cells = read_csv_file(path, text)
    header = list(cells.header)
    orientation, joints = _check_header(header, table, path, cells.header_line)
    if not len(cells):
        raise InputError("no data rows after the header", path=path, line=cells.header_line)
    problems = Problems(cells)
    cells.check_counts(problems)
    poses = np.tile(np.eye(4), (len(cells), 1, 1))
    poses[:, :3, 3] = _positions(cells, problems)
    quaternions = None
    if orientation == "rpy":
        rpy = _numbers(cells, problems, RPY_COLUMNS) * DEG
        poses[:, :3, :3] = rpy_to_matrices(np.where(np.isfinite(rpy).all(axis=1)[:, None], rpy, 0.0))  # bad: a problem
    else:
        quaternions = _quaternions(cells, problems)
        finite = np.isfinite(quaternions).all(axis=1)[:, None]
        poses[:, :3, :3] = quaternion_to_matrix(np.where(finite, quaternions, [1.0, 0.0, 0.0, 0.0]))
    ids, payload = header_pose_ids(cells, problems), header_payload(cells, problems)
    guess = _guesses(cells, problems, table, joints) if joints else None
    temperature = read_temperatures(cells, problems, table.n_joints)
    problems.raise_first()
    return TcpPoses(
        poses=poses,
        orientation=orientation,
        pose_ids=tuple(ids),
        payload_kg=payload,
        q_guess=guess,
        lines=tuple(cells.lines.tolist()),
        quaternions=quaternions,
        temperature_c=temperature,
    )


def _check_header(header: list[str], table: MdhTable, path: Path, line: int) -> tuple[str, list[tuple[str, str]]]:
    """The orientation convention and the (column, unit) of each joint guess ([] without); raises on a bad header."""
    known = {"pose", "payload_kg", *POSITION_COLUMNS, *RPY_COLUMNS, *QUATERNION_COLUMNS}
    found: dict[int, tuple[str, str]] = {}
    for k, name in enumerate(header):
        if name in header[:k]:
            raise InputError("duplicate column", path=path, line=line, field=name)
        joint = joint_column(name, table)
        if joint is not None and 1 <= joint[0] <= table.n_joints:
            if joint[0] in found:
                raise InputError(f"joint {joint[0]} has two columns", path=path, line=line, field=name)
            found[joint[0]] = (name, joint[1])
        elif name not in known and not is_temperature_column(name):
            listed = "pose, x_mm, y_mm, z_mm, roll_deg..yaw_deg or qw..qz, payload_kg, temp_c, q1_deg.."
            raise InputError(f"unknown column (known: {listed})", path=path, line=line, field=name)
    for name in POSITION_COLUMNS:
        if name not in header:
            raise InputError("missing required column", path=path, line=line, field=name)
    present = [kind for kind, names in ORIENTATIONS.items() if any(n in header for n in names)]
    if len(present) != 1:
        reason = "both rpy and quaternion columns" if present else "no orientation (roll_deg.. or qw..)"
        raise InputError(reason, path=path, line=line, field=None)
    for name in ORIENTATIONS[present[0]]:
        if name not in header:
            raise InputError("missing required column", path=path, line=line, field=name)
    if found and len(found) != table.n_joints:
        missing = next(j for j in range(1, table.n_joints + 1) if j not in found)
        raise InputError("a joint guess needs every joint", path=path, line=line, field=f"q{missing}_deg")
    return present[0], [found[j] for j in sorted(found)]


def _numbers(cells: CsvFile, problems: Problems, names: Sequence[str]) -> Array:
    """The required number columns ``names``, shape (M, len(names)) (NaN where a cell is bad)."""
    header = list(cells.header)
    return np.stack([cells.numbers(header.index(name), problems)[0] for name in names], axis=1)


def _positions(cells: CsvFile, problems: Problems) -> Array:
    """The TCP positions [m], shape (M, 3); one beyond :data:`~mdhcal.units.MAX_DISTANCE` is a problem of its row."""
    positions = _numbers(cells, problems, POSITION_COLUMNS) * MM
    header = list(cells.header)
    reason = f"is more than {MAX_DISTANCE:g} m from the base: not a TCP pose"
    for k, name in enumerate(POSITION_COLUMNS):
        column = positions[:, k].copy()
        far = np.abs(column) > MAX_DISTANCE  # NaN (a bad cell, its own problem) is not far
        problems.add(far, header.index(name), lambda row, column=column: f"{column[row] * MM_PER_M:g} mm {reason}")
    positions[~(np.abs(positions) <= MAX_DISTANCE)] = 0.0  # a refused row's stand-in: no overflow before the refusal
    return positions


def _quaternions(cells: CsvFile, problems: Problems) -> Array:
    """Unit quaternions (qw, qx, qy, qz) per row, shape (M, 4); a norm far from 1 is a problem of its row."""
    quaternion = _numbers(cells, problems, QUATERNION_COLUMNS)
    with np.errstate(over="ignore"):  # finite cells whose norm overflows: a norm of inf, far from 1
        norm = np.linalg.norm(quaternion, axis=1)
    read = np.isfinite(quaternion).all(axis=1)  # a bad cell is its own problem already
    bad = read & ~(np.abs(norm - 1.0) <= QUATERNION_NORM_TOLERANCE)
    problems.add(
        bad,
        list(cells.header).index("qw"),
        lambda row: f"the quaternion (qw, qx, qy, qz) has norm {norm[row]:.6g}, not 1",
    )
    usable = read & ~bad
    unit = quaternion / np.where(usable, norm, 1.0)[:, None]
    return np.where(usable[:, None], unit, IDENTITY_QUATERNION)  # a refused row's stand-in


def _guesses(cells: CsvFile, problems: Problems, table: MdhTable, joints: list[tuple[str, str]]) -> Array:
    """Model joint values of the guesses, shape (M, n): NaN rows without a guess; a part-filled row is a problem."""
    header = list(cells.header)
    columns = [header.index(name) for name, _ in joints]
    read = [cells.numbers(c, problems, required=False) for c in columns]
    empty = np.stack([e for _, e in read], axis=1)
    none, every = empty.all(axis=1), ~empty.any(axis=1)
    partly = ~none & ~every
    for k, column in enumerate(columns):
        problems.add(partly & empty[:, k], column, lambda row: "a joint guess fills every joint or none")
    raw = np.stack([v * _UNITS[u] for (v, _), (_, u) in zip(read, joints, strict=True)], axis=1)
    out = np.full(raw.shape, np.nan)
    if every.any():
        out[every] = np.asarray(table.to_model_joints(raw[every]), dtype=float)
    check_turns(np.where(np.isnan(out), 0.0, out), table, problems, columns, [u for _, u in joints])
    return out


__all__ = [
    "ORIENTATIONS",
    "POSITION_COLUMNS",
    "QUATERNION_COLUMNS",
    "RPY_COLUMNS",
    "TcpPoses",
    "load_poses",
    "matrix_to_quaternion",
    "quaternion_to_matrix",
]
