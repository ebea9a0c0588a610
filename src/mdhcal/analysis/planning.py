"""Measurement-pose planning: a pool of feasible poses, then the most informative subset.

:func:`candidate_pool` draws poses that the cell can measure: inside the joint
limits, away from singularities and with the flange above the floor
(:func:`mdhcal.analysis.sampling.sample_poses`), free of gross self-collision and floor
contact (links as capsules), and, with a tracker position, with the target
sphere facing the tracker and in its line of sight.

:func:`plan_poses` picks ``n`` of them to maximise an observability index of
the identifiable parameters: a greedy start, then an exchange over the pool.
Candidates are scored with the matrix determinant lemma on precomputed
Jacobian blocks, so the pool is never re-linearised.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .._arrays import read_only
from ..exceptions import IdentificationError, PoolTooSmall
from ..identification.identifiability import analyse
from ..identification.jacobian import identification_jacobian
from ..identification.parameters import BASE, TARGET, ParameterSet
from ..model.mdh import MdhTable
from ..model.robot import MdhRobot
from .sampling import sample_poses

Array = npt.NDArray[np.float64]
Progress = Callable[[int, int], None]

CRITERIA = ("d", "o1")
_DEG = np.pi / 180.0
_GREEDY_RIDGE = 1e-6  # added to the scaled information matrix while it is still rank deficient
_EXCHANGE_TOL = 1e-9  # least log-det gain of an accepted exchange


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
        "facing": cos_angle >= np.cos(acceptance_deg * _DEG),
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
    **sampling: float | None,
) -> Array:
    """Measurable candidate poses for :func:`plan_poses`.

    Poses come from :func:`mdhcal.analysis.sampling.sample_poses` (Latin hypercube
    inside the joint limits, wrist and shoulder singularities and flange height
    checked); those that fail :func:`collision_constraints` or, with a tracker,
    :func:`tracker_constraints` are rejected and more are drawn.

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
    accepted: list[Array] = []
    have, drawn, passed = 0, 0, 0
    while have < n and drawn < limit:
        rate = max(passed / drawn, 0.01) if drawn else 1.0
        size = min(int(np.ceil((n - have) / rate * 1.2)) + 8, limit - drawn, 200_000)
        q = sample_poses(table, size, rng, robot=robot, **sampling)
        segments = link_segments(robot, q)  # one FK pass for both checks
        checks = _collision_checks(robot, segments, floor_z_m)
        if tracker_position is not None:
            checks |= _tracker_checks(robot, segments, tracker_position, acceptance_deg, target_offset)
        ok = np.logical_and.reduce(list(checks.values()))
        drawn, passed = drawn + size, passed + int(ok.sum())
        accepted.append(q[ok][: n - have])
        have += len(accepted[-1])
    if have < n:
        raise PoolTooSmall(
            f"only {have} of {n} poses pass after {drawn} sampled poses ({100.0 * passed / max(drawn, 1):.2f} % "
            "accepted); move the tracker, widen acceptance_deg or raise max_candidates",
            found=have,
            wanted=n,
        )
    return np.concatenate(accepted, axis=0) if accepted else np.zeros((0, table.n_joints))


# --- information of the pool -------------------------------------------------


@dataclass(frozen=True, eq=False)
class PoolInformation:
    """The pool's scaled Jacobian blocks over the identifiable parameters.

    Attributes:
        parameters: The identifiable parameters (the columns), F of them.
        held: Names the pool cannot separate (held at nominal, not scored).
        scale: Fixed column scale: RMS over the pool poses of each column's
            3S-row block [m per SI unit], shape (F,). A scaled column then has a
            mean squared norm of 1 per pose, whatever the pool size.
        blocks: Scaled Jacobian of each candidate, read-only, shape (K, 3S, F).
    """

    parameters: ParameterSet
    held: tuple[str, ...]
    scale: Array
    blocks: Array

    def scores(self, indices: npt.ArrayLike) -> dict[str, float]:
        """``log_det``, ``o1`` and ``condition_number`` of the poses ``indices`` (see :func:`plan_poses`)."""
        indices = np.asarray(indices, dtype=int)
        rows = self.blocks[indices].reshape(-1, self.blocks.shape[2])
        singular = np.linalg.svd(rows, compute_uv=False)
        f = self.blocks.shape[2]
        if len(singular) < f or singular[-1] <= 0.0:
            return {"log_det": -np.inf, "o1": 0.0, "condition_number": np.inf}
        log_det = float(2.0 * np.sum(np.log(singular)))
        return {
            "log_det": log_det,
            "o1": _o1(log_det, f, len(indices)),
            "condition_number": float(singular[0] / singular[-1]),
        }


