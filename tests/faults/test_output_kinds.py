"""Issue 21, class D: a single-file output replaces only a file of its own kind, never a set's file or measured data.

``view --html`` replaced a set's corrected.urdf, another set's calibration.yaml
and the demo's data.csv; ``--html cal/scene.html`` inside a set made the set
unusable. Each case here gives exit 1, one line naming the file and what it
is, and leaves every byte as it was. The kinds are told by the tests from
the file names mdhcal gives them, not by mdhcal's reader.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

import mdhcal
from mdhcal.exceptions import OutputError

from ..helpers import one_error_line, run, snapshot


@pytest.fixture(autouse=True)
def _fast_scene(monkeypatch: pytest.MonkeyPatch) -> None:
    """A small page for the meshcat scene (a real one takes seconds); the scene's own marks are still added."""
    import mdhcal.report.scene

    def fake(path, scene):
        Path(path).write_text("<!DOCTYPE html>\n<html><body>scene</body></html>\n", encoding="utf-8")
        return Path(path)

    monkeypatch.setattr(mdhcal.report.scene, "write_static_html", fake)


@pytest.fixture
def cal(calibrated: Path, tmp_path: Path) -> Path:
    """A copy of a complete set (identify's, with its manifest) in this test's folder."""
    out = tmp_path / "cal"
    shutil.copytree(calibrated, out)
    assert (out / "manifest.yaml").is_file()
    return out


def writer(command: str, cal: Path, data: Path, target: Path) -> tuple[object, ...]:
    """The command line that writes ``target`` as ``command``'s single-file output."""
    calibration = cal / "calibration.yaml"
    return {
        "view": ("view", "--calibration", calibration, "--html", target),
        "export-urdf": ("export-urdf", "--calibration", calibration, "-o", target),
        "compensate": ("compensate", "--calibration", calibration, "--targets", data, "-o", target),
        "simulate": ("simulate", "--poses", 3, "-o", target, "-q"),
        "plan-poses": ("plan-poses", "--n", 5, "--pool", 50, "-o", target, "-q"),
    }[command]


COMMANDS = ("view", "export-urdf", "compensate", "simulate", "plan-poses")


@pytest.mark.parametrize("member", ["calibration.yaml", "corrected.urdf", "corrected.mdh.yaml", "manifest.yaml"])
@pytest.mark.parametrize("command", COMMANDS)
def test_no_output_replaces_a_file_of_a_set_even_with_force(
    command: str, member: str, cal: Path, data: Path, tmp_path: Path
) -> None:
    other = tmp_path / "other"
    shutil.copytree(cal, other)  # another set: its files are refused as much as those of the set in use
    target = other / member
    before = snapshot(other)
    for force in ((), ("--force",)):
        code, _, err = run(*writer(command, cal, data, target), *force)
        assert code == 1, err
        one_error_line(err, str(target), "of the mdhcal set other/", "choose a file outside the set")
        assert snapshot(other) == before


@pytest.mark.parametrize("command", COMMANDS)
def test_no_output_joins_the_folder_of_a_set(command: str, cal: Path, data: Path) -> None:
    """A scene written into a set's folder made the set unusable: identify could no longer replace it."""
    before = snapshot(cal)
    code, _, err = run(*writer(command, cal, data, cal / "scene.html"))
    assert code == 1, err
    one_error_line(err, str(cal / "scene.html"), "lies in the folder of the mdhcal set cal/", "outside the set")
    assert snapshot(cal) == before


def test_the_files_of_a_set_without_manifest_are_refused_too(cal: Path, data: Path, tmp_path: Path) -> None:
    """A set written by mdhcal 0.4.0 (no manifest) is told by its files that carry one run id."""
    old = tmp_path / "old"
    shutil.copytree(cal, old)
    (old / "manifest.yaml").unlink()
    before = snapshot(old)
    for member in ("corrected.urdf", "calibration.yaml"):
        code, _, err = run(*writer("view", cal, data, old / member), "--force")
        assert code == 1, err
        one_error_line(err, str(old / member), "of the mdhcal set old/")
    assert snapshot(old) == before


@pytest.mark.parametrize(
    ("command", "loose", "what"),
    [
        ("view", "calibration.yaml", "is an mdhcal calibration, not an mdhcal 3-D scene"),
        ("view", "corrected.urdf", "is a URDF written by mdhcal, not an mdhcal 3-D scene"),
        ("export-urdf", "calibration.yaml", "is an mdhcal calibration, not a URDF written by mdhcal"),
        ("simulate", "corrected.mdh.yaml", "is an MD-H table written by mdhcal, not simulated data"),
        ("compensate", "corrected.urdf", "is a URDF written by mdhcal, not corrected commands"),
    ],
)
def test_a_file_of_another_kind_outside_a_set_is_refused_even_with_force(
    command: str, loose: str, what: str, cal: Path, data: Path, tmp_path: Path
) -> None:
    """A set's file copied out of it is still what it is: only its own kind's writer replaces it."""
    target = tmp_path / "loose" / f"copy-{loose}"
    target.parent.mkdir()
    shutil.copy(cal / loose, target)
    before = target.read_bytes()
    code, _, err = run(*writer(command, cal, data, target), "--force")
    assert code == 1, err
    one_error_line(err, str(target), what)
    assert target.read_bytes() == before


