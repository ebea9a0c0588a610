"""The calibration file's form of a calibration: the one place where its mm and deg are made and read.

:func:`to_file_dict` turns a calibration's SI fields into the YAML mapping of
``calibration.yaml`` (mm, deg and the parameters' display units);
:func:`from_file_dict` checks such a mapping and turns it back into the
fields. The arithmetic is the one the file has always been written and read
with, so that the same numbers keep their SI values to the bit and a file
read back and written again is the same file:

- out: ``x * to_display`` for parameters, ``x * 1000`` for mm, ``x * 180/pi`` for deg;
- in: ``x / to_display`` for parameters, ``x / 1000`` for mm, ``x * DEG`` for deg.

The file holds 15 significant digits (:func:`mdhcal._yaml.dump_yaml`), so
``in(out(x))`` is not ``x``; :func:`round_trip` gives the fields a file holds.
Fields are passed by name (``Calibration(**fields)``), so that this module
needs the record types but not the :class:`~mdhcal.calibration.calibration.Calibration`
class, whose :meth:`~mdhcal.calibration.calibration.Calibration.from_result` uses it.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from .._text import brief
from .._yaml import as_written, get_rows, is_finite_number, line_of, with_path
from ..exceptions import InputError
from ..identification.deflection import gravity_descriptions
from ..identification.parameters import (
    BASE,
    COMPLIANCE,
    DEFLECTION_GROUPS,
    GRAVITY,
    KINEMATIC,
    SCALE,
    TARGET,
    Parameter,
    ParameterSet,
    parameter_from_name,
    parameter_misfit,
)
from ..identification.result import TRACKER_TO_BASE
from ..model.mdh_yaml import mdh_from_dict, mdh_to_dict
from ..model.robot import MdhRobot
from ..units import DEG, DEG_PER_RAD, MM_PER_M
from ._file_records import (
    cross_validation_dict,
    data_dict,
    identification_head,
    outliers_list,
    provenance_tail,
    read_identification,
    read_provenance,
    read_validation,
    to_rows,
    validation_dict,
)
from .records import ParameterCovariance, TrackerRegistration

Array = npt.NDArray[np.float64]
Fields = dict[str, Any]

CALIBRATION_FORMAT = "mdhcal-calibration/1"

# Physical ranges [SI]: a parameter's |value| and std beyond them are refused. An MD-H error over 1 m or
# 180 deg is another arm; a tracker within 100 m; a sphere within 10 m of the flange; a compliance of
# 0.01 rad/(N m) would let 100 N m turn a joint by a radian.
_MOST_COMPLIANT, _HEAVIEST_KG = 1e-2, 1e5  # [rad/(N m)], [kg]
_PARAMETER_RANGE = {
    (KINEMATIC, "m"): 1.0,
    (KINEMATIC, "rad"): np.pi,
    (BASE, "m"): 100.0,
    (BASE, "rad"): 2 * np.pi,
    (TARGET, "m"): 10.0,
    (COMPLIANCE, "rad/(N m)"): _MOST_COMPLIANT,
    (GRAVITY, "rad/(N m)"): _MOST_COMPLIANT,
    (GRAVITY, "rad/N"): 10.0 * _MOST_COMPLIANT,
    (GRAVITY, "rad kg/(N m)"): _MOST_COMPLIANT * _HEAVIEST_KG,
    (GRAVITY, "rad kg/N"): _MOST_COMPLIANT * _HEAVIEST_KG,
    (SCALE, "1"): 0.1,
}
# Gravity coefficients: a compliance within 0.01 rad/(N m) times a mass within 100 t (its moment within 1 m), a
# payload centre of mass within 10 m; a transmission off by 10 % is another gear.
_OFFSET_RANGE_MM = 1e4  # sphere offsets, their std and the payload centre of mass: within 10 m of the flange
_TRACKER_RANGE_MM, _TRACKER_RANGE_DEG = 1e5, 360.0  # the tracker placement: within 100 m, angles within a turn

_IDENTIFICATION_KEYS = (
    "method",
    "rank",
    "n_parameters",
    "condition_number",
    "iterations",
    "converged",
    "unidentifiable",
    "metrics",
    "loss",
    "outliers",
)
_KNOWN_KEYS = (
    "format",
    "created",
    "mdhcal_version",
    "parameters",
    "target_offsets_mm",
    "data",
    "frame",
    "base_transform",
    "target_offsets_std_mm",
    "covariance",
    "target_offsets_source",
    "parent",
    "update",
    "payload_com_mm",
    "gravity_columns",
    "validation",
    "nominal_table",
    "warnings",
    "model_selection",
    *_IDENTIFICATION_KEYS,
)


def to_file_dict(fields: Mapping[str, Any]) -> dict:
    """The YAML mapping of a calibration's fields (mm, deg), keys in the file's order.

    ``payload_com_mm`` is written when the calibration has compliance or gravity
    parameters (or a payload centre of mass other than 0); ``gravity_columns``
    (what each ``g<j>_<column>`` stands for, found again from the nominal
    table) when it has gravity parameters. It is derived: read, checked, not kept.
    """
    parameters: ParameterSet = fields["parameters"]
    provenance, identification = fields["provenance"], fields["identification"]
    out: dict[str, object] = {"format": CALIBRATION_FORMAT}
    if provenance.created is not None:
        out["created"] = provenance.created
    if provenance.mdhcal_version is not None:
        out["mdhcal_version"] = provenance.mdhcal_version
    out["parameters"] = {
        p.name: {
            "value": float(v * p.to_display),
            "std": float(s * p.to_display),
            "unit": p.display_unit,
            "status": status,
        }
        for p, v, s, status in zip(parameters, fields["values"], fields["std"], fields["status"], strict=True)
    }
    out["target_offsets_mm"] = to_rows(fields["target_offsets"], MM_PER_M)
    if provenance.data is not None:
        out["data"] = data_dict(provenance.data)
    if identification is not None:
        out.update(identification_head(identification))
    out["frame"] = fields["frame"]
    if identification is not None:
        out["loss"] = identification.loss
    out["base_transform"] = _registration_dict(fields["registration"])
    if fields["target_offsets_std"] is not None:
        out["target_offsets_std_mm"] = to_rows(fields["target_offsets_std"], MM_PER_M)
    if fields["covariance"] is not None:
        out["covariance"] = _covariance_dict(fields["covariance"], parameters)
    if identification is not None:
        out["outliers"] = outliers_list(identification)
        if identification.warnings:
            out["warnings"] = list(identification.warnings)
        if identification.cross_validation is not None:
            out["model_selection"] = cross_validation_dict(identification.cross_validation)
    out.update(provenance_tail(provenance))
    com = np.asarray(fields["payload_com"], dtype=float)
    if any(p.group in DEFLECTION_GROUPS and p.group != SCALE for p in parameters) or np.any(com != 0.0):
        out["payload_com_mm"] = [float(v * MM_PER_M) for v in com]
    if len(parameters.group_indices(GRAVITY)):  # what each g<j>_<col> stands for (derived, not read back)
        robot = MdhRobot.from_table(fields["nominal_table"])
        out["gravity_columns"] = gravity_descriptions(robot, parameters)
    if fields["validation"] is not None:
        out["validation"] = validation_dict(fields["validation"])
    out["nominal_table"] = mdh_to_dict(fields["nominal_table"])
    return out


def from_file_dict(data: object, path: Path | None) -> Fields:
    """A calibration's fields from the parsed YAML of a calibration file (``path`` is named in errors).

    Raises:
        InputError: naming the file, line and key of the first bad entry.
    """
    try:
        return _read(data, path)
    except InputError as err:
        raise with_path(err, path) from None


def round_trip(fields: Mapping[str, Any]) -> Fields:
    """The fields as their calibration file gives them back (its mm and deg, to 15 digits), in memory.

    No YAML text is made: an error names the field, never a line of a file that does not exist.
    """
    return from_file_dict(as_written(to_file_dict(fields)), None)


def _registration_dict(registration: TrackerRegistration | None) -> dict | None:
    if registration is None:
        return None
    return {
        "xyz_mm": [float(v * MM_PER_M) for v in registration.xyz],
        "rpy_deg": [float(v * DEG_PER_RAD) for v in registration.rpy],
        "xyz_std_mm": [float(v * MM_PER_M) for v in registration.xyz_std],
        "rpy_std_deg": [float(v * DEG_PER_RAD) for v in registration.rpy_std],
        "maps": TRACKER_TO_BASE,
    }


def _covariance_dict(covariance: ParameterCovariance, parameters: ParameterSet) -> dict:
    """Names and matrix in display units (mm^2, mm deg, ...)."""
    factors = _display_factors(parameters, covariance.names)
    matrix = covariance.matrix * np.outer(factors, factors)
    return {"parameters": list(covariance.names), "matrix": [[float(v) for v in row] for row in matrix]}


def _display_factors(parameters: ParameterSet, names: tuple[str, ...]) -> Array:
    return np.array([parameters.parameters[parameters.index(n)].to_display for n in names])


def _read(data: object, path: Path | None) -> Fields:
    if not isinstance(data, dict) or data.get("format") != CALIBRATION_FORMAT:
        raise InputError(
            f"not an mdhcal calibration file (expected format: {CALIBRATION_FORMAT})", line=1, field="format"
        )
    unknown = [key for key in data if key not in _KNOWN_KEYS]
    if unknown:
        raise InputError(
            f"unknown key (known: {', '.join(_KNOWN_KEYS)})", line=line_of(data, unknown[0]), field=unknown[0]
        )
    fields: Fields = {"nominal_table": mdh_from_dict(_mapping(data, "nominal_table"), path)}
    offsets = (
        _within(
            get_rows(data, "target_offsets_mm", default=[[0.0, 0.0, 0.0]]),
            _OFFSET_RANGE_MM,
            data,
            "target_offsets_mm",
        )
        / MM_PER_M
    )
    fields.update(_read_parameters(_mapping(data, "parameters"), fields["nominal_table"].n_joints, len(offsets)))
    fields["target_offsets"] = offsets
    fields["frame"] = _read_frame(data)
    fields["registration"] = _read_registration(data, fields["frame"])
    fields["covariance"] = _read_covariance(data, fields["parameters"], fields["status"])
    fields["payload_com"] = np.zeros(3)
    if data.get("payload_com_mm") is not None:
        com = _within(get_rows(data, "payload_com_mm", one=True), _OFFSET_RANGE_MM, data, "payload_com_mm")
        fields["payload_com"] = com / MM_PER_M
    _check_gravity_columns(data, fields["parameters"])
    fields["target_offsets_std"] = None
    if data.get("target_offsets_std_mm") is not None:
        std = _within(get_rows(data, "target_offsets_std_mm"), _OFFSET_RANGE_MM, data, "target_offsets_std_mm", low=0.0)
        if std.shape != offsets.shape:
            raise InputError(
                f"expected {len(offsets)} rows of 3 numbers, one per target offset",
                line=line_of(data, "target_offsets_std_mm"),
                field="target_offsets_std_mm",
            )
        fields["target_offsets_std"] = std / MM_PER_M
    fields["provenance"] = read_provenance(data)
    fields["identification"] = _read_identification(data)
    fields["validation"] = None if data.get("validation") is None else read_validation(data)
    return fields


def _check_gravity_columns(data: dict, parameters: ParameterSet) -> None:
    """``gravity_columns``, when present, maps gravity parameter names to text (it is derived, so not kept)."""
    record = data.get("gravity_columns")
    if record is None:
        return
    if not isinstance(record, dict):
        raise InputError(
            "expected a mapping of gravity parameter names to text",
            line=line_of(data, "gravity_columns"),
            field="gravity_columns",
        )
    for name, text in record.items():
        if name not in parameters.names or parameters.parameters[parameters.index(name)].group != GRAVITY:
            raise InputError(
                "not a gravity parameter of 'parameters'", line=line_of(record, str(name)), field=str(name)
            )
        if not isinstance(text, str):
            raise InputError(f"expected text, got {brief(text)}", line=line_of(record, str(name)), field=str(name))


def _within(values: Array, bound: float, data: dict, key: str, where: str = "", low: float | None = None) -> Array:
    """``values`` when each lies within [``low`` (default -bound), ``bound``], else an InputError naming the key."""
    low = -bound if low is None else low
    bad = values[(values < low) | (values > bound)]
    if bad.size:
        raise InputError(
            f"{bad[0]:g} is outside the physical range {low:g} to {bound:g}", line=line_of(data, key), field=where + key
        )
    return values


def _mapping(data: dict, key: str) -> dict:
    value = data.get(key)
    if not isinstance(value, dict) or not value:
        raise InputError("expected a non-empty mapping", line=line_of(data, key), field=key)
    return value


def _read_parameters(entries: dict, n_joints: int, n_targets: int) -> Fields:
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
                f"unit must be {parameter.display_unit!r}, got {entry.get('unit')!r}", line=line, field=name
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


def _read_frame(data: dict) -> str:
    frame = data.get("frame", "base")
    if frame not in ("base", "tracker"):
        raise InputError(
            f"frame must be 'base' or 'tracker', got {brief(frame)}", line=line_of(data, "frame"), field="frame"
        )
    return frame


def _read_registration(data: dict, frame: str) -> TrackerRegistration | None:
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
        _within(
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


def _read_covariance(data: dict, parameters: ParameterSet, status: tuple[str, ...]) -> ParameterCovariance | None:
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
        raise InputError(f"covariance names {twice!r} twice", line=line, field="covariance")
    held = next((n for n in names if status[parameters.index(n)] == "held"), None)
    if held is not None:
        raise InputError(f"covariance names {held!r}, which is held (not identified)", line=line, field="covariance")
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


def _covariance_problem(matrix: Array, names: list[str]) -> str | None:
    """Why ``matrix`` (F, F) is no covariance (asymmetric, a negative variance, not positive semi-definite), or None."""
    asymmetric = ~np.isclose(matrix, matrix.T, rtol=1e-9, atol=1e-30)
    if asymmetric.any():
        i, j = np.argwhere(asymmetric)[0]
        return f"matrix[{i}][{j}] is {matrix[i, j]:.6g} but matrix[{j}][{i}] is {matrix[j, i]:.6g}: not symmetric"
    variances = np.diag(matrix)
    if np.any(variances < 0.0):
        k = int(np.argmax(variances < 0.0))
        return f"matrix[{k}][{k}], the variance of {names[k]}, is {variances[k]:.6g}: a variance cannot be negative"
    scale = np.where(variances > 0.0, np.sqrt(np.where(variances > 0.0, variances, 1.0)), 1.0)
    lowest = np.linalg.eigvalsh(matrix / np.outer(scale, scale))[0] if len(matrix) else 0.0
    if lowest < -1e-9:  # the correlations admit no real vector: some combination has a negative variance
        return f"matrix is not positive semi-definite (its correlation matrix has eigenvalue {lowest:.3g})"
    return None


def _read_identification(data: dict):
    """The identification record when the file has one (all its keys), else None."""
    present = [key for key in _IDENTIFICATION_KEYS if key in data]
    if not present:
        return None
    missing = [key for key in _IDENTIFICATION_KEYS if key not in data]
    if missing:
        raise InputError(
            f"the identification record ({', '.join(present)}) lacks {', '.join(missing)}",
            line=line_of(data, present[0]),
            field=missing[0],
        )
    return read_identification(data)
