"""Robust losses (iteratively reweighted least squares) and outlier flags.

An observation is one sphere seen at one pose: three residual rows that share
one weight. ``u`` is its whitened residual norm divided by a robust scale (the
median norm over the chi distribution's median, so u ~ chi(3) for clean data).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]

LOSSES = ("linear", "huber", "cauchy")
# Quantiles of chi(3), written out: scipy.stats takes longer to import than an
# identification takes (tests/test_robust.py checks them against it).
THRESHOLD = 2.7954834829151074  # sqrt(chi2.ppf(0.95, 3)): 95 % of clean 3-D residuals lie below
_CHI3_MEDIAN = 1.5381722544550522  # sqrt(chi2.ppf(0.5, 3))
FLAG_ALPHA = 0.01  # family-wise false-alarm rate of the outlier flags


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


def flag_outliers(norms: Array, visible: Array, alpha: float = FLAG_ALPHA) -> Array:
    """Poses whose residual is improbably large for the noise of the others.

    Each pose's sum of squared scaled residuals is tested against chi-square
    with 3 x (spheres seen) degrees of freedom, at a Bonferroni level
    ``alpha / poses``.

    Args:
        norms: Whitened residual norms, shape (M, S) (NaN or any value where not visible).
        visible: shape (M, S).

    Returns:
        Indices of the flagged poses.
    """
    scale = robust_scale(norms[visible])
    squared = np.where(visible, (np.nan_to_num(norms) / scale) ** 2, 0.0).sum(axis=1)
    dof = 3 * visible.sum(axis=1)
    p_values = np.array([chi2_sf(float(s), int(k)) for s, k in zip(squared, np.maximum(dof, 1))])
    return np.flatnonzero((dof > 0) & (p_values < alpha / max(len(norms), 1)))


def chi2_sf(x: float, dof: int) -> float:
    """P(X > x) for X chi-square with an integer ``dof`` >= 1 (``scipy.stats.chi2.sf``).

    The regularized upper incomplete gamma function Q(dof/2, x/2) in closed
    form, with y = x/2: ``sum_{i<m} exp(-y) y^i / i!`` for dof = 2m, and
    ``erfc(sqrt(y)) + sum_{i<m} exp(-y) y^(i+1/2) / Gamma(i+3/2)`` for
    dof = 2m + 1; each term through its logarithm, so that no power overflows.
    """
    if dof < 1:
        raise ValueError(f"dof must be >= 1, got {dof}")
    y = max(x, 0.0) / 2.0
    if y == 0.0:
        return 1.0
    half = 0.0 if dof % 2 == 0 else 0.5
    terms = sum(math.exp((i + half) * math.log(y) - y - math.lgamma(i + half + 1.0)) for i in range(dof // 2))
    return terms + (math.erfc(math.sqrt(y)) if half else 0.0)
