"""The report as an engineer reads it: rendered at 1,280 px with nothing scrolling sideways, a header that names
its sources (the data's SHA-256 checked against hashlib), Tables 6 and 7 once and labelled, an honest headline
colour, binned per-pose charts with several spheres, the scene link exactly when a scene is written, and numbers
recomputed here with numpy from the files."""

from __future__ import annotations

import datetime as dt
import hashlib
import io
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from mdhcal import MdhRobot, default_model_path, load_default_table
from mdhcal._version import __version__
from mdhcal.calibration.files import load_calibration
from mdhcal.identification.jacobian import predict_points
from mdhcal.identification.metrics import compute_metrics
from mdhcal.measurements import load_measurements
from mdhcal.report._charts import MAX_BARS
from mdhcal.report.html import write_report
from mdhcal.units import MM

from ..chromium import page_metrics
from ..helpers import HEAVY, modules_loaded, run, svg_charts

FIT_POSES, FIT_SPHERES = 110, 3  # 330 rows: more than MAX_BARS only because of the spheres


def _cli(*argv: object) -> str:
    code, out, err = run("-q", *argv)
    assert code == 0, err
    return out


@pytest.fixture(scope="module")
def demo(tmp_path_factory) -> Path:
    """``mdhcal demo``: 50 identification and 50 validation poses, with the scene."""
    out = tmp_path_factory.mktemp("demo") / "demo"
    _cli("demo", "--out", out)
    return out


@pytest.fixture(scope="module")
def fit(tmp_path_factory) -> Path:
    """``mdhcal identify`` on data without validation rows, three spheres: a fit-only report, no scene."""
    work = tmp_path_factory.mktemp("fit")
    _cli("simulate", "--poses", FIT_POSES, "--spheres", FIT_SPHERES, "--seed", 4, "-o", work / "data.csv")
    _cli("identify", "--data", work / "data.csv", "--out", work / "out")
    return work / "out"


def _page(folder: Path) -> str:
    return (folder / "report.html").read_text(encoding="utf-8")


def _element(page: str, element_id: str) -> str:
    match = re.search(rf'<(\w+)[^>]*id="{element_id}"[^>]*>(.*?)</\1>', page, re.S)
    assert match, element_id
    return match.group(2)


def _header(page: str) -> dict[str, str]:
    rows = re.findall(r"<tr><th>(.*?)</th><td>(.*?)</td></tr>", _element(page, "source"))
    return {key: re.sub(r"<[^>]+>", "", value) for key, value in rows}


@pytest.mark.parametrize("which", ["demo", "fit"])
def test_report_has_no_sideways_scroll_at_1280_px(which: str, request, tmp_path: Path) -> None:
    folder = request.getfixturevalue(which)
    metrics = page_metrics(folder / "report.html", 1280, 900, tmp_path)
    assert metrics["scrollWidth"] <= metrics["clientWidth"] == 1280, metrics
    assert metrics["scrolling"] == [] and metrics["overflowing"] == [], metrics
    assert metrics["scrollHeight"] > 3000  # the whole report was laid out, not an error page


def test_header_names_robot_files_hash_date_and_version(demo: Path) -> None:
    header = _header(_page(demo))
    assert header["Robot"] == load_default_table().name
    assert header["Model file"] == str(default_model_path())
    assert header["Data file"] == str(demo / "data.csv")
    assert header["Data SHA-256"] == hashlib.sha256((demo / "data.csv").read_bytes()).hexdigest()
    assert header["mdhcal"] == __version__
    assert header["Date"].startswith(dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d"))
    assert header["Poses"].startswith("50 identification, 50 validation")


def test_header_of_data_from_standard_input_hashes_the_bytes_read(demo: Path, tmp_path: Path, monkeypatch) -> None:
    data = (demo / "data.csv").read_bytes()
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(data), encoding="utf-8"))
    _cli("identify", "--data", "-", "--out", tmp_path / "out")
    header = _header(_page(tmp_path / "out"))
    assert header["Data file"] == "standard input (-)"
    assert header["Data SHA-256"] == hashlib.sha256(data).hexdigest()


