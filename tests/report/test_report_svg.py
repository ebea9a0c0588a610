"""The SVG toolkit of the report's charts: round ticks, the data-to-pixel maps, bars drawn to scale."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from mdhcal.report._svg import Panel, legend, log_ticks, nice_ticks, svg, tick_label


@pytest.mark.parametrize(("low", "high"), [(0.0, 10.0), (-3.5, 5.0), (0.0, 0.037), (1.0, 1234.0), (-0.021, 0.02)])
def test_nice_ticks_are_round_evenly_spaced_and_inside(low: float, high: float) -> None:
    ticks = nice_ticks(low, high)
    assert 3 <= len(ticks) <= 10 and all(low - 1e-12 <= t <= high + 1e-12 for t in ticks)
    steps = np.diff(ticks)
    np.testing.assert_allclose(steps, steps[0], rtol=1e-9)
    mantissa = steps[0] / 10.0 ** math.floor(math.log10(steps[0]))
    assert min(abs(mantissa - m) for m in (1.0, 2.0, 5.0)) < 1e-9


def test_log_ticks_are_decades_or_1_2_5_in_a_short_range() -> None:
    assert log_ticks(1e-3, 20.0) == pytest.approx([1e-3, 1e-2, 1e-1, 1.0, 10.0])
    assert log_ticks(0.3, 4.0) == pytest.approx([0.5, 1.0, 2.0])
    assert log_ticks(1e-17, 3.0) == pytest.approx([1e-15, 1e-12, 1e-9, 1e-6, 1e-3, 1.0])  # every third decade
    assert [tick_label(v) for v in (0.0, 1e-5, 0.05, 200.0, 1e6)] == ["0", "1e-5", "0.05", "200", "1e6"]


def test_panel_maps_data_to_pixels_linearly_and_logarithmically() -> None:
    linear = Panel((50.0, 10.0, 400.0, 200.0), (0.0, 4.0), (0.0, 2.0))
    np.testing.assert_allclose(linear.px([0.0, 1.0, 4.0]), [50.0, 150.0, 450.0])
    np.testing.assert_allclose(linear.py([0.0, 0.5, 2.0]), [210.0, 160.0, 10.0])  # y grows upwards
    log = Panel((0.0, 0.0, 100.0, 300.0), (0.0, 1.0), (1e-3, 1.0), log_y=True)
    np.testing.assert_allclose(log.py([1e-3, 1e-2, 1e-1, 1.0]), [300.0, 200.0, 100.0, 0.0])


def test_bars_are_drawn_to_scale_with_their_numbers_as_tooltips() -> None:
    values = np.array([0.5, 1.0, 2.0])
    panel = Panel((0.0, 0.0, 300.0, 100.0), (-0.5, 2.5), (0.0, 2.0))
    panel.bars(np.arange(3.0), 0.8, values, "#123456", [f"{v} mm" for v in values])
    body = panel.frame([(0.0, "a", "#222")], nice_ticks(0.0, 2.0), x_label="x", y_label="y")
    chart = ET.fromstring(svg(300.0, 140.0, legend([("bar", "#123456", "e")], 300.0) + body, "test", "t"))
    bars = [r for r in chart.iter("rect") if r.get("class") == "bar"]
    heights = np.array([float(r.get("height")) for r in bars])
    np.testing.assert_allclose(heights, values / 2.0 * 100.0, atol=0.05)
    np.testing.assert_allclose([float(r.get("width")) for r in bars], 0.8 * 100.0, atol=0.05)
    assert [r.find("title").text for r in bars] == ["0.5 mm", "1.0 mm", "2.0 mm"]
    assert chart.get("viewBox") == "0 0 300 140" and chart.get("aria-label") == "test"
