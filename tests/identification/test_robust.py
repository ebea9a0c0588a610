"""Robust losses: the chi quantiles (the outlier flags: test_outliers.py)."""

from __future__ import annotations

import numpy as np
from scipy import stats

from mdhcal.identification.robust import _CHI3_MEDIAN, THRESHOLD


def test_written_out_chi3_quantiles_are_scipys() -> None:
    assert THRESHOLD == float(np.sqrt(stats.chi2.ppf(0.95, 3)))
    assert _CHI3_MEDIAN == float(np.sqrt(stats.chi2.ppf(0.5, 3)))
