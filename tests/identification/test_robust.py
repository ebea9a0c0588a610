"""Robust losses and outlier flags: the chi quantiles and the chi-square test."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from mdhcal.identification.robust import _CHI3_MEDIAN, THRESHOLD, chi2_sf, flag_outliers, robust_scale


def test_written_out_chi3_quantiles_are_scipys() -> None:
    assert THRESHOLD == float(np.sqrt(stats.chi2.ppf(0.95, 3)))
    assert _CHI3_MEDIAN == float(np.sqrt(stats.chi2.ppf(0.5, 3)))


@pytest.mark.parametrize("dof", [1, 2, 3, 6, 9, 12, 25])
def test_chi_square_survival_is_scipys(dof: int, rng) -> None:
    for x in [0.0, 1e-9, *rng.uniform(0.0, 5.0 * dof + 50.0, 200)]:
        assert chi2_sf(x, dof) == pytest.approx(stats.chi2.sf(x, dof), rel=1e-12, abs=1e-300)
    assert chi2_sf(0.0, dof) == 1.0 and chi2_sf(1e300, dof) == 0.0  # no overflow for a wild residual
    with pytest.raises(ValueError, match="dof must be >= 1"):
        chi2_sf(1.0, 0)


def test_flags_are_the_bonferroni_chi_square_test(rng) -> None:
    norms = np.sqrt(rng.chisquare(3, size=(200, 2)))
    visible = rng.random((200, 2)) > 0.2
    norms[[5, 17, 90], 0] = 9.0
    visible[[5, 17, 90], 0] = True
    visible[3] = False  # a pose with nothing seen is never flagged
    scale = robust_scale(norms[visible])
    squared = np.where(visible, (norms / scale) ** 2, 0.0).sum(axis=1)
    dof = 3 * visible.sum(axis=1)
    p_values = stats.chi2.sf(squared, np.maximum(dof, 1))
    expected = np.flatnonzero((dof > 0) & (p_values < 0.01 / 200))
    flagged = flag_outliers(norms, visible)
    np.testing.assert_array_equal(flagged, expected)
    assert {5, 17, 90} <= set(flagged.tolist()) and 3 not in flagged
