"""Robust losses (iteratively reweighted least squares) and outlier flags.

An observation is one sphere seen at one pose: three residual rows that share
one weight. ``u`` is its whitened residual norm divided by a robust scale (the
median norm over the chi distribution's median, so u ~ chi(3) for clean data).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .._arrays import read_only
from .._blas import one_blas_thread
from ._deletion import cholesky_inverse, quadratics
from ._tails import chi_square_reaches, f_reaches

Array = npt.NDArray[np.float64]

LOSSES = ("linear", "huber", "cauchy")
# Quantiles of chi(3), written out: scipy.stats takes longer to import than an
# identification takes (tests/test_robust.py checks them against it).
THRESHOLD = 2.7954834829151074  # sqrt(chi2.ppf(0.95, 3)): 95 % of clean 3-D residuals lie below
_CHI3_MEDIAN = 1.5381722544550522  # sqrt(chi2.ppf(0.5, 3))
FLAG_ALPHA = 0.01  # family-wise false-alarm rate of the outlier flags: P(any clean pose flagged)
_FLAG_ROUNDS = 10  # refits without the flagged poses, at most
_BLOCK_POSES = 1 << 12  # poses whose leverage blocks are computed at once (some MB of Jacobian: the peak at 1M rows)


@dataclass(frozen=True, eq=False)
class OutlierTest:
    """What :func:`flag_outliers` found.

    Attributes:
        flagged: Indices of the flagged poses, read-only, shape (K,).
        statistic: T_i per pose (F-distributed for a clean pose), NaN where nothing was seen, shape (M,).
        level: Family-wise false-alarm rate over all poses.
        per_pose_level: The level of each pose's test, 1 - (1 - level)^(1/m).
        rounds: Refits without the flagged poses.
        noise: Per-axis residual noise of the clean poses, in stated sigmas (1 when the sigmas are right).
    """

    flagged: npt.NDArray[np.int_]
    statistic: Array
    level: float
    per_pose_level: float
    rounds: int
    noise: float


def robust_scale(norms: Array) -> float:
    """Per-axis noise estimate from 3-D residual norms (median based), >= tiny."""
    return max(float(np.median(norms)) / _CHI3_MEDIAN, 1e-12)


def observation_weights(loss: str, norms: Array) -> Array:
    """IRLS weights w(u) of the observations, shape like ``norms``.

    Args:
        loss: ``linear``, ``huber`` or ``cauchy``.
        norms: Whitened residual norms, one per observation.
    """
    if loss == "linear":
        return np.ones_like(norms)
    u = norms / robust_scale(norms)
    if loss == "huber":
        return np.minimum(1.0, THRESHOLD / np.maximum(u, 1e-300))
    if loss == "cauchy":
        return 1.0 / (1.0 + (u / THRESHOLD) ** 2)
    raise ValueError(f"unknown loss {loss!r}; choose one of {', '.join(LOSSES)}")


def flag_outliers(
    residuals: Array,
    jacobian: Array,
    visible: Array,
    prior: Array | None = None,
    alpha: float = FLAG_ALPHA,
    normal_equations: tuple[Array, Array] | None = None,
    first_round: tuple[Array, float] | None = None,
    sigma: Array | None = None,
) -> OutlierTest:
    """Poses whose residual is improbably large, at a family-wise false-alarm rate ``alpha`` over all poses.

    The test is that of a linear model around the solution (r(x + dx) = r - J dx), run on its own, whatever
    the loss of the fit, so that the flags mean the same after a least-squares and a robust fit:

    1. A clean set: at the start the poses that pass the test below with a median-based scale.
    2. Refit the clean poses (one Gauss-Newton step in the linearisation, prior included as in the fit) and
       take every pose's residual e_i (3 k_i rows, k_i the spheres seen) from that refit.
    3. Deletion statistics: for a clean pose q_i = e_i^T (I - H_ii)^-1 e_i, H_ii = J_i M^-1 J_i^T its
       leverage block (the residual the others predict, so a fitted pose is not favoured by its own
       weight); for a pose outside the clean set q_i = e_i^T (I + J_i M^-1 J_i^T)^-1 e_i.
    4. The noise from the clean poses: s^2 = RSS / (n - F), n their equations; for a clean pose without
       itself, (RSS - q_i) / (n - F - 3 k_i). Then T_i = q_i / (3 k_i s^2) ~ F(3 k_i, dof) for a clean
       pose of a linear model with Gaussian noise (externally studentised residuals).
    5. Flag where P(F > T_i) < 1 - (1 - alpha)^(1/m) (Sidak over the m poses with a sphere seen):
       with no outlier in the data, the chance that any pose is flagged is ``alpha``.
    6. The flagged poses leave the clean set; repeat from 2 until the set no longer changes.

    The stated sigmas set only the relative weights of the rows: the noise level is estimated.

    Args:
        residuals: Whitened residuals (measured - model) / sigma, shape (M, S, 3); any value where not seen.
        jacobian: Whitened d(model)/dx over the F free parameters, shape (M, S, 3, F), or a function of a
            slice of poses that returns those rows (B, S, 3, F), so that the whole need not be held.
        visible: shape (M, S).
        prior: Prior information of the free parameters in whitened units, shape (F, F); None for none.
        alpha: Family-wise false-alarm rate.
        normal_equations: ``J^T J`` (F, F) and ``J^T r`` (F,) of the whitened rows of every seen sphere, when known
            (the solver's, at the solution): the refit of a clean set of every tested pose takes them, not a pass.
        first_round: q_i (M,) and RSS of a first round of every tested pose, taken in a pass (:mod:`._deletion`).
        sigma: When given, ``residuals`` are in metres and these (M, S) whiten them a block at a time.

    Returns:
        The flagged poses, the statistics and the levels.
    """
    visible = np.asarray(visible, dtype=bool)
    residuals = _whitened_blocks(np.asarray(residuals, dtype=float), visible, sigma)  # no (M, S, 3) copy
    jacobian = _masked_blocks(jacobian, visible)
    rows = 3 * visible.sum(axis=1, dtype=np.int32)  # 3 k_i per pose: int32 halves the (M,) arrays made of it
    per_pose = 1.0 - (1.0 - alpha) ** (1.0 / max(int(np.count_nonzero(rows)), 1))
    f = jacobian(slice(0, 1)).shape[-1]
    prior = np.zeros((f, f)) if prior is None else np.asarray(prior, dtype=float)
    clean, scale = _median_screen(residuals, visible, rows, per_pose)
    with one_blas_thread():
        found = _refits(residuals, jacobian, rows, clean, prior, per_pose, normal_equations, first_round)
    clean, statistic, rounds, noise = found
    noise = scale**2 if rounds == 0 else noise  # no round: the median-based scale
    flagged = np.flatnonzero((rows > 0) & ~clean)
    statistic.setflags(write=False)  # its own (M,) array: no copy
    return OutlierTest(read_only(flagged, dtype=int), statistic, alpha, per_pose, rounds, math.sqrt(noise))


def _refits(
    residuals: Callable[[slice], Array],
    jacobian: Callable[[slice], Array],
    rows: Array,
    clean: Array,
    prior: Array,
    per_pose: float,
    known: tuple[Array, Array] | None,
    first: tuple[Array, float] | None = None,
) -> tuple[Array, Array, int, float]:
    """Steps 2-6 of :func:`flag_outliers` from the clean start: the clean set (M,) bool, T_i (M,), the rounds
    and s^2 (NaN when no round ran). ``known``: the normal equations of every tested pose, or None;
    ``first``: the first round's q_i and RSS with every tested pose clean, or None."""
    tested = rows > 0
    statistic, rounds, noise = None, 0, float("nan")  # (M,) only once a round ran: not held during the first
    enough = len(prior) + int(rows.max(initial=3))  # clean equations needed to judge the others
    while rounds < _FLAG_ROUNDS and rows[clean].sum() > enough:
        rounds += 1
        every = np.array_equal(clean, tested)
        if rounds == 1 and every and first is not None:
            statistic, passed, noise = _statistics(first[0], rows, clean, first[1], len(prior), per_pose)
        else:
            equations = known if every else None
            statistic, passed, noise = _deletion_test(residuals, jacobian, rows, clean, prior, per_pose, equations)
        settled = tested & passed
        if np.array_equal(settled, clean):
            break
        clean = settled
    return clean, np.full(len(rows), np.nan) if statistic is None else statistic, rounds, noise


def _median_screen(
    residuals: Callable[[slice], Array], visible: Array, rows: Array, per_pose: float
) -> tuple[Array, float]:
    """Step 1 of :func:`flag_outliers`: the clean start, shape (M,) bool, and its median-based scale.

    A pose is clean when its squared residual, in that scale, passes the chi-square test of
    its ``rows`` (3 k_i) degrees of freedom at the level ``per_pose``; poses with no sphere seen are not.
    """
    blocks = [slice(k, k + _BLOCK_POSES) for k in range(0, len(rows), _BLOCK_POSES)]  # few (M,) temporaries
    norms = np.empty(visible.shape)
    for block in blocks:
        whitened = residuals(block)
        norms[block] = np.sqrt(np.einsum("msk,msk->ms", whitened, whitened))  # |r| per sphere
    scale = robust_scale(norms[visible]) if visible.any() else 1.0
    del norms  # not held with the clean set below (a million poses)
    clean = rows > 0
    for block in blocks:
        whitened = residuals(block)
        squared = np.einsum("msk,msk->m", whitened, whitened) / scale**2
        seen = np.flatnonzero(clean[block])
        clean[block][seen] = chi_square_reaches(squared[seen], rows[block][seen], per_pose)  # chi-square tail
    return clean, scale


def _whitened_blocks(residuals: Array, visible: Array, sigma: Array | None) -> Callable[[slice], Array]:
    """The whitened residuals of a block of poses, shape (B, S, 3) (divided by ``sigma`` when given), 0 where
    a sphere was not seen."""

    def block(poses: slice) -> Array:
        whitened = residuals[poses] if sigma is None else residuals[poses] / sigma[poses][..., None]
        seen = visible[poses]
        return whitened if seen.all() else np.where(seen[..., None], whitened, 0.0)

    return block


def _masked_blocks(jacobian: Array | Callable[[slice], Array], visible: Array) -> Callable[[slice], Array]:
    """The Jacobian of a block of poses, shape (B, S, 3, F), with the rows of unseen spheres set to 0."""
    whole = None if callable(jacobian) else np.asarray(jacobian, dtype=float)

    def block(poses: slice) -> Array:
        jac = whole[poses] if whole is not None else np.asarray(jacobian(poses), dtype=float)
        seen = visible[poses]
        if seen.all():  # no copy of the Jacobian when every sphere was seen
            return jac
        return np.where(seen[..., None, None], np.nan_to_num(jac), 0.0)

    return block


def _deletion_test(
    residuals: Callable[[slice], Array],
    jacobian: Callable[[slice], Array],
    rows: Array,
    clean: Array,
    prior: Array,
    per_pose: float,
    known: tuple[Array, Array] | None = None,
) -> tuple[Array, Array, float]:
    """Step 2-5 of :func:`flag_outliers`: T_i and whether P(F > T_i) >= ``per_pose``, shape (M,) each, and s^2.

    The Jacobian comes a block of poses at a time (``jacobian(poses)``, shape (B, S, 3, F)): twice, or once
    when the clean set's normal equations are ``known``. Each block's products are single matrix products of
    its (3 S B, F) rows; only the leverage blocks (3 S, 3 S) are taken pose by pose.
    """
    m, f, width = len(rows), len(prior), 3 * residuals(slice(0, 1)).shape[1]
    blocks = [slice(k, k + _BLOCK_POSES) for k in range(0, m, _BLOCK_POSES)]  # bounded scratch arrays
    if known is None:
        normal, rhs = prior.copy(), np.zeros(f)
        for block in blocks:
            jac = jacobian(block).reshape(-1, f)
            chosen = np.repeat(clean[block], width)
            normal += jac[chosen].T @ jac[chosen]
            rhs += jac[chosen].T @ residuals(block).reshape(-1)[chosen]
    else:
        normal, rhs = prior + known[0], np.array(known[1], dtype=float)
    inverse = cholesky_inverse(normal)
    step = inverse @ rhs
    quadratic, rss = np.empty(m), 0.0
    for block in blocks:
        jac = jacobian(block).reshape(-1, f)  # (3 S B, F)
        refit = residuals(block).reshape(-1, width) - (jac @ step).reshape(-1, width)
        sign = np.where(clean[block], -1.0, 1.0)  # I - H for a fitted pose, I + H for a predicted
        quadratic[block] = quadratics(refit, jac, inverse, sign)
        rss += float(np.einsum("mr,mr,m->", refit, refit, clean[block].astype(float)))
    return _statistics(quadratic, rows, clean, rss, f, per_pose)


def _statistics(
    quadratic: Array, rows: Array, clean: Array, rss: float, f: int, per_pose: float
) -> tuple[Array, Array, float]:
    """Step 4-5 of :func:`flag_outliers` from the q_i (M,) (overwritten by T_i) and the RSS of the clean poses:
    T_i and whether P(F > T_i) >= ``per_pose``, shape (M,) each, and s^2."""
    m = len(quadratic)
    dof = float(rows[clean].sum() - f)
    statistic, passed = quadratic, np.empty(m, dtype=bool)  # T_i overwrites q_i: a block at a time
    for k in range(0, m, _BLOCK_POSES):
        block = slice(k, k + _BLOCK_POSES)
        statistic[block], passed[block] = _tails(quadratic[block], rows[block], clean[block], rss, dof, per_pose)
    return statistic, passed, rss / max(dof, 1.0)


def _tails(
    quadratic: Array, rows: Array, clean: Array, rss: float, dof: float, per_pose: float
) -> tuple[Array, npt.NDArray[np.bool_]]:
    """Step 4 of :func:`flag_outliers` for a block of poses: T_i and whether P(F > T_i) >= ``per_pose``,
    shape (B,) each (true where nothing was seen).

    Args:
        quadratic: q_i (B,); rows: 3 k_i (B,); clean: (B,) bool; rss, dof: of the clean poses.
    """
    own_dof = np.where(clean, dof - rows, dof)
    noise = np.where(clean, rss - quadratic, rss) / np.maximum(own_dof, 1.0)
    statistic = np.where(rows > 0, quadratic / np.maximum(rows * noise, 1e-300), np.nan)
    passed, seen = np.ones(len(rows), dtype=bool), np.flatnonzero(rows > 0)  # true where nothing was seen
    passed[seen] = f_reaches(np.nan_to_num(statistic[seen]), rows[seen], np.maximum(own_dof[seen], 1.0), per_pose)
    return statistic, passed


def outlier_level_text(level: float, n_poses: int) -> str:
    """``false-alarm rate 1 % over all 64 poses``: the chance that a set without outliers shows a flag."""
    return f"false-alarm rate {100 * level:g} % over all {n_poses} poses"
