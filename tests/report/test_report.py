"""HTML report: self-contained, states the numbers, real inline SVG charts, outliers, escaping, bad input."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from mdhcal import MdhRobot, MdhTable
from mdhcal.identification.metrics import compute_metrics
from mdhcal.identification.result import identify
from mdhcal.identification.solvers import build_identification_problem
from mdhcal.report._charts import MAX_BARS, _Evaluation, pose_bins, pose_chart
from mdhcal.report.html import write_report
from mdhcal.simulation import simulate_experiment

from ..helpers import svg_charts

OUTLIERS = [("V007", 0.052), ("V031", 0.047)]


@pytest.fixture(scope="module")
def run(table: MdhTable):
    """50 identification and 50 validation poses of the paper's experiment, identified."""
    offset = np.array([60.0, 40.0, 100.0]) * 1e-3
    experiment = simulate_experiment(table, target_offset=offset, seed=0)
    nominal = MdhRobot.from_table(table).with_target_offset(offset)
    result = identify(build_identification_problem(nominal, experiment.identification))
    validation = experiment.validation
    before = validation.points[:, 0] - nominal.measured_points(validation.q)
    after = validation.points[:, 0] - result.corrected_robot(nominal).measured_points(validation.q)
    return result, validation, before, after


@pytest.fixture(scope="module")
def report(run, tmp_path_factory) -> str:
    result, validation, before, after = run
    path = write_report(
        tmp_path_factory.mktemp("report") / "report.html",
        result,
        validation_residuals_before=before,
        validation_residuals_after=after,
        validation_pose_ids=validation.pose_ids,
        outliers=OUTLIERS,
        sensitivity_table="link  sensitivity\n3     high\n",
        extra_sections=[("Operator notes", "payload <none> & cold start")],
    )
    assert path.is_file()
    return path.read_text(encoding="utf-8")


def _element(page: str, element_id: str) -> str:
    match = re.search(rf'<(\w+)[^>]*id="{element_id}"[^>]*>(.*?)</\1>', page, re.S)
    assert match, element_id
    return match.group(2)


def test_report_is_self_contained(report: str) -> None:
    assert report.startswith("<!DOCTYPE html>")
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:)?//""", report, re.I)
    assert "<script" not in report.lower() and "<link" not in report.lower()
    assert "@import" not in report and "url(" not in report


def test_headline_and_verdict_state_the_validation_numbers(run, report: str) -> None:
    result, _, before, after = run
    headline = _element(report, "headline")
    rmse_before, rmse_after = compute_metrics(before).total.rmse, compute_metrics(after).total.rmse
    assert rmse_after < 0.03e-3 < 1e-3 < rmse_before  # the data are what the headline is about
    assert "validation poses" in headline
    assert f"{rmse_before * 1e3:.3f} mm" in headline and f"{rmse_after * 1e3:.3f} mm" in headline
    eta = (rmse_before - rmse_after) / rmse_before * 100
    assert f"{eta:.1f}&nbsp;% better" in headline
    verdict = _element(report, "verdict")
    assert f"rank {result.rank} of {len(result.parameters)} parameters" in verdict
    assert f"{len(result.held)} held at nominal" in verdict and result.held[0] in verdict
    assert "at the measurement-noise floor" in verdict and "0.010 mm per axis" in verdict  # sigma recovered
    assert "converged after" in verdict


