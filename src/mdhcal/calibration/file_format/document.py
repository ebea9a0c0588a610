"""The calibration file as one YAML mapping: its keys, their order, and the fields they hold.

:func:`to_file_dict` turns a calibration's SI fields into the mapping of ``calibration.yaml``;
:func:`from_file_dict` checks such a mapping and turns it back into the fields; :func:`round_trip` gives
the fields a file holds, in memory. The parameters block is :mod:`.parameters`', the records
(provenance, identification, validation) :mod:`.records`'.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from ..._text import brief
from ..._yaml import as_written, get_rows, line_of, with_path
from ...exceptions import InputError
from ...identification.deflection import gravity_descriptions
from ...identification.parameters import (
    DEFLECTION_GROUPS,
    GRAVITY,
    HARMONIC,
    SCALE,
    ParameterSet,
)
from ...model.mdh_yaml import mdh_from_dict, mdh_to_dict
from ...model.robot import MdhRobot
from ...model.rotations import matrix_to_rpy, rpy_to_matrix
from ...units import DEG, DEG_PER_RAD, MM_PER_M
from . import rigid
from .parameters import (
    covariance_dict,
    parameters_dict,
    read_covariance,
    read_frame,
    read_parameters,
    read_registration,
    registration_dict,
    within,
)
from .records import (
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
from .thermal import read_thermal, thermal_dict

Array = npt.NDArray[np.float64]
Fields = dict[str, Any]

CALIBRATION_FORMAT = "mdhcal-calibration/1"

# The comment lines a calibration file opens with.
HEADER = (
    "# mdhcal calibration file. Values are errors added to the nominal MD-H table\n"
    "# below (mm and deg). 'held' parameters were not estimated because the data\n"
    "# cannot separate them (see 'unidentifiable'): they stay at nominal, or, after\n"
    "# an update, at the previous calibration's value.\n"
)


# Gravity coefficients: a compliance within 0.01 rad/(N m) times a mass within 100 t (its moment within 1 m), a
# payload centre of mass within 10 m; a transmission off by 10 % is another gear.
_OFFSET_RANGE_MM = 1e4  # sphere offsets, their std and the payload centre of mass: within 10 m of the flange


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
    "payload_range_kg",
    "gravity_columns",
    "validation",
    "nominal_table",
    "warnings",
    "model_selection",
    "urdf_only",
    "thermal",
    "probe_rpy_deg",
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
    out["parameters"] = parameters_dict(parameters, fields["values"], fields["std"], fields["status"])
    out["target_offsets_mm"] = to_rows(fields["target_offsets"], MM_PER_M)
    if provenance.data is not None:
        out["data"] = data_dict(provenance.data)
    if identification is not None:
        out.update(identification_head(identification))
    out["frame"] = fields["frame"]
    if identification is not None:
        out["loss"] = identification.loss
    out["base_transform"] = registration_dict(fields["registration"])
    if fields["target_offsets_std"] is not None:
        out["target_offsets_std_mm"] = to_rows(fields["target_offsets_std"], MM_PER_M)
    if fields.get("probe_rotation") is not None:  # a 6-DoF probe's rotation in the flange, URDF rpy
        out["probe_rpy_deg"] = [float(v * DEG_PER_RAD) for v in matrix_to_rpy(fields["probe_rotation"])]
    if fields["covariance"] is not None:
        out["covariance"] = covariance_dict(fields["covariance"], parameters)
    if identification is not None:
        out["outliers"] = outliers_list(identification)
        if identification.warnings:
            out["warnings"] = list(identification.warnings)
        if identification.cross_validation is not None:
            out["model_selection"] = cross_validation_dict(identification.cross_validation)
    out.update(provenance_tail(provenance))
    com = np.asarray(fields["payload_com"], dtype=float)
    loaded = any(p.group in DEFLECTION_GROUPS and p.group not in (SCALE, HARMONIC) for p in parameters)
    if loaded or np.any(com != 0.0):
        out["payload_com_mm"] = [float(v * MM_PER_M) for v in com]
    if loaded and fields.get("payload_range") is not None:  # what compensate may extrapolate to
        out["payload_range_kg"] = [float(v) for v in fields["payload_range"]]
    if len(parameters.group_indices(GRAVITY)):  # what each g<j>_<col> stands for (derived, not read back)
        robot = MdhRobot.from_table(fields["nominal_table"])
        out["gravity_columns"] = gravity_descriptions(robot, parameters)
    if fields.get("reference_temperature_c") is not None:  # the thermal group's (:mod:`.thermal`)
        out["thermal"] = thermal_dict(fields["reference_temperature_c"], parameters)
    if fields["validation"] is not None:
        out["validation"] = validation_dict(fields["validation"])
    if fields.get("urdf_model") is not None:  # what corrected.urdf carries (non-geometric calibrations)
        out[rigid.KEY] = rigid.urdf_only_dict(fields["urdf_model"], fields["nominal_table"], parameters)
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
        within(
            get_rows(data, "target_offsets_mm", default=[[0.0, 0.0, 0.0]]),
            _OFFSET_RANGE_MM,
            data,
            "target_offsets_mm",
        )
        / MM_PER_M
    )
    fields.update(read_parameters(_mapping(data, "parameters"), fields["nominal_table"].n_joints, len(offsets)))
    fields["target_offsets"] = offsets
    fields["frame"] = read_frame(data)
    fields["registration"] = read_registration(data, fields["frame"])
    fields["covariance"] = read_covariance(data, fields["parameters"], fields["status"])
    fields["payload_com"] = np.zeros(3)
    if data.get("payload_com_mm") is not None:
        com = within(get_rows(data, "payload_com_mm", one=True), _OFFSET_RANGE_MM, data, "payload_com_mm")
        fields["payload_com"] = com / MM_PER_M
    fields["payload_range"] = _payload_range(data)
    _check_gravity_columns(data, fields["parameters"])
    fields["target_offsets_std"] = None
    if data.get("target_offsets_std_mm") is not None:
        std = within(get_rows(data, "target_offsets_std_mm"), _OFFSET_RANGE_MM, data, "target_offsets_std_mm", low=0.0)
        if std.shape != offsets.shape:
            raise InputError(
                f"expected {len(offsets)} rows of 3 numbers, one per target offset",
                line=line_of(data, "target_offsets_std_mm"),
                field="target_offsets_std_mm",
            )
        fields["target_offsets_std"] = std / MM_PER_M
    fields["probe_rotation"] = None
    if data.get("probe_rpy_deg") is not None:
        rpy = within(get_rows(data, "probe_rpy_deg", one=True), 360.0, data, "probe_rpy_deg")
        fields["probe_rotation"] = rpy_to_matrix(rpy * DEG)
    fields["provenance"] = read_provenance(data)
    fields["identification"] = _read_identification(data)
    fields["validation"] = None if data.get("validation") is None else read_validation(data)
    if data.get(rigid.KEY) is not None:
        fields["urdf_model"] = rigid.read_urdf_only(data, fields["nominal_table"])
    fields["reference_temperature_c"] = read_thermal(data, fields["parameters"])
    return fields


def _payload_range(data: dict) -> tuple[float, float] | None:
    """The identified payloads' range [kg]: two numbers, 0 <= least <= largest <= 100 t; None without the key."""
    if data.get("payload_range_kg") is None:
        return None
    low, high = within(get_rows(data, "payload_range_kg", one=True, size=2), 1e5, data, "payload_range_kg", low=0.0)
    if low > high:
        raise InputError(
            f"least payload {low:g} kg above the largest {high:g} kg",
            line=line_of(data, "payload_range_kg"),
            field="payload_range_kg",
        )
    return float(low), float(high)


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


def _mapping(data: dict, key: str) -> dict:
    value = data.get(key)
    if not isinstance(value, dict) or not value:
        raise InputError("expected a non-empty mapping", line=line_of(data, key), field=key)
    return value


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
