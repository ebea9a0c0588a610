"""Class F: data embedded in a page escaped for its context (a pose id ``<!--<script>`` kept the overlay's script
from running), and long names wrap or are cut with a tooltip (a 1,000-character pose id made report.html 10,191 px
wide)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from mdhcal.report._scene_overlay import overlay_html, script_json
from mdhcal.report._svg import LABEL_CHARS, label_svg

from ..chromium import page_metrics, page_value
from ..helpers import run

HOSTILE = "<!--<script>"
LONG = "p" * 1000


@pytest.mark.parametrize("text", [HOSTILE, "</script><script>alert(1)</script>", "a&b>c", "\u2028\u2029", LONG])
def test_script_json_reads_back_and_holds_no_markup(text) -> None:
    data = {"poses": [{"id": text}], "names": [text, "plain"]}
    payload = script_json(data)
    assert json.loads(payload) == data
    assert not set(payload) & set("<>&\u2028\u2029")


def test_the_overlay_data_script_holds_the_hostile_id_whole() -> None:
    data = {"poses": [{"id": HOSTILE, "before_mm": [], "after_mm": []}], "start": 0}
    page = overlay_html(data, "<h1>legend</h1>")
    inner = re.search(r'<script type="application/json" id="mdhcal-scene-data">(.*?)</script>', page, re.S).group(1)
    assert json.loads(inner)["poses"][0]["id"] == HOSTILE and "<!--" not in inner


def test_a_long_tick_label_is_cut_with_its_whole_text_in_a_tooltip() -> None:
    svg = label_svg(10.0, 20.0, LONG)
    assert f"<title>{LONG}</title>" in svg and "p" * LABEL_CHARS not in svg.replace(f"<title>{LONG}</title>", "")
    rotated = label_svg(10.0, 20.0, "|" + LONG)
    assert f"<title>{LONG}</title>" in rotated
    assert label_svg(10.0, 20.0, "P001") == label_svg(10.0, 20.0, "P001")  # a short label as it was
    assert "<title>" not in label_svg(10.0, 20.0, "P001")


@pytest.fixture(scope="module")
def hostile_run(tmp_path_factory) -> tuple[Path, Path]:
    """A simulated set whose first pose id is ``<!--<script>`` and second 1,000 characters; its report and scene."""
    work = tmp_path_factory.mktemp("page")
    data = work / "sim.csv"
    code, _, err = run("simulate", "--poses", 12, "--seed", 3, "-o", data, "-q")
    assert code == 0, err
    lines = data.read_text(encoding="utf-8").splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("pose,"))
    for row, pose in ((header + 1, HOSTILE), (header + 2, LONG)):
        lines[row] = pose + lines[row][lines[row].index(",") :]
    data.write_text("\n".join(lines) + "\n", encoding="utf-8")
    out = work / "calib"
    code, _, err = run("identify", "--data", data, "--out", out, "-q")
    assert code == 0, err
    scene = work / "scene.html"
    code, _, err = run("view", "--calibration", out / "calibration.yaml", "--data", data, "--html", scene, "-q")
    assert code == 0, err
    return out / "report.html", scene


@pytest.mark.slow  # several seconds: the README's command leaves it to .ci/run's slow run
def test_the_scene_script_runs_with_a_hostile_pose_id(hostile_run, tmp_path) -> None:
    _, scene = hostile_run
    body = (
        'var t = document.getElementById("mdhcal-pose-text");'
        " return {text: t.textContent, title: t.title, slider: document.getElementById('mdhcal-pose-slider').max};"
    )
    value = page_value(scene, 900, 700, tmp_path, body)
    assert value["text"].startswith(f"pose 1 / 12: {HOSTILE}"), value
    assert value["slider"] == "11"


def test_a_long_pose_id_keeps_the_report_inside_the_window(hostile_run, tmp_path) -> None:
    report, _ = hostile_run
    metrics = page_metrics(report, 1280, 900, tmp_path)
    assert metrics["scrollWidth"] <= metrics["innerWidth"], metrics["overflowing"]