@pytest.mark.parametrize("command", ["view", "simulate", "compensate"])
def test_measured_data_are_never_replaced_even_with_force(command: str, cal: Path, data: Path, tmp_path: Path) -> None:
    measured = tmp_path / "tracker.csv"  # the tracker's own file: no mdhcal comment
    rows = [line for line in data.read_text(encoding="utf-8").splitlines() if not line.startswith("#")]
    measured.write_text("\n".join(rows) + "\n", encoding="utf-8")
    before = measured.read_bytes()
    code, _, err = run(*writer(command, cal, data, measured), "--force")
    assert code == 1, err
    one_error_line(err, str(measured), "is measured data", "never replaces measured data")
    assert measured.read_bytes() == before


@pytest.mark.parametrize(("command", "name"), [("view", "scene.html"), ("export-urdf", "robot.urdf")])
def test_a_file_of_its_own_kind_is_replaced_without_force(
    command: str, name: str, cal: Path, data: Path, tmp_path: Path
) -> None:
    target = tmp_path / "outputs" / name
    for _ in range(2):
        code, _, err = run(*writer(command, cal, data, target))
        assert code == 0, err
    assert sorted(p.name for p in target.parent.iterdir()) == [name]


def test_a_foreign_file_needs_force_and_is_named_so(cal: Path, data: Path, tmp_path: Path) -> None:
    target = tmp_path / "notes.html"
    target.write_text("<p>my notes</p>\n", encoding="utf-8")
    code, _, err = run(*writer("view", cal, data, target))
    assert code == 1
    one_error_line(err, str(target), "was not written by mdhcal view", "--force")
    assert run(*writer("view", cal, data, target), "--force")[0] == 0


def test_the_library_view_refuses_a_file_of_a_set(cal: Path) -> None:
    calibration = mdhcal.load_calibration(cal / "calibration.yaml")
    before = snapshot(cal)
    with pytest.raises(OutputError, match="corrected.urdf: is a URDF written by mdhcal of the mdhcal set cal/"):
        mdhcal.view(calibration, html=cal / "corrected.urdf", force=True)
    assert snapshot(cal) == before


@pytest.mark.parametrize(
    ("text", "measured"),
    [
        ("pose,q1_deg,q2_deg,x_mm,y_mm,z_mm\nP1,1,2,3,4,5\n", True),
        ("# frame: tracker\npose,q1_deg,x1_mm,y1_mm,z1_mm,x2_mm,y2_mm,z2_mm\nP1,1,2,3,4,5,6,7\n", True),
        ("q1_deg,q2_deg,x_m,y_m,z_m\n1,2,3,4,5\n", True),
        ("pose,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg\nT1,1,2,3,4,5,6\n", False),  # TCP targets to compensate
        ("pose,q1_deg,q2_deg\nT1,1,2\n", False),  # joint targets
        ("x_mm;y_mm;z_mm\n1;2;3\n", False),
    ],
)
def test_measured_data_are_told_by_their_header(text: str, measured: bool, tmp_path: Path) -> None:
    from mdhcal._file_kinds import MEASURED, kind_of

    path = tmp_path / "file.csv"
    path.write_text(text, encoding="utf-8")
    assert (kind_of(path) is MEASURED) is measured


def test_a_tcp_pose_file_is_replaced_with_force_only(cal: Path, data: Path, tmp_path: Path) -> None:
    target = tmp_path / "program.csv"
    target.write_text("pose,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg\nT1,1000,0,1500,0,90,0\n", encoding="utf-8")
    code, _, err = run(*writer("compensate", cal, data, target))
    assert code == 1
    one_error_line(err, str(target), "was not written by mdhcal compensate", "--force")
    assert run(*writer("compensate", cal, data, target), "--force")[0] == 0


def test_a_set_does_not_replace_a_folder_of_single_file_outputs(cal: Path, data: Path, tmp_path: Path) -> None:
    """A folder that holds only a scene (view --html) is no earlier set: identify leaves it alone."""
    folder = tmp_path / "scenes"
    assert run(*writer("view", cal, data, folder / "scene.html"))[0] == 0
    before = snapshot(folder)
    code, _, err = run("identify", "--data", data, "--out", folder, "--no-report", "-q")
    assert code == 1
    one_error_line(err, str(folder), "files mdhcal wrote that are no set (scene.html)", "refusing to replace")
    assert snapshot(folder) == before