def test_tables_6_and_7_appear_once_and_say_which_poses(demo: Path, fit: Path) -> None:
    for folder, where, count in ((demo, "validation", 50), (fit, "identification", FIT_POSES)):
        page = _page(folder)
        assert page.count("<h3>Table 6") == 1 and page.count("<h3>Table 7") == 1
        assert page.count("Comprehensive RMSE</td>") == 1  # no summary table repeating Table 7
        assert f'data-poses="{where}"' in page and f"On the {count} <b>{where} poses</b>" in page
    assert "the fit" in _element(_page(fit), "tables-label")


def _residuals(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    """Validation residuals before (nominal, the demo's known sphere) and after calibration [m], shape (50, 3)."""
    calibration = load_calibration(folder / "calibration.yaml")
    _, held_out = load_measurements(folder / "data.csv", load_default_table()).split()
    offsets = calibration.target_offsets
    after = held_out.points - predict_points(calibration.corrected_robot(), held_out.q, offsets)
    before = held_out.points - predict_points(MdhRobot.from_table(load_default_table()), held_out.q, offsets)
    return before[:, 0], after[:, 0]


def test_numbers_match_numpy_on_the_files(demo: Path) -> None:
    page = _page(demo)
    before, after = _residuals(demo)
    rmse = [np.sqrt(np.mean(np.sum(r**2, axis=1))) / MM for r in (before, after)]
    assert f"{rmse[0]:.3f} mm &rarr; {rmse[1]:.3f} mm" in _element(page, "headline")
    row = re.search(r"<td>RMSE</td><td>After calibration</td>((?:<td class=num>[0-9.]+</td>){4})", page)
    per_axis = [float(v) for v in re.findall(r"[0-9.]+(?=</td>)", row.group(1))]
    expected = [*np.sqrt(np.mean(after**2, axis=0)) / MM, rmse[1]]
    np.testing.assert_allclose(per_axis, expected, atol=0.0005 + 1e-9)
    poses = next(c for c in svg_charts(page) if "poses" in c.get("class"))
    tips = [r.find("title").text for r in poses.iter("rect") if r.get("class") == "bar after"]
    shown = [float(t.split()[-2]) for t in tips]
    np.testing.assert_allclose(shown, np.linalg.norm(after, axis=1) / MM, atol=0.00005 + 1e-9)


def test_headline_colour_is_green_only_for_a_validated_gain(demo: Path, fit: Path, tmp_path: Path) -> None:
    def state(page: str) -> str:
        return re.search(r'<p class="headline (\w+)" id="headline"', page).group(1)

    assert state(_page(demo)) == "good" and "Validated" in _element(_page(demo), "headline")
    assert state(_page(fit)) == "fit" and "Fit only, not validated" in _element(_page(fit), "headline")
    # the same calibration judged on poses where it makes things worse: not green either
    from mdhcal.identification.result import identify
    from mdhcal.identification.solvers import build_identification_problem
    from mdhcal.simulation import simulate_experiment

    table = load_default_table()
    experiment = simulate_experiment(table, target_offset=np.array([0.06, 0.04, 0.1]), seed=2)
    nominal = MdhRobot.from_table(table).with_target_offset(np.array([0.06, 0.04, 0.1]))
    result = identify(build_identification_problem(nominal, experiment.identification))
    small = np.random.default_rng(0).normal(0.0, 1e-5, size=(40, 3))
    page = write_report(
        tmp_path / "r.html", result, validation_residuals_before=small, validation_residuals_after=3.0 * small
    ).read_text(encoding="utf-8")
    assert state(page) == "worse" and "No gain" in _element(page, "headline")
    assert compute_metrics(3.0 * small).total.rmse > compute_metrics(small).total.rmse
    assert "good" not in re.findall(r'class="headline (\w+)"', page)


def test_per_pose_chart_is_binned_with_several_spheres(demo: Path, fit: Path) -> None:
    rows = FIT_POSES * FIT_SPHERES
    assert FIT_POSES < MAX_BARS < rows
    poses = next(c for c in svg_charts(_page(fit)) if "poses" in c.get("class"))
    assert not [r for r in poses.iter("rect") if (r.get("class") or "").startswith("bar")]
    bins = [g for g in poses.iter("g") if g.get("class") == "bin after"]
    assert 10 <= len(bins) <= 100
    covered = [re.match(r"rows (\d+)-(\d+)", g.find("title").text).groups() for g in bins]
    assert covered[0][0] == "1" and covered[-1][1] == str(rows)  # every pose x sphere row, in bins
    assert f"at the {rows} identification pose rows" in _element(_page(fit), "poses")
    demo_poses = next(c for c in svg_charts(_page(demo)) if "poses" in c.get("class"))
    assert len([r for r in demo_poses.iter("rect") if r.get("class") == "bar after"]) == 50


def test_scene_link_exactly_when_a_scene_is_written(demo: Path, fit: Path) -> None:
    assert (demo / "scene.html").is_file()
    link = re.search(r'<a id="scene-link" href="([^"]+)"', _page(demo))
    assert link and (demo / link.group(1)).resolve() == (demo / "scene.html").resolve()
    assert not (fit / "scene.html").exists() and 'id="scene-link"' not in _page(fit)


def test_sensitivity_is_a_table_not_preformatted_text(demo: Path) -> None:
    section = _element(_page(demo), "sensitivity")
    assert "<pre" not in section
    table = ET.fromstring(re.search(r'<table class="table8".*?</table>', section, re.S).group(0))
    header = [th.text for th in table.iter("th")]
    assert header == ["Error source", "RMS (mm)", "Max (mm)", "Per unit error", "Parameters", "Reason"]
    first = [td.text for td in table.find("tbody").find("tr")]
    assert first[0] == "Base joint angle error" and first[4] == "dtheta1" and first[3] == "0.01 deg"
    assert 0.0 < float(first[1]) <= float(first[2])  # RMS at most the maximum


def test_untrusted_warning_comes_first_and_the_headline_says_so(tmp_path: Path) -> None:
    from types import SimpleNamespace

    from mdhcal.identification.result import identify
    from mdhcal.identification.solvers import build_identification_problem
    from mdhcal.simulation import simulate_experiment

    table = load_default_table()
    experiment = simulate_experiment(table, target_offset=np.array([0.06, 0.04, 0.1]), seed=3)
    nominal = MdhRobot.from_table(table).with_target_offset(np.array([0.06, 0.04, 0.1]))
    result = identify(build_identification_problem(nominal, experiment.identification))

    class Untrusted:  # the result, with a problem (as --accept-untrusted writes it)
        def __getattr__(self, name: str):
            return getattr(result, name)

        def problems(self):
            return (SimpleNamespace(message="rank 3 of 25 parameters, far below 23"),)

    page = write_report(tmp_path / "u.html", Untrusted()).read_text(encoding="utf-8")
    assert "rank 3 of 25 parameters, far below 23" in _element(page, "untrusted")
    assert page.index('id="untrusted"') < page.index('id="headline"') < page.index('id="tables"')
    assert re.search(r'<p class="headline untrusted" id="headline"', page) and "Not trustworthy" in page


def test_identify_with_its_report_loads_no_matplotlib(tmp_path: Path) -> None:
    """The report's cost is bounded by what it imports (scripts/bench_report.py times it): no plotting library."""
    _cli("simulate", "--poses", 15, "--seed", 2, "-o", tmp_path / "data.csv")
    code = (
        "import contextlib, io\nfrom mdhcal.cli import main\nwith contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert main(['-q', 'identify', '--data', 'data.csv', '--out', 'out']) == 0"
    )
    assert modules_loaded(code, *HEAVY, cwd=tmp_path) == []
    assert 'id="headline"' in _page(tmp_path / "out")
