"""Robust losses: the chi quantiles and the chi-square tail (the outlier flags: test_outliers.py)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from mdhcal.identification.robust import _CHI3_MEDIAN, THRESHOLD, chi2_sf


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
