"""The library's two plain writers, mdhcal.save_measurements and mdhcal.save_mdh_yaml, follow the rules of every
other output: they wrote through a symbolic link and over any file (measured data, a calibration, your notes)."""

from __future__ import annotations

from pathlib import Path

import pytest

import mdhcal
from mdhcal.exceptions import OutputError


@pytest.fixture(scope="module")
def measured(data: Path):
    return mdhcal.load_measurements(data, mdhcal.load_robot())


def _writers(measured):
    table = mdhcal.load_robot().table
    return {
        "save_measurements": lambda path, **kw: mdhcal.save_measurements(measured, path, **kw),
        "save_mdh_yaml": lambda path, **kw: mdhcal.save_mdh_yaml(table, path, **kw),
    }


@pytest.mark.parametrize("writer", ["save_measurements", "save_mdh_yaml"])
def test_a_plain_writer_never_writes_through_a_link_or_over_a_file_it_did_not_write(
    writer: str, measured, data: Path, calibrated: Path, tmp_path: Path
) -> None:
    save = _writers(measured)[writer]
    notes = tmp_path / "notes.txt"
    notes.write_text("mine\n", encoding="utf-8")
    link = tmp_path / "link.csv"
    link.symlink_to(notes)
    for target in (link, notes):
        with pytest.raises(OutputError, match="symbolic link|not written by mdhcal"):
            save(target)
    with pytest.raises(OutputError, match="symbolic link"):
        save(link, force=True)  # not even with force
    assert notes.read_text(encoding="utf-8") == "mine\n" and link.is_symlink()
    tracker = tmp_path / "tracker.csv"  # a tracker's file: the simulated one without mdhcal's first comment
    lines = data.read_text(encoding="utf-8").splitlines(keepends=True)
    tracker.write_text("".join(line for line in lines if not line.startswith("# simulated")), encoding="utf-8")
    before = tracker.read_bytes()
    with pytest.raises(OutputError, match="mdhcal never replaces measured data"):
        save(tracker, force=True)  # measured data: never
    assert tracker.read_bytes() == before
    with pytest.raises(OutputError):
        save(calibrated / "calibration.yaml", force=True)  # a file of a set: never
    save(notes, force=True)  # a file mdhcal did not write: on request
    assert notes.read_text(encoding="utf-8") != "mine\n"
    fresh = tmp_path / "fresh.out"
    save(fresh)
    assert fresh.is_file() and sorted(p.name for p in tmp_path.iterdir()) == [
        "fresh.out",
        "link.csv",
        "notes.txt",
        "tracker.csv",
    ]


def test_export_urdf_replaces_its_own_file_and_refuses_what_no_robot_carries(
    measured, calibrated: Path, tmp_path: Path
) -> None:
    """mdhcal.export_urdf wrote no run comment, so a second export to the same file was refused as 'not written
    by mdhcal'; a payload of -1 or NaN kg and 500 deg C were ignored for a geometric calibration (the command
    line refuses them), and a calibration run was refused (temperature_c: an AttributeError)."""
    calibration = mdhcal.load_calibration(calibrated / "calibration.yaml")
    target = tmp_path / "robot.urdf"
    mdhcal.export_urdf(calibration, target)
    mdhcal.export_urdf(calibration, target)  # its own file: replaced
    assert "<!-- mdhcal run: " in target.read_text(encoding="utf-8")
    for keywords, field in [
        ({"payload_kg": -1.0}, "payload_kg"),
        ({"payload_kg": float("nan")}, "payload_kg"),
        ({"temperature_c": 500.0}, "temperature_c"),
        ({"temperature_c": "20"}, "temperature_c"),
    ]:
        with pytest.raises(mdhcal.InputError) as caught:
            mdhcal.export_urdf(calibration, tmp_path / "never.urdf", **keywords)
        assert caught.value.field == field
    assert not (tmp_path / "never.urdf").exists()
    run = mdhcal.calibrate(mdhcal.load_robot(), measured)
    mdhcal.export_urdf(run, tmp_path / "run.urdf", temperature_c=20.0)  # as every other job takes a run
    assert (tmp_path / "run.urdf").is_file()
