"""A calibration with every deflection group, and its joint deflection computed independently.

The deflection ``dq = -sum x_k dV_k/dq + s q`` comes from potential energies of a plain numpy MD-H
product by central finite differences, never from the code under test. Shared by the full-model tests
of the calibration and of the scene.
"""

from __future__ import annotations

import numpy as np

from mdhcal.calibration.calibration import Calibration
from mdhcal.identification.parameters import ParameterSet, parameter_from_name
from mdhcal.resources import load_default_table

G = 9.81  # [m/s^2] Pinocchio's default gravity, along -z of the base
OFFSET = np.array([0.06, 0.04, 0.1])
COM = np.array([0.05, -0.03, 0.15])
DEFLECTION = {"c2": 5e-8, "c3": 1e-7, "g2_pm": 4e-8, "g3_pmz": -6e-8, "g2_m3": 3e-8, "g3_mx4": 2e-8}
SCALE = {"s1": 2e-4, "s3": -1.5e-4}


def _rot(axis: int, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out = np.eye(4)
    out[i, i], out[i, j], out[j, i], out[j, j] = c, -s, s, c
    return out


def _shift(axis: int, length: float) -> np.ndarray:
    out = np.eye(4)
    out[axis, 3] = length
    return out


def _links(calibration: Calibration) -> list[dict[str, float]]:
    """The corrected MD-H values per link: nominal plus the d<kind><link> errors, by hand."""
    links = []
    for k, link in enumerate(calibration.nominal_table.links, start=1):
        values = {"theta": link.theta_offset, "d": link.d, "a": link.a, "alpha": link.alpha, "beta": link.beta or 0.0}
        for kind in values:
            name = f"d{kind}{k}"
            if name in calibration.parameters.names:
                values[kind] += calibration.values[calibration.parameters.index(name)]
        links.append(values)
    return links


def frames(calibration: Calibration, q: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
    """The URDF link_k frames (joint k turned, its fixed geometry not yet) and the flange, in the base."""
    frame, link_frames = np.eye(4), []
    for values, qk in zip(_links(calibration), q, strict=True):
        link_frames.append(frame @ _rot(2, qk))
        frame = link_frames[-1] @ _rot(2, values["theta"]) @ _shift(2, values["d"]) @ _shift(0, values["a"])
        frame = frame @ _rot(0, values["alpha"]) @ _rot(1, values["beta"])
    return link_frames, frame


def _potentials(calibration: Calibration, q: np.ndarray, payload_kg: float) -> dict[str, float]:
    """Per deflection parameter, the potential energy [J per unit] whose q-gradient is its torque column."""
    link_frames, flange = frames(calibration, q)
    arm = 0.0
    for frame, link in zip(link_frames, calibration.nominal_table.links, strict=True):
        arm += link.inertia.mass * (frame @ np.r_[link.inertia.com, 1.0])[2]
    payload_at = (flange @ np.r_[COM, 1.0])[2]
    return {
        "c2": G * (arm + payload_kg * payload_at),
        "c3": G * (arm + payload_kg * payload_at),
        "g2_pm": G * payload_kg * payload_at,
        "g3_pmz": G * payload_kg * flange[2, 2],  # per metre of centre-of-mass shift along the flange z
        "g2_m3": G * link_frames[2][2, 3],  # unit mass at the origin of link_3
        "g3_mx4": G * link_frames[3][2, 0],  # unit first moment along link_4's x
    }


def expected_dq(calibration: Calibration, q: np.ndarray, payload_kg: float, step: float = 1e-6) -> np.ndarray:
    """``dq = -sum_k x_k dV_k/dq_j + s_j q_j``, the gradient by central differences."""
    dq = np.zeros_like(q)
    for j in range(len(q)):
        e = np.zeros_like(q)
        e[j] = step
        up, down = _potentials(calibration, q + e, payload_kg), _potentials(calibration, q - e, payload_kg)
        for name, value in DEFLECTION.items():
            if int(name[1]) == j + 1:
                dq[j] -= value * (up[name] - down[name]) / (2 * step)
    for name, value in SCALE.items():
        dq[int(name[1]) - 1] += value * q[int(name[1]) - 1]
    return dq


def full_model_calibration(deflection: bool = True) -> Calibration:
    table = load_default_table()
    parameters = ParameterSet.kinematic(table)
    rng = np.random.default_rng(20)
    values = list(rng.normal(0.0, 3e-4, len(parameters)))  # [m, rad]: mm-sized and 0.02 deg-sized errors
    if deflection:
        names = [*DEFLECTION, *SCALE]
        parameters = parameters + ParameterSet(tuple(parameter_from_name(n) for n in names))
        values += [{**DEFLECTION, **SCALE}[n] for n in names]
    n = len(parameters)
    return Calibration(
        table, parameters, np.array(values), np.zeros(n), ("identified",) * n, OFFSET[None, :], payload_com=COM
    )
