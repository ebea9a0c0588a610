"""A calibration read back from its set (:func:`mdhcal.workflow.open_calibration`), and the jobs that take it.

The rules moved from cli/ into the library (issue 19): the set is checked when it is read, a bare file name
is the set's file, the set's own files are told from another run's, ``update`` records the file as the
parent, ``export_robot_urdf`` writes the set's run id, ``view`` draws a set's ``corrected.urdf`` or a robot
alone; and the job's progress lines are counted before the job (``calibrate_steps``, ``update_steps``).
"""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import numpy as np
import pytest

import mdhcal
from mdhcal.exceptions import InputError, OptionsError
from mdhcal.workflow import (
    SavedCalibration,
    calibrate_steps,
    export_robot_urdf,
    open_calibration,
    update,
    update_steps,
    view,
)


@pytest.fixture(scope="module")
def cell(tmp_path_factory) -> tuple[Path, mdhcal.MeasurementSet, list[str]]:
    """A calibration set written by the library (12 + 12 poses), its data, and the progress lines of the run."""
    folder = tmp_path_factory.mktemp("saved")
    robot = mdhcal.load_robot()
    mdhcal.simulate(robot, 12, split=True, seed=3).save(folder / "data.csv")
    data = mdhcal.load_measurements(folder / "data.csv", robot)  # with its '# target_offset_mm:' comment
    lines: list[str] = []
    run = mdhcal.calibrate(robot, data, progress=lines.append)
    run.write(folder / "calib", report=False, progress=lines.append)
    assert run.urdf_warning == ""  # a geometric calibration: corrected.urdf is its model, nothing to warn of
    return folder / "calib", data, lines


def test_open_calibration_reads_the_set_and_its_run_id(cell) -> None:
    folder, _, _ = cell
    saved = open_calibration(folder / "calibration.yaml")
    first = (folder / "corrected.urdf").read_text(encoding="utf-8").splitlines()[:3]
    assert saved.run_id is not None and any(saved.run_id in line for line in first)  # the id the URDF carries
    assert saved.path == folder / "calibration.yaml" and saved.untrusted == ()
    assert saved.calibration.corrected_table == mdhcal.load_calibration(folder / "calibration.yaml").corrected_table


def test_a_set_edited_by_hand_is_refused(cell, tmp_path: Path) -> None:
    folder, _, _ = cell
    copy = tmp_path / "calib"
    shutil.copytree(folder, copy)
    urdf = copy / "corrected.urdf"
    urdf.write_text(urdf.read_text(encoding="utf-8") + "<!-- edited -->\n", encoding="utf-8")
    with pytest.raises(InputError, match="corrected.urdf"):
        open_calibration(copy / "calibration.yaml")


def test_a_bare_name_is_the_sets_file_and_the_sets_own_files_are_told(cell, tmp_path: Path, monkeypatch) -> None:
    folder, _, _ = cell
    saved = open_calibration(folder / "calibration.yaml")
    monkeypatch.chdir(tmp_path)
    assert saved.file() == folder / "corrected.urdf"  # the default: the set's corrected.urdf
    assert saved.file("corrected.mdh.yaml") == folder / "corrected.mdh.yaml"
    (tmp_path / "corrected.urdf").write_text("<robot name='mine'/>", encoding="utf-8")
    assert saved.file("corrected.urdf") == Path("corrected.urdf")  # a file here is taken as given
    assert saved.file(tmp_path / "x" / "a.urdf") == tmp_path / "x" / "a.urdf"
    assert saved.wrote(folder / "corrected.urdf")
    assert not saved.wrote(tmp_path / "corrected.urdf")  # no run id: not this run's


def test_the_jobs_take_a_saved_calibration(cell, tmp_path: Path) -> None:
    folder, data, _ = cell
    saved = open_calibration(folder / "calibration.yaml")
    check = mdhcal.validate(saved, data)
    assert check.after.total.rmse == mdhcal.validate(saved.calibration, data).after.total.rmse
    refreshed = update(saved, data)
    assert refreshed.previous_path == folder / "calibration.yaml"  # recorded as the parent, as with path=
    exported = export_robot_urdf(saved, tmp_path / "robot.urdf")
    assert saved.run_id in (tmp_path / "robot.urdf").read_text(encoding="utf-8")
    assert exported.path == tmp_path / "robot.urdf"


def test_view_routes_a_robot_a_set_and_refuses_offsets_with_a_calibration(cell, tmp_path: Path) -> None:
    """The checks run before anything is drawn: each raises naming its option."""
    folder, data, _ = cell
    saved = open_calibration(folder / "calibration.yaml")
    with pytest.raises(OptionsError) as caught:
        view(saved, data, target_offsets=np.zeros((1, 3)))
    assert caught.value.option == "target_offsets"
    with pytest.raises(OptionsError, match="the data have 1 spheres but 2 offsets") as caught:
        view(mdhcal.load_robot(), data, target_offsets=np.zeros((2, 3)))  # a robot alone: nominal_view's rule
    assert caught.value.option == "target_offsets"
    bare = tmp_path / "bare"
    bare.mkdir()
    shutil.copy(folder / "calibration.yaml", bare / "calibration.yaml")
    alone = SavedCalibration(bare / "calibration.yaml", saved.calibration, saved.run_id)
    with pytest.raises(OptionsError, match="corrected.urdf, which does not exist") as caught:
        view(alone, data, nominal_urdf=tmp_path / "robot.urdf")  # a set's corrected.urdf: set_urdfs's rule
    assert caught.value.option == "nominal_urdf"


def test_the_progress_lines_are_counted_before_the_job(cell) -> None:
    folder, data, lines = cell
    assert len(lines) == calibrate_steps(data, report=False) == 3  # identify, validate, export
    assert calibrate_steps(data) == 4 and calibrate_steps(data.split()[0]) == 3  # + report; no validation rows
    assert calibrate_steps(data, mdhcal.CalibrationOptions(select="cv")) == 5
    steps: list[str] = []
    outcome = update(open_calibration(folder / "calibration.yaml"), data, progress=steps.append)
    outcome.write(folder.parent / "updated", progress=steps.append)
    assert len(steps) == update_steps(data) == 4  # update, compare, export, report
    assert update_steps(data.split()[0], report=False) == 2


def test_the_remarks_name_the_way_to_register_a_new_set_up(cell) -> None:
    folder, data, _ = cell
    calibration = mdhcal.load_calibration(folder / "calibration.yaml")
    fit = mdhcal.validate(calibration, data, rows="all")  # the identification rows are the fit's own
    assert fit.remarks() == ("these rows include identification poses: that part is the fit, not an independent check",)
    held = mdhcal.validate(calibration, data)
    assert held.remarks() == () and held.after.total.rmse * 10.0 < held.before.total.rmse
    # tracker-frame points the calibration fits ten times worse than the nominal model: another set-up
    worse = dataclasses.replace(held.evaluation, before=held.evaluation.after, after=held.evaluation.before)
    moved = dataclasses.replace(held, evaluation=worse, tracker_frame=True)
    assert moved.set_up_moved
    assert moved.remarks("--register-poses K") == (
        "the calibration is far worse than the nominal model on these points: if the tracker or the probe moved "
        "since the calibration session, --register-poses K registers this session (calibration frozen)",
    )
    assert "register=K registers this session" in moved.remarks()[0]  # a script's words: the option
