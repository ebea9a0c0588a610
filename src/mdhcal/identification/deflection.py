"""Joint deflection of the compliance, gravity, scale and harmonic groups: ``q_arm = q + dq``, linear in the parameters.

Every parameter of these groups acts on one joint (its ``index``)::

    dq_j = sum_k x_k w_k(q),    w_k = -tau_j(q)   (c<j>, torques from the model's masses)
                                w_k = -W_jb(q)    (g<j>_<label>, a static regressor column)
                                w_k = q_j         (s<j>)
                                w_k = sin q_j, cos q_j, sin 2q_j, cos 2q_j  (h<j>_s1.., :mod:`.harmonic`)

:func:`deflection_columns` gives the ``w_k`` [rad per SI unit]; the
identification's column of ``x_k`` is then exactly ``J_j(q + dq) w_k``, with
``J_j`` the measured point's Jacobian column of joint j. The torque and
regressor columns are taken at the commanded ``q`` (the drive holds the arm
there, to first order), and the payload of each row counts with its mass.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from ..model.compliance import DEFAULT_PAYLOAD_COM, gravity_torques
from ..model.gravity import regressor_columns
from ..model.robot import Robot
from .harmonic import harmonic_terms
from .parameters import COMPLIANCE, DEFLECTION_GROUPS, GRAVITY, HARMONIC, SCALE, THERMAL, ParameterSet

Array = npt.NDArray[np.float64]


def has_deflection(parameters: ParameterSet) -> bool:
    """Whether any parameter moves the joints."""
    return any(p.group in DEFLECTION_GROUPS for p in parameters)


def deflection_columns(
    robot: Robot,
    parameters: ParameterSet,
    q: npt.ArrayLike,
    payload_kg: npt.ArrayLike = 0.0,
    payload_com: npt.ArrayLike = DEFAULT_PAYLOAD_COM,
    torques: npt.ArrayLike | None = None,
) -> Array:
    """``w_k(q)`` for every parameter (0 for those that move no joint), shape (M, P).

    Args:
        robot: The model whose kinematics (and, for ``c<j>``, masses) give the columns.
        parameters: The parameter layout.
        q: Commanded joint values [rad, m], shape (M, n).
        payload_kg: Payload per row [kg], scalar or shape (M,).
        payload_com: Payload centre of mass in the flange frame [m], shape (3,): where the
            compliance torques put it, and the reference point of the ``g<j>_pm`` columns.
        torques: Gravity torques per row [N m], shape (M, n), for the ``c<j>`` columns instead
            of the model's.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    out = np.zeros((len(q), len(parameters)))
    groups = [p.group for p in parameters]
    payload = np.broadcast_to(np.asarray(payload_kg, dtype=float), (len(q),))
    com = np.asarray(payload_com, dtype=float).reshape(3)
    if COMPLIANCE in groups:
        tau = gravity_torques(robot, q, payload, com) if torques is None else np.asarray(torques, dtype=float)
        for k, p in enumerate(parameters):
            if p.group == COMPLIANCE:
                out[:, k] = -tau[:, p.index - 1]
    gravity = [k for k, group in enumerate(groups) if group == GRAVITY]
    if gravity:
        labels = [(parameters.parameters[k].index, parameters.parameters[k].kind) for k in gravity]
        out[:, gravity] = -regressor_columns(robot, q, labels, payload, com)
    for k, p in enumerate(parameters):
        if p.group == SCALE:
            out[:, k] = q[:, p.index - 1]
        elif p.group == HARMONIC:
            out[:, k] = harmonic_terms(p.kind, q[:, p.index - 1])
    return out


