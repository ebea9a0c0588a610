"""The identified numbers in the calibration file: parameters, their covariance, the tracker registration.

Each parameter is written in its display unit (``x * to_display``: mm, deg, urad/(kN m), ...) and read
back by dividing; the covariance in the products of those units; the tracker placement in mm and deg.
Values beyond a physical range (``_PARAMETER_RANGE``) are refused, naming the key.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from ..._text import brief
from ..._yaml import get_rows, is_finite_number, line_of
from ...exceptions import InputError
from ...identification.parameters import (
    BASE,
    COMPLIANCE,
    GRAVITY,
    HARMONIC,
    KINEMATIC,
    SCALE,
    TARGET,
    THERMAL,
    Parameter,
    ParameterSet,
    parameter_from_name,
    parameter_misfit,
)
from ...identification.result import TRACKER_TO_BASE
from ...units import DEG, DEG_PER_RAD, MM_PER_M
from ..records import ParameterCovariance, TrackerRegistration

Array = npt.NDArray[np.float64]
Fields = dict[str, Any]

# Physical ranges [SI]: a parameter's |value| and std beyond them are refused. An MD-H error over 1 m or
# 180 deg is another arm; a tracker within 100 m; a sphere within 10 m of the flange; a compliance of
# 0.01 rad/(N m) would let 100 N m turn a joint by a radian.
_MOST_COMPLIANT, _HEAVIEST_KG = 1e-2, 1e5  # [rad/(N m)], [kg]
_ALUMINIUM_PER_K = 23e-6  # [1/K] the linear expansion of aluminium, the most of a robot's structural metals
_MOST_EXPANDING = 40 * _ALUMINIUM_PER_K  # [1/K, rad/K] 920 ppm/K (urad/K): a thermal coefficient beyond is a misfit
_LARGEST_HARMONIC = 1e-2  # [rad] a cyclic joint error of 10 mrad is a broken reducer, not a calibration


_PARAMETER_RANGE = {
    (KINEMATIC, "m"): 1.0,
    (KINEMATIC, "rad"): np.pi,
    (BASE, "m"): 100.0,
    (BASE, "rad"): 2 * np.pi,
    (TARGET, "m"): 10.0,
    (TARGET, "rad"): 2 * np.pi,  # the 6-DoF probe's rotation
    (COMPLIANCE, "rad/(N m)"): _MOST_COMPLIANT,
    (GRAVITY, "rad/(N m)"): _MOST_COMPLIANT,
    (GRAVITY, "rad/N"): 10.0 * _MOST_COMPLIANT,
    (GRAVITY, "rad kg/(N m)"): _MOST_COMPLIANT * _HEAVIEST_KG,
    (GRAVITY, "rad kg/N"): _MOST_COMPLIANT * _HEAVIEST_KG,
    (SCALE, "1"): 0.1,
    (THERMAL, "1/K"): _MOST_EXPANDING,
    (THERMAL, "rad/K"): _MOST_EXPANDING,
    (HARMONIC, "rad"): _LARGEST_HARMONIC,
}


_TRACKER_RANGE_MM, _TRACKER_RANGE_DEG = 1e5, 360.0  # the tracker placement: within 100 m, angles within a turn


def parameters_dict(parameters: ParameterSet, values: Array, std: Array, status: tuple[str, ...]) -> dict:
    """The ``parameters`` mapping: value and std in each parameter's display unit, its unit and status."""
    return {
        p.name: {
            "value": float(v * p.to_display),
            "std": float(s * p.to_display),
            "unit": p.display_unit,
            "status": state,
        }
        for p, v, s, state in zip(parameters, values, std, status, strict=True)
    }


