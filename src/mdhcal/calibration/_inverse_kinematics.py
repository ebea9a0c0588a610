"""Damped least-squares inverse kinematics of the flange pose, batched over targets.

:func:`solve` finds, for every target pose ``T_d``, the joint values ``q``
with ``T(q + dq(q)) = T_d`` (``dq`` an optional joint deflection) by
Levenberg-Marquardt: the robot gives every target's flange pose and
LOCAL_WORLD_ALIGNED frame Jacobian (batched), numpy solves the n x n damped normal
equations of all targets at once.

The error is written in base axes, ``e = [p - p_d, log(R R_d^T)]``: its first
half is the flange position error [m], the norm of its second half the
rotation angle [rad]. Its Jacobian is the frame Jacobian with the inverse left
Jacobian of SO(3) on the rotation rows (exact, not the small-angle identity).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..exceptions import CompensationError
from ..model.robot import MdhRobot
from ..model.rotations import rotation_vectors
from ..model.urdf import FLANGE_FRAME

Array = npt.NDArray[np.float64]
Deflection = Callable[[Array], Array]
"""Joint deflection model: commands [rad], shape (M, n) -> deflections [rad], shape (M, n)."""

MIN_DAMPING = 1e-10  # [m^2 ~ rad^2], keeps the normal equations regular at a singularity
# [m^2 ~ rad^2]: above it a step is below 1e-9 |e| rad (J^T J is a few m^2 at most), so a row
# whose rejected steps have pushed its damping this far has stalled and stops (no overflow).
MAX_DAMPING = 1e10


@dataclass(frozen=True, eq=False)
class PoseSolution:
    """What :func:`solve` found, one row per target.

    Attributes:
        q: Joint values [rad], shape (N, n); the last iterate where not converged.
        position_error: Flange position error, norm [m], shape (N,).
        orientation_error: Angle of the flange rotation error [rad], shape (N,).
        converged: Both errors within their tolerances, shape (N,).
        iterations: Steps taken (0 when the start already fits), shape (N,).
        stalled: Not converged and stopped because no step lowered the error, shape (N,).
    """

    q: Array
    position_error: Array
    orientation_error: Array
    converged: npt.NDArray[np.bool_]
    iterations: npt.NDArray[np.int64]
    stalled: npt.NDArray[np.bool_]


def solve(
    robot: MdhRobot,
    targets: Array,
    q_start: Array,
    deflection: Deflection | None,
    position_tolerance: float,
    orientation_tolerance: float,
    max_iterations: int,
) -> PoseSolution:
    """Levenberg-Marquardt over all targets; only unconverged rows are evaluated.

    A step is kept when it lowers the row's error norm (then that row's damping
    scale drops, to at least 1); otherwise it is rejected and the scale grows 10x.
    A row whose damping passes ``MAX_DAMPING`` has stalled (a local minimum,
    an unreachable target): it stops with its last iterate, so the damping stays
    finite and only finite steps reach the solver and the kinematics.

    Args:
        robot: The model to solve on.
        targets: Flange poses to reach [m], shape (N, 4, 4).
        q_start: Starting joint values [rad], shape (N, n).
        deflection: Optional joint deflection (see :data:`Deflection`).
        position_tolerance: Flange position error to reach [m].
        orientation_tolerance: Flange rotation error to reach [rad].
        max_iterations: Steps per target at most.
    """
    q = q_start.copy()
    error, jac = error_and_jacobian(robot, q, targets, deflection)
    iterations = np.zeros(len(q), dtype=np.int64)
    scale = np.ones(len(q))
    stalled = np.zeros(len(q), dtype=bool)

    def unconverged(e: Array) -> npt.NDArray[np.bool_]:
        return (np.linalg.norm(e[:, :3], axis=1) > position_tolerance) | (
            np.linalg.norm(e[:, 3:], axis=1) > orientation_tolerance
        )

    active = unconverged(error)
    for _ in range(max_iterations):
        rows = np.flatnonzero(active)
        if rows.size == 0:
            break
        q_trial = q[rows] + damped_step(jac[rows], error[rows], scale[rows])
        better = np.zeros(rows.size, dtype=bool)
        finite = np.flatnonzero(np.all(np.isfinite(q_trial), axis=1))  # a non-finite step is rejected
        e_trial, j_trial = error_and_jacobian(robot, q_trial[finite], targets[rows[finite]], deflection)
        better[finite] = np.linalg.norm(e_trial, axis=1) < np.linalg.norm(error[rows[finite]], axis=1)
        kept, kept_trial = rows[better], better[finite]
        q[kept], error[kept], jac[kept] = q_trial[better], e_trial[kept_trial], j_trial[kept_trial]
        scale[kept] = np.maximum(scale[kept] / 10.0, 1.0)
        scale[rows[~better]] *= 10.0
        iterations[rows] += 1
        stalled[rows] = damping(error[rows], scale[rows]) > MAX_DAMPING
        active[rows] = unconverged(error[rows]) & ~stalled[rows]
    position_error = np.linalg.norm(error[:, :3], axis=1)
    orientation_error = np.linalg.norm(error[:, 3:], axis=1)
    converged = (position_error <= position_tolerance) & (orientation_error <= orientation_tolerance)
    return PoseSolution(q, position_error, orientation_error, converged, iterations, stalled & unconverged(error))


SEED_TOLERANCE = 1e-9  # [rad, m]: a row whose seed moved less than this keeps its solution (LM reaches the same point)
MAX_SOLVES_PER_ROW = 3  # batched solves per chained row of a window at most; then the rest of it row by row
WINDOW = (1, 16, 4096)  # rows of a window of chained rows: least, first, most (doubled while rows settle fast)


def solve_chained(
    robot: MdhRobot,
    targets: Array,
    guess: Array,
    home: Array,
    position_tolerance: float,
    orientation_tolerance: float,
    max_iterations: int,
) -> tuple[PoseSolution, Array]:
    """:func:`solve` with each row seeded by its guess, else by the solution of the last converged row before it,
    else by ``home``: the rows in order, as a controller would solve them, but in batches.

    The guessed rows are one batch. The others go by windows of consecutive rows (:func:`_settle`): a
    window's rows start from the last converged solution before it, then are solved again from their
    predecessors' new solutions until no seed moves. A window that settles in a few rounds (rows near
    each other) makes the next one twice as long; one that needs more, a quarter as long, down to one
    row (rows whose branches wander, solved as one row at a time would).

    Args:
        robot, targets, position_tolerance, orientation_tolerance, max_iterations: As :func:`solve`'s.
        guess: Seed of each row [rad, m], shape (N, n); a NaN row for none. home: Seed without one, (n,).

    Returns:
        The solution and each row's seed (its guess, else the one it was solved from), shape (N, n).
    """
    chained = ~np.all(np.isfinite(guess), axis=1)
    m, n = guess.shape
    found = {
        "q": np.zeros((m, n)),
        "position_error": np.full(m, np.inf),
        "orientation_error": np.full(m, np.inf),
        "converged": np.zeros(m, dtype=bool),
        "iterations": np.zeros(m, dtype=np.int64),
        "stalled": np.zeros(m, dtype=bool),
    }
    seeds = np.where(chained[:, None], np.nan, guess)
    settings = (position_tolerance, orientation_tolerance, max_iterations)

    def batch(rows: npt.NDArray[np.intp]) -> None:
        solution = solve(robot, targets[rows], seeds[rows], None, *settings)
        for name, values in found.items():
            values[rows] = getattr(solution, name)

    if not chained.all():
        batch(np.flatnonzero(~chained))
    start, size, previous = 0, WINDOW[1], np.asarray(home, dtype=float)
    while start < m:
        rows = slice(start, min(start + size, m))
        rounds = _settle(rows, chained[rows], seeds, found, previous, batch)
        size = min(2 * size, WINDOW[2]) if rounds <= 3 else max(size // 4, WINDOW[0])
        converged = np.flatnonzero(found["converged"][rows])
        previous = found["q"][start + converged[-1]] if converged.size else previous
        start = rows.stop
    return PoseSolution(**found), seeds


def _settle(rows: slice, chained, seeds: Array, found: dict, previous: Array, batch) -> int:
    """Solve the chained rows of the window ``rows`` until their seeds stop moving; the rounds it took.

    ``previous`` is the last converged solution before the window. Each round seeds every chained row
    with the last converged solution before it as the rows stand, and solves again, in one batch, those
    whose seed moved by more than :data:`SEED_TOLERANCE` (LM from a seed that close reaches the same
    point): the rows before the first moved seed are then as one row at a time gives them, so a round
    settles a row at least. Past :data:`MAX_SOLVES_PER_ROW` solves per row the rest goes row by row.
    """
    own = np.flatnonzero(chained)
    solved_from, budget, rounds = np.full((len(chained), seeds.shape[1]), np.nan), MAX_SOLVES_PER_ROW * len(own), 0
    while True:
        seeds[rows][own] = _previous_solutions(found["q"][rows], found["converged"][rows], previous)[own]
        moved = own[~(np.abs(seeds[rows][own] - solved_from[own]).max(axis=1) <= SEED_TOLERANCE)]  # NaN: not solved
        if not moved.size or moved.size > budget:
            break
        budget, rounds = budget - moved.size, rounds + 1
        batch(rows.start + moved)
        solved_from[moved] = seeds[rows][moved]
    if moved.size:  # the window did not settle: the rest one row at a time, as it is defined
        last = _previous_solutions(found["q"][rows], found["converged"][rows], previous)[moved[0]]
        for k in range(rows.start + int(moved[0]), rows.stop):
            if chained[k - rows.start]:
                seeds[k] = last
                batch(np.array([k]))
            last = found["q"][k] if found["converged"][k] else last
        rounds += len(own)
    return rounds


def _previous_solutions(q: Array, converged: npt.NDArray[np.bool_], before_first: Array) -> Array:
    """Each row's chained seed: the solution of the last converged row before it, else ``before_first``, (N, n)."""
    last = np.maximum.accumulate(np.where(converged, np.arange(len(q)), -1))  # the last converged row up to each
    before = np.r_[-1, last[:-1]]
    return np.where(before[:, None] >= 0, q[np.maximum(before, 0)], before_first)


