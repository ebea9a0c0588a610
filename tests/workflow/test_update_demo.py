"""The update and demo jobs from a script: the same files as ``mdhcal update`` and ``mdhcal demo``, and the refusals."""

from __future__ import annotations

import dataclasses
import hashlib
import re
from pathlib import Path

import numpy as np
import pytest

import mdhcal
from mdhcal.exceptions import ImpossibleData, OptionsError
from tests.helpers import manifest_names
from tests.helpers import run as run_cli


def _without_run_id(path: Path) -> list[str]:
    """The file's lines but those of the run (its id, its time)."""
    text = path.read_text(encoding="utf-8")
    text = re.sub(r"\d{4}-\d\d-\d\d[T ]\d\d:\d\d(:\d\d\+00:00| UTC)", "TIME", text)
    return [line for line in text.splitlines() if "mdhcal run:" not in line and "run_id" not in line]


@pytest.fixture(scope="module")
def previous_and_new(tmp_path_factory) -> tuple[Path, Path]:
    """(a 30-pose calibration of the Table 5 robot, 8 + 8 new poses of it)."""
    root = tmp_path_factory.mktemp("update")
    assert run_cli("simulate", "--poses", 30, "--seed", 21, "-o", root / "d.csv", "-q")[0] == 0
    code, _, err = run_cli("identify", "--data", root / "d.csv", "--out", root / "calib", "--no-report", "-q")
    assert code == 0, err
    assert run_cli("simulate", "--poses", 8, "--split", "--seed", 5, "-o", root / "new.csv", "-q")[0] == 0
    return root / "calib" / "calibration.yaml", root / "new.csv"


def test_update_saves_the_files_of_the_command_line(previous_and_new, tmp_path: Path) -> None:
    previous, new = previous_and_new
    table = mdhcal.load_calibration(previous).nominal_table
    run = mdhcal.update(previous, mdhcal.load_measurements(new, table))
    assert run.n_poses == 8 and run.on_validation is not None and run.untrusted == ()
    # the parent record is the previous file's hash, computed here from its bytes
    assert run.calibration.provenance.parent.sha256 == hashlib.sha256(previous.read_bytes()).hexdigest()
    files = run.save(tmp_path / "library")
    code, _, err = run_cli("update", "--calibration", previous, "--data", new, "--out", tmp_path / "cli", "-q")
    assert code == 0, err
    assert sorted(p.name for p in files.values()) == sorted(mdhcal.workflow.OUTPUT_NAMES)
    for kind, written in files.items():
        if kind == "manifest":  # the SHA-256 of files that differ in their run id: the same files listed
            expected = sorted(p.name for p in files.values() if p.name != written.name)
            assert manifest_names(written) == manifest_names(tmp_path / "cli" / written.name) == expected
            continue
        assert _without_run_id(written) == _without_run_id(tmp_path / "cli" / written.name), kind


def test_a_chain_of_update_jobs_keeps_the_prior_of_what_the_new_poses_cannot_see(previous_and_new, tmp_path) -> None:
    previous, new = previous_and_new
    first = mdhcal.load_calibration(previous)
    data = mdhcal.load_measurements(new, first.nominal_table)
    once = mdhcal.update(previous, data)
    twice = mdhcal.update(once.save(tmp_path / "once")["calibration"], data)
    unseen = [n for n in once.result.held if n in first.covariance.names]
    assert unseen  # 4 update poses cannot see every parameter
    k_first = [first.covariance.names.index(n) for n in unseen]
    for run in (once, twice):
        covariance = run.calibration.covariance
        assert set(first.covariance.names) <= set(covariance.names)
        k = [covariance.names.index(n) for n in unseen]
        expected = first.covariance.matrix[np.ix_(k_first, k_first)]  # read from the first file
        np.testing.assert_allclose(covariance.matrix[np.ix_(k, k)], expected, rtol=1e-12)


def test_update_refuses_points_in_mm_read_as_metres_and_writes_nothing(previous_and_new, tmp_path: Path) -> None:
    previous, new = previous_and_new
    calibration = mdhcal.load_calibration(previous)
    data = mdhcal.load_measurements(new, calibration.nominal_table)
    scaled = dataclasses.replace(data, points=data.points * 1000.0)
    with pytest.raises(ImpossibleData) as refused:
        mdhcal.update(calibration, scaled, path=previous)
    assert refused.value.findings and str(new) in str(refused.value)
    with pytest.raises(OptionsError, match="method"):
        mdhcal.update(calibration, data, method="newton")
    with pytest.raises(mdhcal.InputError, match="no update rows"):
        mdhcal.update(calibration, data.split()[1], path=previous)


def _set_lines(folder: Path, name: str) -> list[str]:
    """The lines of a demo file, its folder written OUT and the data's hash (of a file with the run id) checked."""
    lines = [line.replace(str(folder), "OUT") for line in _without_run_id(folder / name)]
    digest = hashlib.sha256((folder / "data.csv").read_bytes()).hexdigest()
    return [line.replace(digest, "DATA_SHA256") for line in lines]


def test_demo_writes_the_set_of_the_command_line(tmp_path: Path) -> None:
    demo = mdhcal.demo(tmp_path / "lib", seed=3)  # a folder name as long as "cli": YAML wraps a long path
    code, _, err = run_cli("demo", "--out", tmp_path / "cli", "--seed", 3, "-q")
    assert code == 0, err
    names = {"data.csv", "true_errors.yaml", *mdhcal.workflow.OUTPUT_NAMES, "scene.html"}
    assert {p.name for p in demo.files.values()} == names
    assert {p.name for p in (tmp_path / "cli").iterdir()} == names
    for name in ("data.csv", "true_errors.yaml", "calibration.yaml", "corrected.mdh.yaml", "corrected.urdf"):
        library, cli = (_set_lines(tmp_path / folder, name) for folder in ("lib", "cli"))
        assert library == cli, name
    assert demo.calibration_run.n_validation == 50 and demo.calibration_run.n_identification == 50
