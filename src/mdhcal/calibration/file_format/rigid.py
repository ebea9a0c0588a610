"""The ``urdf_only`` block of calibration.yaml: what corrected.urdf carries for a non-geometric calibration.

Written only when the calibration's model moves the joints (a purely
geometric calibration's file has no such block: its URDF is its model). The
rigid table's errors are kept in the parameters' display units (mm, deg) with
the file's arithmetic (``x * to_display`` out, ``x / to_display`` in), so
that exporting a loaded calibration writes the same corrected.urdf.
"""

from __future__ import annotations

import numpy as np

from ..._text import brief
from ..._yaml import is_finite_number, line_of
from ...exceptions import InputError
from ...identification.parameters import KINEMATIC, ParameterSet, parameter_from_name
from ...model.mdh import MdhTable
from ...units import DEG_PER_RAD, MM_PER_M
from ..rigid_record import URDF_MODELS, JointRegion, RigidEquivalent, sag_note

KEY = "urdf_only"
MAX_SAMPLE = 100_000  # configurations of a region's sample a file may ask for (the default is 2000)


def _joint_factors(table: MdhTable) -> np.ndarray:
    """SI -> file factor of each joint value: deg for revolute joints, mm for prismatic ones."""
    return np.array([MM_PER_M if link.is_prismatic else DEG_PER_RAD for link in table.links])


def urdf_only_dict(record: RigidEquivalent, table: MdhTable, parameters: ParameterSet | None = None) -> dict:
    """The ``urdf_only`` mapping (mm, deg, kg); ``parameters``: the full model's (its note names harmonic errors)."""
    factors = _joint_factors(table)
    return {
        "model": record.model,
        "reason": record.reason,
        "payload_kg": float(record.payload_kg),
        "region": {
            "source": record.region.source,
            "joint_min": [float(v) for v in record.region.q_min * factors],
            "joint_max": [float(v) for v in record.region.q_max * factors],
            "joint_units": ["mm" if link.is_prismatic else "deg" for link in table.links],
            "sample": int(record.n_sample),
        },
        "rmse_mm": float(record.rmse * MM_PER_M),
        "validation_rmse_mm": None if record.validation_rmse is None else float(record.validation_rmse * MM_PER_M),
        "note": sag_note(parameters) + " (rmse_mm: the URDF against mdhcal's full model over the region's sample)",
        "errors": {p.name: float(v * p.to_display) for p, v in zip(record.parameters, record.values, strict=True)},
    }


def read_urdf_only(data: dict, table: MdhTable) -> RigidEquivalent:
    """The record of a calibration file's ``urdf_only`` mapping.

    Raises:
        InputError: naming the line and key of the first bad entry.
    """
    block = data[KEY]
    where = line_of(data, KEY)
    if not isinstance(block, dict):
        raise _entry_error("expected a mapping", where, KEY)
    model = block.get("model")
    if model not in URDF_MODELS:
        raise _entry_error(
            f"model must be one of {', '.join(URDF_MODELS)}", line_of(block, "model") or where, f"{KEY}.model"
        )
    region = _region(block, table, where)
    errors = block.get("errors")
    if not isinstance(errors, dict) or not errors:
        raise _entry_error("expected a mapping of MD-H error names to values", where, f"{KEY}.errors")
    parameters, values = [], []
    for name, value in errors.items():
        try:
            parameter = parameter_from_name(str(name))
        except InputError as err:
            raise _entry_error(err.reason, line_of(errors, name) or where, f"{KEY}.errors.{name}") from None
        if parameter.group != KINEMATIC or parameter.index > table.n_joints or not is_finite_number(value):
            raise _entry_error("expected a finite MD-H error", line_of(errors, name) or where, f"{KEY}.errors.{name}")
        parameters.append(parameter)
        values.append(float(value) / parameter.to_display)
    return RigidEquivalent(
        ParameterSet(tuple(parameters)),
        np.array(values),
        _number(block, "payload_kg", where),
        region,
        _number(block, "rmse_mm", where) / MM_PER_M,
        None if block.get("validation_rmse_mm") is None else _number(block, "validation_rmse_mm", where) / MM_PER_M,
        model,
        str(block.get("reason") or ""),
        _sample(block["region"], where),
    )


def _region(block: dict, table: MdhTable, where: int | None) -> JointRegion:
    region = block.get("region")
    if not isinstance(region, dict):
        raise _entry_error("expected a mapping (source, joint_min, joint_max)", where, f"{KEY}.region")
    factors = _joint_factors(table)
    bounds = []
    for key in ("joint_min", "joint_max"):
        row = region.get(key)
        if not isinstance(row, list) or len(row) != table.n_joints or not all(is_finite_number(v) for v in row):
            raise _entry_error(
                f"expected {table.n_joints} numbers, one per joint",
                line_of(region, key) or where,
                f"{KEY}.region.{key}",
            )
        bounds.append(np.array(row, dtype=float) / factors)
    units = region.get("joint_units")
    expected = ["mm" if link.is_prismatic else "deg" for link in table.links]
    if units is not None and units != expected:
        raise _entry_error(
            f"expected {expected} (mm for a prismatic joint, deg for a revolute one), got {brief(units)}",
            line_of(region, "joint_units") or where,
            f"{KEY}.region.joint_units",
        )
    if np.any(bounds[1] < bounds[0]):
        raise _entry_error("joint_max is below joint_min", line_of(region, "joint_max") or where, f"{KEY}.region")
    return JointRegion(bounds[0], bounds[1], str(region.get("source") or ""))


def _sample(region: dict, where: int | None) -> int:
    """The region's sample size: an integer from 1 to :data:`MAX_SAMPLE`."""
    value = region.get("sample")
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_SAMPLE:
        raise _entry_error(
            f"expected a whole number of configurations from 1 to {MAX_SAMPLE}, got {brief(value)}",
            line_of(region, "sample") or where,
            f"{KEY}.region.sample",
        )
    return value


def _number(block: dict, key: str, where: int | None) -> float:
    value = block.get(key)
    if not is_finite_number(value) or value < 0:
        raise _entry_error("expected a finite number >= 0", line_of(block, key) or where, f"{KEY}.{key}")
    return float(value)


def _entry_error(reason: str, line: int | None, field: str) -> InputError:
    """A bad entry of the block: why, its line and its key (the reader adds the file)."""
    return InputError(reason, line=line, field=field)