def test_parameters_identifiability_and_tables_appear(run, report: str) -> None:
    result, _, _, _ = run
    parameters = _element(report, "parameters")
    for name in result.identified:
        i = result.parameters.index(name)
        p = result.parameters.parameters[i]
        row = rf"<td>{name}</td><td class=num>([+-][0-9.]+)</td><td class=num>±([0-9.]+)</td><td>{p.display_unit}</td>"
        match = re.search(row, parameters)
        assert match, name
        decimals = len(match.group(1).split(".")[1])
        assert float(match.group(1)) == pytest.approx(result.values[i] * p.to_display, abs=0.51 * 10**-decimals)
        assert float(match.group(2)) == pytest.approx(result.std[i] * p.to_display, abs=0.51 * 10**-decimals)
    for name in result.held:
        assert re.search(rf'<tr class="held"><td>{name}</td><td class=num>0 \(nominal\)</td>', parameters)
    identifiability = _element(report, "identifiability")
    assert f"Rank {result.rank} of {len(result.parameters)}" in identifiability
    assert f"condition number {result.condition_number:.3g}" in identifiability
    for combination in result.unidentifiable:
        assert f"<code>{combination}</code>" in identifiability
    assert "changes no measured point" in identifiability
    tables = _element(report, "tables")
    assert tables.count("<h3>Table 6") == 1 and tables.count("<h3>Table 7") == 1  # once: on the validation poses
    assert "<th>Comprehensive error (mm)</th>" in tables and "<td>Comprehensive RMSE</td>" in tables
    rmse_after = np.sqrt(np.mean(np.sum(run[3] ** 2, axis=1)))
    assert f"<td class=num>{rmse_after * 1e3:.3f}</td>" in tables


def test_charts_are_inline_svg_with_their_marks(run, report: str) -> None:
    found = {chart.get("class").split()[1]: chart for chart in svg_charts(report)}
    assert set(found) == {"poses", "axes", "convergence", "singular"}
    assert "data:image" not in report
    for chart in found.values():
        assert chart.get("viewBox", "").startswith("0 0 ") and chart.get("aria-label")
    bars = [r for r in found["poses"].iter("rect") if (r.get("class") or "").startswith("bar")]
    assert len(bars) == 2 * len(run[2])  # before and after at each validation pose
    heights = {r.get("class"): float(r.get("height")) for r in bars}
    assert heights["bar before"] > heights["bar after"] > 0  # drawn to scale, not empty
    hist = [r for r in found["axes"].iter("rect") if (r.get("class") or "").startswith("hist")]
    counts = [int(r.find("title").text.split(": ")[1].split()[0]) for r in hist]
    assert sum(counts) == 6 * len(run[2])  # every point in each of the 6 histograms
    result = run[0]
    singular = [r for r in found["singular"].iter("rect") if (r.get("class") or "").startswith("bar")]
    assert len(singular) == len(result.singular_values)
    assert sum(r.get("class") == "bar lost" for r in singular) == len(result.singular_values) - result.rank


def test_outliers_box_near_the_top_only_when_given(run, report: str, tmp_path) -> None:
    box = _element(report, "outliers")
    assert "Flagged outlier poses (2)" in box
    assert "<td>V007</td><td class=num>0.052</td>" in box and "<td>V031</td>" in box
    assert report.index('id="outliers"') < report.index('id="poses"')
    result = run[0]
    assert f"false-alarm rate {100 * result.outlier_level:g} % over all {len(result.pose_ids)} poses" in box
    plain = write_report(tmp_path / "plain.html", result).read_text(encoding="utf-8")
    assert 'id="outliers"' not in plain
    empty = write_report(tmp_path / "empty.html", result, outliers=[]).read_text(encoding="utf-8")
    assert "no pose was flagged." in _element(empty, "outliers") and 'class="outliers"' not in empty  # no alarm
    assert f"over all {len(result.pose_ids)} poses" in _element(empty, "outliers")


def test_without_validation_the_headline_says_identification_poses(run, tmp_path) -> None:
    result = run[0]
    page = write_report(tmp_path / "id.html", result).read_text(encoding="utf-8")
    headline = _element(page, "headline")
    assert "identification poses" in headline and f"{result.after.total.rmse * 1e3:.3f} mm" in headline
    assert "not an independent check" in page
    assert 'id="sensitivity"' not in page


