"""The columns of the groups that move the joints or the lengths: compliance, gravity, scale, harmonic, thermal.

Their model point is ``p_model(q + dq)`` with ``dq = sum_k w_k(q) x_k`` (:mod:`.deflection`,
:mod:`.harmonic`; the thermal group's joint-offset drifts too), and the thermal group's
length changes shift it along the length's axis (:mod:`.thermal`). So each column is a
geometric one, taken at ``q + dq``, times a fixed term per pose: a joint's own column times
``w_k(q)``, a length's axis times ``L_k dT_k``.

Their inputs from a measurement set (gravity torques, payloads, temperatures) are gathered
here too (:func:`group_inputs`). Private to :mod:`mdhcal.identification.problem`.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..model.robot import MdhRobot
from . import thermal
from ._problem_inputs import pose_torques
from .deflection import deflection_columns, has_deflection, moves_joint
from .jacobian import column_array
from .options import IdentificationOptions
from .parameters import KINEMATIC, TARGET, THERMAL, ParameterSet, kinematic_parameter

Array = npt.NDArray[np.float64]


def group_inputs(
    nominal: MdhRobot, measurements, q: Array, parameters: ParameterSet, options: IdentificationOptions, payload: Array
) -> dict[str, object]:
    """The fields of :class:`.problem.IdentificationProblem` that the compliance, gravity, scale and thermal
    groups read: ``torques`` [N m] (M, n) or None, ``payload_kg`` (M,), ``payload_com`` [m] (3,), the rows'
    ``temperature_delta`` ``T - T_ref`` [K] (M, n) or None and ``reference_temperature_c`` [deg C] or None.

    Args:
        nominal: The nominal model.
        measurements: The measurement set (its ``temperature_c``, when it has one).
        q: Joint values [rad], shape (M, n).
        parameters: The problem's columns.
        options: The problem's options (given torques, the payload's centre of mass, the reference temperature).
        payload: Payload per pose [kg], shape (M,).
    """
    temperature = getattr(measurements, "temperature_c", None)
    delta, reference = thermal.problem_temperatures(
        parameters, temperature, nominal.nq, options.reference_temperature_c
    )
    return {
        "torques": pose_torques(nominal, measurements, q, len(q), parameters, options.torques, options.payload_com),
        "payload_kg": payload,
        "payload_com": np.asarray(options.payload_com, dtype=float).reshape(3),
        "temperature_delta": delta,
        "reference_temperature_c": reference,
    }


def fixed_terms(
    nominal: MdhRobot,
    parameters: ParameterSet,
    q: Array,
    payload_kg: Array | None,
    payload_com: Array,
    torques: Array | None,
    temperature_delta: Array | None,
) -> tuple[Array | None, Array | None]:
    """``w_k(q)`` per pose and parameter [rad per SI unit], shape (M, P), and the thermal length scales
    ``L_k dT_k`` (M, P), read-only; each None without its groups. Taken at the commanded ``q``, fixed."""
    terms, scales = None, None
    if has_deflection(parameters):
        payload = 0.0 if payload_kg is None else payload_kg
        terms = deflection_columns(nominal, parameters, q, payload, payload_com, torques)
    if temperature_delta is not None and thermal.has_thermal(parameters):
        drift = thermal.joint_terms(parameters, temperature_delta)
        terms = drift if terms is None else terms + drift
        scales = thermal.length_scales(parameters, nominal.table, temperature_delta)
        scales.setflags(write=False)
    if terms is not None:
        terms.setflags(write=False)
    return terms, scales


def geometric_columns(nominal: MdhRobot, parameters: ParameterSet) -> ParameterSet:
    """The kinematic and target columns of ``parameters``, then the joints' own columns and the lengths'
    axes that the other groups need and ``parameters`` lacks: what :func:`.jacobian.identification_jacobian` takes."""
    geometric = ParameterSet(tuple(p for p in parameters if p.group in (KINEMATIC, TARGET)))
    joints = sorted({p.index for p in parameters if moves_joint(p)})
    joint_columns = [kinematic_parameter(own_kind(nominal, j), j) for j in joints]
    extra = [p for p in (*joint_columns, *thermal.length_axes(parameters)) if p.name not in geometric.names]
    return geometric + ParameterSet(tuple({p.name: p for p in extra}.values()))


def own_kind(nominal: MdhRobot, joint: int) -> str:
    """The MD-H kind whose column is joint ``joint``'s own: ``d`` for a prismatic joint, else ``theta``."""
    return "d" if nominal.table.links[joint - 1].is_prismatic else "theta"


def problem_columns(
    nominal: MdhRobot,
    parameters: ParameterSet,
    taken: ParameterSet,
    geometric: Array,
    points: Array,
    terms: tuple[Array | None, Array | None],
    x: Array,
) -> tuple[Array, Array]:
    """The model points and d(model)/dx in the order of ``parameters`` from the geometric columns.

    Args:
        nominal: The nominal model (the joints' kinds).
        parameters: The problem's columns, P of them.
        taken: The columns of ``geometric`` (:func:`geometric_columns`).
        geometric: Their Jacobian at ``q + dq``, shape (B, S, 3, G).
        points: The model points at ``q + dq`` [m], shape (B, S, 3).
        terms: :func:`fixed_terms` of these poses, (B, P) each or None.
        x: The parameter values [SI], shape (P,).

    Returns:
        The points with the thermal length changes [m], shape (B, S, 3), and the Jacobian (B, S, 3, P),
        parameter-major (:func:`.jacobian.column_array`); the registration columns are left at zero.
    """
    joint_terms, length_scales = terms
    names = taken.names
    jac = column_array(points.shape, len(parameters))
    for k, p in enumerate(parameters):
        if p.group in (KINEMATIC, TARGET):
            jac[..., k] = geometric[..., names.index(p.name)]
        elif moves_joint(p):  # exact: J_j(q + dq) w_k(q)
            own = geometric[..., names.index(f"d{own_kind(nominal, p.index)}{p.index}")]
            jac[..., k] = own * joint_terms[:, None, None, k]
        elif p.group == THERMAL:  # exact: the length's axis u_k(q + dq) times L_k dT_k (a joint offset's drift
            # column above neglects the lever of the length changes: a relative 1e-4, the residual is exact)
            axis = geometric[..., names.index(f"d{p.kind}{p.index}")]
            jac[..., k] = axis * length_scales[:, None, None, k]
            points = points + jac[..., k] * x[k]
    return points, jac