def damped_step(jac: Array, error: Array, scale: Array) -> Array:
    """Batched LM step ``-(J^T J + lambda I)^-1 J^T e``, ``lambda = scale (|e|^2 + min)``.

    The damping vanishes with the error, so convergence stays quadratic
    (Sugihara's choice), and stays finite at a singular Jacobian.

    Args:
        jac: Error Jacobians, shape (M, 6, n). error: shape (M, 6). scale: shape (M,).

    Returns:
        Joint steps [rad], shape (M, n).
    """
    lam = damping(error, scale)
    jac_t = jac.transpose(0, 2, 1)
    normal = jac_t @ jac + lam[:, None, None] * np.eye(jac.shape[2])
    return -np.linalg.solve(normal, jac_t @ error[:, :, None])[:, :, 0]


def damping(error: Array, scale: Array) -> Array:
    """LM damping ``scale (|e|^2 + min)`` [m^2 ~ rad^2], shape (M,) from errors (M, 6) and scales (M,)."""
    return scale * (np.einsum("ki,ki->k", error, error) + MIN_DAMPING)


def error_and_jacobian(robot: MdhRobot, q: Array, targets: Array, deflection: Deflection | None) -> tuple[Array, Array]:
    """Pose error of the (deflected) arm at commands ``q`` and its Jacobian in q.

    Returns:
        ``[p - p_d, log(R R_d^T)]`` [m, rad], shape (M, 6); d(error)/dq, shape (M, 6, n),
        with the deflection's own Jacobian neglected.
    """
    q_arm = q if deflection is None else q + _deflections(deflection, q)
    poses, jac = robot.frame_placements_and_jacobians(q_arm, FLANGE_FRAME)
    error = pose_error(poses, targets)
    jac[:, 3:, :] = inverse_left_jacobian_so3(error[:, 3:]) @ jac[:, 3:, :]
    return error, jac


