"""Class D: the rigid-equivalent URDF's inputs and outputs (export-urdf, validate --urdf-only, the library's
export_urdf): a UTF-16 URDF, a foreign or missing target, each one clear error line and no file written."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

import mdhcal
from mdhcal.exceptions import InputError, OutputError

from ..helpers import one_error_line, run

pytestmark = pytest.mark.slow  # a gravity calibration per module and several CLI runs: .ci/run's slow run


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


@pytest.mark.slow  # several seconds: the README's command leaves it to .ci/run's slow run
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


EDITS = [
    (r"  payload_kg: [0-9.]+\n", "  payload_kg: -3\n", "urdf_only.payload_kg", "finite number >= 0"),
    (r"  rmse_mm: [0-9.e-]+\n", "  rmse_mm: .nan\n", "urdf_only.rmse_mm", "finite number >= 0"),
    (r"  model: rigid equivalent\n", "  model: magic\n", "urdf_only.model", "model must be one of"),
    (r"    sample: \d+\n", "    sample: 0\n", "urdf_only.region.sample", "from 1 to 100000, got 0"),
    (r"    sample: \d+\n", "    sample: 100000000000\n", "urdf_only.region.sample", "from 1 to 100000"),
    (r"    sample: \d+\n", "    sample: 2000.5\n", "urdf_only.region.sample", "whole number"),
    (r"    joint_units: \[deg, ", "    joint_units: [mm, ", "urdf_only.region.joint_units", "mm for a prismatic"),
    (r"    joint_max: \[[-0-9.e]+, ", "    joint_max: [-500, ", "urdf_only.region", "joint_max is below joint_min"),
    (r"    joint_min: \[[-0-9.e]+, ", "    joint_min: [", "urdf_only.region.joint_min", "expected 6 numbers"),
]


@pytest.mark.parametrize(("pattern", "new", "field", "reason"), EDITS)
def test_a_hand_edited_urdf_only_block_is_one_error_line(
    tmp_path: Path, loaded: Path, pattern, new, field, reason
) -> None:
    folder = tmp_path
    text = (loaded / "calib" / "calibration.yaml").read_text(encoding="utf-8")
    block = text.index("\nurdf_only:\n")
    match = re.compile(pattern).search(text, block)
    assert match is not None, pattern
    edited = folder / "calibration.yaml"
    edited.write_text(text[: match.start()] + new + text[match.end() :], encoding="utf-8")
    line = text.count("\n", 0, match.start()) + 1
    target = folder / "robot_210kg.urdf"
    code, out, err = run("export-urdf", "--calibration", edited, "--payload-kg", 210, "-o", target)
    assert code == 1 and out == "" and not target.exists()
    one_error_line(err, f"{edited}, line {line}, field '{field}'", reason)


def test_urdf_only_with_another_urdf_says_so(loaded: Path) -> None:
    calibration = loaded / "calib" / "calibration.yaml"
    data = loaded / "data.csv"
    shipped = Path(mdhcal.__file__).parent / "data" / "kr210_r2700.urdf"
    code, out, err = run("validate", "--calibration", calibration, "--data", data, "--urdf-only", shipped)
    assert code == 0 and "Comprehensive RMSE" in out
    note = f"mdhcal: note: {shipped} is not this calibration's URDF (another run's, or not mdhcal's): scored as given"
    assert err.strip() == note
    code, _, err = run("validate", "--calibration", calibration, "--data", data, "--urdf-only")
    assert code == 0 and err == ""


def test_the_urdf_comment_names_the_payload_of_its_validation_figure(loaded: Path) -> None:
    record = yaml.safe_load((loaded / "calib" / "calibration.yaml").read_text(encoding="utf-8"))["urdf_only"]
    assert record["validation_rmse_mm"] is not None
    comment = (loaded / "calib" / "corrected.urdf").read_text(encoding="utf-8").splitlines()[2]
    figure = f"{record['validation_rmse_mm']:.3f} mm on the validation rows at {record['payload_kg']:g} kg"
    assert figure in comment, comment


@pytest.mark.parametrize("command", [("export-urdf", "--calibration", "CAL"), ("simulate", "--poses", "3")])
def test_an_empty_output_name_is_one_error_line(loaded: Path, command) -> None:
    argv = [str(loaded / "calib" / "calibration.yaml") if a == "CAL" else a for a in command]
    code, out, err = run(*argv, "-o", "")
    assert code == 1 and out == ""
    one_error_line(err, "the output file name is empty (give a file)")
