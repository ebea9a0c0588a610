"""Temperature columns of every row file: ``temp_c`` (one per row) or ``temp1_c``..``tempN_c`` (one per joint).

Measurement, joint-target and TCP-pose files may carry a temperature [deg C] per row:

- ``temp_c`` (``temperature_c`` is read as its older name): the ambient or structure temperature;
- ``temp<j>_c`` for every joint j = 1..N: each joint's (its motor or link) own temperature.

A file gives one form or the other, every cell filled, each within the bounds of
:func:`mdhcal.units.temperature_problem`. The values stay in deg C (a temperature is not a
length or an angle: the thermal group works with differences to a reference, in K).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from ..exceptions import InputError
from ..units import MAX_TEMPERATURE_C, MIN_TEMPERATURE_C, temperature_problem
from ._cells import CsvFile, Problems

Array = npt.NDArray[np.float64]

ROW_TEMPERATURE_COLUMNS = ("temp_c", "temperature_c")  # the name, and the older one still read
JOINT_TEMPERATURE_RE = re.compile(r"temp([1-9][0-9]*)_c")


def is_temperature_column(name: str) -> bool:
    """Whether ``name`` is a temperature column (``temp_c``, ``temperature_c``, ``temp<j>_c``)."""
    return name in ROW_TEMPERATURE_COLUMNS or JOINT_TEMPERATURE_RE.fullmatch(name) is not None


def temperature_columns(header: Sequence[str], n_joints: int, path: Path | None, line: int) -> tuple[int, ...]:
    """The 0-based columns of the temperatures: one (``temp_c``), N (``temp1_c``..``tempN_c``) or none.

    Raises:
        InputError: naming the file, the header line and the column: both forms, both names of the
            row temperature, a joint that does not exist, or a joint without its column.
    """
    row = [k for k, name in enumerate(header) if name in ROW_TEMPERATURE_COLUMNS]
    joints = {int(m.group(1)): k for k, name in enumerate(header) if (m := JOINT_TEMPERATURE_RE.fullmatch(name))}
    if len(row) > 1:
        raise InputError("give temp_c or temperature_c, not both", path=path, line=line, field=header[row[1]])
    if row and joints:
        reason = "give temp_c (one temperature per row) or temp1_c..tempN_c (one per joint), not both"
        raise InputError(reason, path=path, line=line, field=header[min(joints.values())])
    if row:
        return (row[0],)
    if not joints:
        return ()
    extra = sorted(j for j in joints if j > n_joints)
    if extra:
        reason = f"the model has {n_joints} joints: no joint {extra[0]}"
        raise InputError(reason, path=path, line=line, field=header[joints[extra[0]]])
    missing = [j for j in range(1, n_joints + 1) if j not in joints]
    if missing:
        reason = f"per-joint temperatures need every joint: temp1_c..temp{n_joints}_c"
        raise InputError(reason, path=path, line=line, field=f"temp{missing[0]}_c")
    return tuple(joints[j] for j in range(1, n_joints + 1))


def read_temperatures(cells: CsvFile, problems: Problems, n_joints: int) -> Array | None:
    """The temperatures of a file's rows [deg C]: shape (M,) for ``temp_c``, (M, N) per joint, None without.

    Bad cells (not a number, outside the bounds) are added to ``problems``, named by file, line and column.

    Raises:
        InputError: on a bad header (:func:`temperature_columns`).
    """
    columns = temperature_columns(list(cells.header), n_joints, cells.path, cells.header_line)
    if not columns:
        return None
    values = np.column_stack([_checked(cells, problems, k) for k in columns])
    return values[:, 0] if len(columns) == 1 and cells.header[columns[0]] in ROW_TEMPERATURE_COLUMNS else values


def _checked(cells: CsvFile, problems: Problems, column: int) -> Array:
    values, _ = cells.numbers(column, problems)
    outside = (values < MIN_TEMPERATURE_C) | (values > MAX_TEMPERATURE_C)  # NaN (a bad cell) is already a problem
    problems.add(outside, column, lambda row: temperature_problem(float(values[row])) or "")
    return values


__all__ = [
    "JOINT_TEMPERATURE_RE",
    "ROW_TEMPERATURE_COLUMNS",
    "is_temperature_column",
    "read_temperatures",
    "temperature_columns",
]
