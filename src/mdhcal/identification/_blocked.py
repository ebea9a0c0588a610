"""Passes over the poses a block at a time: the normal equations and the R factor of the whitened Jacobian.

The stacked Jacobian of N poses has 3 N S rows (S spheres) and P columns: 700 MB
at a million poses. The solvers and the rank analysis need only P x P
summaries of it, which are accumulated here over blocks of ``BLOCK_POSES``
poses, so that time is O(N P^2) and memory O(P^2) beyond the data:

- :func:`normal_equations`: ``J^T J``, ``J^T r``, ``r^T r`` (the solvers'
  steps and the covariance; the condition number of ``J^T J`` is the square of
  that of ``J``, which is fine for solving a well-posed, prior-damped system);
- :func:`triangular_factor`: the R of ``J = Q R`` by a blocked (TSQR-like)
  QR, the R of each block stacked under the R so far. ``R`` has the singular
  values, right singular vectors and column norms of ``J``, and a pivoted QR
  of ``R`` picks the same columns as one of ``J``: the rank decisions take it,
  not ``J^T J``.

A pass evaluates its blocks on up to two threads (:mod:`mdhcal._threads`) and sums them in the blocks'
order: the same numbers whatever the thread count.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .._blas import one_blas_thread
from .._threads import in_order, usable_workers
from ._linalg import tall_triangular_r, triangular_r

Array = npt.NDArray[np.float64]

BLOCK_POSES = 1 << 13  # poses per block: some MB of Jacobian
_LAST: list = [(lambda: None, None, None)]  # (weak reference to the problem, key, NormalEquations)
Visit = Callable[[slice, Array, Array], None]
"""What a pass calls with each block: its poses, whitened residual rows (K_b,) and Jacobian rows (K_b, P)."""


@dataclass(frozen=True)
class NormalEquations:
    """Whitened summaries of the residual and Jacobian at one point.

    Attributes:
        normal: ``J^T J`` [1/SI^2], shape (P, P).
        gradient: ``J^T r`` [1/SI], shape (P,).
        cost: ``r^T r`` (whitened, weighted) [-].
        squared_m: Sum of the squared weighted point residuals with the whitening undone [m^2].
        rows: Number of residual rows K (points and a 6-DoF probe's rotations).
        point_rows: Number of point rows among them.
    """

    normal: Array
    gradient: Array
    cost: float
    squared_m: float
    rows: int
    point_rows: int

    @property
    def rms(self) -> float:
        """Residual RMS per point coordinate [m] (weights kept, whitening undone)."""
        return float(np.sqrt(self.squared_m / self.point_rows)) if self.point_rows else float("nan")


def pose_blocks(n_poses: int, block: int | None = None):
    """Slices of consecutive poses, ``block`` (default :data:`BLOCK_POSES`) at a time."""
    block = block or BLOCK_POSES
    return (slice(start, start + block) for start in range(0, n_poses, block))


def normal_equations(problem, x: Array, weights: Array | None = None, visit: Visit | None = None) -> NormalEquations:
    """``J^T J``, ``J^T r`` and ``r^T r`` of ``problem.stacked(x, weights)``, accumulated over blocks of poses.

    The last result is remembered (the solver's last point is where the covariance and the residual
    ratio are taken: one pass over a million poses saved each). Weights of 1 count as no weights.

    Args:
        visit: Called with each block's poses, whitened residual rows (K_b,) and Jacobian rows (K_b, P)
            when the pass is taken (not when the result is remembered).
    """
    unit = weights is None or bool(np.all(weights == 1.0))
    key = _key(x, None if unit else weights)
    problem_ref, last_key, last = _LAST[0]
    if problem_ref() is problem and last_key == key:
        return last
    with one_blas_thread():
        equations, _ = _accumulate(problem, x, None if unit else weights, visit=visit)
    _LAST[0] = (weakref.ref(problem), key, equations)
    return equations


def triangular_factor(problem, x: Array, consistent: bool = False) -> Array:
    """The upper-triangular R (P, P) of the whitened Jacobian at ``x`` (``J = Q R``), by a blocked QR.

    The same pass gives the normal equations at ``x`` (remembered for :func:`normal_equations`, whose
    first call the solver makes there).
    """
    with one_blas_thread():
        equations, factor = _accumulate(problem, x, None, consistent, with_factor=True)
    if not consistent:
        _LAST[0] = (weakref.ref(problem), _key(x, None), equations)
    return factor


def _key(x: Array, weights: Array | None) -> tuple[bytes, bytes]:
    return np.asarray(x, dtype=float).tobytes(), b"" if weights is None else np.asarray(weights, dtype=float).tobytes()


def _accumulate(
    problem, x: Array, weights: Array | None, consistent: bool = False, with_factor: bool = False, visit=None
) -> tuple[NormalEquations, Array | None]:
    """The normal equations computed afresh, and the R factor (P, P) when asked for (else None).

    The blocks are evaluated by :func:`block_workers` threads; their sums are taken in the blocks' order,
    so that the result does not depend on the thread count.
    """
    p = len(problem.parameters)
    normal, gradient, cost, squared, rows, point_rows = np.zeros((p, p)), np.zeros(p), 0.0, 0.0, 0, 0
    factor = np.zeros((0, p))
    problem.forget_pass_residuals()  # the last pass's: this one's replace them
    residuals = np.empty(problem.measured.shape)  # kept for problem.residuals: the result's before and after
    problem.model(x, copy=False)  # the working robot at x, made once: the blocks' threads only read it

    def block(poses: slice) -> _Block:
        residuals[poses], jac = problem.evaluate_poses(x, poses, consistent)
        r, jac = problem.whitened(x, residuals[poses], jac, poses, weights, consistent, overwrite=True)
        point_sigma = np.repeat(problem.sigma[poses][problem.visible[poses]], 3)
        if visit is not None:
            visit(poses, r, jac)
        return _Block(
            jac.T @ jac,
            jac.T @ r,
            float(r @ r),
            float(np.sum((r[: len(point_sigma)] * point_sigma) ** 2)),  # the point rows: [m^2]
            len(point_sigma),
            len(r),
            tall_triangular_r(jac)[: min(p, len(jac))] if with_factor else None,  # the R of each block (TSQR)
        )

    for part in in_order(block, list(pose_blocks(len(problem.q))), block_workers(problem)):
        normal += part.normal
        gradient += part.gradient
        cost += part.cost
        squared += part.squared_m
        point_rows += part.point_rows
        rows += part.rows
        if with_factor:  # each block's R stacked under the R so far
            stacked = np.vstack([factor, part.factor])
            factor = triangular_r(stacked)[: min(p, len(stacked))]
    problem.remember_residuals(x, residuals)
    if with_factor and len(factor) < p:  # fewer rows than columns: pad to square, the missing singular values are 0
        factor = np.vstack([factor, np.zeros((p - len(factor), p))])
    return NormalEquations(normal, gradient, cost, squared, rows, point_rows), factor if with_factor else None


@dataclass(frozen=True)
class _Block:
    """One block's share of a pass (:class:`NormalEquations`' sums, and its R when asked for)."""

    normal: Array
    gradient: Array
    cost: float
    squared_m: float
    point_rows: int
    rows: int
    factor: Array | None


def block_workers(problem) -> int:
    """Threads for the blocks of a pass (:func:`mdhcal._threads.usable_workers`) where the model's kinematics
    is numpy's, and 1 where it is Pinocchio's loop (one shared ``pin.Data``) or for a 6-DoF probe's rotation rows."""
    if problem.orientation is not None or not problem.nominal.batched:
        return 1
    return usable_workers(-(-len(problem.q) // BLOCK_POSES))
