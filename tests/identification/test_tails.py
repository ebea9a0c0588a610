"""The chi-square and F tails and the positive-definite solves on numpy, against scipy's."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from scipy import special

from mdhcal.identification._linalg import inverse_positive, solve_positive, triangular_r
from mdhcal.identification._tails import LARGE_DOF, SMALL, chi2_sf, f_sf

RNG = np.random.default_rng(24)


@pytest.mark.parametrize("dof", [1, 2, 3, 6, 9, 12, 30, 100, 301])
def test_chi_square_tail_is_scipys(dof: int) -> None:
    x = np.concatenate([[0.0], np.linspace(1e-6, 6 * dof + 60, 1500), RNG.exponential(dof, 300)])
    expected = special.chdtrc(dof, x)
    assert chi2_sf(x, dof)[0] == 1.0
    np.testing.assert_allclose(chi2_sf(x, dof), expected, rtol=1e-12, atol=0)


@pytest.mark.parametrize("dfn", [1, 3, 6, 9])
@pytest.mark.parametrize("dfd", [1.0, 2.0, 5.0, 22.0, 47.0, 122.0, 147.0, 1000.0, LARGE_DOF])
def test_f_tail_is_scipys(dfn: int, dfd: float) -> None:
    """The outlier test's p-values: numerator 3 per sphere seen, denominator the clean rows left."""
    x = np.concatenate([[0.0], np.linspace(1e-6, 80.0, 1500), RNG.exponential(3.0, 300)])
    expected = special.fdtrc(dfn, dfd, x)
    got = f_sf(x, dfn, dfd)
    assert got[0] == 1.0
    np.testing.assert_allclose(got, expected, rtol=1e-12 if dfd <= 500 else 1e-10, atol=0)


def test_large_sets_and_many_dof_take_scipys_tails() -> None:
    x = RNG.exponential(3.0, SMALL + 1)
    np.testing.assert_array_equal(chi2_sf(x, 3), special.chdtrc(3, x))
    np.testing.assert_array_equal(f_sf(x, 3, 500.0), special.fdtrc(3, 500.0, x))
    np.testing.assert_array_equal(f_sf(x[:10], 3, 2 * LARGE_DOF), special.fdtrc(3, 2 * LARGE_DOF, x[:10]))


@pytest.mark.parametrize("p", [1, 7, 25, 60])
def test_positive_definite_solve_and_inverse_are_scipys(p: int) -> None:
    a = RNG.normal(size=(3 * p, p))
    normal = a.T @ a + 1e-3 * np.eye(p)
    rhs = RNG.normal(size=p)
    np.testing.assert_allclose(solve_positive(normal, rhs), scipy.linalg.solve(normal, rhs, assume_a="pos"), rtol=1e-10)
    np.testing.assert_allclose(normal @ solve_positive(normal, rhs), rhs, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(inverse_positive(normal) @ normal, np.eye(p), atol=1e-10)


def test_an_indefinite_matrix_is_refused() -> None:
    with pytest.raises(np.linalg.LinAlgError):
        solve_positive(np.diag([1.0, -1.0]), np.ones(2))


def test_r_factor_is_scipys_up_to_row_signs() -> None:
    a = RNG.normal(size=(40, 9))
    r, expected = triangular_r(a), scipy.linalg.qr(a, mode="r")[0][:9]
    signs = np.sign(np.diag(r)) * np.sign(np.diag(expected))
    np.testing.assert_allclose(r * signs[:, None], expected, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(r.T @ r, a.T @ a, rtol=1e-10)
