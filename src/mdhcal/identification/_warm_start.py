"""A large problem's start: the fit of every k-th pose, so that the passes over every pose start near the solution.

From the nominal model the damped solver needs four or five passes over the poses (a million poses: 2 s
each); from the fit of a regular subsample of :data:`SUBSAMPLE_POSES` poses it needs three (the normal equations
at the fit, one step, and the step that shows convergence), and the rank analysis at the start asked one more
(the held columns are the same as without the subsample). The solution is the same point: the passes over every
pose decide it and its convergence, by the same tests; the subsample only moves the start (and the damped
solver's damping: where the subsample's fit left it), and a subsample fit that fails or does not converge
leaves the start as it was.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import numpy.typing as npt

from ..exceptions import IdentificationError

Array = npt.NDArray[np.float64]

SUBSAMPLE_POSES = 1 << 15  # poses of the subsample fit (some 100k rows: 1/30 of a million poses' passes)
MIN_STRIDE = 4  # a problem of fewer than 4 subsamples' poses starts where it was asked to (a pass saved is small)


def stride(problem) -> int:
    """k of the subsample (every k-th pose), or 1 where the problem starts as asked: too small, or a 6-DoF probe's
    rotation rows (their own observations, not thinned here)."""
    k = len(problem.q) // SUBSAMPLE_POSES
    return k if k >= MIN_STRIDE and problem.orientation is None else 1


def thinned(problem, k: int):
    """The problem of every ``k``-th pose (its per-pose arrays sliced and made contiguous)."""
    m = len(problem.q)

    def every_kth(values):
        if values is None or np.ndim(values) == 0 or len(values) != m:
            return values
        return np.ascontiguousarray(values[::k])

    return replace(
        problem,
        q=every_kth(problem.q),
        measured=every_kth(problem.measured),
        visible=every_kth(problem.visible),
        sigma=every_kth(problem.sigma),
        pose_ids=tuple(problem.pose_ids[::k]),
        torques=every_kth(problem.torques),
        payload_kg=every_kth(problem.payload_kg),
        temperature_delta=every_kth(problem.temperature_delta),
    )


def subsample_start(problem, x: Array, solve, damping: float) -> tuple[Array, int, float]:
    """The start of ``problem``'s passes: the fit of every k-th pose from ``x``, k (1: ``x`` kept) and the damping
    to start with (the subsample fit's last: the damped solver goes on where it stopped, ``damping`` where not).

    Args:
        problem: The identification problem.
        x: The start asked for [SI], shape (P,).
        solve: :func:`.solvers.solve` (``solve(problem, start=x)``).
        damping: The damping asked for.
    """
    k = stride(problem)
    if k == 1:
        return x, 1, damping
    sub = thinned(problem, k)
    try:
        solution = solve(sub, start=x)
    except IdentificationError:  # the subsample cannot be fitted: every pose from the start asked for
        return x, 1, damping
    finally:
        sub.forget_evaluations()
    if not solution.converged or not np.all(np.isfinite(solution.values)):
        return x, 1, damping
    return solution.values, k, min(damping, solution.history[-1].damping)


__all__ = ["SUBSAMPLE_POSES", "stride", "subsample_start", "thinned"]
