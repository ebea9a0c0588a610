"""A thermal calibration as the rigid chain it is at one temperature: what a URDF at ``--temp-c`` carries.

A URDF cannot hold a thermal drift, but at one stated temperature the drift is a geometry: the joint
offsets turned by ``thermal_theta<j> dT``, the lengths grown by ``thermal_a<k> a_k dT`` and
``thermal_d<k> d_k dT`` (:mod:`mdhcal.identification.thermal`). :func:`at_temperature` folds them
into the MD-H errors, exactly (the thermal model is linear in those errors).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..exceptions import InputError
from ..identification import THERMAL, ParameterSet, parameter_from_name
from ..units import temperature_problem
from .calibration import Calibration
from .rigid_equivalent import fit_rigid_equivalent


def at_temperature(calibration: Calibration, temperature_c: float) -> Calibration:
    """``calibration`` without its thermal group, its MD-H errors those of ``temperature_c`` [deg C].

    A calibration without thermal parameters is returned as it is. The record of the rigid
    equivalent (a calibration that also moves the joints) is refitted at the temperature.

    Raises:
        InputError: for a temperature outside the bounds of :func:`mdhcal.units.temperature_problem`.
    """
    drift = calibration.thermal
    if drift is None:
        return calibration
    problem = temperature_problem(float(temperature_c))
    if problem:
        raise InputError(problem, field="temperature_c")
    delta = float(temperature_c) - drift.reference_c
    keep = [k for k, p in enumerate(calibration.parameters) if p.group != THERMAL]
    parameters = list(calibration.parameters.parameters[k] for k in keep)
    values, std = list(np.asarray(calibration.values)[keep]), list(np.asarray(calibration.std)[keep])
    status = [calibration.status[k] for k in keep]
    for p, v in zip(drift.parameters, drift.values, strict=True):
        name = f"d{p.kind}{p.index}"
        amount = v * delta * (1.0 if p.kind == "theta" else getattr(drift.nominal_table.links[p.index - 1], p.kind))
        names = [q.name for q in parameters]
        if name in names:
            values[names.index(name)] += amount
            continue
        parameters.append(parameter_from_name(name))  # an MD-H error the calibration did not hold: only the drift
        values.append(amount)
        std.append(0.0)
        status.append("held")
    folded = replace(
        calibration,
        parameters=ParameterSet(tuple(parameters)),
        values=np.array(values),
        std=np.array(std),
        status=tuple(status),
        covariance=None,
        reference_temperature_c=None,
    )
    record = calibration.urdf_model
    if record is None or delta == 0.0:
        return folded
    refit = fit_rigid_equivalent(folded, record.payload_kg, record.region, n_sample=record.n_sample or 2000)
    return replace(folded, urdf_model=refit)


__all__ = ["at_temperature"]
