"""The outlier test's tails: a bound decides where it can, scipy's exact tail the rest, as the exact tail would."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, special

from mdhcal.identification._tails import chi_square_reaches, f_reaches

LEVELS = (0.5, 0.01, 2e-4, 1e-8, 1e-12)


def _draws(rng: np.random.Generator, high: float) -> np.ndarray:
    """Statistics spread over [0, high], with the edge values 0, inf and NaN."""
    return np.concatenate([rng.uniform(0.0, high, 4000), [0.0, np.inf, np.nan, 1e300]])


@pytest.mark.parametrize("dof", [3, 6, 9, 30])
def test_chi_square_answers_as_scipy_s_tail_at_every_level(dof: int) -> None:
    x = _draws(np.random.default_rng(dof), 200.0)
    for level in LEVELS:
        exact = special.gammaincc(dof / 2.0, x / 2.0) >= level
        np.testing.assert_array_equal(chi_square_reaches(x, np.full(len(x), dof), level), exact)


@pytest.mark.parametrize(("dfn", "dfd"), [(3, 1), (3, 5), (6, 122), (9, 1000), (3, 3e6)])
def test_f_answers_as_scipy_s_tail_at_every_level(dfn: int, dfd: float) -> None:
    x = _draws(np.random.default_rng(dfn), 100.0)
    for level in LEVELS:
        exact = special.fdtrc(dfn, dfd, x) >= level
        np.testing.assert_array_equal(f_reaches(x, np.full(len(x), dfn), np.full(len(x), dfd), level), exact)


def test_the_bounds_lie_below_the_tails_computed_by_quadrature() -> None:
    """The bounds in the module's docstring, against the tails' integrals (scipy.integrate, not scipy.special)."""
    for a, y in [(1.5, 0.2), (1.5, 9.0), (4.5, 3.0), (4.5, 25.0)]:
        tail = integrate.quad(lambda t, a=a: t ** (a - 1) * math.exp(-t), y, math.inf)[0] / math.gamma(a)
        m = max(y, a - 1)
        assert m ** (a - 1) * math.exp(-m) / math.gamma(a) <= tail
    for a, b, w in [(1.5, 61.0, 0.01), (1.5, 61.0, 0.2), (4.5, 5.0, 0.5)]:
        beta = math.gamma(a) * math.gamma(b) / math.gamma(a + b)
        tail = integrate.quad(lambda t, a=a, b=b: t ** (a - 1) * (1 - t) ** (b - 1), w, 1.0)[0] / beta
        m = max(w, (a - 1) / (a - 1 + b))
        assert 0.5 * tail < m ** (a - 1) * (1 - m) ** b / (b * beta) <= tail  # a bound, and not a loose one
