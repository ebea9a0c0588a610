"""Joint configurations to measure or to judge: well spread, inside the limits, away from singularities.

Both the candidate pool of pose planning (:mod:`.candidates`) and the simulated experiment
(:mod:`mdhcal.simulation`) draw their poses here.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ..model.mdh import MdhTable
from ..model.robot import MdhRobot
from ..units import DEG

if TYPE_CHECKING:
    from scipy.stats import qmc

Array = npt.NDArray[np.float64]

_BLOCK_ROWS = 1 << 13  # candidates whose placements are computed at once
# Least flange dexterity of a planned pose (:func:`flange_dexterity`). On the shipped arm with the paper's
# Table 5 errors, every pose of 10 000 candidates that compensation could not solve (no convergence, or a
# correction beyond 5 deg) had a dexterity below 0.02; 0.03 rejects 11 % of the candidates.
MIN_DEXTERITY = 0.03


def _latin_hypercube(dimension: int, rng: np.random.Generator) -> qmc.LatinHypercube:
    from scipy.stats import qmc  # scipy.stats takes ~0.5 s to import: only when poses are drawn

    try:
        return qmc.LatinHypercube(d=dimension, rng=rng)
    except TypeError:  # scipy < 1.15 calls it seed
        return qmc.LatinHypercube(d=dimension, seed=rng)


def _sampling_limits(table: MdhTable, wrist_range_deg: float | None) -> tuple[Array, Array]:
    """The joint ranges to draw from [rad, m], shape (N,) each: a continuous joint's is [-pi, pi]."""
    continuous = np.array([link.is_continuous for link in table.links])
    lower = np.where(continuous, -np.pi, table.lower_limits)
    upper = np.where(continuous, np.pi, table.upper_limits)
    if wrist_range_deg is not None and table.n_joints >= 4:  # fewer: pose_constraints says why not
        for j in (table.n_joints - 3, table.n_joints - 1):  # joints 4 and 6 of a 6R arm
            lower[j] = max(lower[j], -wrist_range_deg * DEG)
            upper[j] = min(upper[j], wrist_range_deg * DEG)
    if np.any(lower >= upper):
        raise ValueError(f"empty joint range with wrist_range_deg={wrist_range_deg}")
    return lower, upper


def pose_constraints(
    robot: MdhRobot,
    q: npt.ArrayLike,
    *,
    min_q5_deg: float = 5.0,
    min_flange_height_m: float = 0.3,
    min_wrist_radius_m: float = 0.4,
) -> dict[str, npt.NDArray[np.bool_]]:
    """Which poses satisfy each constraint of :func:`sample_poses`.

    The wrist is the last three joints (4, 5, 6 of a 6R arm); its centre is the
    origin of frame N-2, where the axes of joints 5 and 6 meet that of joint 4.

    Args:
        robot: The robot (its table gives the geometry).
        q: Joint values [rad], shape (M, N).
        min_q5_deg: Least angle between the axes of joints 4 and 6 [deg]; it is
            |q5| for the shipped arm. 0 is the wrist singularity.
        min_flange_height_m: Least z of the flange origin in the base [m].
        min_wrist_radius_m: Least distance of the wrist centre from the axis of
            joint 1 [m] (the shoulder singularity).

    Returns:
        ``{"flange_height", "wrist", "shoulder"}`` -> True where satisfied, each shape (M,).
    """
    n = robot.nq
    if n < 4:
        raise ValueError(f"pose constraints need an arm with a 3-joint wrist, got {n} joints")
    frames = robot.joint_placements(q)  # frame j-1 turned by q_j, for each joint j
    flange = robot.flange_poses(q)
    axis_4, axis_6 = frames[:, n - 3, :3, 2], frames[:, n - 1, :3, 2]
    cos_wrist = np.clip(np.abs(np.sum(axis_4 * axis_6, axis=1)), 0.0, 1.0)
    wrist = frames[:, n - 2, :3, 3]
    axis_1, origin_1 = frames[:, 0, :3, 2], frames[:, 0, :3, 3]
    lever = wrist - origin_1
    radial = lever - np.sum(lever * axis_1, axis=1)[:, None] * axis_1
    return {
        "flange_height": flange[:, 2, 3] >= min_flange_height_m,
        "wrist": np.arccos(cos_wrist) >= min_q5_deg * DEG,
        "shoulder": np.linalg.norm(radial, axis=1) >= min_wrist_radius_m,
    }


def characteristic_length(table: MdhTable) -> float:
    """The arm's reach [m]: sum over the links of sqrt(a^2 + d^2), without the base column d_1, plus the tool.

    2.96 m for the shipped arm. It is the length that makes a flange Jacobian dimensionless in
    :func:`flange_dexterity`.
    """
    links = table.links
    lengths = [abs(links[0].a)] + [float(np.hypot(link.a, link.d)) for link in links[1:]]
    reach = float(sum(lengths) + np.linalg.norm(table.transform_flange_to_frame_n[:3, 3]))
    if not reach > 0.0:
        raise ValueError(f"the arm {table.name!r} has no length to scale its flange Jacobian by")
    return reach


