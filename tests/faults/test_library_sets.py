"""The library reads a set as the command line does: ``mdhcal.load_calibration`` refuses a calibration file
edited since its set was written, and one left in the folder of a run that did not finish (a save killed
before its swap leaves ``OUT.tmp-ID/`` holding a complete calibration.yaml without the manifest)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

import mdhcal
from mdhcal.exceptions import InputError

from ..helpers import run


def test_load_calibration_refuses_a_file_edited_since_its_set_was_written(calibrated: Path, tmp_path: Path) -> None:
    """The command line refused the edited file (validate, compensate); mdhcal.load_calibration read it."""
    edited = tmp_path / "calib"
    shutil.copytree(calibrated, edited)
    path = edited / "calibration.yaml"
    text = path.read_text(encoding="utf-8")
    assert "std: 0." in text
    path.write_text(text.replace("std: 0.", "std: 9.", 1), encoding="utf-8")
    with pytest.raises(InputError, match="changed since mdhcal wrote the set"):
        mdhcal.load_calibration(path)
    code, _, err = run("validate", "--calibration", path, "--data", edited / "nope.csv")
    assert code == 1 and "changed since mdhcal wrote the set" in err  # the command line, for comparison
    mdhcal.load_calibration(calibrated / "calibration.yaml")  # the untouched set still reads


@pytest.mark.parametrize("kind", ["tmp", "old"])
def test_load_calibration_refuses_the_folder_of_an_unfinished_run(kind: str, calibrated: Path, tmp_path: Path) -> None:
    left = tmp_path / f"calib.{kind}-20261222T094515Z-6f920e"
    shutil.copytree(calibrated, left)
    (left / "manifest.yaml").unlink()  # a save killed before it wrote the manifest and swapped
    with pytest.raises(InputError, match="the folder of a run that did not finish") as caught:
        mdhcal.load_calibration(left / "calibration.yaml")
    assert caught.value.path == left / "calibration.yaml" and "read the set in calib (" in str(caught.value)
    code, _, err = run("validate", "--calibration", left / "calibration.yaml", "--data", tmp_path / "nope.csv")
    assert code == 1 and err.count("\n") == 1 and "did not finish" in err