def joint_deflection(
    robot: Robot,
    parameters: ParameterSet,
    values: npt.ArrayLike,
    q: npt.ArrayLike,
    payload_kg: npt.ArrayLike = 0.0,
    payload_com: npt.ArrayLike = DEFAULT_PAYLOAD_COM,
) -> Array:
    """``dq`` [rad, m] of the deflection parameters at ``values`` (SI), shape (M, n)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    columns = deflection_columns(robot, parameters, q, payload_kg, payload_com)
    return spread_to_joints(parameters, columns * np.asarray(values, dtype=float)[None, :], q.shape[1])


def moves_joint(parameter) -> bool:
    """Whether ``parameter`` acts as a joint deflection: the deflection groups and the thermal joint-offset drifts."""
    return parameter.group in DEFLECTION_GROUPS or (parameter.group == THERMAL and parameter.kind == "theta")


def spread_to_joints(parameters: ParameterSet, terms: Array, n_joints: int) -> Array:
    """Sum per-parameter joint terms (M, P) into their joints, shape (M, n)."""
    out = np.zeros((len(terms), n_joints))
    for k, p in enumerate(parameters):
        if moves_joint(p):
            out[:, p.index - 1] += terms[:, k]
    return out


def deflection_function(
    robot: Robot,
    parameters: ParameterSet,
    values: npt.ArrayLike,
    payload_kg: float = 0.0,
    payload_com: npt.ArrayLike = DEFAULT_PAYLOAD_COM,
) -> Callable[[Array], Array]:
    """``q -> dq`` at one payload, for :func:`mdhcal.calibration.compensation.solve_joint_commands`."""

    def function(q: Array) -> Array:
        return joint_deflection(robot, parameters, values, q, payload_kg, payload_com)

    return function


def payload_com_estimates(
    parameters: ParameterSet,
    values: npt.ArrayLike,
    names: tuple[str, ...],
    covariance: npt.ArrayLike,
    payload_com: npt.ArrayLike = DEFAULT_PAYLOAD_COM,
) -> dict[int, tuple[Array, Array]]:
    """The payload's centre of mass each gravity joint implies: ``com = payload_com + g_j_pm<a> / g_j_pm``.

    Args:
        parameters, values: The parameters and their values [SI].
        names: Names of the identified parameters, the rows of ``covariance``.
        covariance: Their covariance [SI^2], shape (F, F).
        payload_com: The reference centre of mass the ``g<j>_pm`` columns are taken at [m], shape (3,).

    Returns:
        1-based joint -> (centre of mass [m], its one-sigma [m] to first order), shapes (3,) and (3,),
        for every joint whose ``pm``, ``pmx``, ``pmy`` and ``pmz`` were all identified.
    """
    values = np.asarray(values, dtype=float)
    covariance = np.asarray(covariance, dtype=float)
    position = {name: k for k, name in enumerate(names)}
    out = {}
    for joint in sorted({p.index for p in parameters if p.group == GRAVITY}):
        labels = [f"g{joint}_{label}" for label in ("pm", "pmx", "pmy", "pmz")]
        if not all(label in position and label in parameters.names for label in labels):
            continue
        kappa = np.array([values[parameters.index(label)] for label in labels])
        rows = [position[label] for label in labels]
        sub = covariance[np.ix_(rows, rows)]
        com = kappa[1:] / kappa[0]
        gradient = np.hstack([-com[:, None] / kappa[0], np.eye(3) / kappa[0]])  # d com / d (pm, pmx, pmy, pmz)
        std = np.sqrt(np.maximum(np.einsum("ai,ij,aj->a", gradient, sub, gradient), 0.0))
        out[joint] = (np.asarray(payload_com, dtype=float).reshape(3) + com, std)
    return out


def combined_payload_com(estimates: dict[int, tuple[Array, Array]]) -> tuple[Array, Array]:
    """One centre of mass [m] and its one-sigma [m], shapes (3,), from :func:`payload_com_estimates`' joints.

    Inverse-variance weighted per axis (the joints' estimates taken as independent).
    """
    if not estimates:
        raise ValueError("no payload centre of mass was identified")
    com = np.array([c for c, _ in estimates.values()])
    weight = 1.0 / np.maximum(np.array([s for _, s in estimates.values()]), 1e-300) ** 2
    return (weight * com).sum(axis=0) / weight.sum(axis=0), 1.0 / np.sqrt(weight.sum(axis=0))


def gravity_descriptions(robot: Robot, parameters: ParameterSet) -> dict[str, str]:
    """What each gravity coefficient stands for: name -> ``c2 * (my2 - 1.15 m3 - ...)`` (see :mod:`..model.gravity`).

    The base is found again on ``robot`` (the nominal model), seeded as in
    :func:`~.parameters.gravity_parameters`, so the text is reproducible from the calibration file.
    """
    from ..model.gravity import gravity_base

    payload = any(p.group == GRAVITY and p.kind.startswith("p") for p in parameters)
    out = {}
    for joint in sorted({p.index for p in parameters if p.group == GRAVITY}):
        base = {column.label: column for column in gravity_base(robot, joint, payload=payload)}
        for p in parameters:
            if p.group == GRAVITY and p.index == joint:
                column = base.get(p.kind)
                out[p.name] = column.description() if column else f"c{joint} * {p.kind} (not a base column)"
    return out
