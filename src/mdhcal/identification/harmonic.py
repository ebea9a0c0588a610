"""Harmonic joint errors: reducer cyclic errors, and a counterbalance whose torque depends on its own joint.

Each revolute joint j may carry, on top of its offset, an error periodic in its own angle::

    dq_j = h_s1 sin q_j + h_c1 cos q_j + h_s2 sin 2q_j + h_c2 cos 2q_j        [rad]

The parameters are ``h<j>_s1``, ``h<j>_c1``, ``h<j>_s2`` and ``h<j>_c2`` [rad, shown in urad]. Like the
other groups that move the joints (:mod:`.deflection`) they act through joint j's own Jacobian column,
so a term the joint offset or a gravity column of the same joint already holds cannot be told apart
from it: on a joint whose gravity torque depends on its own angle alone (joint 2 under a vertical joint
1), ``sin q2`` and ``cos q2`` are what the gravity columns of body 2 are. :func:`harmonic_base` finds the
terms that remain identifiable, numerically: a pivoted QR of the joint's deflection functions over a
seeded sample of configurations, with the joint offset and the gravity columns in the model taken first
(they keep their meaning) and the harmonic terms pivoted after them, as
:func:`mdhcal.model.gravity.gravity_base` does for the gravity columns.

The angle is the joint value the controller reports (the one the data and the compensation use), and
the terms are taken at the commanded ``q``, as the other groups' are.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np
import numpy.typing as npt

from ..exceptions import InputError
from ..model.gravity import PAYLOAD_LABELS, regressor_columns
from ..model.robot import Robot
from .parameters import GRAVITY, HARMONIC, ParameterSet, parameter_from_name

Array = npt.NDArray[np.float64]

HARMONIC_TERMS = ("s1", "c1", "s2", "c2")  # sin q, cos q, sin 2q, cos 2q
_BASE_RTOL = 1e-8  # a pivot below this fraction of the largest (unit-norm columns) is dependent (the gravity base's)
_SAMPLES = 400  # configurations of the structural sample (as the gravity base's)


def harmonic_terms(kind: str, angle: npt.ArrayLike) -> Array:
    """The function ``w(q_j)`` of a harmonic term [rad per rad]: ``sin q``, ``cos q``, ``sin 2q`` or ``cos 2q``.

    Args:
        kind: ``s1``, ``c1``, ``s2`` or ``c2``.
        angle: Joint angles [rad], any shape.
    """
    if kind not in HARMONIC_TERMS:
        raise ValueError(f"unknown harmonic term {kind!r} (known: {', '.join(HARMONIC_TERMS)})")
    order = float(kind[1])
    angle = np.asarray(angle, dtype=float)
    return np.sin(order * angle) if kind[0] == "s" else np.cos(order * angle)


def harmonic_deflection(values: Mapping[str, float], q: npt.ArrayLike) -> Array:
    """``dq`` [rad] of harmonic errors ``values`` (name such as ``h2_s2`` -> value [rad]) at ``q``, shape (M, n).

    Args:
        values: Harmonic parameter name -> value [rad].
        q: Joint values [rad], shape (M, n).

    Raises:
        InputError: naming a name that is no harmonic term or a joint beyond ``q``'s (field: the name).
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    out = np.zeros_like(q)
    for name, value in values.items():
        parameter = parameter_from_name(name)
        if parameter.group != HARMONIC:
            raise InputError(f"{name} is no harmonic term (h<j>_s1, _c1, _s2 or _c2)", field=name)
        if not 1 <= parameter.index <= q.shape[1]:
            raise InputError(
                f"{name} is for joint {parameter.index}, but the robot has {q.shape[1]} joints", field=name
            )
        out[:, parameter.index - 1] += float(value) * harmonic_terms(parameter.kind, q[:, parameter.index - 1])
    return out


def harmonic_parameters(joints: Iterable[int], terms: Sequence[str] = HARMONIC_TERMS) -> ParameterSet:
    """The harmonic parameters ``h<j>_<term>`` of ``joints`` (1-based), joint by joint."""
    return ParameterSet(tuple(parameter_from_name(f"h{j}_{t}") for j in joints for t in terms))