def _o1(log_det: float, n_parameters: int, n_poses: int) -> float:
    return float(np.exp(log_det / (2.0 * n_parameters)) / np.sqrt(n_poses))


def pool_information(
    robot: MdhRobot,
    pool: npt.ArrayLike,
    *,
    parameters: ParameterSet | None = None,
    target_offsets: npt.ArrayLike | None = None,
) -> PoolInformation:
    """Linearise the pool once: Jacobian blocks, fixed scale, identifiable set.

    The rank analysis (:func:`mdhcal.identification.identifiability.analyse`, base and target
    groups kept first, as the solver does) runs on the whole pool's
    column-scaled Jacobian; the held parameters are dropped.

    Args:
        robot: The nominal robot.
        pool: Candidate joint values [rad], shape (K, N).
        parameters: Columns; default ``ParameterSet.kinematic(robot.table)``.
            Kinematic, target and base groups are supported.
        target_offsets: Sphere centres in the flange [m], shape (S, 3); default
            ``robot.target_offset``.
    """
    parameters = ParameterSet.kinematic(robot.table) if parameters is None else parameters
    offsets = (
        robot.target_offset[None, :] if target_offsets is None else np.asarray(target_offsets, float).reshape(-1, 3)
    )
    pool = np.asarray(pool, dtype=float)
    jac = _pool_jacobian(robot, pool, parameters, offsets)  # (K, 3S, P)
    scale = np.sqrt(np.mean(np.sum(jac**2, axis=1), axis=0))
    safe = np.where(scale > 1e-12 * max(scale.max(initial=0.0), 1e-300), scale, 1.0)
    priority = tuple(int(i) for g in (BASE, TARGET) for i in parameters.group_indices(g))
    analysis = analyse(jac.reshape(-1, len(parameters)) / safe, parameters.names, priority=priority)
    base = list(analysis.base)
    return PoolInformation(
        parameters=ParameterSet(tuple(parameters.parameters[i] for i in base)),
        held=tuple(parameters.names[i] for i in analysis.held),
        scale=read_only(safe[base]),
        blocks=read_only(jac[:, :, base] / safe[base]),
    )


def _pool_jacobian(robot: MdhRobot, pool: Array, parameters: ParameterSet, offsets: Array) -> Array:
    """d(points)/dx for every candidate, shape (K, 3S, P); base columns act on the model points."""
    others = ParameterSet(tuple(p for p in parameters if p.group != BASE))
    points, jac_others = identification_jacobian(robot, pool, others, offsets)  # (K, S, 3, P')
    jac = np.zeros(points.shape + (len(parameters),))
    jac[..., [p.group != BASE for p in parameters]] = jac_others
    for k in parameters.group_indices(BASE):
        kind = parameters.parameters[k].kind
        axis = np.eye(3)["xyz".index(kind[1])]
        jac[..., k] = axis if kind[0] == "t" else np.cross(axis, points)
    return jac.reshape(len(pool), -1, len(parameters))


# --- planning ----------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PosePlan:
    """The planned measurement poses.

    Attributes:
        q: Joint values [rad], read-only, shape (n, N).
        indices: Rows of the pool, read-only, shape (n,).
        criterion: ``d`` or ``o1``.
        value: The criterion at ``q`` (``log_det`` or ``o1``).
        log_det: D index, log det of the scaled information matrix.
        o1: O1 index (Borm & Menq).
        condition_number: s_max / s_min of the scaled Jacobian of ``q``.
        history: The criterion after the greedy start, then after every
            accepted exchange (non-decreasing).
        parameters: The identifiable parameters scored (columns), F of them.
        held: Parameters the pool cannot separate, left out of the criterion.
        scale: The pool's fixed column scale [m per SI unit], shape (F,).
    """

    q: Array
    indices: npt.NDArray[np.int_]
    criterion: str
    value: float
    log_det: float
    o1: float
    condition_number: float
    history: tuple[float, ...]
    parameters: ParameterSet
    held: tuple[str, ...]
    scale: Array


