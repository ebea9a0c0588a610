"""Tail probabilities of the chi-square and F distributions, vectorised in numpy.

The outlier flags of every identification test each pose against these tails.
``scipy.special`` has them (``gammaincc``, ``fdtrc``), but importing any of
scipy takes about 0.3 s, longer than identifying 50 poses takes. These are
the textbook series and continued fractions (Numerical Recipes, 3rd ed.,
6.2 and 6.4), accurate to 1e-12 relative up to some hundred degrees of
freedom and 1e-10 up to thousands (tests/identification/test_tails.py checks
them against scipy). Larger sets take scipy's, whose import is then a small
part of the run.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]

_EPS = 4e-16  # relative size of the last term or factor (2 ulp)
_TINY = 1e-300  # Lentz's guard against a zero denominator
_MAX_TERMS = 10_000  # far beyond the ~sqrt(a) terms these need; reaching it raises
SMALL = 20_000  # more values than this go to scipy.special, whose import is then a small part of the run
LARGE_DOF = 3_000.0  # and so do F tails of more denominator dof (~sqrt(dof) terms here, and ln B loses digits)


def chi2_sf(x: npt.ArrayLike, dof: npt.ArrayLike) -> Array:
    """P(X >= x) for X chi-square with ``dof`` degrees of freedom (as ``scipy.special.chdtrc``).

    Args:
        x: Values >= 0, any shape.
        dof: Degrees of freedom > 0, broadcast with ``x``.
    """
    x, dof = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(dof, dtype=float))
    if x.size > SMALL:
        from scipy.special import chdtrc

        return np.asarray(chdtrc(dof, x), dtype=float)
    return gamma_upper(dof / 2.0, x / 2.0)


def f_sf(x: npt.ArrayLike, dfn: npt.ArrayLike, dfd: npt.ArrayLike) -> Array:
    """P(X >= x) for X F-distributed with ``dfn`` and ``dfd`` degrees of freedom (as ``scipy.special.fdtrc``).

    ``I_w(dfd / 2, dfn / 2)`` with ``w = dfd / (dfd + dfn x)``: the regularised incomplete beta function.
    """
    x, dfn, dfd = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x, dfn, dfd)))
    x = np.maximum(x, 0.0)
    if x.size > SMALL or np.any(dfd > LARGE_DOF):
        from scipy.special import fdtrc

        return np.asarray(fdtrc(dfn, dfd, x), dtype=float)
    ratio = dfn * x / dfd  # w = 1 / (1 + ratio), 1 - w = ratio / (1 + ratio): their logs without rounding w
    with np.errstate(divide="ignore"):  # x = 0: ln(1 - w) = -inf, the tail is 1
        log_1mw = np.log(ratio) - np.log1p(ratio)
    return _beta_regularised(dfd / 2.0, dfn / 2.0, -np.log1p(ratio), log_1mw)


def gamma_upper(a: npt.ArrayLike, x: npt.ArrayLike) -> Array:
    """The regularised upper incomplete gamma function Q(a, x) = Gamma(a, x) / Gamma(a), a > 0, x >= 0.

    The series of P = 1 - Q where x < a + 1, the continued fraction of Q elsewhere, so that neither
    tail is taken as a difference of nearly equal numbers.
    """
    a, x = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(x, dtype=float))
    out = np.empty(a.shape)
    low = x < a + 1.0
    out[low] = 1.0 - _gamma_series(a[low], x[low])
    out[~low] = _gamma_fraction(a[~low], x[~low])
    return out


def _beta_regularised(a: Array, b: Array, log_x: Array, log_1mx: Array) -> Array:
    """The regularised incomplete beta function I_x(a, b), a, b > 0, 0 <= x <= 1, from ln x and ln(1 - x).

    Its continued fraction where x < (a + 1) / (a + b + 2), else ``1 - I_{1-x}(b, a)``.
    """
    out = np.empty(a.shape)
    direct = np.exp(log_x) < (a + 1.0) / (a + b + 2.0)
    out[direct] = _beta_front(a[direct], b[direct], log_x[direct], log_1mx[direct])
    out[~direct] = 1.0 - _beta_front(b[~direct], a[~direct], log_1mx[~direct], log_x[~direct])
    return out


def _log_gamma(a: Array) -> Array:
    """ln Gamma(a) elementwise (the degrees of freedom take few distinct values: one call each)."""
    values, where = np.unique(a, return_inverse=True)
    return np.array([math.lgamma(v) for v in values])[where].reshape(a.shape)


def _gamma_series(a: Array, x: Array) -> Array:
    """P(a, x) by its series (x < a + 1)."""
    term = 1.0 / a
    total = term.copy()
    ap = a.copy()
    for _ in range(_MAX_TERMS):
        if not np.any(term > total * _EPS):  # positive terms, each smaller than the last once ap > x
            break
        ap += 1.0
        term = term * x / ap
        total += term
    else:
        raise ArithmeticError("the incomplete gamma series did not converge")
    with np.errstate(divide="ignore"):
        return total * np.exp(a * np.log(x) - x - _log_gamma(a))


def _gamma_fraction(a: Array, x: Array) -> Array:
    """Q(a, x) by its continued fraction, modified Lentz (x >= a + 1)."""
    b = x + 1.0 - a
    c = np.full(a.shape, 1.0 / _TINY)
    d = 1.0 / b
    h = d.copy()
    done = np.zeros(a.shape, dtype=bool)
    for i in range(1, _MAX_TERMS):
        an = -i * (i - a)
        b = b + 2.0
        d = _guard(an * d + b)
        c = _guard(b + an / c)
        d = 1.0 / d
        delta = d * c
        h = np.where(done, h, h * delta)  # an element that has converged keeps its value
        done |= np.abs(delta - 1.0) <= _EPS
        if done.all():
            break
    else:
        raise ArithmeticError("the incomplete gamma continued fraction did not converge")
    return np.exp(a * np.log(x) - x - _log_gamma(a)) * h


def _beta_front(a: Array, b: Array, log_x: Array, log_1mx: Array) -> Array:
    """I_x(a, b) by its continued fraction (x < (a + 1) / (a + b + 2), where it converges fast)."""
    log_front = _log_gamma(a + b) - _log_gamma(a) - _log_gamma(b) + a * log_x + b * log_1mx
    return np.exp(log_front) * _beta_fraction(a, b, np.exp(log_x)) / a


def _beta_fraction(a: Array, b: Array, x: Array) -> Array:
    """The continued fraction of the incomplete beta function, modified Lentz."""
    c = np.ones(a.shape)
    d = 1.0 / _guard(1.0 - (a + b) * x / (a + 1.0))
    h = d.copy()
    done = np.zeros(a.shape, dtype=bool)
    for m in range(1, _MAX_TERMS):
        even = m * (b - m) * x / ((a - 1.0 + 2 * m) * (a + 2 * m))
        d = 1.0 / _guard(1.0 + even * d)
        c = _guard(1.0 + even / c)
        even_factor = d * c
        odd = -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 1.0 + 2 * m))
        d = 1.0 / _guard(1.0 + odd * d)
        c = _guard(1.0 + odd / c)
        delta = d * c
        h = np.where(done, h, h * even_factor * delta)  # an element that has converged keeps its value
        done |= np.abs(delta - 1.0) <= _EPS
        if done.all():
            break
    else:
        raise ArithmeticError("the incomplete beta continued fraction did not converge")
    return h


def _guard(v: Array) -> Array:
    return np.where(np.abs(v) < _TINY, _TINY, v)
