"""Whether a tail probability reaches a level, with scipy.special only where a bound cannot tell.

The outlier test (:mod:`.robust`) needs of each pose only whether its chi-square or F tail is at
least the per-pose level. Importing ``scipy.special`` takes about 0.2 s, a quarter of a 50-pose
``identify``, and a clean pose's tail is far above the level. So a rigorous lower bound decides
first, and the exact tail (``gammaincc``, ``fdtrc``) decides only the poses the bound leaves open:
the answers are those of the exact tails, and on clean data scipy is not imported at all.

The bounds, for a shape ``a >= 1`` (3 k_i >= 3 rows give a >= 3/2), where ``t^(a-1)`` does not
decrease:

- Gamma: Q(a, y) = int_y^inf t^(a-1) e^-t dt / Gamma(a) >= Q(a, m) >= m^(a-1) e^-m / Gamma(a),
  m = max(y, a - 1) (the tail falls with y; the last factor peaks at a - 1).
- Beta: P(B > w) = int_w^1 t^(a-1) (1-t)^(b-1) dt / B(a, b) >= m^(a-1) (1-m)^b / (b B(a, b)),
  m = max(w, (a-1) / (a-1+b)), B ~ Beta(a, b). The F tail is that of w = d1 T / (d1 T + d2),
  a = d1 / 2, b = d2 / 2.

Only ``math.lgamma`` enters them, no series of our own. A bound counts only when it exceeds the level
by a relative margin far above the rounding of the bound and of scipy's tails, so that no pose is
judged otherwise than the exact tail would judge it.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
Mask = npt.NDArray[np.bool_]

_MARGIN = 1e-6  # relative: the bound must exceed the level by this (their roundings are ~1e-12)


def chi_square_reaches(squared: Array, dof: Array, level: float) -> Mask:
    """P(X > squared) >= level for X chi-square with ``dof`` degrees of freedom, per element.

    Args:
        squared: The statistics, shape (M,).
        dof: Their degrees of freedom, shape (M,), each >= 1.
        level: The level the tail is compared with.

    Returns:
        Shape (M,) bool, as ``scipy.special.gammaincc(dof / 2, squared / 2) >= level``.
    """
    a = np.asarray(dof, dtype=float) / 2.0
    y = np.asarray(squared, dtype=float) / 2.0
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        m = np.maximum(y, a - 1.0)
        bound = (a - 1.0) * np.log(m) - m - _lgamma(a)
    reaches = _proven(bound, level, (a >= 1.0) & (y >= 0.0))
    open_ = np.flatnonzero(~reaches)
    if len(open_):
        from scipy.special import gammaincc  # scipy.special imports in ~0.2 s: only for the poses left open

        reaches[open_] = gammaincc(a[open_], y[open_]) >= level
    return reaches


def f_reaches(statistic: Array, dfn: Array, dfd: Array, level: float) -> Mask:
    """P(F > statistic) >= level for F with ``dfn`` and ``dfd`` degrees of freedom, per element.

    Args:
        statistic: The statistics, shape (M,).
        dfn: Numerator degrees of freedom, shape (M,), each >= 1.
        dfd: Denominator degrees of freedom, shape (M,), each >= 1.
        level: The level the tail is compared with.

    Returns:
        Shape (M,) bool, as ``scipy.special.fdtrc(dfn, dfd, statistic) >= level``.
    """
    dfn, dfd = np.asarray(dfn, dtype=float), np.asarray(dfd, dtype=float)
    x = np.asarray(statistic, dtype=float)
    a, b = dfn / 2.0, dfd / 2.0
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        w = dfn * x / (dfn * x + dfd)
        m = np.maximum(w, (a - 1.0) / (a - 1.0 + b))
        log_beta = _lgamma(a) + _lgamma(b) - _lgamma(a + b)
        bound = (a - 1.0) * np.log(m) + b * np.log1p(-m) - np.log(b) - log_beta
    reaches = _proven(bound, level, (a >= 1.0) & (x >= 0.0))
    open_ = np.flatnonzero(~reaches)
    if len(open_):
        from scipy.special import fdtrc  # the F distribution's tail, only for the poses left open

        reaches[open_] = fdtrc(dfn[open_], dfd[open_], x[open_]) >= level
    return reaches


def _proven(log_bound: Array, level: float, valid: Mask) -> Mask:
    """Where the lower bound ``exp(log_bound)`` shows the tail >= ``level`` (False where NaN or not valid)."""
    threshold = math.log(level * (1.0 + _MARGIN)) if level > 0.0 else -math.inf
    return valid & (log_bound >= threshold)


def _lgamma(values: Array) -> Array:
    """log Gamma of each element, shape of ``values`` (few distinct values: one ``math.lgamma`` each)."""
    flat = np.asarray(values, dtype=float).reshape(-1)
    distinct, where = np.unique(flat, return_inverse=True)  # return_inverse: numpy.ma stays unimported
    logs = np.array([math.lgamma(v) if v > 0.0 else math.nan for v in distinct.tolist()])
    return logs[where].reshape(np.shape(values))
