"""Measurement sets: CSV reading with line-exact errors, writing, round trips, views."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from mdhcal import InputError, MdhTable
from mdhcal.measurements import MeasurementSet, load_measurements, save_measurements

from .csv_cases import BASE, FAILURES

DEG, MM = np.pi / 180.0, 1e-3


def _write(tmp_path: Path, text: str, name: str = "poses.csv") -> Path:
    path = tmp_path / name
    path.write_bytes(text.encode("utf-8"))
    return path


@pytest.mark.parametrize(("edit", "line", "field", "pattern"), FAILURES)
def test_bad_input_names_file_line_and_column(
    tmp_path: Path, table: MdhTable, edit: Callable[[str], str], line: int, field: str | None, pattern: str
) -> None:
    path = _write(tmp_path, edit(BASE))
    with pytest.raises(InputError, match=pattern) as info:
        load_measurements(path, table)
    err = info.value
    assert (err.path, err.line, err.field) == (path, line, field)
    assert str(err).startswith(f"{path}, line {line}")


def test_unreadable_and_empty_files(tmp_path: Path, table: MdhTable) -> None:
    with pytest.raises(InputError, match="cannot read file") as info:
        load_measurements(tmp_path / "missing.csv", table)
    assert info.value.line is None
    with pytest.raises(InputError, match="no header row"):
        load_measurements(_write(tmp_path, "# nothing but a comment\n\n"), table)


def test_base_file_values_units_and_lines(tmp_path: Path, table: MdhTable) -> None:
    path = _write(tmp_path, BASE)
    ms = load_measurements(path, table)
    assert len(ms) == 3 and ms.n_joints == 6 and ms.n_targets == 1
    np.testing.assert_allclose(ms.q[0], np.array([0, 0, 0, 0, 10, 0]) * DEG, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ms.q[1], np.array([10, 20, -30, 40, 50, 60]) * DEG, rtol=1e-15)
    np.testing.assert_allclose(ms.single_point()[0], [1.7655, 0.00025, 1.866], rtol=1e-15)
    np.testing.assert_allclose(ms.points[2, 0], [2.001, 2.002, 2.003], rtol=1e-15)
    assert ms.pose_ids == ("P1", "P2", "P3")
    assert ms.sets == ("identification", "validation", "")
    assert ms.lines == (3, 5, 6)
    assert ms.frame == "base" and ms.source == path
    np.testing.assert_array_equal(ms.payload_kg, np.zeros(3))
    assert ms.temperature_c is None and ms.sigma is None
    assert ms.row_label(1) == f"pose 'P2' ({path} line 5)"


def test_default_ids_crlf_bom_blank_lines_and_tracker_frame(tmp_path: Path, table: MdhTable) -> None:
    text = BASE.replace("P1,", "").replace("P2,", "").replace("P3,", "").replace("pose,", "")
    text = "\ufeff" + text.replace("\n", "\r\n").replace("# a comment", "\r\n# a comment") + "# frame: Tracker\r\n"
    ms = load_measurements(_write(tmp_path, text), table)
    assert ms.pose_ids == ("1", "2", "3")
    assert ms.lines == (3, 6, 7)  # the blank line 4 counts, as do the comments
    assert ms.frame == "tracker"
    np.testing.assert_allclose(ms.points[1, 0], [1.001, 1.002, 1.003], rtol=1e-15)


def test_columns_in_any_order_and_optional_columns(tmp_path: Path, table: MdhTable) -> None:
    text = (
        "z_mm,q6_deg,q5_deg,q4_deg,q3_deg,q2_deg,q1_deg,y_mm,x_mm,sigma_mm,payload_kg,temperature_c,set\n"
        "3,6,5,4,3,2,1,2,1,0.015,210,20.5,validation\n"
        " 30 , 60 ,50,40,30,20,10,20,10,2.5e-2,0,21,\n"
    )
    ms = load_measurements(_write(tmp_path, text), table)
    np.testing.assert_allclose(ms.q, np.array([[1, 2, 3, 4, 5, 6], [10, 20, 30, 40, 50, 60]]) * DEG, rtol=1e-15)
    np.testing.assert_allclose(ms.single_point(), np.array([[1, 2, 3], [10, 20, 30]]) * MM, rtol=1e-15)
    np.testing.assert_allclose(ms.sigma, [15e-6, 25e-6], rtol=1e-15)
    np.testing.assert_array_equal(ms.payload_kg, [210.0, 0.0])
    np.testing.assert_array_equal(ms.temperature_c, [20.5, 21.0])
    assert ms.sets == ("validation", "")


def test_joint_values_at_the_limits_are_accepted(tmp_path: Path, table: MdhTable) -> None:
    text = BASE.replace("10,20,-30,40,50,60", "185,-50,78,-350,122.5,350")
    ms = load_measurements(_write(tmp_path, text), table)
    np.testing.assert_allclose(ms.q[1], np.array([185, -50, 78, -350, 122.5, 350]) * DEG, rtol=1e-15)
    assert ms.q[1, 0] == table.upper_limits[0] and ms.q[1, 1] == table.lower_limits[1]


def test_several_spheres_with_empty_cells(tmp_path: Path, table: MdhTable) -> None:
    text = (
        "pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,x1_mm,y1_mm,z1_mm,x2_mm,y2_mm,z2_mm,x3_mm,y3_mm,z3_mm\n"
        "A,0,0,0,0,10,0,1,2,3,,,,7,8,9\n"
        "B,0,0,0,0,10,0, , , ,4,5,6,,,\n"
    )
    ms = load_measurements(_write(tmp_path, text), table)
    assert ms.n_targets == 3
    np.testing.assert_array_equal(ms.visible, [[True, False, True], [False, True, False]])
    np.testing.assert_allclose(ms.points[0, 2], [7e-3, 8e-3, 9e-3], rtol=1e-15)
    np.testing.assert_allclose(ms.points[1, 1], [4e-3, 5e-3, 6e-3], rtol=1e-15)
    assert np.isnan(ms.points[1, 0]).all() and np.isnan(ms.points[1, 2]).all()
    with pytest.raises(ValueError, match="3 target spheres, not one"):
        ms.single_point()


def _random_set(table: MdhTable, rng: np.random.Generator, m: int, n_targets: int) -> MeasurementSet:
    points = rng.normal(0.0, 1.5, size=(m, n_targets, 3))
    if n_targets > 1:
        points[rng.random((m, n_targets)) < 0.3] = np.nan
    return MeasurementSet(
        q=rng.uniform(table.lower_limits, table.upper_limits, size=(m, table.n_joints)),
        points=points,
        pose_ids=tuple(f"pose {i}, take 2" if i == 3 else f"R{i:02d}" for i in range(m)),
        sets=tuple(rng.choice(["", "identification", "validation"], size=m)),
        payload_kg=rng.uniform(0.0, 210.0, size=m),
        temperature_c=rng.normal(20.0, 2.0, size=m),
        sigma=rng.uniform(5e-6, 2e-5, size=m),
        frame="tracker",
    )


@pytest.mark.parametrize("n_targets", [1, 3])
def test_save_load_round_trip(tmp_path: Path, table: MdhTable, rng: np.random.Generator, n_targets: int) -> None:
    ms = _random_set(table, rng, 20, n_targets)
    path = tmp_path / "round.csv"
    save_measurements(ms, path, joint_names_count=6)
    back = load_measurements(path, table)
    np.testing.assert_allclose(back.q, ms.q, rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(back.points, ms.points, rtol=1e-12)  # NaN positions must match too
    for name in ("payload_kg", "temperature_c", "sigma"):
        np.testing.assert_allclose(getattr(back, name), getattr(ms, name), rtol=1e-12)
    assert (back.pose_ids, back.sets, back.frame) == (ms.pose_ids, ms.sets, "tracker")
    assert back.lines == tuple(range(3, 23))  # line 1 is the frame comment, line 2 the header


def test_minimal_set_writes_minimal_columns(tmp_path: Path, table: MdhTable) -> None:
    ms = MeasurementSet(q=np.zeros((2, 6)) + [0, 0, 0, 0, 0.2, 0], points=[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])
    path = tmp_path / "min.csv"
    save_measurements(ms, path)
    lines = path.read_text().splitlines()
    assert lines[0] == "pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,x_mm,y_mm,z_mm"
    assert lines[2].split(",")[0] == "2" and lines[2].split(",")[-3:] == ["4000.0", "5000.0", "6000.0"]
    assert load_measurements(path, table).frame == "base"
    with pytest.raises(ValueError, match="6 joint values per row, the model 7"):
        save_measurements(ms, path, joint_names_count=7)


def test_one_sphere_not_always_seen_is_written_numbered(tmp_path: Path, table: MdhTable) -> None:
    ms = MeasurementSet(q=np.zeros((2, 6)), points=[[1.0, 2.0, 3.0], [np.nan] * 3])
    path = tmp_path / "hidden.csv"
    save_measurements(ms, path)
    assert "x1_mm,y1_mm,z1_mm" in path.read_text().splitlines()[0]
    # a pose where no sphere was seen at all carries no measurement: refused on reading
    with pytest.raises(InputError, match="line 3, field 'x1_mm': no sphere was measured at this pose"):
        load_measurements(path, table)


def test_sigma_per_sphere(tmp_path: Path, table: MdhTable) -> None:
    path = tmp_path / "sigma.csv"
    header = "pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,x1_mm,y1_mm,z1_mm,x2_mm,y2_mm,z2_mm,sigma1_mm,sigma2_mm"
    path.write_text(f"{header}\nA,0,0,0,0,10,0,1,2,3,4,5,6,0.01,0.05\nB,0,0,0,0,10,0,1,2,3,,,,0.02,\n")
    ms = load_measurements(path, table)
    np.testing.assert_allclose(ms.sigma[0], [1e-5, 5e-5])
    assert ms.sigma[1, 0] == pytest.approx(2e-5) and np.isnan(ms.sigma[1, 1])
    save_measurements(ms, tmp_path / "again.csv")
    again = load_measurements(tmp_path / "again.csv", table)
    np.testing.assert_allclose(again.sigma, ms.sigma, equal_nan=True)
    for row, message in (
        ("C,0,0,0,0,10,0,1,2,3,4,5,6,0.01,", "field 'sigma2_mm': empty cell"),
        ("C,0,0,0,0,10,0,1,2,3,,,,0.01,0.05", "field 'sigma2_mm': sphere 2 was not seen"),
        ("C,0,0,0,0,10,0,1,2,3,4,5,6,0.01,-1", "field 'sigma2_mm': sigma must be > 0"),
    ):
        bad = tmp_path / "bad.csv"
        bad.write_text(f"{header}\n{row}\n")
        with pytest.raises(InputError, match=message):
            load_measurements(bad, table)
    both = tmp_path / "both.csv"
    both.write_text(f"{header},sigma_mm\nA,0,0,0,0,10,0,1,2,3,4,5,6,0.01,0.05,0.01\n")
    with pytest.raises(InputError, match="not both"):
        load_measurements(both, table)


def test_subset_and_split_keep_file_order(tmp_path: Path, table: MdhTable) -> None:
    ms = load_measurements(_write(tmp_path, BASE), table)
    part = ms.subset([2, 0])
    assert part.pose_ids == ("P1", "P3") and part.lines == (3, 6)
    np.testing.assert_array_equal(part.q, ms.q[[0, 2]])
    assert ms.subset(np.array([False, True, True])).pose_ids == ("P2", "P3")
    assert ms.subset([-1]).pose_ids == ("P3",)
    identification, validation = ms.split()
    assert identification.pose_ids == ("P1", "P3") and validation.pose_ids == ("P2",)
    assert validation.lines == (5,) and validation.source == ms.source
    with pytest.raises(ValueError, match="repeated row indices"):
        ms.subset([1, 1])
    with pytest.raises(IndexError, match="out of range"):
        ms.subset([3])
    with pytest.raises(ValueError, match=r"mask: expected shape \(3,\)"):
        ms.subset([True, False])
    assert ms.subset(np.ones(3, dtype=bool)) is ms and ms.subset([2, 1, 0]) is ms  # every row: no copy


def test_arrays_are_read_only(tmp_path: Path, table: MdhTable) -> None:
    ms = load_measurements(_write(tmp_path, BASE), table)
    for array in (ms.q, ms.points, ms.payload_kg):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 1.0
    q, points = np.zeros((2, 6)), np.ones((2, 3))
    given = MeasurementSet(q=q, points=points)
    q[0, 0], points[0, 0] = 1.0, 5.0  # the set holds copies of its own
    assert given.q[0, 0] == 0.0 and given.points[0, 0, 0] == 1.0 and q.flags.writeable


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"pose_ids": ("a", "a")}, "duplicate pose ids"),
        ({"pose_ids": ("a", " b")}, "surrounding blanks"),
        ({"sets": ("train", "")}, "sets must be"),
        ({"points": [[1.0, np.nan, 3.0], [1.0, 2.0, 3.0]]}, "all finite or all NaN"),
        ({"sigma": [1e-5, 0.0]}, "sigma must be finite and > 0"),
        ({"payload_kg": [1.0]}, r"field 'payload_kg': expected shape \(2,\)"),
        ({"frame": "world"}, "frame must be one of"),
        ({"lines": (3,)}, "expected 2 line numbers or none"),
    ],
)
def test_measurement_set_checks_its_fields(kwargs: dict, pattern: str) -> None:
    fields = {"q": np.zeros((2, 6)), "points": np.ones((2, 3))} | kwargs
    with pytest.raises(ValueError, match=pattern):
        MeasurementSet(**fields)


def test_si_columns_and_joint_named_columns(tmp_path) -> None:
    from mdhcal import load_default_table

    table = load_default_table()
    names = ",".join(f"{name}_rad" for name in table.joint_names)
    path = tmp_path / "si.csv"
    path.write_text(f"pose,{names},x_m,y_m,z_m\nA,0.1,0.2,-0.3,0.4,0.5,0.6,1.5,0.25,1.75\n")
    ms = load_measurements(path, table)
    np.testing.assert_allclose(ms.q[0], [0.1, 0.2, -0.3, 0.4, 0.5, 0.6])
    np.testing.assert_allclose(ms.points[0, 0], [1.5, 0.25, 1.75])
    mixed = tmp_path / "mixed.csv"
    mixed.write_text("q1_deg,joint_2_rad,q3_deg,q4_deg,q5_deg,q6_deg,x1_m,y1_m,z1_m\n10,0.2,-30,40,50,60,1,2,3\n")
    ms = load_measurements(mixed, table)
    assert ms.q[0, 0] == pytest.approx(np.radians(10)) and ms.q[0, 1] == pytest.approx(0.2)
    assert ms.points[0, 0, 2] == pytest.approx(3.0)


@pytest.mark.parametrize(
    ("header", "row", "field", "message"),
    [
        ("q1_mm,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,x_mm,y_mm,z_mm", "1,2,3,4,5,6,1,2,3", "q1_mm", "revolute"),
        (
            "q1_deg,joint_1_rad,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,x_mm,y_mm,z_mm",
            "1,2,3,4,5,6,7,1,2,3",
            "joint_1_rad",
            "two columns",
        ),
        ("q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,x_mm,y_m,z_mm", "1,2,3,4,5,6,1,2,3", None, "mix units"),
        (
            "q1_rad,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,x_mm,y_mm,z_mm",
            "4,2,3,4,5,6,1,2,3",
            "q1_rad",
            "above the upper limit 3.22886 rad",
        ),
    ],
)
def test_unit_errors_name_the_column(tmp_path, header, row, field, message) -> None:
    from mdhcal import load_default_table

    path = tmp_path / "bad.csv"
    path.write_text(f"{header}\n{row}\n")
    with pytest.raises(InputError, match=message) as info:
        load_measurements(path, load_default_table())
    assert info.value.field == field
