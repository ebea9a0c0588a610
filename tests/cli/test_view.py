"""``mdhcal view`` and the scene.html of ``identify``: the URDF files drawn, pose by pose."""

from __future__ import annotations

import base64
import json
import re
from pathlib import Path

import numpy as np
import pytest
import umsgpack

from mdhcal import default_model_path
from mdhcal.report._scene_overlay import OVERLAY_MARK

from ..helpers import run


@pytest.fixture(scope="module")
def data(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("sim") / "data.csv"  # 10 identification + 10 validation poses
    assert run("simulate", "--poses", 10, "--split", "--seed", 3, "-o", path, "-q")[0] == 0
    return path


@pytest.fixture(scope="module")
def identified(data: Path, tmp_path_factory) -> Path:
    """The output folder of one identification of ``data`` (with its report and scene)."""
    out = tmp_path_factory.mktemp("calib") / "calib"
    code, _, stderr = run("identify", "--data", data, "--out", out, "-q")
    assert code == 0, stderr
    return out


def _scene_data(html: str) -> dict:
    found = re.search(r'<script type="application/json" id="mdhcal-scene-data">(.*?)</script>', html, re.S)
    assert found, "no pose data in the page"
    return json.loads(found.group(1).replace("<\\/", "</"))


def _set_objects(html: str) -> set[str]:
    commands = [
        umsgpack.unpackb(base64.b64decode(b))
        for b in re.findall(r"data:application/octet-binary;base64,([^\"]+)", html)
    ]
    return {c["path"] for c in commands if c["type"] == "set_object"}


def test_view_draws_the_corrected_urdf_file_beside_the_calibration(identified: Path, tmp_path: Path) -> None:
    # a copy of the run whose corrected.urdf has one more visual (a box on the flange) than mdhcal writes
    run_copy = tmp_path / "run"
    run_copy.mkdir()
    (run_copy / "calibration.yaml").write_bytes((identified / "calibration.yaml").read_bytes())
    text = (identified / "corrected.urdf").read_text(encoding="utf-8")
    flange = text.index('<link name="flange">') + len('<link name="flange">')
    extra = '<visual><geometry><box size="0.3 0.3 0.3"/></geometry></visual>'
    (run_copy / "corrected.urdf").write_text(text[:flange] + extra + text[flange:], encoding="utf-8")
    html = tmp_path / "scene.html"
    assert run("view", "--calibration", run_copy / "calibration.yaml", "--html", html)[0] == 0
    page = html.read_text(encoding="utf-8")
    drawn = {p for p in _set_objects(page) if p.startswith("/meshcat/calibration/corrected/")}
    assert len(drawn) == text.count("<visual") + 1  # every visual of the file, the extra box too
    assert OVERLAY_MARK in page and "different visuals" in page  # the generated nominal URDF has one fewer


def test_view_writes_every_pose_and_opens_at_pose(identified: Path, data: Path, tmp_path: Path) -> None:
    html = tmp_path / "scene" / "scene.html"
    code, stdout, err = run(
        "view",
        "--calibration",
        identified / "calibration.yaml",
        "--data",
        data,
        "--pose",
        "V003",
        "--magnify",
        7,
        "--html",
        html,
    )
    assert code == 0, err
    assert stdout == f"wrote {html}\n"
    text = html.read_text()
    assert "<!DOCTYPE html>" in text[:200] and not re.search(r"<script[^>]*\bsrc\s*=", text, re.IGNORECASE)
    scene = _scene_data(text)
    ids = [p["id"] for p in scene["poses"]]
    assert len(ids) == 20 and ids[scene["start"]] == "V003"
    assert "difference from the nominal \u00d77" in text
    code, _, _ = run(
        "view", "--calibration", identified / "calibration.yaml", "--data", data, "--pose", 2, "--html", html
    )
    assert code == 0 and _scene_data(html.read_text())["start"] == 1  # a 1-based row
    bare = tmp_path / "bare.html"
    assert run("view", "--calibration", identified / "calibration.yaml", "--html", bare)[0] == 0
    assert [p["id"] for p in _scene_data(bare.read_text())["poses"]] == ["home"]
    code, _, err = run("view", "--data", data, "--pose", "nope", "--html", bare)
    assert code == 2 and "no pose 'nope'" in err


def test_view_options_are_checked(identified: Path, tmp_path: Path) -> None:
    calibration = identified / "calibration.yaml"
    code, _, err = run("view", "--calibration", calibration, "--urdf", "robot.urdf", "--html", tmp_path / "a.html")
    assert code == 2 and "--urdf" in err and "--base-frame" in err
    code, _, err = run(
        "view", "--calibration", calibration, "--package-dir", tmp_path / "none", "--html", tmp_path / "a.html"
    )
    assert code == 1 and "package folder does not exist" in err and "none" in err
    code, _, err = run("view", "--calibration", calibration, "--magnify", 0, "--html", tmp_path / "a.html")
    assert code == 2 and "--magnify" in err


def test_view_serves_until_ctrl_c(identified: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import mdhcal.report.scene
    import mdhcal.report.serving

    calls: dict[str, object] = {}

    def fake_open(scene, *, host, open_browser=False):
        calls["scene"], calls["host"] = scene, host
        print("meshcat viewer: http://127.0.0.1:7000/static/")
        return "vis"

    def interrupt(_seconds: float) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(mdhcal.report.scene, "open_viewer", fake_open)
    monkeypatch.setattr(mdhcal.report.scene, "close_viewer", lambda vis: calls.setdefault("closed", vis))
    monkeypatch.setattr(mdhcal.report.serving.time, "sleep", interrupt)
    code, stdout, err = run("view", "--calibration", identified / "calibration.yaml")
    assert code == 0 and "http://127.0.0.1" in stdout and "Ctrl-C" in err
    assert calls["closed"] == "vis" and calls["host"] == "127.0.0.1"
    scene = calls["scene"]
    assert scene.pose_ids == ("home",) and scene.measured is None
    assert scene.corrected.placements.shape == (1, len(scene.corrected.visuals), 4, 4)
    np.testing.assert_allclose(scene.corrected.placements[0, 0], scene.nominal.placements[0, 0], atol=1e-12)
    code, _, err = run("view", "--calibration", identified / "calibration.yaml", "--model", default_model_path())
    assert code == 2 and "--calibration" in err