def plan_poses(
    robot: MdhRobot,
    pool: npt.ArrayLike,
    n: int,
    *,
    criterion: str = "d",
    parameters: ParameterSet | None = None,
    target_offsets: npt.ArrayLike | None = None,
    progress: Progress | None = None,
    rng: np.random.Generator | None = None,
    max_passes: int = 20,
) -> PosePlan:
    """Choose ``n`` poses of ``pool`` that maximise an observability index.

    With J the (3 S n, F) Jacobian of the chosen poses over the F identifiable
    parameters, columns divided by the pool's fixed scale
    (:class:`PoolInformation`), and s_1 >= ... >= s_F its singular values:

    - ``d`` (D-optimality): log det(J^T J) = 2 sum log s_i.
    - ``o1`` (Borm & Menq 1991): O1 = (s_1 s_2 ... s_F)^(1/F) / sqrt(n)
      = exp(log det(J^T J) / (2 F)) / sqrt(n), n the number of poses.

    For a fixed n, O1 is an increasing function of log det, so both criteria
    pick the same poses; they differ in the value reported.

    The search: a greedy start adds, one pose at a time, the candidate with the
    largest log det(I + A_k M^-1 A_k^T) (matrix determinant lemma; A_k the
    candidate's 3S x F block, M the information so far plus a 1e-6 ridge that
    keeps it invertible before it has full rank). Then a Fedorov/DETMAX-style
    exchange visits each chosen pose in turn and swaps it for the pool
    candidate that raises det M the most (the rank-3S addition and removal
    scored together by two 3S x 3S determinants, see :func:`_exchange`),
    until a pass makes no swap or ``max_passes`` is reached. Each candidate's
    block is computed once; no pose is re-linearised.

    Args:
        robot: The nominal robot (with the sphere offset, unless given).
        pool: Candidate joint values [rad], shape (K, N), e.g. :func:`candidate_pool`.
        n: Number of poses to plan.
        criterion: ``d`` or ``o1``.
        parameters, target_offsets: See :func:`pool_information`.
        progress: Called as ``progress(done, total)``; greedy steps and exchange
            visits count one each, ``total = n (1 + max_passes)``; the last call
            is ``(total, total)`` even when the exchange stops early.
        rng: Shuffles the order of the exchange visits; None for pool order.
        max_passes: Most exchange passes over the chosen poses.

    Raises:
        ValueError: bad ``criterion``, or ``n`` larger than the pool or too small
            for the identifiable parameters.
        IdentificationError: when the best ``n`` poses still leave the
            information matrix singular.
    """
    if criterion not in CRITERIA:
        raise ValueError(f"unknown criterion {criterion!r}; choose one of {', '.join(CRITERIA)}")
    pool = np.asarray(pool, dtype=float)
    info = pool_information(robot, pool, parameters=parameters, target_offsets=target_offsets)
    k, rows, f = info.blocks.shape
    if not 0 < n <= k:
        raise ValueError(f"cannot plan {n} poses from a pool of {k}")
    if n * rows < f:
        raise ValueError(f"{n} poses give {n * rows} equations, fewer than the {f} identifiable parameters")
    total = n * (1 + max_passes)
    report = progress if progress is not None else (lambda done, total: None)
    chosen = _greedy(info.blocks, n, lambda done: report(done, total))
    chosen, history = _exchange(info.blocks, chosen, max_passes, rng, lambda done: report(n + done, total))
    report(total, total)
    scores = info.scores(chosen)
    to_criterion = (lambda v: v) if criterion == "d" else (lambda v: _o1(v, f, n))
    return PosePlan(
        q=read_only(pool[chosen]),
        indices=read_only(chosen, dtype=int),
        criterion=criterion,
        value=scores["log_det"] if criterion == "d" else scores["o1"],
        log_det=scores["log_det"],
        o1=scores["o1"],
        condition_number=scores["condition_number"],
        history=tuple(float(to_criterion(v)) for v in history),
        parameters=info.parameters,
        held=info.held,
        scale=info.scale,
    )


def _inverse(matrix: Array) -> Array:
    """Inverse of a symmetric positive-definite matrix by Cholesky."""
    import scipy.linalg

    factor = scipy.linalg.cho_factor(matrix)
    return scipy.linalg.cho_solve(factor, np.eye(len(matrix)))


