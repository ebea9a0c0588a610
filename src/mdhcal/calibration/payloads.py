"""Corrected joint commands of a target file, one IK run per payload, with the calibration's joint compliance."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np
import numpy.typing as npt

from ..identification.deflection import deflection_function
from ..measurements.csv_columns import csv_text
from ..measurements.targets import CARTESIAN_COLUMNS, Targets, controller_columns, file_units
from ..model.mdh import MdhTable
from .calibration import Calibration
from .compensation import (
    DEFAULT_MAX_CORRECTION,
    DEFAULT_MAX_PRISMATIC_CORRECTION,
    CompensationResult,
    solve_joint_commands,
)
from .evaluation import payload_com
from .status import with_payload_reasons

# The last columns of a corrected-commands file (what tells one from any other CSV).
COMPENSATION_COLUMNS = ("position_error_mm", "orientation_error_deg", "status")


@dataclass(frozen=True, eq=False)
class Compensation:
    """Corrected commands of a target file.

    Attributes:
        result: One row per target, in the file's order.
        payloads_kg: The payloads the deflection was compensated for (one IK
            run each); () when the calibration has no compliance.
    """

    result: CompensationResult
    payloads_kg: tuple[float, ...] = ()


def corrected_joint_commands(
    calibration: Calibration,
    q_nominal: npt.ArrayLike,
    *,
    payload_kg: npt.ArrayLike | None = None,
    max_correction: float = DEFAULT_MAX_CORRECTION,
    max_prismatic_correction: float = DEFAULT_MAX_PRISMATIC_CORRECTION,
    temperature_c: npt.ArrayLike | None = None,
    **settings: float | int,
) -> CompensationResult:
    """Joint commands that make the calibrated arm, its full model, reach the nominal program's flange poses.

    Solves ``T_cal(q_cmd + dq(q_cmd, payload)) = T_nom(q_nom)``: the corrected chain at the
    joints the calibration's identified deflection (compliance, gravity, scale;
    :meth:`Calibration.joint_deflection`) puts the arm at, one solve per distinct payload.

    Args:
        calibration: The calibration; its nominal table is the controller's model.
        q_nominal: Nominal joint targets [rad or m], shape (N, n) or (n,).
        payload_kg: Payload [kg], scalar or shape (N,); may be omitted only when the
            deflection does not depend on it (no :attr:`Calibration.payload_parameters`).
        max_correction: Largest allowed change of a revolute joint [rad].
        max_prismatic_correction: Largest allowed change of a prismatic joint [m].
        temperature_c: With thermal parameters: the temperature [deg C], one, one per target (N,) or
            one per target and joint (N, n); None: the calibration's reference temperature.
        **settings: ``position_tolerance`` [m], ``orientation_tolerance`` [rad],
            ``max_iterations`` of :func:`~mdhcal.calibration.compensation.solve_joint_commands`.

    Returns:
        One row per target, in the given order.

    Raises:
        PayloadRequiredError: when the deflection depends on the payload and none is given.
        CompensationError: on bad targets or settings.
    """
    nominal, calibrated = calibration.nominal_robot(), calibration.corrected_robot()
    bounds = {"max_correction": max_correction, "max_prismatic_correction": max_prismatic_correction, **settings}
    if not calibration.moves_joints and calibration.thermal is None:
        return solve_joint_commands(nominal, calibrated, q_nominal, **bounds)
    q = np.atleast_2d(np.asarray(q_nominal, dtype=float))
    if q.ndim != 2 or q.shape[1] != calibration.nominal_table.n_joints or not len(q) or not np.isfinite(q).all():
        return solve_joint_commands(nominal, calibrated, q_nominal, **bounds)  # it says what is wrong
    q, payload = calibration.prediction_inputs(q, payload_kg if calibration.moves_joints else None)
    drift, shift = _thermal_rows(calibration, q, temperature_c)
    result = _solved_per_payload(calibration, q, payload, bounds, (drift, shift))
    return replace(result, status=with_payload_reasons(result.status, payload, calibration.checked_payload_range))


def _solved_per_payload(
    calibration: Calibration, q: np.ndarray, payload: np.ndarray, bounds: dict, thermal_rows: tuple
) -> CompensationResult:
    """One solve per distinct payload, with the calibration's deflection at it, and each row's thermal
    drift and shift (or Nones); rows in the given order."""
    nominal, calibrated = calibration.nominal_robot(), calibration.corrected_robot()
    drift, shift = thermal_rows
    parts = []
    for value in np.unique(payload):
        rows = np.nonzero(payload == value)[0]
        bend = None
        if calibration.moves_joints:
            com = payload_com(calibration)
            bend = deflection_function(
                calibrated, *calibration.joint_parameters, payload_kg=float(value), payload_com=com
            )
        thermal = None if drift is None else (drift[rows], shift[rows])
        parts.append(
            (rows, solve_joint_commands(nominal, calibrated, q[rows], deflection=bend, thermal_rows=thermal, **bounds))
        )
    return _merge(parts, len(payload))


def _thermal_rows(
    calibration: Calibration, q: np.ndarray, temperature_c: npt.ArrayLike | None
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Each row's thermal joint drift [rad], shape (N, n), and flange shift [m], shape (N, 3), near ``q``; Nones."""
    drift_model = calibration.thermal
    if drift_model is None:
        return None, None
    delta = drift_model.delta_k(temperature_c, len(q))
    drift = drift_model.joint_drift(delta)
    return drift, drift_model.flange_shift(calibration.corrected_robot(), q + drift, delta)


