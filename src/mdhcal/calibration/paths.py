"""Paths: consecutive Cartesian targets solved continuously, their jumps and their wrist singularities.

A path is solved point after point, each from the previous point's solution,
so that the nominal inverse kinematics follows one branch
(:func:`follow_path`). Along a smooth path the calibration's correction
``q* - q_nom`` changes smoothly; a step whose correction increment departs
from its neighbours' (:func:`correction_jumps`, robust: the median absolute
deviation of those departures) is a sign of a solver that changed branch or
lost the path. A spherical wrist (:func:`wrist_joint`) is singular where
``sin q5 = 0``: :func:`wrist_distance` says how far each point is from it, and
a sign change of ``sin q5`` along the path is a wrist flip.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..model.mdh import PRISMATIC, MdhTable
from ..model.robot import MdhRobot
from ._inverse_kinematics import PoseSolution, solve

Array = npt.NDArray[np.float64]

DEFAULT_JUMP_FLOOR = 1e-5  # [rad]: 2 arcsec, 100x the joint noise of the IK tolerances, 27 um at 2.7 m
JUMP_MAD_FACTOR = 10.0  # robust z-score of a jump (in MAD-sigmas)
_MAD_TO_SIGMA = 1.4826  # median absolute deviation -> standard deviation of a normal law


def wrist_joint(table: MdhTable) -> int | None:
    """The 0-based middle joint of a spherical wrist (the last three axes meet), or None.

    For six or more joints: the last three are revolute, joint n-2 has ``a = 0``
    and joint n-1 has ``a = d = 0`` (the KR210's joints 4, 5, 6); joint n-1 is
    then singular where its sine vanishes.
    """
    links = table.links
    if len(links) < 6 or any(link.joint_type == PRISMATIC for link in links[-3:]):
        return None
    if links[-3].a == 0.0 and links[-2].a == 0.0 and links[-2].d == 0.0:
        return len(links) - 2
    return None


def wrist_distance(q: Array, joint: int) -> Array:
    """Distance of the wrist joint to its singularity, ``arcsin |sin q|`` [rad], shape (N,) from q (N, n)."""
    return np.arcsin(np.minimum(np.abs(np.sin(q[:, joint])), 1.0))


def follow_path(
    robot: MdhRobot,
    targets: Array,
    q_start: Array,
    position_tolerance: float,
    orientation_tolerance: float,
    max_iterations: int,
) -> PoseSolution:
    """Inverse kinematics along a path: each point from the previous point's solution.

    The seed of point k is the solution of point k-1 plus its step from k-2
    (a first-order predictor), so that a smooth path needs one or two
    iterations a point; a point that does not converge seeds the next one with
    the last converged solution.

    Args:
        robot: The model to solve on (the nominal one: what the controller runs).
        targets: Flange poses to reach, in path order [m], shape (N, 4, 4).
        q_start: Seed of the first point [rad], shape (n,).
        position_tolerance, orientation_tolerance: As in :func:`~._inverse_kinematics.solve` [m, rad].
        max_iterations: Steps per point at most.
    """
    n_rows = len(targets)
    q = np.zeros((n_rows, len(q_start)))
    errors = np.zeros((2, n_rows))
    converged = np.zeros(n_rows, dtype=bool)
    iterations = np.zeros(n_rows, dtype=np.int64)
    stalled = np.zeros(n_rows, dtype=bool)
    last, step = np.asarray(q_start, dtype=float), np.zeros(len(q_start))
    for k in range(n_rows):
        found = solve(
            robot,
            targets[k : k + 1],
            (last + step)[None],
            None,
            position_tolerance,
            orientation_tolerance,
            max_iterations,
        )
        q[k], converged[k], iterations[k], stalled[k] = (
            found.q[0],
            found.converged[0],
            found.iterations[0],
            found.stalled[0],
        )
        errors[:, k] = found.position_error[0], found.orientation_error[0]
        if found.converged[0]:
            step = found.q[0] - last if k else np.zeros_like(step)
            last = found.q[0]
    return PoseSolution(q, errors[0], errors[1], converged, iterations, stalled)


def correction_jumps(corrections: Array, floor: float = DEFAULT_JUMP_FLOOR) -> tuple[Array, float]:
    """How much each step's correction increment departs from its neighbours', and the bound for a jump.

    With ``c_k = q*_k - q_nom_k`` and the increment ``d_k = c_k - c_(k-1)``,
    step k departs by ``r_k = max_j |d_k - (d_(k-1) + d_(k+1)) / 2|`` (one
    neighbour at the ends). On a smooth path ``r`` is the correction's second
    difference, tiny; a jump of the correction shows as one large ``r_k``. The
    bound is ``max(floor, 10 * 1.4826 * MAD(r))``.

    Args:
        corrections: ``q* - q_nom`` along the path [rad or m], shape (N, n).
        floor: Least bound [rad]: below it a departure is solver noise.

    Returns:
        ``r`` [rad], shape (N,) (0 for the first point), and the bound [rad].
    """
    n_rows = len(corrections)
    departure = np.zeros(n_rows)
    if n_rows < 3:
        return departure, floor
    increments = np.diff(corrections, axis=0)  # d_1 .. d_(N-1), shape (N-1, n)
    padded = np.concatenate([increments[1:2], increments, increments[-2:-1]])  # mirrored ends
    neighbours = 0.5 * (padded[:-2] + padded[2:])
    departure[1:] = np.max(np.abs(increments - neighbours), axis=1)
    mad = float(np.median(np.abs(departure[1:] - np.median(departure[1:]))))
    return departure, max(floor, JUMP_MAD_FACTOR * _MAD_TO_SIGMA * mad)


__all__ = ["correction_jumps", "follow_path", "wrist_distance", "wrist_joint"]