def _quadratic(blocks: Array, inverse: Array) -> Array:
    """A_k M^-1 A_k^T for every candidate, shape (K, R, R)."""
    k, rows, f = blocks.shape
    weighted = (blocks.reshape(-1, f) @ inverse).reshape(k, rows, f)
    return weighted @ blocks.transpose(0, 2, 1)


def _log_det(matrices: Array) -> Array:
    """log det of a batch of small matrices, -inf where det <= 0, shape (...)."""
    if matrices.shape[-1] != 3:
        sign, log = np.linalg.slogdet(matrices)
        return np.where(sign > 0, log, -np.inf)
    m = matrices  # 3 x 3: closed form, several times faster than LAPACK on tiny blocks
    det = (
        m[..., 0, 0] * (m[..., 1, 1] * m[..., 2, 2] - m[..., 1, 2] * m[..., 2, 1])
        - m[..., 0, 1] * (m[..., 1, 0] * m[..., 2, 2] - m[..., 1, 2] * m[..., 2, 0])
        + m[..., 0, 2] * (m[..., 1, 0] * m[..., 2, 1] - m[..., 1, 1] * m[..., 2, 0])
    )
    with np.errstate(divide="ignore"):
        return np.log(np.maximum(det, 0.0))


def _greedy(blocks: Array, n: int, report: Callable[[int], None]) -> Array:
    """Add the best candidate n times (determinant lemma on a ridge-regularised M)."""
    k, rows, f = blocks.shape
    information = _GREEDY_RIDGE * np.eye(f)
    free = np.ones(k, dtype=bool)
    chosen = []
    for step in range(n):
        gain = _log_det(np.eye(rows) + _quadratic(blocks, _inverse(information)))
        j = int(np.argmax(np.where(free, gain, -np.inf)))
        chosen.append(j)
        free[j] = False
        information += blocks[j].T @ blocks[j]
        report(step + 1)
    return np.array(chosen, dtype=int)


def _exchange(
    blocks: Array, chosen: Array, max_passes: int, rng: np.random.Generator | None, report: Callable[[int], None]
) -> tuple[Array, list[float]]:
    """Swap chosen poses for pool candidates while det M rises; returns the poses and the log-det history.

    Replacing pose i by candidate j, with C_jj = A_j M^-1 A_j^T and X_j = A_j M^-1 A_i^T:
    det(M - A_i^T A_i + A_j^T A_j) / det M = det(I + C_jj) det(I - C_ii + X_j^T (I + C_jj)^-1 X_j)
    (add j by the determinant lemma, then remove i from the updated inverse).
    """
    k, rows, f = blocks.shape
    chosen = chosen.copy()
    information = np.einsum("nrf,nrg->fg", blocks[chosen], blocks[chosen])
    sign, log_det = np.linalg.slogdet(information)
    if sign <= 0 or np.linalg.cond(information) > 1e12:
        rank = int(np.linalg.matrix_rank(information))
        raise IdentificationError("the planned poses leave the information matrix singular", rank=rank, parameters=f)
    history = [float(log_det)]
    in_design = np.zeros(k, dtype=bool)
    in_design[chosen] = True
    flat, identity = blocks.reshape(-1, f), np.eye(rows)
    visits, stale = 0, True
    for _ in range(max_passes):
        swapped = False
        for slot in np.arange(len(chosen)) if rng is None else rng.permutation(len(chosen)):
            if stale:  # M changed: refresh M^-1 and every candidate's C_jj
                inverse = _inverse(information)
                quadratic = _quadratic(blocks, inverse)
                added = identity + quadratic
                added_inverse, log_added = np.linalg.inv(added), _log_det(added)
            i = chosen[slot]
            cross = (flat @ (inverse @ blocks[i].T)).reshape(k, rows, rows)  # X_j
            removal = identity - quadratic[i] + cross.transpose(0, 2, 1) @ (added_inverse @ cross)
            gain = np.where(in_design, -np.inf, log_added + _log_det(removal))
            j = int(np.argmax(gain))
            stale = bool(gain[j] > _EXCHANGE_TOL)
            if stale:
                information += blocks[j].T @ blocks[j] - blocks[i].T @ blocks[i]
                chosen[slot], in_design[i], in_design[j] = j, False, True
                history.append(float(np.linalg.slogdet(information)[1]))
                swapped = True
            visits += 1
            report(visits)
        if not swapped:
            break
    return chosen, history
