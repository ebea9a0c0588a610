"""The reader's fast path: the same MeasurementSet as the row-by-row parser, to the bit, and the same first error."""

from __future__ import annotations

import io
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from mdhcal import InputError, MdhTable
from mdhcal.measurements import MeasurementSet, save_measurements
from mdhcal.measurements import _fast_rows as fast_rows
from mdhcal.measurements.reader import read_measurements
from mdhcal.model.joints import JointMap

from ..helpers import assert_same_to_the_bit
from .csv_cases import BASE
from .csv_cases import FAILURES as TEST_MEASUREMENTS_FAILURES

SOURCE = Path("poses.csv")
HEADER = "pose,set,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,x_mm,y_mm,z_mm,sigma_mm"
ROWS = [
    "P1,identification,0,0,0,0,10,0,1765.5,0.25,1866,0.01",
    "P2,validation,10,20,-30,40,50,60,1001,1002,1003,0.02",
    "P3,,-10,5,-20,30,-40,100,2001,2002,2003,0.015",
    "P4,identification,1.5e1,-.5,+7.,1E-3,33.333333333333336,-179.9,1e3,-2.5E+2,0.000001,1e-2",
    "P5,validation,  -12.5 , 3 ,4,5,6,7, 8 , 9 ,10 , 0.01",
]
# Line 1 a comment, line 2 the header, lines 3.. the rows.
REGULAR = "# frame: base\n" + HEADER + "\n" + "\n".join(ROWS) + "\n"
SPHERES = (
    "pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,x1_mm,y1_mm,z1_mm,x2_mm,y2_mm,z2_mm,sigma1_mm,sigma2_mm\n"
    "A,0,0,0,0,10,0,1,2,3,4,5,6,0.01,0.05\n"
    "B,0,0,0,0,10,0,1,2,3,,,,0.02,\n"
    "C,0,0,0,0,10,0, , ,  ,4.5,5.5,6.5,,0.03\n"
)


def _both(content: bytes, table: MdhTable) -> tuple[MeasurementSet, MeasurementSet]:
    fast = read_measurements(io.BytesIO(content), table, source=SOURCE)
    careful = read_measurements(io.BytesIO(content), table, source=SOURCE, fast=False)
    return fast, careful


def _errors(content: bytes, table: MdhTable) -> tuple[InputError, InputError]:
    found = []
    for fast in (True, False):
        with pytest.raises(InputError) as info:
            read_measurements(io.BytesIO(content), table, source=SOURCE, fast=fast)
        found.append(info.value)
    return found[0], found[1]


def _takes_the_fast_path(content: bytes, table: MdhTable) -> bool:
    """True when the rows are read by the fast path, without a doubt."""
    body = fast_rows.find_body(content)
    if body is None:
        return False
    from mdhcal.measurements._layout import parse_header
    from mdhcal.measurements.reader import _scan

    header_line, header, _, _ = _scan(content[body.text_start : body.header_end].decode(), SOURCE)
    try:
        fast_rows.read_rows(content, body, parse_header(header, header_line, table, SOURCE), table)
    except fast_rows.Doubt:
        return False
    return True


@pytest.mark.parametrize(
    "text",
    [
        pytest.param(REGULAR, id="regular"),
        pytest.param(REGULAR.replace("\n", "\r\n"), id="crlf"),
        pytest.param("\ufeff" + REGULAR + "\n \n\n", id="bom and trailing blank lines"),
        pytest.param(REGULAR.replace("# frame: base", "# frame: tracker\n\n# second comment"), id="tracker frame"),
        pytest.param(REGULAR.replace(",sigma_mm", ",temperature_c"), id="temperature"),
        pytest.param(SPHERES, id="spheres, sigma per sphere, empty cells"),
        pytest.param(SPHERES.replace("pose,", "").replace("A,", "").replace("B,", "").replace("C,", ""), id="no ids"),
    ],
)
def test_regular_files_read_fast_give_the_careful_set_to_the_bit(text: str, table: MdhTable) -> None:
    content = text.encode("utf-8")
    assert _takes_the_fast_path(content, table)
    fast, careful = _both(content, table)
    assert_same_to_the_bit(fast, careful)
    assert fast.lines[0] == careful.lines[0] and len(fast) in (3, 5)