def read_parameters(entries: dict, n_joints: int, n_targets: int) -> Fields:
    """Parameters, values and std [SI], status, from the ``parameters`` mapping (for the robot and its spheres)."""
    parameters, values, stds, status = [], [], [], []
    for name, entry in entries.items():
        line = line_of(entries, str(name))
        if not isinstance(name, str):
            raise InputError(f"a parameter name is text, got {brief(name)}", line=line, field=str(name))
        try:
            parameter = parameter_from_name(name)
        except InputError as err:
            raise InputError(err.reason, line=line, field=name) from None
        misfit = parameter_misfit(parameter, n_joints, n_targets)
        if misfit:
            raise InputError(misfit, line=line, field=name)
        if not isinstance(entry, dict) or entry.get("status") not in ("identified", "held"):
            raise InputError("expected {value, std, unit, status: identified|held}", line=line, field=name)
        if entry.get("unit") != parameter.display_unit:
            raise InputError(
                f"unit must be {brief(parameter.display_unit)}, got {brief(entry.get('unit'))}", line=line, field=name
            )
        for key in ("value", "std"):
            value = entry.get(key)
            if not is_finite_number(value):
                raise InputError(f"'{key}' must be a finite number, got {brief(value)}", line=line, field=name)
        if entry["std"] < 0:
            raise InputError("'std' must be >= 0", line=line, field=name)
        _check_parameter_range(parameter, entry, line, name)
        parameters.append(parameter)
        values.append(float(entry["value"]))
        stds.append(float(entry["std"]))
        status.append(entry["status"])
    parameters = ParameterSet(tuple(parameters))
    factors = parameters.display_factors()
    return {
        "parameters": parameters,
        "values": np.array(values) / factors,
        "std": np.array(stds) / factors,
        "status": tuple(status),
    }


def _check_parameter_range(parameter: Parameter, entry: dict, line: int | None, name: str) -> None:
    """A value or std beyond the parameter's physical range (``_PARAMETER_RANGE``) is an InputError."""
    bound = _PARAMETER_RANGE.get((parameter.group, parameter.unit))
    if bound is None:
        return
    limit = bound * parameter.to_display
    for key in ("value", "std"):
        if abs(entry[key]) > limit:
            unit = parameter.display_unit
            raise InputError(
                f"'{key}' {entry[key]:g} {unit} is outside the physical range +-{limit:g} {unit}", line=line, field=name
            )


def read_frame(data: dict) -> str:
    frame = data.get("frame", "base")
    if frame not in ("base", "tracker"):
        raise InputError(
            f"frame must be 'base' or 'tracker', got {brief(frame)}", line=line_of(data, "frame"), field="frame"
        )
    return frame


def registration_dict(registration: TrackerRegistration | None) -> dict | None:
    if registration is None:
        return None
    return {
        "xyz_mm": [float(v * MM_PER_M) for v in registration.xyz],
        "rpy_deg": [float(v * DEG_PER_RAD) for v in registration.rpy],
        "xyz_std_mm": [float(v * MM_PER_M) for v in registration.xyz_std],
        "rpy_std_deg": [float(v * DEG_PER_RAD) for v in registration.rpy_std],
        "maps": TRACKER_TO_BASE,
    }


def read_registration(data: dict, frame: str) -> TrackerRegistration | None:
    record = data.get("base_transform")
    if record is None:
        if frame == "tracker":
            raise InputError(
                "a tracker-frame calibration needs its base_transform",
                line=line_of(data, "frame"),
                field="base_transform",
            )
        return None
    if not isinstance(record, dict):
        raise InputError("expected xyz_mm and rpy_deg", line=line_of(data, "base_transform"), field="base_transform")
    where = "base_transform."
    ranges = {
        "xyz_mm": _TRACKER_RANGE_MM,
        "rpy_deg": _TRACKER_RANGE_DEG,
        "xyz_std_mm": _TRACKER_RANGE_MM,
        "rpy_std_deg": _TRACKER_RANGE_DEG,
    }
    xyz, rpy, xyz_std, rpy_std = (
        within(
            get_rows(record, key, default=None if "std" not in key else [0.0] * 3, where=where, one=True),
            bound,
            record,
            key,
            where,
            low=0.0 if "std" in key else None,
        )
        for key, bound in ranges.items()
    )
    return TrackerRegistration(xyz / MM_PER_M, rpy * DEG, xyz_std / MM_PER_M, rpy_std * DEG)


def covariance_dict(covariance: ParameterCovariance, parameters: ParameterSet) -> dict:
    """Names and matrix in display units (mm^2, mm deg, ...)."""
    factors = _display_factors(parameters, covariance.names)
    matrix = covariance.matrix * np.outer(factors, factors)
    return {"parameters": list(covariance.names), "matrix": [[float(v) for v in row] for row in matrix]}


