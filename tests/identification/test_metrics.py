"""Accuracy metrics: Eq. (10)-(14) against hand-computed numbers and the paper's Tables 6 and 7."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mdhcal.identification.metrics import (
    ErrorStats,
    Metrics,
    compute_metrics,
    format_table6,
    format_table7,
    improvement_percent,
)

# Three errors [mm] whose norms are whole numbers: |(3, 4, 0)| = 5, |(-1, 2, -2)| = 3, |(0, -6, 8)| = 10.
SMALL_MM = np.array([[3.0, 4.0, 0.0], [-1.0, 2.0, -2.0], [0.0, -6.0, 8.0]])

# The paper's Table 6 [mm].
PAPER_BEFORE = {
    "max_mm": 19.257,
    "mean_mm": 5.778,
    "rmse_mm": 6.949,
    "x": {"max_mm": 15.105, "mean_mm": 3.011, "rmse_mm": 4.293},
    "y": {"max_mm": 11.907, "mean_mm": 2.934, "rmse_mm": 3.969},
    "z": {"max_mm": 9.611, "mean_mm": 2.782, "rmse_mm": 3.757},
}
PAPER_AFTER = {
    "max_mm": 1.278,
    "mean_mm": 0.408,
    "rmse_mm": 0.481,
    "x": {"max_mm": 0.613, "mean_mm": 0.199, "rmse_mm": 0.246},
    "y": {"max_mm": 0.769, "mean_mm": 0.174, "rmse_mm": 0.236},
    "z": {"max_mm": 1.276, "mean_mm": 0.226, "rmse_mm": 0.340},
}

# The paper's tables as printed (one space between cells).
PAPER_TABLE6 = """\
Error type Stage x-axis error (mm) y-axis error (mm) z-axis error (mm) Comprehensive error (mm)
Maximum error Before calibration 15.105 11.907 9.611 19.257
Maximum error After calibration 0.613 0.769 1.276 1.278
Mean error Before calibration 3.011 2.934 2.782 5.778
Mean error After calibration 0.199 0.174 0.226 0.408
RMSE Before calibration 4.293 3.969 3.757 6.949
RMSE After calibration 0.246 0.236 0.340 0.481
"""
PAPER_TABLE7 = """\
Metric Before calibration (mm) After calibration (mm) Improvement (%)
x-axis maximum error 15.105 0.613 95.94
y-axis maximum error 11.907 0.769 93.54
z-axis maximum error 9.611 1.276 86.72
Comprehensive maximum error 19.257 1.278 93.36
x-axis mean error 3.011 0.199 93.39
y-axis mean error 2.934 0.174 94.07
z-axis mean error 2.782 0.226 91.88
Comprehensive mean error 5.778 0.408 92.94
x-axis RMSE 4.293 0.246 94.27
y-axis RMSE 3.969 0.236 94.05
z-axis RMSE 3.757 0.340 90.95
Comprehensive RMSE 6.949 0.481 93.08
"""


def _single_spaced(text: str) -> list[str]:
    return [" ".join(line.split()) for line in text.splitlines()]


def test_small_array_against_hand_computation() -> None:
    metrics = compute_metrics(SMALL_MM * 1e-3)
    expected = {
        "mean_mm": 6.0,
        "max_mm": 10.0,
        "rmse_mm": math.sqrt(134 / 3),
        "x": {"mean_mm": 4 / 3, "max_mm": 3.0, "rmse_mm": math.sqrt(10 / 3)},
        "y": {"mean_mm": 4.0, "max_mm": 6.0, "rmse_mm": math.sqrt(56 / 3)},
        "z": {"mean_mm": 10 / 3, "max_mm": 8.0, "rmse_mm": math.sqrt(68 / 3)},
    }
    as_dict = metrics.to_dict()
    assert list(as_dict) == ["mean_mm", "max_mm", "rmse_mm", "x", "y", "z"]
    for key, value in expected.items():
        if isinstance(value, dict):
            assert list(as_dict[key]) == ["mean_mm", "max_mm", "rmse_mm"]
            assert as_dict[key] == pytest.approx(value, rel=1e-14)
        else:
            assert type(as_dict[key]) is float and as_dict[key] == pytest.approx(value, rel=1e-14)
    assert metrics.total.max == pytest.approx(0.010, rel=1e-14)  # stored in metres
    assert metrics.x.mean == pytest.approx(4e-3 / 3, rel=1e-14)


def test_signs_and_row_order_do_not_matter(rng: np.random.Generator) -> None:
    errors = rng.normal(0.0, 1e-3, size=(40, 3))
    flipped = errors[rng.permutation(40)] * rng.choice([-1.0, 1.0], size=(40, 3))
    one, two = compute_metrics(errors).to_dict(), compute_metrics(flipped).to_dict()
    for key in ("mean_mm", "max_mm", "rmse_mm"):
        assert one[key] == pytest.approx(two[key], rel=1e-12)
        for axis in "xyz":
            assert one[axis][key] == pytest.approx(two[axis][key], rel=1e-12)


def test_dict_round_trip() -> None:
    metrics = Metrics.from_dict(PAPER_BEFORE)
    for got, want in zip((metrics.z.mean, metrics.z.max, metrics.z.rmse), (2.782e-3, 9.611e-3, 3.757e-3), strict=True):
        assert got == pytest.approx(want, rel=1e-15)
    assert isinstance(metrics.z, ErrorStats)
    back = Metrics.from_dict(metrics.to_dict())
    for name in ("x", "y", "z", "total"):
        for stat in ("mean", "max", "rmse"):
            assert getattr(getattr(back, name), stat) == pytest.approx(getattr(getattr(metrics, name), stat), rel=1e-15)
    assert metrics.total.rmse == pytest.approx(6.949e-3, rel=1e-15)


@pytest.mark.parametrize(
    ("data", "pattern"),
    [
        ({k: v for k, v in PAPER_BEFORE.items() if k != "y"}, "missing mapping 'y'"),
        ({**PAPER_BEFORE, "x": {"max_mm": 1.0, "mean_mm": 1.0}}, "missing key x.'rmse_mm'"),
        ({**PAPER_BEFORE, "rmse_mm": "7"}, "'rmse_mm' must be a finite number"),
        ({**PAPER_BEFORE, "max_mm": float("nan")}, "'max_mm' must be a finite number"),
    ],
)
def test_from_dict_names_the_bad_key(data: dict, pattern: str) -> None:
    with pytest.raises(ValueError, match=pattern):
        Metrics.from_dict(data)


def test_improvement_reproduces_the_papers_table7() -> None:
    eta = improvement_percent(Metrics.from_dict(PAPER_BEFORE), Metrics.from_dict(PAPER_AFTER))
    assert eta["max_mm"] == pytest.approx((19.257 - 1.278) / 19.257 * 100, rel=1e-12)
    assert round(eta["max_mm"], 2) == 93.36
    printed = {}
    for line in PAPER_TABLE7.splitlines()[1:]:
        words = line.split()
        printed[" ".join(words[:-3])] = float(words[-1])
    names = {"max_mm": "maximum error", "mean_mm": "mean error", "rmse_mm": "RMSE"}
    for key, word in names.items():
        assert round(eta[key], 2) == printed[f"Comprehensive {word}"]
        for axis in "xyz":
            assert round(eta[axis][key], 2) == printed[f"{axis}-axis {word}"]
    assert set(eta) == {"mean_mm", "max_mm", "rmse_mm", "x", "y", "z"}


def test_improvement_of_hand_numbers_and_zero_before() -> None:
    before = compute_metrics(SMALL_MM * 1e-3)
    after = compute_metrics(SMALL_MM * 0.25e-3)
    eta = improvement_percent(before, after)
    assert eta["rmse_mm"] == pytest.approx(75.0, rel=1e-12) and eta["z"]["max_mm"] == pytest.approx(75.0, rel=1e-12)
    worse = improvement_percent(after, before)
    assert worse["mean_mm"] == pytest.approx(-300.0, rel=1e-12)
    zero_x = compute_metrics(np.array([[0.0, 1e-3, 0.0]]))
    with pytest.raises(ValueError, match="x mean before calibration is 0"):
        improvement_percent(zero_x, zero_x)


def test_table6_layout_matches_the_paper() -> None:
    text = format_table6(Metrics.from_dict(PAPER_BEFORE), Metrics.from_dict(PAPER_AFTER))
    assert _single_spaced(text) == PAPER_TABLE6.splitlines()
    lines = text.splitlines()
    assert len({len(line) for line in lines}) == 1  # right-aligned numbers: every line as long as the header


def test_table7_layout_matches_the_paper() -> None:
    text = format_table7(Metrics.from_dict(PAPER_BEFORE), Metrics.from_dict(PAPER_AFTER))
    assert _single_spaced(text) == PAPER_TABLE7.splitlines()
    assert text.endswith("\n") and len(text.splitlines()) == 13


@pytest.mark.parametrize(
    ("errors", "pattern"),
    [
        (np.zeros((0, 3)), r"no errors to evaluate \(M = 0\)"),
        (np.zeros(3), r"expected errors of shape \(M, 3\), got \(3,\)"),
        (np.zeros((4, 2)), r"expected errors of shape \(M, 3\), got \(4, 2\)"),
        (np.array([[0.0, 0.0, 0.0], [np.nan, 0.0, 0.0], [0.0, np.inf, 0.0]]), r"not finite in rows \[1, 2\]"),
    ],
)
def test_compute_metrics_rejects_bad_input(errors: np.ndarray, pattern: str) -> None:
    with pytest.raises(ValueError, match=pattern):
        compute_metrics(errors)
