"""One cell rule for every CSV: a measurement file, a targets file and a working-poses file refuse the same cell
with the same error (file, line, column), and read the same cells as the same numbers."""

from __future__ import annotations

import re

import numpy as np
import pytest

from mdhcal import InputError, MdhTable
from mdhcal.measurements import load_measurements
from mdhcal.measurements.targets import load_targets, targets_csv

# Lines: 1 comment, 2 header, 3 A, 4 comment, 5 blank, 6 B, 7 C.
JOINTS = "q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg"
ROWS = ("A,0,0,0,0,10,0", "B,10,20,-30,40,50,60", "C,-10,5,-20,30,-40,100")
POINTS = ("1765.5,0.25,1866", "1001,1002,1003", "2001,2002,2003")


def _files(rows: tuple[str, ...] = ROWS) -> dict[str, str]:
    """The same poses as a measurement file and as a targets (or working-poses) file."""
    measured = [f"{row},{point}" for row, point in zip(rows, POINTS, strict=True)]
    template = "# poses\n{header}\n{0}\n# between rows\n\n{1}\n{2}\n"
    return {
        "measurements": template.format(*measured, header=f"pose,{JOINTS},x_mm,y_mm,z_mm"),
        "targets": template.format(*rows, header=f"pose,{JOINTS}"),
    }


def _read(kind: str, text: str, table: MdhTable) -> np.ndarray:
    if kind == "measurements":
        return load_measurements(f"{kind}.csv", table, text=text).q
    return load_targets(f"{kind}.csv", table, text=text).q


def _errors(
    rows: tuple[str, ...], table: MdhTable, kinds: tuple[str, ...] = ("measurements", "targets", "working poses")
) -> dict[str, tuple[str, int | None, str | None]]:
    """(message, line, field) of each kind of file; the targets file both as targets and as working poses."""
    found = {}
    readers = {
        "measurements": lambda text: load_measurements("poses.csv", table, text=text),
        "targets": lambda text: load_targets("poses.csv", table, text=text, check_limits=False),
        "working poses": lambda text: load_targets("poses.csv", table, text=text),
    }
    files = _files(rows)
    for kind in kinds:
        read = readers[kind]
        with pytest.raises(InputError) as info:
            read(files["measurements" if kind == "measurements" else "targets"])
        error = info.value
        assert str(error.path) == "poses.csv"
        found[kind] = (error.reason, error.line, error.field)
    return found


BAD_CELLS = {
    "underscore": ("1_0", "not a number: '1_0'"),
    "full-width digits": ("\uff11\uff10", "not a number: '\uff11\uff10'"),
    "arabic-indic digits": ("\u0661\u0660", "not a number: '\u0661\u0660'"),
    "hex": ("0x10", "not a number: '0x10'"),
    "two signs": ("+-1", r"not a number: '\+-1'"),
    "two points": ("1.0.1", r"not a number: '1\.0\.1'"),
    "nan": ("nan", "value is not finite: 'nan'"),
    "inf": ("-Infinity", "value is not finite: '-Infinity'"),
    "overflow": ("1e999", "value is not finite: '1e999'"),
    "empty": ("", "empty cell"),
    "blank": ("  ", "empty cell"),
}


@pytest.mark.parametrize(("cell", "message"), BAD_CELLS.values(), ids=BAD_CELLS.keys())
def test_a_bad_cell_is_the_same_error_in_every_csv(cell: str, message: str, table: MdhTable) -> None:
    rows = (ROWS[0], ROWS[1].replace("-30", cell), ROWS[2])
    found = _errors(rows, table)
    assert len(set(found.values())) == 1, found
    text, line, field = found["measurements"]
    assert (line, field) == (6, "q3_deg")
    assert re.search(message, text), text


def test_the_limit_check_is_the_same_in_every_csv_that_checks_it(table: MdhTable) -> None:
    rows = (ROWS[0], ROWS[1], ROWS[2].replace("-10,5", "-10,90"))  # joint 2's upper limit is 85 deg
    found = _errors(rows, table, ("measurements", "working poses"))
    assert found["measurements"] == found["working poses"]
    text, line, field = found["measurements"]
    assert (line, field) == (7, "q2_deg") and "90 deg is above the upper limit 85 deg of joint_2" in text
    q = load_targets("poses.csv", table, text=_files(rows)["targets"], check_limits=False).q
    assert q[2, 1] == pytest.approx(np.radians(90.0))  # a targets file leaves the limits to the caller