def _display_factors(parameters: ParameterSet, names: tuple[str, ...]) -> Array:
    return np.array([parameters.parameters[parameters.index(n)].to_display for n in names])


def read_covariance(data: dict, parameters: ParameterSet, status: tuple[str, ...]) -> ParameterCovariance | None:
    """The covariance of identified parameters: names known, once each, not held; a covariance matrix."""
    record = data.get("covariance")
    if record is None:
        return None
    line = line_of(data, "covariance")
    names = record.get("parameters") if isinstance(record, dict) else None
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise InputError("expected {parameters: [...], matrix: [[...]]}", line=line, field="covariance")
    unknown = set(names) - set(parameters.names)
    if unknown:
        raise InputError(
            f"covariance names parameters that are not in 'parameters': {sorted(unknown)}",
            line=line,
            field="covariance",
        )
    twice = next((n for k, n in enumerate(names) if n in names[:k]), None)
    if twice is not None:
        raise InputError(f"covariance names {brief(twice)} twice", line=line, field="covariance")
    held = next((n for n in names if status[parameters.index(n)] == "held"), None)
    if held is not None:
        raise InputError(
            f"covariance names {brief(held)}, which is held (not identified)", line=line, field="covariance"
        )
    matrix = get_rows(record, "matrix", size=len(names), where="covariance.") if names else np.zeros((0, 0))
    if matrix.shape != (len(names), len(names)):
        raise InputError(
            f"matrix must be a symmetric {len(names)}x{len(names)} matrix, got {len(matrix)} rows",
            line=line,
            field="covariance",
        )
    problem = _covariance_problem(matrix, names)
    if problem:
        raise InputError(problem, line=line_of(record, "matrix"), field="covariance")
    factors = _display_factors(parameters, tuple(names))
    return ParameterCovariance(tuple(names), matrix / np.outer(factors, factors) if names else matrix)


_SYMMETRY_RTOL = 1e-6  # |C_ij - C_ji| beyond this times sqrt(C_ii C_jj): not a symmetric matrix


def _covariance_problem(matrix: Array, names: list[str]) -> str | None:
    """Why ``matrix`` (F, F) is no covariance (asymmetric, a negative variance, not positive semi-definite), or None."""
    # asymmetry on the scale of the entry's variances (an inverse of an ill-conditioned normal matrix is
    # symmetric to round-off of that scale, not of each small covariance): a correlation off by 1e-6
    diagonal = np.sqrt(np.abs(np.diag(matrix)))
    asymmetric = np.abs(matrix - matrix.T) > _SYMMETRY_RTOL * np.outer(diagonal, diagonal) + 1e-300
    if asymmetric.any():
        i, j = np.argwhere(asymmetric)[0]
        return f"matrix[{i}][{j}] is {matrix[i, j]:.10g} but matrix[{j}][{i}] is {matrix[j, i]:.10g}: not symmetric"
    variances = np.diag(matrix)
    if np.any(variances < 0.0):
        k = int(np.argmax(variances < 0.0))
        return f"matrix[{k}][{k}], the variance of {names[k]}, is {variances[k]:.6g}: a variance cannot be negative"
    scale = np.where(variances > 0.0, np.sqrt(np.where(variances > 0.0, variances, 1.0)), 1.0)
    lowest = np.linalg.eigvalsh(matrix / np.outer(scale, scale))[0] if len(matrix) else 0.0
    if lowest < -1e-9:  # the correlations admit no real vector: some combination has a negative variance
        return f"matrix is not positive semi-definite (its correlation matrix has eigenvalue {lowest:.3g})"
    return None


def within(values: Array, bound: float, data: dict, key: str, where: str = "", low: float | None = None) -> Array:
    """``values`` when each lies within [``low`` (default -bound), ``bound``], else an InputError naming the key."""
    low = -bound if low is None else low
    bad = values[(values < low) | (values > bound)]
    if bad.size:
        raise InputError(
            f"{bad[0]:g} is outside the physical range {low:g} to {bound:g}", line=line_of(data, key), field=where + key
        )
    return values
