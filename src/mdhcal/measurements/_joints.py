"""Joint columns of any CSV: cells to model joint values [rad, m], and the one check of the joint limits."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

from ..model.mdh import MdhTable
from ..units import SI_FACTORS
from ._cells import CsvFile, Problems

Array = npt.NDArray[np.float64]

LIMIT_TOL = 1e-9  # [rad or m] slack on joint limits, for values written at the limit
# Turns a revolute joint (continuous ones included) may be at, either way: beyond any cable or
# multi-turn counter; a double still resolves 1e-12 rad there (at 3.6e14 deg, 0.06 rad).
MAX_TURNS = 1000


def read_joints(
    cells: CsvFile,
    problems: Problems,
    columns: Sequence[int],
    units: Sequence[str],
    table: MdhTable,
    *,
    check_limits: bool = True,
) -> Array:
    """Model joint values of every row [rad, m], shape (M, n): numbers, units, controller map, limits.

    Args:
        cells: The file.
        problems: Where a bad cell or a value past a limit is added.
        columns: The file column of joint 1..n.
        units: Their units (``deg``, ``rad``, ``mm``, ``m``).
        table: The model: controller map and limits.
        check_limits: Add a value outside the limits (:func:`check_joint_limits`); False leaves that to the caller.
    """
    raw = np.empty((len(cells), len(columns)))
    for j, (k, unit) in enumerate(zip(columns, units, strict=True)):
        raw[:, j] = cells.numbers(k, problems)[0] * SI_FACTORS[unit]
    model = np.asarray(table.to_model_joints(raw), dtype=float).reshape(raw.shape)  # the model file's controller map
    check_turns(model, table, problems, columns, units)
    if check_limits:
        check_joint_limits(model, table, problems, columns, [cells.header[k] for k in columns], units)
    return model


def check_joint_limits(
    q: Array, table: MdhTable, problems: Problems, columns: Sequence[int], names: Sequence[str], units: Sequence[str]
) -> None:
    """Add each model joint value [rad, m] of ``q`` (M, n) below ``q_min`` or above ``q_max`` of its link.

    The message gives the value and the limit in the column's unit; after a controller map the field
    says the value is the model's.
    """
    mapped = table.controller_map is not None
    for j, (link, k, name, unit) in enumerate(zip(table.links, columns, names, units, strict=True)):
        field = f"{name} (model value after the controller map)" if mapped else name
        below = q[:, j] < link.q_min - LIMIT_TOL
        problems.add(below, k, _limit_reason(q[:, j], "below the lower", link.q_min, unit, link.joint_name), field)
        above = q[:, j] > link.q_max + LIMIT_TOL
        problems.add(above, k, _limit_reason(q[:, j], "above the upper", link.q_max, unit, link.joint_name), field)


def _limit_reason(values: Array, side: str, limit: float, unit: str, joint: str) -> Callable[[int], str]:
    """The message for row ``row`` of ``values`` [SI] past ``limit`` [SI], in ``unit``."""
    factor = SI_FACTORS[unit]
    return lambda row: f"{values[row] / factor:g} {unit} is {side} limit {limit / factor:g} {unit} of {joint}"


def check_turns(q: Array, table: MdhTable, problems: Problems, columns: Sequence[int], units: Sequence[str]) -> None:
    """Add each revolute joint value [rad] of ``q`` (M, n) beyond :data:`MAX_TURNS` turns (a limit or not)."""
    for j, (link, k, unit) in enumerate(zip(table.links, columns, units, strict=True)):
        if not link.is_prismatic:  # NaN is the cell reader's problem, not this one
            problems.add(np.abs(q[:, j]) > MAX_TURNS * 2.0 * np.pi, k, _turns_reason(q[:, j], unit, link.joint_name))


def _turns_reason(values: Array, unit: str, joint: str) -> Callable[[int], str]:
    """The message for row ``row`` of ``values`` [rad] beyond the turns, in ``unit``."""
    factor, bound = SI_FACTORS[unit], MAX_TURNS * 2.0 * np.pi
    return lambda row: (
        f"{values[row] / factor:g} {unit} is beyond any turn count of {joint} "
        f"(within +-{bound / factor:g} {unit}, {MAX_TURNS} turns)"
    )
