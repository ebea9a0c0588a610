"""Issue 21, class J: the mark of a calibration written with ``--accept-untrusted`` travels to every output.

It was lost in ``view --html``, in ``validate --json`` and in an ``update``
built from it. The mark is the calibration's own (its file's
``identification.warnings``, :attr:`mdhcal.Calibration.untrusted`); each test
reads it from the output built from the calibration and compares it with the
reasons the identification printed as JSON.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import mdhcal

from ..helpers import one_error_line, run


@pytest.fixture(scope="module")
def untrusted(data: Path, tmp_path_factory) -> tuple[Path, list[str]]:
    """A calibration of a sphere offset typed 10 mm off (a gross model error), written anyway; its reasons."""
    out = tmp_path_factory.mktemp("untrusted") / "cal"
    code, stdout, err = run(
        "identify", "--data", data, "--out", out, "--target-offset-mm=60,40,110", "--accept-untrusted", "--json", "-q"
    )
    assert code == 0, err
    reasons = json.loads(stdout)["warnings"]
    assert reasons and all(r.startswith("not trustworthy: ") for r in reasons), reasons
    return out / "calibration.yaml", reasons


def test_the_mark_is_part_of_the_calibration(untrusted: tuple[Path, list[str]], calibrated: Path) -> None:
    path, reasons = untrusted
    assert mdhcal.load_calibration(path).untrusted == tuple(reasons)
    assert mdhcal.load_calibration(calibrated / "calibration.yaml").untrusted == ()


def test_validate_shows_the_mark_in_its_text_and_json(
    untrusted: tuple[Path, list[str]], calibrated: Path, data: Path
) -> None:
    path, reasons = untrusted
    code, stdout, _ = run("validate", "--calibration", path, "--data", data, "--json")
    assert code == 0
    payload = json.loads(stdout)
    assert payload["trusted"] is False and payload["warnings"] == reasons
    code, stdout, _ = run("validate", "--calibration", path, "--data", data)
    assert code == 0 and stdout.splitlines()[: len(reasons)] == [f"WARNING: {r}" for r in reasons]
    code, stdout, _ = run("validate", "--calibration", calibrated / "calibration.yaml", "--data", data, "--json")
    assert code == 0 and (json.loads(stdout)["trusted"], json.loads(stdout)["warnings"]) == (True, [])


def test_the_scene_shows_the_mark(untrusted: tuple[Path, list[str]], tmp_path: Path) -> None:
    path, reasons = untrusted
    scene = tmp_path / "scene.html"
    code, _, err = run("view", "--calibration", path, "--html", scene)
    assert code == 0, err
    page = scene.read_text(encoding="utf-8")
    start = page.index('<div id="mdhcal-untrusted">')
    box = page[start : page.index("</div>", start)]
    assert "<b>Not trustworthy</b>" in box
    assert "dd6 = " in reasons[0] and reasons[0].removeprefix("not trustworthy: ")[:40] in box
    from mdhcal.report._scene_overlay import legend_html

    assert "mdhcal-untrusted" not in legend_html("arm", [], [], [])  # a trusted calibration's legend has none


def test_an_update_built_on_an_untrusted_calibration_carries_the_mark(
    untrusted: tuple[Path, list[str]], data: Path, tmp_path: Path
) -> None:
    path, _ = untrusted
    out = tmp_path / "updated"
    code, _, err = run("update", "--calibration", path, "--data", data, "--out", out, "-q")
    assert code == 1
    one_error_line(err, "calibration not written, not trustworthy", "this update's prior", "--accept-untrusted")
    assert not out.exists()
    code, stdout, err = run(
        "update", "--calibration", path, "--data", data, "--out", out, "--accept-untrusted", "--json", "-q"
    )
    assert code == 0, err
    payload = json.loads(stdout)
    inherited = [p for p in payload["problems"] if p["code"] == "untrusted_prior"]
    assert len(inherited) == 1 and inherited[0]["reasons"] == list(mdhcal.load_calibration(path).untrusted)
    mark = f"not trustworthy: {inherited[0]['message']}"
    assert mark in payload["warnings"]
    assert mark in mdhcal.load_calibration(out / "calibration.yaml").untrusted  # the new set's file carries it
    report = (out / "report.html").read_text(encoding="utf-8")
    assert "this update&#x27;s prior, was itself written although not trustworthy" in report


def test_export_urdf_of_an_untrusted_calibration_warns(
    untrusted: tuple[Path, list[str]], calibrated: Path, tmp_path: Path
) -> None:
    """export-urdf wrote the URDF of an untrusted calibration without a word (validate and compensate warn)."""
    path, reasons = untrusted
    code, stdout, err = run("export-urdf", "--calibration", path, "-o", tmp_path / "robot.urdf")
    assert code == 0 and stdout.startswith("wrote ")
    (line,) = err.strip().splitlines()
    assert line.startswith(f"mdhcal: warning: {path}: this calibration was written with --accept-untrusted: ")
    assert reasons[0][:60] in line
    code, _, err = run("export-urdf", "--calibration", calibrated / "calibration.yaml", "-o", tmp_path / "good.urdf")
    assert code == 0 and err == ""
