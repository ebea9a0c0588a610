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

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._text import read_text
from ..exceptions import InputError
from ..model.mdh import MdhTable
from ..model.rotations import rpy_to_matrix
from ..units import DEG, MM
from ._layout import joint_column
from ._units import _UNITS
from .dataset import pose_id_problem
from .targets import _cell_number

Array = npt.NDArray[np.float64]

POSITION_COLUMNS = ("x_mm", "y_mm", "z_mm")
RPY_COLUMNS = ("roll_deg", "pitch_deg", "yaw_deg")
QUATERNION_COLUMNS = ("qw", "qx", "qy", "qz")
ORIENTATIONS = {"rpy": RPY_COLUMNS, "quaternion": QUATERNION_COLUMNS}
QUATERNION_NORM_TOLERANCE = 5e-4  # a quaternion written with 4 decimals is within 1e-4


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
    """

    poses: Array
    orientation: str
    pose_ids: tuple[str, ...]
    payload_kg: Array | None
    q_guess: Array | None
    lines: tuple[int, ...]
    quaternions: Array | None = None


def load_poses(path: str | Path, table: MdhTable, *, text: str | None = None) -> TcpPoses:
    """Read TCP poses: ``x_mm, y_mm, z_mm``, rpy or quaternion, optional ``pose``, ``payload_kg``, joint guess.

    Args:
        path: The CSV file; with ``text``, only its name (errors name it), e.g. ``<stdin>``.
        table: The model (number of joints, joint names and units, controller map).
        text: The file's text, already read (standard input); default: read ``path``.

    Raises:
        InputError: naming the file, line and column of the first problem.
    """
    path = Path(path)
    text = (read_text(path, encoding="utf-8-sig") if text is None else text).removeprefix("\ufeff")
    lines = [(k, s) for k, s in enumerate(text.splitlines(), start=1) if s.strip() and not s.lstrip().startswith("#")]
    if not lines:
        raise InputError("no header row", path=path)
    header_line, header = lines[0][0], [c.strip() for c in next(csv.reader([lines[0][1]]))]
    orientation, joints = _check_header(header, table, path, header_line)
    if len(lines) == 1:
        raise InputError("no data rows after the header", path=path, line=header_line)
    rows = _Rows(path, table, orientation, joints)
    for number, line in lines[1:]:
        cells = [c.strip() for c in next(csv.reader([line]))]
        if len(cells) != len(header):
            raise InputError(f"expected {len(header)} cells as in the header, got {len(cells)}", path=path, line=number)
        rows.add(number, dict(zip(header, cells, strict=True)))
    return rows.result("payload_kg" in header)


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
        elif name not in known:
            listed = "pose, x_mm, y_mm, z_mm, roll_deg..yaw_deg or qw..qz, payload_kg, q1_deg.."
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


class _Rows:
    """Collects the rows of a pose file, one error per bad cell."""

    def __init__(self, path: Path, table: MdhTable, orientation: str, joints: list[tuple[str, str]]) -> None:
        self.path, self.table, self.orientation, self.joints = path, table, orientation, joints
        self.poses: list[Array] = []
        self.quaternions: list[Array] = []
        self.ids: list[str] = []
        self.payload: list[float] = []
        self.guess: list[Array] = []
        self.lines: list[int] = []

    def add(self, line: int, row: dict[str, str]) -> None:
        path = self.path
        pose = np.eye(4)
        pose[:3, 3] = [_cell_number(row[c], path, line, c) * MM for c in POSITION_COLUMNS]
        if self.orientation == "rpy":
            pose[:3, :3] = rpy_to_matrix([_cell_number(row[c], path, line, c) * DEG for c in RPY_COLUMNS])
        else:
            quaternion = self._quaternion(line, row)
            pose[:3, :3] = quaternion_to_matrix(quaternion)
            self.quaternions.append(quaternion)
        pose_id = row.get("pose", str(len(self.ids) + 1))
        problem = pose_id_problem(pose_id) or (f"duplicate pose id {pose_id!r}" if pose_id in self.ids else None)
        if problem:
            raise InputError(problem, path=path, line=line, field="pose")
        if "payload_kg" in row:
            self.payload.append(_cell_number(row["payload_kg"], path, line, "payload_kg", minimum=0.0))
        if self.joints:
            self.guess.append(self._guess(line, row))
        self.poses.append(pose)
        self.ids.append(pose_id)
        self.lines.append(line)

    def _quaternion(self, line: int, row: dict[str, str]) -> Array:
        quaternion = np.array([_cell_number(row[c], self.path, line, c) for c in QUATERNION_COLUMNS])
        norm = float(np.linalg.norm(quaternion))
        if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
            reason = f"the quaternion (qw, qx, qy, qz) has norm {norm:.6g}, not 1"
            raise InputError(reason, path=self.path, line=line, field="qw")
        return quaternion / norm

    def _guess(self, line: int, row: dict[str, str]) -> Array:
        cells = [row[name] for name, _ in self.joints]
        if not any(cells):
            return np.full(self.table.n_joints, np.nan)
        if not all(cells):
            empty = next(name for (name, _), cell in zip(self.joints, cells, strict=True) if not cell)
            raise InputError("a joint guess fills every joint or none", path=self.path, line=line, field=empty)
        raw = np.array([_cell_number(row[n], self.path, line, n) * _UNITS[u] for n, u in self.joints])
        return np.asarray(self.table.to_model_joints(raw), dtype=float)

    def result(self, with_payload: bool) -> TcpPoses:
        return TcpPoses(
            poses=np.array(self.poses),
            orientation=self.orientation,
            pose_ids=tuple(self.ids),
            payload_kg=np.array(self.payload) if with_payload else None,
            q_guess=np.array(self.guess) if self.joints else None,
            lines=tuple(self.lines),
            quaternions=np.array(self.quaternions) if self.quaternions else None,
        )


def quaternion_to_matrix(quaternion: npt.ArrayLike) -> Array:
    """Rotation of unit quaternions (w, x, y, z), shape (..., 4) -> (..., 3, 3)."""
    w, x, y, z = np.moveaxis(np.asarray(quaternion, dtype=float), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=-2,
    )


def matrix_to_quaternion(rotation: npt.ArrayLike, like: npt.ArrayLike | None = None) -> Array:
    """Unit quaternions (w, x, y, z) of rotations (..., 3, 3), shape (..., 4).

    Args:
        rotation: Rotation matrices, shape (..., 3, 3).
        like: Quaternions whose sign to keep, shape (..., 4) (a quaternion and its negative are one
            rotation); default: ``w >= 0``.
    """
    from scipy.spatial.transform import Rotation

    matrices = np.asarray(rotation, dtype=float)
    xyzw = Rotation.from_matrix(matrices.reshape(-1, 3, 3)).as_quat()
    wxyz = np.column_stack([xyzw[:, 3], xyzw[:, :3]]).reshape(*matrices.shape[:-2], 4)
    reference = np.broadcast_to([1.0, 0.0, 0.0, 0.0], wxyz.shape) if like is None else np.asarray(like, dtype=float)
    return np.where(np.sum(wxyz * reference, axis=-1, keepdims=True) < 0.0, -wxyz, wxyz)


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
