"""Class D: the rigid-equivalent URDF's inputs and outputs (export-urdf, validate --urdf-only, the library's
export_urdf): a UTF-16 URDF, a foreign or missing target, each one clear error line and no file written."""

from __future__ import annotations

from pathlib import Path

import pytest

import mdhcal
from mdhcal.exceptions import InputError, OutputError

from ..helpers import one_error_line, run


@pytest.fixture(scope="module")
def loaded(tmp_path_factory) -> Path:
    """A calibration with joint deflection (--gravity 2,3): its URDF is a rigid equivalent."""
    folder = tmp_path_factory.mktemp("rigid")
    data = folder / "data.csv"
    code, _, err = run(
        "simulate", "--poses", 30, "--split", "--payloads", "0,210", "--compliance", "--seed", 2, "-o", data, "-q"
    )
    assert code == 0, err
    code, _, err = run("identify", "--data", data, "--gravity", "2,3", "--out", folder / "calib", "--no-report", "-q")
    assert code == 0, err
    return folder


def test_a_utf16_urdf_for_urdf_only_is_one_error_line(loaded: Path) -> None:
    text = (loaded / "calib" / "corrected.urdf").read_text(encoding="utf-8")
    utf16 = loaded / "utf16.urdf"
    utf16.write_text(text, encoding="utf-16")
    calibration = loaded / "calib" / "calibration.yaml"
    code, out, err = run("validate", "--calibration", calibration, "--data", loaded / "data.csv", "--urdf-only", utf16)
    assert code == 1 and out == ""
    one_error_line(err, "utf16.urdf", "line 1", "not UTF-8 text (UTF-16?)")


def test_a_utf16_urdf_is_an_input_error_in_the_library(loaded: Path) -> None:
    utf16 = loaded / "robot16.urdf"
    utf16.write_text((loaded / "calib" / "corrected.urdf").read_text(encoding="utf-8"), encoding="utf-16")
    with pytest.raises(InputError, match=r"robot16\.urdf, line 1: not UTF-8 text"):
        mdhcal.Robot.from_urdf(utf16)


def test_the_library_export_refuses_a_foreign_file_and_keeps_it(loaded: Path) -> None:
    calibration = mdhcal.load_calibration(loaded / "calib" / "calibration.yaml")
    foreign = loaded / "notes.urdf"
    foreign.write_text("my own notes\n", encoding="utf-8")
    with pytest.raises(OutputError, match=r"notes\.urdf: exists and was not written by mdhcal"):
        mdhcal.export_urdf(calibration, foreign, payload_kg=210.0)
    assert foreign.read_text(encoding="utf-8") == "my own notes\n"
    mdhcal.export_urdf(calibration, foreign, payload_kg=210.0, force=True)
    assert "payload 210 kg" in foreign.read_text(encoding="utf-8")


def test_export_urdf_into_a_new_folder_creates_it(loaded: Path) -> None:
    target = loaded / "new" / "deeper" / "robot_210kg.urdf"
    code, out, err = run(
        "export-urdf", "--calibration", loaded / "calib" / "calibration.yaml", "--payload-kg", 210, "-o", target
    )
    assert code == 0, err
    assert out.startswith(f"wrote {target}: the rigid equivalent") and ".tmp-" not in out + err
    assert "payload 210 kg" in target.read_text(encoding="utf-8")


def test_export_urdf_force_still_replaces_a_foreign_file(loaded: Path) -> None:
    target = loaded / "theirs.urdf"
    target.write_text("theirs\n", encoding="utf-8")
    calibration = loaded / "calib" / "calibration.yaml"
    code, _, err = run("export-urdf", "--calibration", calibration, "-o", target)
    one_error_line(err, "theirs.urdf", "not written by mdhcal")
    assert code == 1 and target.read_text(encoding="utf-8") == "theirs\n"
    code, _, err = run("export-urdf", "--calibration", calibration, "-o", target, "--force")
    assert code == 0, err
    assert target.read_bytes() == (loaded / "calib" / "corrected.urdf").read_bytes()