def harmonic_base(
    robot: Robot, joint: int, gravity_labels: Sequence[str] = (), *, seed: int = 0, n_samples: int = _SAMPLES
) -> tuple[str, ...]:
    """The harmonic terms of ``joint`` that its offset and its gravity columns ``gravity_labels`` do not hold.

    QR of the joint's deflection functions over ``n_samples`` seeded configurations (uniform within
    +-pi), columns of unit norm: the constant (the joint offset) and the gravity columns are taken
    first (pivots below ``_BASE_RTOL``, the gravity base's tolerance, of the largest are dropped);
    the harmonic terms, projected off them, are pivoted; a term whose pivot (the share of its norm
    the others do not hold) is below ``sqrt(_BASE_RTOL)`` is dependent and left out.

    Args:
        robot: The nominal robot (its kinematics give the gravity columns; no mass is needed).
        joint: 1-based revolute joint.
        gravity_labels: The gravity base columns of this joint in the model (``mx2``, ``m3``, ...);
            payload columns are left out (a term that does not change with the payload cannot hold them).
        seed: Seed of the sample (the base is reproducible).

    Returns:
        The kept terms, in the order of :data:`HARMONIC_TERMS`.
    """
    import scipy.linalg  # deferred: the package imports without scipy's linear algebra

    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, size=(n_samples, robot.nq))
    body = [label for label in gravity_labels if label not in PAYLOAD_LABELS]
    fixed = np.hstack([np.ones((n_samples, 1)), regressor_columns(robot, q, [(joint, b) for b in body], 0.0, None)])
    harmonic = np.column_stack([harmonic_terms(kind, q[:, joint - 1]) for kind in HARMONIC_TERMS])
    fixed = fixed / np.maximum(np.linalg.norm(fixed, axis=0), 1e-300)
    harmonic = harmonic / np.linalg.norm(harmonic, axis=0)
    basis, r_fixed, _ = scipy.linalg.qr(fixed, mode="economic", pivoting=True)
    diagonal = np.abs(np.diag(r_fixed))
    basis = basis[:, diagonal > _BASE_RTOL * diagonal[0]]
    rest = harmonic - basis @ (basis.T @ harmonic)  # what the offset and the gravity columns do not hold
    _, r, pivots = scipy.linalg.qr(rest, mode="economic", pivoting=True)
    kept = {int(k) for k, pivot in zip(pivots, np.abs(np.diag(r))) if pivot > np.sqrt(_BASE_RTOL)}
    return tuple(kind for k, kind in enumerate(HARMONIC_TERMS) if k in kept)


def harmonic_columns(robot: Robot, joints: Iterable[int], gravity: ParameterSet | None = None) -> ParameterSet:
    """The identifiable harmonic parameters of ``joints`` beside the joint offsets and the ``gravity`` columns.

    Args:
        robot: The nominal robot.
        joints: 1-based revolute joints.
        gravity: The gravity columns of the model (``g<j>_<label>``), or None.
    """
    names = []
    for joint in joints:
        labels = [p.kind for p in (gravity or ParameterSet(())) if p.group == GRAVITY and p.index == joint]
        names += [f"h{joint}_{kind}" for kind in harmonic_base(robot, joint, labels)]
    return ParameterSet(tuple(parameter_from_name(n) for n in names))


def independent_harmonics(robot: Robot, parameters: ParameterSet) -> ParameterSet:
    """``parameters`` without the harmonic terms their joint offsets and gravity columns already hold.

    The other parameters keep their order; for a set without harmonic terms it is ``parameters`` itself.
    """
    wanted = parameters.group(HARMONIC)
    if not len(wanted):
        return parameters
    joints = sorted({p.index for p in wanted})
    kept = set(harmonic_columns(robot, joints, parameters.group(GRAVITY)).names)
    return ParameterSet(tuple(p for p in parameters if p.group != HARMONIC or p.name in kept))


__all__ = [
    "HARMONIC_TERMS",
    "harmonic_base",
    "harmonic_columns",
    "harmonic_deflection",
    "harmonic_parameters",
    "harmonic_terms",
    "independent_harmonics",
]
