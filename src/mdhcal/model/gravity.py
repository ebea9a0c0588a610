"""Gravity without masses: the static joint torque regressor and its identifiable base.

The gravity torque is linear in the links' barycentric parameters::

    tau(q) = Y(q) pi,        pi_k = (m_k, m_k c_kx, m_k c_ky, m_k c_kz)

with ``Y`` Pinocchio's joint torque regressor at zero velocity and
acceleration (``computeJointTorqueRegressor``; its inertia columns vanish
there and are dropped) and ``c_k`` the centre of mass of body k in the frame
``link_k`` that joint k turns. A point payload of known mass ``m_p`` [kg] at
``com`` in the flange frame adds ``m_p (y0(q) + Yc(q) com)``: the flange
point Jacobian is ``J_v - [R com]x J_w``, so the holding torque is
``J_v^T w - J_w^T [w]x R com`` for the holding force ``w = -g`` per kg.

Column labels: ``m<k>``, ``mx<k>``, ``my<k>``, ``mz<k>`` for body k;
``pm`` (the payload at the reference centre of mass, per kg) and ``pmx``,
``pmy``, ``pmz`` (per kg and metre of centre-of-mass shift, flange frame).

Nothing here needs a mass: the regressor is kinematics only. Which
combinations of the columns a joint's deflection can show is found
numerically (:func:`gravity_base`), by QR with column pivoting over a seeded
sample of configurations, as for the geometric parameters.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .mdh import LinkInertia, MdhTable
from .robot import Robot
from .urdf import FLANGE_FRAME

Array = npt.NDArray[np.float64]

BODY_COMPONENTS = ("m", "mx", "my", "mz")  # the static part of Pinocchio's 10 dynamic parameters, in its order
PAYLOAD_LABELS = ("pm", "pmx", "pmy", "pmz")
BASE_RTOL = 1e-8  # a pivot below this fraction of the largest (unit-norm columns) is dependent
_ZERO_TORQUE = 1e-9  # [N m per kg, N m per kg m] rms: a column this small loads the joint with nothing
_SAMPLES = 400  # configurations of the structural sample
_SHOWN_RTOL = 1e-6  # coefficients smaller than this (relative) are left out of the descriptions


def body_labels(n_joints: int) -> tuple[str, ...]:
    """Labels of the static regressor columns in their order: m1, mx1, my1, mz1, m2, ..., length 4 n."""
    return tuple(f"{c}{k}" for k in range(1, n_joints + 1) for c in BODY_COMPONENTS)


def gravity_regressor(robot: Robot, q: npt.ArrayLike) -> Array:
    """Static joint torque regressor [N m per kg, N m per kg m], shape (M, n, 4 n).

    ``tau = Y pi`` with ``pi`` the bodies' (m, m c_x, m c_y, m c_z) in the order of :func:`body_labels`.

    Args:
        robot: Any serial robot (its inertias are not used).
        q: Joint values [rad], shape (M, n) or (n,).
    """
    qs = np.atleast_2d(np.asarray(q, dtype=float))
    model, data = robot.model, robot.data
    zero = np.zeros(model.nv)
    out = np.empty((len(qs), model.nv, 4 * (model.njoints - 1)))
    for k, qk in enumerate(qs):
        full = pin.computeJointTorqueRegressor(model, data, qk, zero, zero)
        out[k] = full.reshape(model.nv, -1, 10)[:, :, :4].reshape(model.nv, -1)
    return out


def payload_regressor(robot: Robot, q: npt.ArrayLike, payload_com: Sequence[float] = (0.0, 0.0, 0.0)) -> Array:
    """Holding torque of a payload per kg, and its change per metre of centre of mass, shape (M, n, 4).

    Column 0 [N m/kg] is the torque of 1 kg at ``payload_com`` [m] (flange frame); columns 1-3
    [N m/(kg m)] its derivative along the flange x, y, z axes (exact: the torque is linear in the com).
    """
    qs = np.atleast_2d(np.asarray(q, dtype=float))
    com = np.asarray(payload_com, dtype=float).reshape(3)
    weight = -np.asarray(robot.model.gravity.linear)  # [N/kg] the holding force, up
    jac = robot.frame_jacobians(qs, FLANGE_FRAME)  # (M, 6, n), LOCAL_WORLD_ALIGNED
    rotation = robot.frame_placements(qs, FLANGE_FRAME)[:, :3, :3]
    cross = np.array([[0.0, -weight[2], weight[1]], [weight[2], 0.0, -weight[0]], [-weight[1], weight[0], 0.0]])
    per_com = -np.einsum("mik,ij,mjl->mkl", jac[:, 3:, :], cross, rotation)  # (M, n, 3)
    at_origin = np.einsum("mik,i->mk", jac[:, :3, :], weight)  # (M, n)
    return np.concatenate([(at_origin + per_com @ com)[..., None], per_com], axis=2)


@dataclass(frozen=True)
class BaseColumn:
    """One identifiable gravity coefficient of a joint.

    Attributes:
        joint: 1-based joint whose deflection it drives.
        label: The regressor column it multiplies (``mx4``, ``pm``, ...).
        combination: (label, coefficient) of the lumped parameters it stands for,
            its own label first with coefficient 1: the value is ``c_j * sum(coef * pi_label)``.
    """

    joint: int
    label: str
    combination: tuple[tuple[str, float], ...]

    def description(self) -> str:
        """e.g. ``c2 * (mx4 + 0.3 m5)`` (coefficients in m where they mix masses and moments)."""
        terms = [self.combination[0][0]] + [
            f"{'-' if c < 0 else '+'} {abs(c):.6g} {lab}" for lab, c in self.combination[1:]
        ]
        return f"c{self.joint} * ({' '.join(terms)})"


def gravity_base(
    robot: Robot, joint: int, *, payload: bool = False, seed: int = 0, n_samples: int = _SAMPLES
) -> tuple[BaseColumn, ...]:
    """The identifiable combinations of ``c_j pi_k`` in joint ``joint``'s gravity deflection.

    QR with column pivoting of the joint's regressor row over ``n_samples`` seeded random
    configurations (uniform within +-pi), with unit-norm columns: zero columns (bodies before
    the joint, moments along a parallel axis) and dependent ones are folded into the pivots.

    Args:
        robot: Any serial robot.
        joint: 1-based joint.
        payload: Add the payload columns (for data whose payload varies); their rows carry a
            random payload of 0 or 1 kg.
        seed: Seed of the sample (the base is reproducible).
    """
    import scipy.linalg  # deferred: the package imports without scipy's linear algebra (tests/test_startup.py)

    n = robot.nq
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, size=(n_samples, n))
    columns = gravity_regressor(robot, q)[:, joint - 1, :]
    labels = body_labels(n)
    if payload:
        mass = rng.integers(0, 2, size=n_samples).astype(float)
        columns = np.hstack([columns, mass[:, None] * payload_regressor(robot, q)[:, joint - 1, :]])
        labels = labels + PAYLOAD_LABELS
    norms = np.linalg.norm(columns, axis=0)
    live = np.flatnonzero(norms / np.sqrt(n_samples) > _ZERO_TORQUE)
    scaled = columns[:, live] / norms[live]
    _, r, pivots = scipy.linalg.qr(scaled, mode="economic", pivoting=True)
    diagonal = np.abs(np.diag(r))
    rank = int(np.sum(diagonal > BASE_RTOL * diagonal[0])) if len(diagonal) else 0
    # scaled[:, dependent] = scaled[:, independent] @ B, so beta_b = kappa_b + sum_d B_bd kappa_d (unscaled)
    dependent_of = scipy.linalg.solve_triangular(r[:rank, :rank], r[:rank, rank:])
    independent, dependent = live[pivots[:rank]], live[pivots[rank:]]
    order = {label: k for k, label in enumerate(labels)}
    out = []
    for b, column in enumerate(independent):
        terms = [(labels[column], 1.0)]
        for d, other in enumerate(dependent):
            coefficient = dependent_of[b, d] * norms[other] / norms[column]
            if abs(dependent_of[b, d]) > _SHOWN_RTOL:
                terms.append((labels[other], float(coefficient)))
        out.append(BaseColumn(joint, labels[column], (terms[0], *sorted(terms[1:], key=lambda t: order[t[0]]))))
    return tuple(sorted(out, key=lambda c: order[c.label]))


def regressor_columns(
    robot: Robot, q: npt.ArrayLike, labels: Sequence[tuple[int, str]], payload_kg: npt.ArrayLike, payload_com
) -> Array:
    """Torque columns ``W`` [N m per unit] of (joint, label) pairs at ``q``, shape (M, L).

    Body labels give the regressor entry; payload labels are multiplied by each row's payload [kg].
    """
    qs = np.atleast_2d(np.asarray(q, dtype=float))
    out = np.zeros((len(qs), len(labels)))
    if not len(labels) or not len(qs):
        return out
    body = {label: k for k, label in enumerate(body_labels(robot.nq))}
    regressor = gravity_regressor(robot, qs) if any(lab in body for _, lab in labels) else None
    payload = None
    if any(lab in PAYLOAD_LABELS for _, lab in labels):
        mass = np.broadcast_to(np.asarray(payload_kg, dtype=float), (len(qs),))
        payload = mass[:, None, None] * payload_regressor(robot, qs, payload_com)
    for k, (joint, label) in enumerate(labels):
        if label in body:
            out[:, k] = regressor[:, joint - 1, body[label]]
        elif label in PAYLOAD_LABELS:
            out[:, k] = payload[:, joint - 1, PAYLOAD_LABELS.index(label)]
        else:
            raise ValueError(f"unknown gravity column {label!r}")
    return out


def with_mass_factors(table: MdhTable, factors: float | Sequence[float], com_shift: npt.ArrayLike = 0.0) -> MdhTable:
    """The table with each link's mass (and inertia) scaled, for simulating wrong model masses.

    Args:
        table: A table whose links carry inertias (links without one are left alone).
        factors: One factor for every link, or one per link, shape (n,).
        com_shift: Added to each centre of mass [m], shape (3,) or (n, 3).
    """
    factor = np.broadcast_to(np.asarray(factors, dtype=float), (table.n_joints,))
    shift = np.broadcast_to(np.asarray(com_shift, dtype=float), (table.n_joints, 3))
    links = []
    for link, f, s in zip(table.links, factor, shift):
        inertia = link.inertia
        if inertia is not None:
            com, tensor = tuple(float(v) for v in np.add(inertia.com, s)), tuple(float(v) * f for v in inertia.inertia)
            inertia = LinkInertia(float(inertia.mass * f), com, tensor)
        links.append(replace(link, inertia=inertia))
    return replace(table, links=tuple(links))
