"""The ``thermal`` key of the calibration file: the reference temperature of the thermal group.

Written only when the calibration has thermal parameters (``thermal_a<k>``, ``thermal_d<k>`` in
ppm/K, ``thermal_theta<j>`` in urad/K, in ``parameters``), so a geometric calibration's file is
unchanged::

    thermal:
      reference_temperature_c: 21.0
      model: 'linear in T - reference: temp<j>_c drives link j, temp_c all'
"""

from __future__ import annotations

from ..._text import brief
from ..._yaml import is_finite_number, line_of
from ...exceptions import InputError
from ...identification import has_thermal
from ...identification.parameters import ParameterSet
from ...units import temperature_problem

KEY = "thermal"
_MODEL = "linear in T - reference: temp<j>_c drives link j, temp_c all"


def thermal_dict(reference_c: float, parameters: ParameterSet) -> dict:
    """The ``thermal`` mapping of a calibration whose ``parameters`` hold thermal ones."""
    if not has_thermal(parameters):
        raise ValueError("a reference temperature without thermal parameters")
    return {"reference_temperature_c": float(reference_c), "model": _MODEL}


def read_thermal(data: dict, parameters: ParameterSet) -> float | None:
    """The reference temperature [deg C] of the file's ``thermal`` key; None for a file without thermal parameters.

    Raises:
        InputError: thermal parameters without the key, the key without them, or a bad temperature.
    """
    record = data.get(KEY)
    if record is None:
        if has_thermal(parameters):
            raise InputError("thermal parameters need 'thermal: {reference_temperature_c: ...}'", field=KEY)
        return None
    if not has_thermal(parameters):
        raise InputError("a thermal record without thermal parameters", line=line_of(data, KEY), field=KEY)
    if not isinstance(record, dict) or set(record) - {"reference_temperature_c", "model"}:
        reason = "expected {reference_temperature_c: deg C, model: text}"
        raise InputError(reason, line=line_of(data, KEY), field=KEY)
    value = record.get("reference_temperature_c")
    field = "reference_temperature_c"
    if not is_finite_number(value):
        raise InputError(f"expected a number of deg C, got {brief(value)}", line=line_of(record, field), field=field)
    problem = temperature_problem(float(value))
    if problem:
        raise InputError(problem, line=line_of(record, field), field=field)
    return float(value)