def test_random_sets_written_and_read_back_fast_equal_the_careful_reading(table: MdhTable, tmp_path: Path) -> None:
    rng = np.random.default_rng(7)
    for n_targets in (1, 3):
        m = 200
        points = rng.normal(0.0, 1.5, size=(m, n_targets, 3))
        if n_targets > 1:
            points[rng.random((m, n_targets)) < 0.3] = np.nan
            points[np.all(np.isnan(points[:, :, 0]), axis=1), 0] = 0.5  # every pose sees a sphere
        ms = MeasurementSet(
            q=rng.uniform(table.lower_limits, table.upper_limits, size=(m, table.n_joints)),
            points=points,
            pose_ids=tuple(f"R{i:04d}" for i in range(m)),
            sets=tuple(rng.choice(["", "identification", "validation"], size=m)),
            payload_kg=rng.uniform(0.0, 210.0, size=m),
            temperature_c=rng.normal(20.0, 2.0, size=m),
            sigma=rng.uniform(5e-6, 2e-5, size=(m, n_targets) if n_targets > 1 else m),
            frame="tracker",
        )
        if n_targets > 1:
            ms = replace(ms, sigma=np.where(ms.visible, ms.sigma, np.nan))
        path = tmp_path / f"random{n_targets}.csv"
        save_measurements(ms, path)
        content = path.read_bytes()
        assert _takes_the_fast_path(content, table)
        fast, careful = _both(content, table)
        assert_same_to_the_bit(fast, careful)
        np.testing.assert_allclose(fast.q, ms.q, rtol=1e-12, atol=1e-300)  # and it is the set that was written


def test_controller_maps_and_prismatic_joints_read_fast_as_carefully(table: MdhTable) -> None:
    matrix, offset = np.eye(6), np.zeros(6)
    matrix[2, 1], matrix[4, 4], offset[2] = -1.0, -1.0, np.radians(-90.0)
    mapped = replace(table, controller_map=JointMap(matrix, offset))
    content = REGULAR.encode()
    assert _takes_the_fast_path(content, mapped)
    assert_same_to_the_bit(*_both(content, mapped))
    links = list(table.links)
    links[2] = replace(links[2], joint_type="prismatic", q_min=-0.5, q_max=0.5)
    slider = replace(table, links=tuple(links))
    content = REGULAR.replace("q3_deg", "q3_mm").replace("-30,", "-300,").encode()
    assert _takes_the_fast_path(content, slider)
    fast, careful = _both(content, slider)
    assert_same_to_the_bit(fast, careful)
    assert fast.q[1, 2] == -0.3


def _row(k: int, old: str, new: str) -> bytes:
    """REGULAR with ``old`` replaced by ``new`` in data row ``k`` (file line k + 3)."""
    rows = list(ROWS)
    assert old in rows[k], old
    rows[k] = rows[k].replace(old, new, 1)
    return ("# frame: base\n" + HEADER + "\n" + "\n".join(rows) + "\n").encode()


MALFORMED = {
    "not a number": _row(1, "-30", "abc"),
    "underscore": _row(1, "1001", "1_001"),
    "hex": _row(2, "2001", "0x10"),
    "two signs": _row(2, "2001", "+-1"),
    "nan": _row(0, "1866", "nan"),
    "inf": _row(0, "1866", "-inf"),
    "overflow": _row(3, "1e3", "1e999"),
    "empty joint": _row(2, "-20", ""),
    "blank joint": _row(2, "-20", "   "),
    "empty sigma": _row(4, "0.01", ""),
    "sigma zero": _row(1, "0.02", "0"),
    "below the limit": _row(1, "20,-30", "-100,-30"),
    "above the limit": _row(4, "7, 8", "351, 8"),
    "duplicate id": _row(4, "P5", "P2"),
    "empty id": _row(2, "P3", ""),
    "id like a comment": _row(2, "P3", '"#3"'),
    "bad set": _row(1, "validation", "training"),
    "short row": _row(2, "2002,2003", "2002"),
    "long row": _row(2, "2003", "2003,7"),
    "quoted cell": _row(1, "P2", '"P2"x'),
    "latin-1 byte": _row(1, "P2", "P\xe92").replace("\xe9".encode(), b"\xe9"),
    "bad header": _row(2, "P3", "P3").replace(b"z_mm,", b"speed,"),
    "comment and bad row": _row(2, "P3", "# a comment\nP3").replace(b"P4,", b"P4,x"),
    "bad frame after rows": REGULAR.encode() + b"# frame: world\n",
    "bad header and a quote below": _row(2, "P3", '"P3"x').replace(b"z_mm,", b"z_m,"),
}