def flange_dexterity(robot: MdhRobot, q: npt.ArrayLike, length_m: float | None = None) -> Array:
    """Smallest singular value of the dimensionless flange Jacobian at each pose, shape (M,).

    The 6 x n Jacobian of the flange (linear velocity over angular velocity, base axes) has its
    linear rows divided by the reach L (:func:`characteristic_length`) and its prismatic columns
    multiplied by L: a joint turning by 1 rad (or sliding by L) that moves the flange by L or turns it
    by 1 rad counts 1. Near 0 at a singularity (stretched elbow, aligned wrist axes, wrist centre on
    the axis of joint 1); about 0.12 in the middle of the shipped arm's workspace.

    Args:
        robot: The robot.
        q: Joint values [rad, m], shape (M, N).
        length_m: L [m]; default :func:`characteristic_length`.
    """
    from ..model.urdf import FLANGE_FRAME

    length = characteristic_length(robot.table) if length_m is None else length_m
    prismatic = np.array([link.is_prismatic for link in robot.table.links])
    jac = robot.frame_jacobians(np.atleast_2d(np.asarray(q, dtype=float)), FLANGE_FRAME)
    jac[:, :3] /= length
    jac[:, :, prismatic] *= length
    return np.linalg.svd(jac, compute_uv=False)[:, -1]


def sample_poses(
    table: MdhTable,
    n: int,
    rng: np.random.Generator,
    *,
    min_q5_deg: float = 5.0,
    min_flange_height_m: float = 0.3,
    min_wrist_radius_m: float = 0.4,
    wrist_range_deg: float | None = 180.0,
    robot: MdhRobot | None = None,
    max_candidates: int | None = None,
) -> Array:
    """Well-spread joint configurations inside the limits, away from singularities.

    Candidates come from a Latin hypercube over the joint ranges (seeded by
    ``rng``); those that violate a constraint of :func:`pose_constraints` are
    rejected, and further hypercubes fill the gap. Candidates are kept in the
    order drawn.

    Args:
        table: The model whose limits and geometry are used.
        n: Number of poses.
        rng: Random generator (the only source of randomness).
        min_q5_deg, min_flange_height_m, min_wrist_radius_m: See :func:`pose_constraints`.
        wrist_range_deg: Keep joints 4 and 6 within +- this [deg]; None for
            their full limits.
        robot: ``MdhRobot.from_table(table)``, if already built.
        max_candidates: Give up after this many candidates (default 100 n + 1000).

    Returns:
        Joint values [rad], shape (n, N).

    Raises:
        ValueError: when fewer than ``n`` candidates pass within ``max_candidates``.
    """
    from scipy.stats import qmc

    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}")
    robot = MdhRobot.from_table(table) if robot is None else robot
    lower, upper = _sampling_limits(table, wrist_range_deg)
    limit = 100 * n + 1000 if max_candidates is None else max_candidates
    accepted: list[Array] = []
    have, drawn, passed = 0, 0, 0
    while have < n and drawn < limit:
        rate = max(passed / drawn, 0.05) if drawn else 1.0
        size = min(int(np.ceil((n - have) / rate * 1.1)) + 1, limit - drawn)
        unit = _latin_hypercube(table.n_joints, rng).random(size)
        candidates = qmc.scale(unit, lower, upper)
        ok = _satisfies_constraints(robot, candidates, min_q5_deg, min_flange_height_m, min_wrist_radius_m)
        drawn, passed = drawn + size, passed + int(ok.sum())
        accepted.append(candidates[ok][: n - have])
        have += len(accepted[-1])
    if have < n:
        raise ValueError(
            f"only {have} of {n} poses pass the constraints after {drawn} candidates "
            f"({100.0 * passed / max(drawn, 1):.1f} % accepted); relax the constraints or raise max_candidates"
        )
    return np.concatenate(accepted, axis=0) if accepted else np.zeros((0, table.n_joints))


def _satisfies_constraints(
    robot: MdhRobot, q: Array, min_q5_deg: float, min_flange_height_m: float, min_wrist_radius_m: float
) -> npt.NDArray[np.bool_]:
    """True where a pose satisfies every constraint of :func:`pose_constraints`, shape (M,).

    Checked a block of poses at a time: the (M, N, 4, 4) placements of a million candidates would take 800 MB.
    """
    ok = np.zeros(len(q), dtype=bool)
    for start in range(0, len(q), _BLOCK_ROWS):
        checks = pose_constraints(
            robot,
            q[start : start + _BLOCK_ROWS],
            min_q5_deg=min_q5_deg,
            min_flange_height_m=min_flange_height_m,
            min_wrist_radius_m=min_wrist_radius_m,
        )
        ok[start : start + _BLOCK_ROWS] = np.logical_and.reduce(list(checks.values()))
    return ok


__all__ = ["MIN_DEXTERITY", "characteristic_length", "flange_dexterity", "pose_constraints", "sample_poses"]
