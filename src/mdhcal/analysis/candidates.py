"""Candidate poses the cell can measure: link capsules, collision and tracker checks, and the pool.

:func:`candidate_pool` draws poses inside the joint limits, away from
singularities (a bound on the flange Jacobian's smallest singular value) and with the flange above the floor
(:func:`mdhcal.analysis.sampling.sample_poses`), and keeps those free of gross
self-collision and floor contact (:func:`collision_constraints`, links as
capsules) and, with a tracker position, with the target sphere facing the
tracker and in its line of sight (:func:`tracker_constraints`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from ..exceptions import PoolTooSmall
from ..model.mdh import MdhTable
from ..model.robot import MdhRobot
from ..units import DEG
from .sampling import MIN_DEXTERITY, flange_dexterity, sample_poses

Array = npt.NDArray[np.float64]


# --- geometry: link capsules, segment distances ------------------------------


def segment_distances(start_a: Array, end_a: Array, start_b: Array, end_b: Array) -> Array:
    """Least distance between segments [a0, a1] and [b0, b1], broadcast over leading axes.

    Closest points by the clamped parametric method (Ericson, Real-Time
    Collision Detection, 5.1.9); a zero-length segment is a point.

    Args:
        start_a, end_a, start_b, end_b: End points [m], shape (..., 3).

    Returns:
        Distances [m], shape (...).
    """
    da, db, r = end_a - start_a, end_b - start_b, start_a - start_b
    a, e = np.sum(da * da, -1), np.sum(db * db, -1)
    b, c, f = np.sum(da * db, -1), np.sum(da * r, -1), np.sum(db * r, -1)
    tiny = 1e-18
    safe_a, safe_e = np.where(a > tiny, a, 1.0), np.where(e > tiny, e, 1.0)
    denom = a * e - b * b  # >= 0; 0 for parallel segments
    general = np.where(denom > 1e-12 * a * e, (b * f - c * e) / np.where(denom > 0, denom, 1.0), 0.0)
    s = np.where(e > tiny, np.clip(general, 0.0, 1.0), np.clip(-c / safe_a, 0.0, 1.0))
    t = np.where(e > tiny, (b * s + f) / safe_e, 0.0)
    t_clamped = np.clip(t, 0.0, 1.0)  # t outside [0, 1]: clamp it, then s for that t
    s = np.where(t != t_clamped, np.clip((b * t_clamped - c) / safe_a, 0.0, 1.0), s)
    s = np.where(a > tiny, s, 0.0)  # segment a is a point
    t_clamped = np.where(a > tiny, t_clamped, np.clip(f / safe_e, 0.0, 1.0))
    gap = (start_a + s[..., None] * da) - (start_b + t_clamped[..., None] * db)
    return np.linalg.norm(gap, axis=-1)


def link_segments(robot: MdhRobot, q: npt.ArrayLike) -> tuple[Array, Array, Array]:
    """The axis of every link's capsule and the flange, from Pinocchio FK.

    Link i runs from the origin of joint frame ``link_i`` (frame i-1) to that
    of ``link_(i+1)`` (frame i); the last link ends at the flange.

    Returns:
        ``(starts, ends, flange)``: segment ends [m], each shape (M, N, 3), and
        flange placements, shape (M, 4, 4).
    """
    joints = robot.joint_placements(q)
    rest = np.zeros((1, robot.nq))  # the flange is fixed in the last joint frame: read it off one FK
    flange = joints[:, -1] @ (np.linalg.inv(robot.joint_placements(rest)[0, -1]) @ robot.flange_poses(rest)[0])
    origins = np.concatenate([joints[:, :, :3, 3], flange[:, None, :3, 3]], axis=1)
    return origins[:, :-1], origins[:, 1:], flange


def _checked_pairs(robot: MdhRobot) -> list[tuple[int, int]]:
    """Link pairs (0-based) whose capsules must not touch.

    Neighbours always touch; two links further apart are checked when the
    links between them are longer than the two radii together (otherwise the
    capsules overlap by construction, e.g. upper arm and forearm across the
    short elbow link). Lengths are taken at q = 0 (fixed for revolute joints).
    """
    starts, ends, _ = link_segments(robot, np.zeros((1, robot.nq)))
    lengths = np.linalg.norm(ends[0] - starts[0], axis=1)
    radii = [link.radius for link in robot.table.links]
    n = len(lengths)
    return [(i, j) for i in range(n) for j in range(i + 2, n) if lengths[i + 1 : j].sum() > radii[i] + radii[j]]


def collision_constraints(
    robot: MdhRobot, q: npt.ArrayLike, floor_z_m: float = 0.0
) -> dict[str, npt.NDArray[np.bool_]]:
    """Which poses are free of self-collision and floor contact, links as capsules.

    Each link is a capsule around :func:`link_segments` with the table's link
    radius (``MdhLink.radius``). A coarse check: it rejects folded poses, not
    contact of the real castings.

    Args:
        robot: The robot.
        q: Joint values [rad], shape (M, N).
        floor_z_m: Height of the floor in the base frame [m].

    Returns:
        ``{"self_collision", "floor"}`` -> True where free, each shape (M,).
        ``floor`` covers the moving links 2..N (link 1 stands on the floor).
    """
    return _collision_checks(robot, link_segments(robot, q), floor_z_m)


def _collision_checks(robot: MdhRobot, segments: tuple[Array, Array, Array], floor_z_m: float) -> dict:
    starts, ends, _ = segments
    radii = np.array([link.radius for link in robot.table.links])
    free = np.ones(len(starts), dtype=bool)
    for i, j in _checked_pairs(robot):
        free &= segment_distances(starts[:, i], ends[:, i], starts[:, j], ends[:, j]) > radii[i] + radii[j]
    lowest = np.minimum(starts[:, 1:, 2], ends[:, 1:, 2]) - radii[1:]
    return {"self_collision": free, "floor": np.all(lowest >= floor_z_m, axis=1)}


def tracker_constraints(
    robot: MdhRobot,
    q: npt.ArrayLike,
    tracker_position: npt.ArrayLike,
    *,
    acceptance_deg: float = 30.0,
    target_offset: Sequence[float] | None = None,
) -> dict[str, npt.NDArray[np.bool_]]:
    """Which poses the tracker can measure.

    Facing: the sphere faces along the flange z axis (the tool axis); the angle
    between it and the direction from the sphere to the tracker must be at most
    ``acceptance_deg``. Line of sight: the beam from the tracker to the sphere
    passes no link capsule (segment distance > link radius), except the last
    link, which carries the sphere.

    Args:
        robot: The robot.
        q: Joint values [rad], shape (M, N).
        tracker_position: Tracker head in the base frame [m], shape (3,).
        acceptance_deg: Half-angle of the sphere's acceptance cone [deg].
        target_offset: Sphere centre in the flange frame [m], shape (3,);
            default ``robot.target_offset``.

    Returns:
        ``{"facing", "line_of_sight"}`` -> True where satisfied, each shape (M,).
    """
    offset = robot.target_offset if target_offset is None else target_offset
    return _tracker_checks(robot, link_segments(robot, q), tracker_position, acceptance_deg, offset)


def _tracker_checks(
    robot: MdhRobot,
    segments: tuple[Array, Array, Array],
    tracker_position: npt.ArrayLike,
    acceptance_deg: float,
    target_offset: npt.ArrayLike,
) -> dict:
    tracker = np.asarray(tracker_position, dtype=float).reshape(3)
    offset = np.asarray(target_offset, dtype=float).reshape(3)
    starts, ends, flange = segments
    sphere = flange[:, :3, 3] + flange[:, :3, :3] @ offset
    to_tracker = tracker - sphere
    cos_angle = np.sum(flange[:, :3, 2] * to_tracker, axis=1) / np.linalg.norm(to_tracker, axis=1)
    radii = np.array([link.radius for link in robot.table.links[:-1]])
    beam_start = np.broadcast_to(tracker, sphere.shape)[:, None, :]
    gap = segment_distances(beam_start, sphere[:, None, :], starts[:, :-1], ends[:, :-1])  # (M, N-1)
    return {
        "facing": cos_angle >= np.cos(acceptance_deg * DEG),
        "line_of_sight": np.all(gap > radii, axis=1),
    }


def candidate_pool(
    table: MdhTable,
    n: int,
    rng: np.random.Generator,
    *,
    tracker_position: npt.ArrayLike | None = None,
    acceptance_deg: float = 30.0,
    target_offset: Sequence[float] = (0.0, 0.0, 0.0),
    floor_z_m: float = 0.0,
    robot: MdhRobot | None = None,
    max_candidates: int | None = None,
    min_dexterity: float | None = MIN_DEXTERITY,
    **sampling: float | None,
) -> Array:
    """Measurable candidate poses for :func:`mdhcal.analysis.planning.plan_poses`.

    Poses come from :func:`mdhcal.analysis.sampling.sample_poses` (Latin hypercube
    inside the joint limits, wrist and shoulder singularities and flange height
    checked); those that fail :func:`collision_constraints`, come nearer a
    singularity than ``min_dexterity`` (:func:`mdhcal.analysis.sampling.flange_dexterity`, which
    also sees the stretched elbow) or, with a tracker, fail :func:`tracker_constraints` are rejected
    and more are drawn.

    Args:
        table: The nominal table (limits and geometry).
        n: Number of poses.
        rng: Random generator (the only source of randomness).
        tracker_position: Tracker head in the base frame [m], shape (3,); None
            for no facing or line-of-sight check.
        acceptance_deg: Half-angle of the sphere's acceptance cone [deg].
        target_offset: Sphere centre in the flange frame [m], shape (3,).
        floor_z_m: Floor height in the base frame [m].
        robot: ``MdhRobot.from_table(table, target_offset)``, if already built.
        max_candidates: Give up after this many poses from ``sample_poses``
            (default 200 n + 10000).
        min_dexterity: Least smallest singular value of the dimensionless flange Jacobian; None for no bound.
        **sampling: ``min_q5_deg``, ``min_flange_height_m``, ``min_wrist_radius_m``,
            ``wrist_range_deg`` of :func:`mdhcal.analysis.sampling.sample_poses`.

    Returns:
        Joint values [rad], shape (n, N), in the order drawn.

    Raises:
        ValueError: when fewer than ``n`` poses pass within ``max_candidates``.
    """
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}")
    robot = MdhRobot.from_table(table, target_offset) if robot is None else robot
    limit = 200 * n + 10000 if max_candidates is None else max_candidates
    accepted, drawn, passed = np.zeros((0, table.n_joints)), 0, 0
    while len(accepted) < n and drawn < limit:
        size = _batch_size(n - len(accepted), drawn, passed, limit - drawn)
        q = sample_poses(table, size, rng, robot=robot, **sampling)
        ok = _measurable(robot, q, floor_z_m, tracker_position, acceptance_deg, target_offset, min_dexterity)
        drawn, passed = drawn + size, passed + int(ok.sum())
        accepted = np.concatenate([accepted, q[ok][: n - len(accepted)]], axis=0)
    if len(accepted) < n:
        raise _too_few(len(accepted), n, drawn, passed)
    return accepted


def _too_few(found: int, wanted: int, drawn: int, passed: int) -> PoolTooSmall:
    """The error for a pool that stayed short: how many passed of how many drawn."""
    return PoolTooSmall(
        f"only {found} of {wanted} poses pass after {drawn} sampled poses "
        f"({100.0 * passed / max(drawn, 1):.2f} % accepted); move the tracker, widen acceptance_deg or raise "
        "max_candidates",
        found=found,
        wanted=wanted,
    )


def _batch_size(missing: int, drawn: int, passed: int, room: int) -> int:
    """Poses to draw next: the ``missing`` ones at the pass rate so far, with a margin, at most ``room``."""
    rate = max(passed / drawn, 0.01) if drawn else 1.0
    return min(int(np.ceil(missing / rate * 1.2)) + 8, room, 200_000)


def _measurable(
    robot: MdhRobot,
    q: Array,
    floor_z_m: float,
    tracker_position: npt.ArrayLike | None,
    acceptance_deg: float,
    target_offset: Sequence[float],
    min_dexterity: float | None = None,
) -> npt.NDArray[np.bool_]:
    """True where a pose passes the collision checks, with a tracker the tracker checks, and keeps
    ``min_dexterity`` (None: no bound) away from a singularity; shape (M,)."""
    segments = link_segments(robot, q)  # one FK pass for both checks
    checks = _collision_checks(robot, segments, floor_z_m)
    if tracker_position is not None:
        checks |= _tracker_checks(robot, segments, tracker_position, acceptance_deg, target_offset)
    ok = np.logical_and.reduce(list(checks.values()))
    if min_dexterity is not None and ok.any():
        ok[ok] = flange_dexterity(robot, q[ok]) >= min_dexterity
    return ok