def test_the_first_bad_cell_in_file_order_is_the_error(table: MdhTable) -> None:
    later_line = (ROWS[0], ROWS[1].replace("40,50", "40,x"), ROWS[2].replace("-10,5", "y,5"))
    assert {e[1:] for e in _errors(later_line, table).values()} == {(6, "q5_deg")}
    same_line = (ROWS[0], ROWS[1].replace("10,20,-30", "10,1_0,\uff13"), ROWS[2])
    assert {e[1:] for e in _errors(same_line, table).values()} == {(6, "q2_deg")}
    short = (ROWS[0], ROWS[1].rsplit(",", 1)[0].replace("10,", "1_0,", 1), ROWS[2])  # a cell short, and a bad one
    for text, line, _ in _errors(short, table).values():
        assert line == 6 and "cells as in the header" in text


def test_every_csv_reads_the_same_cells_as_the_same_numbers(table: MdhTable) -> None:
    long_zero = "0." + "0" * 5000  # wider than numpy converts at once
    odd = (
        f"A, +0.0 ,{long_zero},0,0,1E1,0",
        'B,"10",2e1,-30.,.4e2,50,60',
        "C,-10,5,-20,30,-40,100.000000000000000000000001",
    )
    files = _files(odd)
    crlf = {kind: "\ufeff" + text.replace("\n", "\r\n") for kind, text in files.items()}
    expected = np.radians([[0, 0, 0, 0, 10, 0], [10, 20, -30, 40, 50, 60], [-10, 5, -20, 30, -40, 100]])
    for texts in (files, crlf):
        for kind, text in texts.items():
            np.testing.assert_allclose(_read(kind, text, table), expected, rtol=1e-15, atol=1e-15)


def test_planned_poses_read_back_as_measurements_and_as_targets(table: MdhTable) -> None:
    rng = np.random.default_rng(3)
    q = rng.uniform(table.lower_limits, table.upper_limits, size=(40, table.n_joints))
    planned = targets_csv(table, q, [f"P{i}" for i in range(40)], comments=["planned"])
    lines = planned.splitlines()
    measured = "\n".join([lines[0], lines[1] + ",x_mm,y_mm,z_mm"] + [row + ",1,2,3" for row in lines[2:]]) + "\n"
    as_targets = load_targets("plan.csv", table, text=planned)
    as_measurements = load_measurements("plan.csv", table, text=measured)
    np.testing.assert_array_equal(as_targets.q, as_measurements.q)
    np.testing.assert_allclose(as_targets.q, q, rtol=1e-12, atol=1e-15)
    assert as_targets.pose_ids == as_measurements.pose_ids and as_targets.lines == as_measurements.lines


def test_a_bad_pose_id_is_the_same_error_in_every_csv(table: MdhTable) -> None:
    for old, new, message in (("B,", "A,", "duplicate pose id 'A' (first on line 3)"), ("B,", '"#B",', "starts")):
        found = _errors((ROWS[0], ROWS[1].replace(old, new), ROWS[2]), table)
        assert len(set(found.values())) == 1, found
        text, line, field = found["measurements"]
        assert (line, field) == (6, "pose") and message in text


def test_a_bad_cell_deep_in_a_long_file_names_its_line(table: MdhTable) -> None:
    rows = [f"P{i},0,0,0,0,{10 + i % 7},0" for i in range(3000)]
    rows[2500] = rows[2500].replace(",0,0,0,0,", ",0,0,\u0663,0,", 1)  # an Arabic-Indic 3 in q3
    text = "# plan\npose," + JOINTS + "\n" + "\n".join(rows[:1000]) + "\n# half way\n\n" + "\n".join(rows[1000:]) + "\n"
    with pytest.raises(InputError, match="not a number") as info:
        load_targets("long.csv", table, text=text)
    assert (info.value.line, info.value.field) == (2 + 2500 + 1 + 2, "q3_deg")
