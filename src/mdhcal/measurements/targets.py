"""Joint-target CSV files: the nominal program to compensate, planned poses, corrected commands.

A joint-target file follows the conventions of the measurement CSV
(:mod:`mdhcal.measurements`): lines that start with ``#`` are comments
(counted for line numbers), blank lines are skipped, one header row, then
one row per pose. Columns:

- ``q1_deg`` .. ``qN_deg`` (required): nominal joint targets as the controller
  reports them, one column per joint; ``_rad``, ``_mm`` (prismatic) or ``_m``
  instead of ``_deg``, or the joint's name (``joint_2_deg``), as in a
  measurement CSV. The model file's controller map turns them into model
  joint values (:mod:`mdhcal.model.joints`), whose limits are checked (unless
  the caller judges each row itself: ``mdhcal compensate`` refuses a row past
  a limit in its status, not the whole file);
- ``pose`` (id, default "1", "2", ...) and ``payload_kg`` (>= 0): optional;
- ``temp_c`` or ``temp1_c``..``tempN_c`` (deg C, :mod:`.temperature`): optional, for a
  calibration with the thermal group;
- the measured-point columns of a measurement file (``x_mm``, ``x1_mm``, ...,
  ``set``, ``sigma_mm``) are ignored, so a data file can serve as targets.

Written files hold controller values: planned poses ``q<j>_deg`` for revolute
and ``q<j>_mm`` for prismatic joints; corrected commands the joint columns of
their targets file, names and units (:attr:`Targets.joint_columns`).
``mdhcal plan-poses`` writes ``pose,q1_deg..qN_deg``: after measuring, add the
``x_mm, y_mm, z_mm`` columns (or ``x1_mm, y1_mm, z1_mm, x2_mm, ...`` for
several spheres) and the file is a measurement CSV for ``mdhcal identify``.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._text import as_path, brief
from ..exceptions import InputError, MeasurementsError
from ..model.mdh import MdhTable
from ._cells import Problems, read_csv_file
from ._joints import read_joints
from ._layout import check_joint_unit, joint_column
from ._units import _UNITS
from .csv_columns import csv_text
from .reader import header_payload, header_pose_ids
from .temperature import is_temperature_column, read_temperatures

Array = npt.NDArray[np.float64]

CARTESIAN_COLUMNS = ("x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg")
_IGNORED_COLUMNS = re.compile(r"[xyz][0-9]*_(mm|m)|set|sigma_mm")


@dataclass(frozen=True, eq=False)
class Targets:
    """Nominal joint targets read from a CSV file.

    Attributes:
        q: Model joint targets [rad or m], shape (N, n) (after the controller map).
        pose_ids: One per row (default "1", "2", ...).
        payload_kg: Per row [kg], shape (N,), or None when the file has no payload column.
        lines: 1-based file line of each row.
        joint_columns: The file's joint columns (``q1_deg``, ``torso_lift_joint_m``), in
            the order of the file; () when not read from a file (then mdhcal's own
            ``q<j>_deg`` / ``q<j>_mm`` are written).
        joint_units: Their units (``deg``, ``rad``, ``mm``, ``m``), same order.
        joint_indices: The 0-based model joint of each of them, same order.
        temperature_c: Per row [deg C], shape (N,) (``temp_c``) or (N, n) (``temp<j>_c``), or None.
    """

    q: Array
    pose_ids: tuple[str, ...]
    payload_kg: Array | None
    lines: tuple[int, ...]
    joint_columns: tuple[str, ...] = ()
    joint_units: tuple[str, ...] = ()
    joint_indices: tuple[int, ...] = ()
    temperature_c: Array | None = None

    def __post_init__(self) -> None:
        """Refuse fields of another row count than ``q``'s (``dataclasses.replace``): the commands file's
        writer failed on them with 'expected 17 columns of one length', or wrote the rows without lines.

        Raises:
            MeasurementsError: naming the field (a ValueError too).
        """
        n = np.shape(self.q)[0] if np.ndim(self.q) == 2 else None
        if n is None:
            raise MeasurementsError(f"expected joint targets of shape (N, n), got {np.shape(self.q)}", field="q")
        sizes = {"pose_ids": len(self.pose_ids), "lines": len(self.lines) or n}
        if self.payload_kg is not None:
            sizes["payload_kg"] = np.shape(self.payload_kg)[0] if np.ndim(self.payload_kg) == 1 else -1
        if self.temperature_c is not None:
            sizes["temperature_c"] = np.shape(self.temperature_c)[0] if np.ndim(self.temperature_c) in (1, 2) else -1
        for name, size in sizes.items():
            if size != n:
                raise MeasurementsError(
                    f"expected one per target row ({n}), got {brief(getattr(self, name))}", field=name
                )


def load_targets(path: str | Path, table: MdhTable, *, check_limits: bool = True, text: str | None = None) -> Targets:
    """Read nominal joint targets: ``q1_deg``..``qn_deg``, optional ``pose`` and ``payload_kg``.

    Args:
        path: The CSV file; with ``text``, only its name (errors name it), e.g. ``<stdin>``.
        table: The model (joint names and types, controller map, limits).
        check_limits: Refuse the file when a target lies outside the joint limits;
            False leaves that to the caller (per row).
        text: The file's text, already read (standard input); default: read ``path``.

    Raises:
        InputError: naming the file, line and column of the first problem.
    """
    path = as_path(path, "path")
    cells = read_csv_file(path, text)
    joints = _check_header(list(cells.header), table, path, cells.header_line)
    if not len(cells):
        raise InputError("no data rows after the header", path=path, line=cells.header_line)
    header = cells.header
    problems = Problems(cells)
    cells.check_counts(problems)
    columns = [header.index(name) for name, _ in joints]
    q = read_joints(cells, problems, columns, [unit for _, unit in joints], table, check_limits=check_limits)
    ids, payload = header_pose_ids(cells, problems), header_payload(cells, problems)
    temperature = read_temperatures(cells, problems, table.n_joints)
    problems.raise_first()
    order = sorted(range(len(joints)), key=lambda j: columns[j])
    return Targets(
        q,
        ids,
        payload,
        tuple(cells.lines.tolist()),
        joint_columns=tuple(joints[j][0] for j in order),
        joint_units=tuple(joints[j][1] for j in order),
        joint_indices=tuple(order),
        temperature_c=temperature,
    )


def _check_header(header: list[str], table: MdhTable, path: Path, line: int) -> list[tuple[str, str]]:
    """(column, unit) of each joint in order; raises on an unknown, duplicate or missing column."""
    found: dict[int, tuple[str, str]] = {}
    units = file_units(table)
    for k, name in enumerate(header):
        if name in header[:k]:
            raise InputError("duplicate column", path=path, line=line, field=name)
        joint = joint_column(name, table)
        if joint is not None and 1 <= joint[0] <= table.n_joints:
            check_joint_unit(
                table, joint, lambda reason, field: InputError(reason, path=path, line=line, field=field), name
            )
            if joint[0] in found:
                raise InputError(f"joint {joint[0]} has two columns", path=path, line=line, field=name)
            found[joint[0]] = (name, joint[1])
        elif (
            name not in ("pose", "payload_kg")
            and not _IGNORED_COLUMNS.fullmatch(name)
            and not is_temperature_column(name)
        ):
            known = f"pose, q1_{units[0]}..q{table.n_joints}_{units[-1]}, payload_kg, temp_c"
            raise InputError(f"unknown column (known: {known})", path=path, line=line, field=name)
    for j in range(1, table.n_joints + 1):
        if j not in found:
            raise InputError("missing required column", path=path, line=line, field=f"q{j}_{units[j - 1]}")
    return [found[j] for j in range(1, table.n_joints + 1)]


def file_units(table: MdhTable) -> list[str]:
    """The unit mdhcal writes each joint in: deg (revolute) or mm (prismatic), :attr:`MdhTable.joint_units`."""
    return list(table.joint_units)


def targets_csv(table: MdhTable, q: npt.ArrayLike, pose_ids: Sequence[str], comments: Sequence[str] = ()) -> str:
    """A joint-target CSV ``pose,q1_deg..qn_deg`` (controller values) that :func:`load_targets` reads back."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    units = file_units(table)
    header = ["pose"] + [f"q{j + 1}_{u}" for j, u in enumerate(units)]
    columns = controller_columns(table, q.reshape(-1, table.n_joints), units) if len(pose_ids) else [[]] * len(units)
    return "".join(f"# {line}\n" for line in comments) + csv_text(header, [list(pose_ids), *columns])


def controller_cells(table: MdhTable, q_model: Array, units: list[str]) -> list[str]:
    """One row's controller values as CSV cells in ``units``, from model joints [rad or m], shape (n,)."""
    return [column[0] for column in controller_columns(table, np.reshape(q_model, (1, -1)), units)]


def controller_columns(table: MdhTable, q_model: npt.ArrayLike, units: Sequence[str]) -> list[list[str]]:
    """Controller values as CSV cells, one list per joint, from model joints [rad or m], shape (N, n).

    All rows at once (one controller map, one division per column): linear in N.
    """
    q_file = np.asarray(table.to_controller_joints(np.asarray(q_model, dtype=float).reshape(-1, table.n_joints)))
    return [list(map(repr, (q_file[:, j] / _UNITS[u]).tolist())) for j, u in enumerate(units)]


__all__ = [
    "CARTESIAN_COLUMNS",
    "Targets",
    "controller_cells",
    "controller_columns",
    "file_units",
    "load_targets",
    "targets_csv",
]