def pose_error(poses: Array, targets: Array) -> Array:
    """``[p - p_d, log(R R_d^T)]`` in base axes [m, rad], shape (M, 6), from (M, 4, 4) each."""
    rotation = rotation_vectors(poses[:, :3, :3] @ targets[:, :3, :3].transpose(0, 2, 1))
    return np.column_stack([poses[:, :3, 3] - targets[:, :3, 3], rotation])


def inverse_left_jacobian_so3(phi: Array) -> Array:
    """``d log(exp(w) R) / dw`` at ``log R = phi``, shape (M, 3, 3) from (M, 3) [rad].

    ``J_l^-1(phi) = I - K/2 + (1/t^2 - (1 + cos t) / (2 t sin t)) K^2`` with
    ``K = [phi]x``, ``t = |phi|``; the factor's series is used below t = 1e-4.
    """
    t = np.linalg.norm(phi, axis=1)
    small = t < 1e-4
    t_safe = np.where(small, 1.0, t)
    exact = 1.0 / t_safe**2 - (1.0 + np.cos(t_safe)) / np.maximum(2.0 * t_safe * np.sin(t_safe), 1e-300)
    factor = np.where(small, 1.0 / 12.0 + t**2 / 720.0, exact)
    skew = np.zeros((len(phi), 3, 3))
    skew[:, 0, 1], skew[:, 0, 2], skew[:, 1, 2] = -phi[:, 2], phi[:, 1], -phi[:, 0]
    skew -= skew.transpose(0, 2, 1)
    return np.eye(3) - 0.5 * skew + factor[:, None, None] * (skew @ skew)


def _deflections(deflection: Deflection, q: Array) -> Array:
    """Call the deflection model and check what it returns, shape (M, n) [rad]."""
    dq = np.asarray(deflection(q.copy()), dtype=float)
    if dq.shape != q.shape:
        raise CompensationError(f"deflection returned shape {dq.shape} for joint values of shape {q.shape}")
    if not np.all(np.isfinite(dq)):
        raise CompensationError("deflection returned non-finite values")
    return dq