def test_text_is_escaped_and_sections_are_added(run, report: str, tmp_path) -> None:
    assert "payload &lt;none&gt; &amp; cold start" in _element(report, "extra1")
    assert "<pre>link  sensitivity\n3     high\n</pre>" in _element(report, "sensitivity")
    page = write_report(
        tmp_path / "t.html", run[0], title="<script>x</script>", sensitivity_table="<table><tr><td>1</td></tr></table>"
    )
    text = page.read_text(encoding="utf-8")
    assert "<script>" not in text and "&lt;script&gt;x&lt;/script&gt;" in text
    assert "<table><tr><td>1</td></tr></table>" in _element(text, "sensitivity")  # HTML is inserted as given


def test_bad_input_is_rejected(run, tmp_path) -> None:
    result, _, before, after = run
    with pytest.raises(ValueError, match="both before and after"):
        write_report(tmp_path / "r.html", result, validation_residuals_before=before)
    with pytest.raises(ValueError, match="both before and after"):
        write_report(tmp_path / "r.html", result, validation_before=result.before)
    with pytest.raises(ValueError, match="shape"):
        write_report(
            tmp_path / "r.html",
            result,
            validation_residuals_before=before[:, :2],
            validation_residuals_after=after[:, :2],
        )
    with pytest.raises(ValueError, match="3 pose ids, 50 and 50"):
        write_report(
            tmp_path / "r.html",
            result,
            validation_residuals_before=before,
            validation_residuals_after=after,
            validation_pose_ids=["a", "b", "c"],
        )
    with pytest.raises(ValueError, match="external resource"):
        write_report(tmp_path / "r.html", result, extra_sections=[("x", '<p><img src="https://e.com/a.png"></p>')])
    assert not (tmp_path / "r.html").exists()


def _view(before: np.ndarray, after: np.ndarray) -> _Evaluation:
    labels = tuple(f"V{i:04d}" for i in range(len(before)))
    return _Evaluation(
        "validation", compute_metrics(before), compute_metrics(after), "validation", labels, before, after
    )


def test_many_pose_rows_are_binned_not_one_bar_each(run, tmp_path) -> None:
    rng = np.random.default_rng(3)
    before, after = rng.normal(0.0, 1e-3, size=(1000, 3)), rng.normal(0.0, 1e-5, size=(1000, 3))
    path = write_report(
        tmp_path / "big.html", run[0], validation_residuals_before=before, validation_residuals_after=after
    )
    page = path.read_text(encoding="utf-8")
    poses = _element(page, "poses")
    assert "at the 1000 validation pose rows" in poses and "<b>binned</b>" in poses and f"more than {MAX_BARS}" in poses
    assert len(svg_charts(page)) == 4
    for rows, bars in ((1000, 0), (MAX_BARS + 1, 0), (MAX_BARS, 2 * MAX_BARS), (50, 100)):
        chart = ET.fromstring(pose_chart(_view(before[:rows], after[:rows]), 1e-5, {"V0010"}))
        rects = [r for r in chart.iter("rect") if (r.get("class") or "").startswith("bar")]
        assert len(rects) == bars  # two bars per row, or none
        bands = [p for p in chart.iter("polygon") if p.get("class") == "band"]
        assert len(bands) == (2 if bars == 0 else 0)  # the 5-95 % bands of before and after
    assert "binned" not in _element(write_report(tmp_path / "few.html", run[0]).read_text(encoding="utf-8"), "poses")


def test_pose_bins_hold_consecutive_rows_and_their_statistics() -> None:
    values = np.random.default_rng(5).exponential(size=1234)
    bins = pose_bins(values)
    sizes = np.diff(bins.edges)
    assert bins.edges[0] == 0 and bins.edges[-1] == 1234 and len(sizes) == 1234 // 20
    assert sizes.min() >= 20 and sizes.max() - sizes.min() <= 1
    for (a, b), row in zip(zip(bins.edges[:-1], bins.edges[1:]), bins.stats, strict=True):
        chunk = np.sort(values[a:b])
        expected = [np.quantile(chunk, 0.05), np.median(chunk), np.quantile(chunk, 0.95), chunk[-1]]
        np.testing.assert_allclose(row, expected, rtol=1e-12)
    assert len(pose_bins(values[:7]).stats) == 1 and len(pose_bins(np.ones(10**5)).stats) == 100
