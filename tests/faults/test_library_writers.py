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