def compensate(
    calibration: Calibration,
    targets: Targets,
    *,
    max_correction: float = DEFAULT_MAX_CORRECTION,
    max_prismatic_correction: float = DEFAULT_MAX_PRISMATIC_CORRECTION,
) -> Compensation:
    """Joint commands that make the calibrated arm reach the nominal program's flange poses.

    :func:`corrected_joint_commands` at each row's ``payload_kg``; a target file without
    that column holds no payload (0 kg), as the identification data do.

    Args:
        calibration: The calibration.
        targets: The nominal joint targets.
        max_correction: Largest allowed change of a revolute joint [rad].
        max_prismatic_correction: Largest allowed change of a prismatic joint [m].
    """
    bounds = {"max_correction": max_correction, "max_prismatic_correction": max_prismatic_correction}
    if calibration.thermal is not None:
        bounds["temperature_c"] = targets.temperature_c
    if not calibration.moves_joints:
        return Compensation(corrected_joint_commands(calibration, targets.q, **bounds))
    payload = np.zeros(len(targets.q)) if targets.payload_kg is None else np.asarray(targets.payload_kg, dtype=float)
    result = corrected_joint_commands(calibration, targets.q, payload_kg=payload, **bounds)
    return Compensation(result, tuple(float(v) for v in np.unique(payload)))


def _merge(parts: list[tuple[np.ndarray, CompensationResult]], n_rows: int) -> CompensationResult:
    """One result from per-group results, rows back in the targets' order."""
    first = parts[0][1]
    values = {}
    for spec in fields(CompensationResult):
        if spec.name in ("joint_names", "joint_types"):
            values[spec.name] = getattr(first, spec.name)
        elif spec.name == "status":
            status = [None] * n_rows
            for rows, part in parts:
                for row, row_status in zip(rows, part.status, strict=True):
                    status[row] = row_status
            values[spec.name] = tuple(status)
        else:
            template = np.asarray(getattr(first, spec.name))
            merged = np.zeros((n_rows, *template.shape[1:]), dtype=template.dtype)
            for rows, part in parts:
                merged[rows] = getattr(part, spec.name)
            values[spec.name] = merged
    return CompensationResult(**values)


def compensation_csv(table: MdhTable, targets: Targets, result: CompensationResult) -> str:
    """The corrected-commands CSV; its header ends with :data:`COMPENSATION_COLUMNS`.

    One row per target: pose, [payload_kg], corrected joint commands, Cartesian flange target, errors, status.
    The commands are controller values (through the model's controller map) in the joint columns of the
    targets file, same names, order and units (``torso_lift_joint_m, arm_1_joint_rad, ...`` or ``q1_deg..``);
    mdhcal's own ``q<j>_deg`` / ``q<j>_mm`` when ``targets`` does not name them. Rows whose status is not
    ``ok`` get empty command and target cells, so that they cannot be sent by mistake; the status says why.
    Built column by column (linear in the rows).
    """
    values = result.to_columns()
    columns, units, order = _joint_columns(table, targets)
    header = ["pose"] + ["payload_kg"] * (targets.payload_kg is not None) + columns + list(CARTESIAN_COLUMNS)
    header += list(COMPENSATION_COLUMNS)
    model_units = [""] * len(order)
    for unit, j in zip(units, order, strict=True):
        model_units[j] = unit
    commands = controller_columns(table, result.q_commands, model_units)
    sent = [commands[j] for j in order] + [list(map(repr, values[name])) for name in CARTESIAN_COLUMNS]
    cells = leading_cells(targets.pose_ids, targets.payload_kg, sent, result.ok)
    cells += [[f"{v:.6g}" for v in values[name]] for name in ("position_error_mm", "orientation_error_deg")]
    cells.append(values["status"])
    return csv_text(header, cells)


def _joint_columns(table: MdhTable, targets: Targets) -> tuple[list[str], list[str], list[int]]:
    """Joint column names, their units and their 0-based model joints, in the order to write them."""
    if targets.joint_columns:
        return list(targets.joint_columns), list(targets.joint_units), list(targets.joint_indices)
    units = file_units(table)
    return [f"q{j + 1}_{u}" for j, u in enumerate(units)], units, list(range(table.n_joints))


def leading_cells(
    pose_ids: tuple[str, ...] | list[str],
    payload_kg: npt.NDArray[np.float64] | None,
    sent: list[list[str]],
    ok: npt.NDArray[np.bool_],
) -> list[list[str]]:
    """The first columns of a compensation CSV: pose, [payload_kg], then what to send, blank on a row not ok.

    Args:
        pose_ids: The rows' pose ids.
        payload_kg: Each row's payload [kg], or None (no column).
        sent: The columns of what to send (text cells), blanked in place where ``ok`` is False.
        ok: Whether each row was solved, shape (N,).
    """
    for k in np.flatnonzero(~np.asarray(ok)).tolist():  # nothing to send on a row that is not ok
        for column in sent:
            column[k] = ""
    cells = [list(pose_ids)]
    cells += [list(map(repr, payload_kg.tolist()))] if payload_kg is not None else []
    return cells + sent
