"""Tracker exports (Leica, SpatialAnalyzer, a column map) joined with joint files, as mdhcal's measurement CSV."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
import pytest

from mdhcal import load_measurements, load_robot
from mdhcal.exceptions import InputError
from mdhcal.measurements import import_tracker, parse_column_map, read_export

LEICA = (
    "Point ID;X  [mm];Y  [mm];Z  [mm];Q0;Q1;Q2;Q3;Temperature  [°C];Pressure  [hPa];Humidity  [%]\n"
    "P1;1234,5;-20,25;1500,0;1;0;0;0;21,5;1013,2;40\n"
    "P2;1300;10;1400;0,7071068;0,7071068;0;0;21,6;1013,1;41\n"
)
JOINTS = "pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\nP2,1,2,3,4,5,6\nP1,0,0,0,0,30,0\n"


def _rows(text: str) -> list[dict[str, str]]:
    return list(csv.DictReader(io.StringIO("\n".join(line for line in text.splitlines() if not line.startswith("#")))))


@pytest.fixture()
def files(tmp_path: Path) -> tuple[Path, Path]:
    export, joints = tmp_path / "leica.csv", tmp_path / "joints.csv"
    export.write_bytes(LEICA.encode("latin-1"))  # the degree sign as one Latin-1 byte, as Windows tools write it
    joints.write_text(JOINTS, encoding="utf-8")
    return export, joints


def test_a_latin1_leica_export_with_decimal_commas_is_joined_by_pose_id(files) -> None:
    joined = import_tracker(*files)
    assert joined.join == "id" and joined.export.encoding == "latin-1"
    rows = _rows(joined.text)
    assert [r["pose"] for r in rows] == ["P1", "P2"]
    assert [r["q5_deg"] for r in rows] == ["30", "5"]  # P1's joints come from the joint file's second row
    assert float(rows[0]["x_mm"]) == 1234.5 and float(rows[0]["y_mm"]) == -20.25
    assert [float(rows[1][k]) for k in ("qw", "qx", "qy", "qz")] == [0.7071068, 0.7071068, 0.0, 0.0]
    assert float(rows[0]["temp_c"]) == 21.5 and float(rows[1]["pressure_hpa"]) == 1013.1
    assert "# frame: tracker" in joined.text.splitlines()


def test_units_in_the_header_are_converted(tmp_path: Path) -> None:
    export = tmp_path / "sa.csv"
    export.write_text(
        "Point Name,X (m),Y (in),Z (m),Temperature (F),Pressure (mmHg)\nA,1.5,10,0.25,68,760\n", encoding="utf-8"
    )
    table = read_export(export, preset="spatialanalyzer")
    np.testing.assert_allclose([table.values[k][0] for k in "xyz"], [1500.0, 254.0, 250.0])
    assert table.values["temp"][0] == pytest.approx(20.0)  # (68 - 32) * 5 / 9
    assert table.values["pressure"][0] == pytest.approx(1013.25, abs=0.01)  # one standard atmosphere


def test_a_column_map_names_any_layout_and_the_result_reads_as_measurements(tmp_path: Path) -> None:
    robot = load_robot()
    q_deg = np.array([[10.0, -20.0, 30.0, 5.0, 40.0, 0.0], [-15.0, 10.0, 20.0, -5.0, 60.0, 10.0]])
    export, joints = tmp_path / "points.txt", tmp_path / "q.csv"
    export.write_text("Nr\tEast [m]\tNorth [m]\tUp [m]\n1\t2.0\t0.1\t1.5\n2\t1.9\t-0.2\t1.4\n", encoding="utf-8")
    joints.write_text(
        "q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\n" + "\n".join(",".join(map(str, q)) for q in q_deg) + "\n",
        encoding="utf-8",
    )
    columns = parse_column_map("pose=Nr,x=East [m],y=North,z=Up")
    joined = import_tracker(export, joints, columns=columns)
    assert joined.join == "rows"
    out = joined.save(tmp_path / "data.csv")
    data = load_measurements(out, robot)
    np.testing.assert_allclose(data.q, np.radians(q_deg))
    np.testing.assert_allclose(data.points[:, 0], [[2.0, 0.1, 1.5], [1.9, -0.2, 1.4]])


def test_an_xlsx_joint_file_is_read_from_its_first_sheet(files, tmp_path: Path) -> None:
    openpyxl = pytest.importorskip("openpyxl")
    book = openpyxl.Workbook()
    book.active.append(["pose", "q1_deg", "q2_deg", "q3_deg", "q4_deg", "q5_deg", "q6_deg"])
    book.active.append(["P1", 0, 0, 0, 0, 30, 0])
    book.active.append(["P2", 1, 2, 3, 4, 5, 6.5])
    book.create_sheet("notes").append(["not read"])
    book.save(tmp_path / "joints.xlsx")
    rows = _rows(import_tracker(files[0], tmp_path / "joints.xlsx").text)
    assert [float(rows[1][f"q{j}_deg"]) for j in range(1, 7)] == [1, 2, 3, 4, 5, 6.5]


@pytest.mark.parametrize(
    ("joints", "join", "message"),
    [
        (JOINTS + "P3,0,0,0,0,0,0\n", "rows", "has 3 joint rows and leica.csv has 2 measured rows"),
        (
            JOINTS.replace("P1,", "P9,"),
            "id",
            "leica.csv, line 2, field 'Point ID': pose 'P1' has no row in joints.csv .1 unmatched ids.",
        ),
        (JOINTS, "rows", "row 1 is pose 'P2' here and 'P1' in leica.csv"),
        (JOINTS.replace("P1,", "P2,"), "id", "joints.csv, line 3: duplicate pose id 'P2' .first on line 2."),
        (JOINTS.replace(",30,", ",3O,"), "id", "joints.csv, line 3, field 'q5_deg': not a number: '3O'"),
    ],
    ids=["row-counts", "unmatched-id", "rows-out-of-order", "duplicate-id", "bad-cell"],
)
def test_a_bad_join_is_one_error_naming_the_file_and_line(files, joints: str, join: str, message: str) -> None:
    files[1].write_text(joints, encoding="utf-8")
    with pytest.raises(InputError, match=message):
        import_tracker(*files, join=join)


def test_an_export_error_names_the_line_and_column(files) -> None:
    files[0].write_bytes(LEICA.replace("1300;", "13O0;").encode("latin-1"))
    with pytest.raises(InputError, match=r"leica.csv, line 3, field 'X  \[mm\]': not a number: '13O0'"):
        import_tracker(*files)
    files[0].write_bytes(LEICA.replace("Z  [mm]", "Z  [deg]").encode("latin-1"))
    with pytest.raises(InputError, match=r"unit 'deg' is not a length"):
        import_tracker(*files)
    files[0].write_bytes(LEICA.replace(";Q3", ";Qz").encode("latin-1"))
    with pytest.raises(InputError, match=r"line 1, field 'qz': no column for 'qz'"):
        import_tracker(*files)


def test_the_output_never_replaces_an_input_or_a_foreign_file(files, tmp_path: Path) -> None:
    joined = import_tracker(*files)
    with pytest.raises(InputError.__mro__[1], match="input of this run"):
        joined.save(files[0])
    mine = tmp_path / "mine.csv"
    mine.write_text("my notes\n", encoding="utf-8")
    with pytest.raises(InputError.__mro__[1], match="not written by mdhcal import-tracker"):
        joined.save(mine)
    assert mine.read_text(encoding="utf-8") == "my notes\n"
    joined.save(tmp_path / "data.csv")
    joined.save(tmp_path / "data.csv")  # its own file is replaced


def test_a_6dof_export_with_weather_reads_as_a_measurement_file(files, tmp_path: Path) -> None:
    """The quaternion, temperature, pressure and humidity columns of the result are columns the reader knows."""
    data = load_measurements(import_tracker(*files).save(tmp_path / "data.csv"), load_robot())
    assert data.frame == "tracker"
    assert data.temperature_c.tolist() == [21.5, 21.6]
    np.testing.assert_allclose(data.orientations[0], np.eye(3), atol=1e-12)  # Q0..Q3 = 1, 0, 0, 0
    quarter_turn_about_x = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]  # Q0 = Q1 = 1/sqrt(2)
    np.testing.assert_allclose(data.orientations[1], quarter_turn_about_x, atol=1e-6)
