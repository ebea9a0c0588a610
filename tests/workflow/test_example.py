"""``mdhcal.workflow.write_example``: the documentation's files from the package, never over a user's file."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from mdhcal import load_measurements, load_robot
from mdhcal.exceptions import OutputError
from mdhcal.model.loading import widen_limits
from mdhcal.workflow import EXAMPLE_FILES, write_example

from ..tiago import BASE_FRAME, DATA, TIP_FRAME, TRAIN, VALIDATION, convert


def test_the_files_are_written_and_read_as_models_and_data(tmp_path: Path) -> None:
    written = write_example(tmp_path / "ex")
    assert [f.path.name for f in written] == [name for name, _, _ in EXAMPLE_FILES] and all(f.written for f in written)
    robot = load_robot(tmp_path / "ex" / "kr210_r2700_controller.mdh.yaml")
    assert robot.table.controller_map is not None and not robot.table.controller_map.is_identity
    tiago = load_robot(tmp_path / "ex" / "tiago_48_schunk.urdf", base_frame=BASE_FRAME, tip_frame=TIP_FRAME)
    data = load_measurements(tmp_path / "ex" / "tiago_2021-11-30.csv", widen_limits(tiago.table, margin_mm=1.0))
    assert data.q.shape == (37, 8)


@pytest.mark.parametrize(("shipped", "raw"), [("tiago_2021-11-30.csv", TRAIN), ("tiago_2021-11-26.csv", VALIDATION)])
def test_the_shipped_tiago_data_are_the_published_files_converted(tmp_path: Path, shipped: str, raw: str) -> None:
    """An independent conversion of the published file (tests/tiago.py) reads to the same numbers."""
    write_example(tmp_path / "ex")
    tiago = load_robot(tmp_path / "ex" / "tiago_48_schunk.urdf", base_frame=BASE_FRAME, tip_frame=TIP_FRAME)
    mine = convert(DATA / raw, tmp_path / "mine.csv", tiago.table.joint_names)
    table = widen_limits(tiago.table, margin_mm=1.0)  # the torso sits up to 0.2 mm past its limit in the data
    a, b = load_measurements(tmp_path / "ex" / shipped, table), load_measurements(mine, table)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.points, b.points)


def test_a_second_call_keeps_the_same_files_and_a_changed_file_is_refused(tmp_path: Path) -> None:
    write_example(tmp_path)
    again = write_example(tmp_path)
    assert not any(f.written for f in again)
    mine = tmp_path / "tiago_2021-11-26.csv"
    mine.write_text("my own data\n", encoding="utf-8")
    (tmp_path / "kr210_r2700.urdf").unlink()
    with pytest.raises(OutputError, match="tiago_2021-11-26.csv.*never replaces a file"):
        write_example(tmp_path)
    assert mine.read_text(encoding="utf-8") == "my own data\n"
    assert not (tmp_path / "kr210_r2700.urdf").exists()  # refused before anything is written


def test_a_link_is_never_followed(tmp_path: Path) -> None:
    outside = tmp_path / "outside.urdf"
    outside.write_text("keep\n", encoding="utf-8")
    (tmp_path / "ex").mkdir()
    os.symlink(outside, tmp_path / "ex" / "kr210_r2700.urdf")
    with pytest.raises(OutputError, match="not a regular file"):
        write_example(tmp_path / "ex")
    assert outside.read_text(encoding="utf-8") == "keep\n"
