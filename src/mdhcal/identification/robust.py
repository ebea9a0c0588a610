"""Robust losses (iteratively reweighted least squares) and outlier flags.

An observation is one sphere seen at one pose: three residual rows that share
one weight. ``u`` is its whitened residual norm divided by a robust scale (the
median norm over the chi distribution's median, so u ~ chi(3) for clean data).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy import stats

Array = npt.NDArray[np.float64]

LOSSES = ("linear", "huber", "cauchy")
THRESHOLD = float(np.sqrt(stats.chi2.ppf(0.95, 3)))  # 2.80: 95 % of clean 3-D residuals lie below
_CHI3_MEDIAN = float(np.sqrt(stats.chi2.ppf(0.5, 3)))  # 1.538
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
    p_values = stats.chi2.sf(squared, np.maximum(dof, 1))
    return np.flatnonzero((dof > 0) & (p_values < alpha / max(len(norms), 1)))