@pytest.mark.parametrize("content", MALFORMED.values(), ids=MALFORMED.keys())
def test_a_bad_file_gives_the_careful_parsers_first_error(content: bytes, table: MdhTable) -> None:
    fast, careful = _errors(content, table)
    assert (str(fast), fast.path, fast.line, fast.field) == (str(careful), careful.path, careful.line, careful.field)
    assert fast.path == SOURCE and (fast.line is not None or "UTF-8" in str(fast))


def test_doubts_that_are_no_errors_still_read_the_careful_set(table: MdhTable) -> None:
    blank_line = REGULAR.replace(ROWS[2] + "\n", ROWS[2] + "\n\n").encode()  # line numbers shift
    comment = REGULAR.replace(ROWS[2] + "\n", ROWS[2] + "\n# a comment\n").encode()
    long_number = _row(1, "1001", "1001." + "0" * 80)  # longer than the fast path converts
    nul = _row(1, "P2", "P\x002")  # a control character: the csv module takes it in an id
    for content in (blank_line, comment, long_number, nul, SPHERES.replace("\nC,", "\nC ,").encode()):
        fast, careful = _both(content, table)
        assert_same_to_the_bit(fast, careful)
    assert _both(blank_line, table)[0].lines == (3, 4, 5, 7, 8)


def test_chunks_doubts_and_duplicates_across_chunks(table: MdhTable, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(fast_rows, "_CHUNK_ROWS", 2)  # chunks of rows 3-4, 5-6, 7
    content = REGULAR.encode()
    assert _takes_the_fast_path(content, table)
    assert_same_to_the_bit(*_both(content, table))
    for bad in (_row(4, "P5", "P1"), _row(4, "7, 8", "351, 8"), _row(0, "1866", "x"), _row(3, "P4", "P3")):
        fast, careful = _errors(bad, table)
        assert (str(fast), fast.line, fast.field) == (str(careful), careful.line, careful.field)
    fast, _ = _errors(_row(4, "P5", "P1"), table)
    assert fast.line == 7 and "duplicate pose id 'P1' (first on line 3)" in str(fast)


def test_a_text_stream_and_an_empty_body_are_read_as_carefully(table: MdhTable) -> None:
    fast = read_measurements(io.StringIO(REGULAR), table, source=SOURCE)
    assert_same_to_the_bit(fast, read_measurements(io.BytesIO(REGULAR.encode()), table, source=SOURCE, fast=False))
    only_header = ("# frame: base\n" + HEADER + "\n\n").encode()
    fast_error, careful_error = _errors(only_header, table)
    assert str(fast_error) == str(careful_error) and "no data rows" in str(fast_error)


@pytest.mark.parametrize(("edit", "line", "field", "pattern"), TEST_MEASUREMENTS_FAILURES)
def test_every_failure_of_the_reader_tests_is_found_by_both_paths(edit, line, field, pattern, table: MdhTable) -> None:
    """test_measurements.FAILURES without its comment between rows (which keeps the fast path out): any new check
    of the row-by-row parser shows here until the fast path doubts what it refuses."""
    content = edit(BASE).replace("# a comment between rows\n", "").encode("utf-8")
    fast, careful = _errors(content, table)
    assert (str(fast), fast.line, fast.field) == (str(careful), careful.line, careful.field)
    assert careful.field == field and re.search(pattern, str(careful))
