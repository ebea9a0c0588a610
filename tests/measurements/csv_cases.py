"""Test harness: a measurement CSV of three poses (BASE) and the edits that break it (FAILURES).

Each failure is an edit of BASE with the line, the field and the message
pattern the reader must give; the measurement tests and the row-parser tests
run the same table.
"""

from __future__ import annotations

from collections.abc import Callable

import pytest

# Lines: 1 comment, 2 header, 3 P1, 4 comment, 5 P2, 6 P3.
BASE = """# measurements of the test arm
pose,set,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,x_mm,y_mm,z_mm
P1,identification,0,0,0,0,10,0,1765.5,0.25,1866
# a comment between rows
P2,validation,10,20,-30,40,50,60,1001,1002,1003
P3,,-10,5,-20,30,-40,100,2001,2002,2003
"""


def replaced(*pairs: tuple[str, str]) -> Callable[[str], str]:
    def edit(text: str) -> str:
        for old, new in pairs:
            assert old in text, old
            text = text.replace(old, new, 1)
        return text

    return edit


def with_column(name: str, values: tuple[str, str, str]) -> Callable[[str], str]:
    """Append a column to the header and to the three rows."""
    ends = ("1866", "1003", "2003")
    return replaced(("z_mm\n", f"z_mm,{name}\n"), *((end, f"{end},{v}") for end, v in zip(ends, values, strict=True)))


def only_header(text: str) -> str:
    return "\n".join(text.splitlines()[:2]) + "\n# no rows, only comments\n\n"


# edit of BASE, line, field, message pattern
FAILURES = [
    pytest.param(replaced(("x_mm,y_mm,z_mm", "x_mm,y_mm")), 2, "z_mm", "missing required column", id="missing column"),
    pytest.param(
        replaced(("z_mm\n", "z_mm,speed\n")), 2, "speed", r"unknown column \(known: q1_deg..q6_deg", id="unknown column"
    ),
    pytest.param(
        replaced(("q3_deg,q4_deg", "q3_deg,q2_deg")),
        2,
        "q2_deg",
        r"duplicate column \(columns 4 and 6\)",
        id="duplicate column",
    ),
    pytest.param(replaced(("z_mm\n", "z_mm,\n")), 2, None, r"empty column name \(column 12\)", id="empty column name"),
    pytest.param(replaced(("10,20,-30", "10,20,abc")), 5, "q3_deg", "not a number: 'abc'", id="non-numeric"),
    pytest.param(replaced(("1001", "1.0.1")), 5, "x_mm", r"not a number: '1\.0\.1'", id="two points"),
    pytest.param(replaced(("2002", "nan")), 6, "y_mm", "value is not finite: 'nan'", id="nan"),
    pytest.param(replaced(("1003", "-inf")), 5, "z_mm", "value is not finite: '-inf'", id="inf"),
    pytest.param(replaced(("1003", "1e999")), 5, "z_mm", "value is not finite: '1e999'", id="overflow"),
    pytest.param(replaced(("1001,", ",")), 5, "x_mm", "empty cell", id="empty required"),
    pytest.param(replaced(("-10,5", "-10,")), 6, "q2_deg", "empty cell", id="empty joint"),
    pytest.param(
        replaced(("P3,", "P1,")), 6, "pose", r"duplicate pose id 'P1' \(first on line 3\)", id="duplicate pose"
    ),
    pytest.param(replaced(("P2,", ",")), 5, "pose", "empty pose id", id="empty pose"),
    pytest.param(replaced(("P2,", '"#2",')), 5, "pose", "starts with '#'", id="pose like comment"),
    pytest.param(
        replaced(("10,20,-30", "10,90,-30")),
        5,
        "q2_deg",
        "90 deg is above the upper limit 85 deg of joint_2",
        id="above limit",
    ),
    pytest.param(
        replaced(("30,-40,100", "30,-130,100")),
        6,
        "q5_deg",
        "-130 deg is below the lower limit -122.5 deg",
        id="below limit",
    ),
    pytest.param(
        replaced((",q6_deg", "")),
        2,
        "q6_deg",
        "missing joint columns q6_deg: the model has 6 joints, the file 5",
        id="fewer joints",
    ),
    pytest.param(
        replaced((",q4_deg", ""), (",q6_deg", "")), 2, "q4_deg", "missing joint columns q4_deg, q6_deg", id="two fewer"
    ),
    pytest.param(
        replaced(("q6_deg,", "q6_deg,q7_deg,q8_deg,")),
        2,
        "q7_deg",
        "more joint columns than the model's 6 joints: q7_deg, q8_deg",
        id="more joints",
    ),
    pytest.param(only_header, 2, None, "no data rows after the header", id="no rows"),
    pytest.param(
        replaced(("1001,1002,1003", "1001,1002")),
        5,
        "z_mm",
        "expected 11 cells as in the header, got 10",
        id="short row",
    ),
    pytest.param(replaced(("2003", "2003,7")), 6, None, "expected 11 cells as in the header, got 12", id="long row"),
    pytest.param(
        replaced(("validation", "training")),
        5,
        "set",
        "set must be 'identification', 'validation' or empty, got 'training'",
        id="bad set",
    ),
    pytest.param(
        with_column("sigma_mm", ("0.01", "0", "0.02")), 5, "sigma_mm", "sigma must be > 0, got 0", id="sigma zero"
    ),
    pytest.param(with_column("sigma_mm", ("0.01", "0.01", "")), 6, "sigma_mm", "empty cell", id="sigma empty"),
    pytest.param(
        with_column("payload_kg", ("0", "210", "-5")),
        6,
        "payload_kg",
        "payload must be >= 0, got -5",
        id="payload negative",
    ),
    pytest.param(
        with_column("temperature_c", ("20", "warm", "21")),
        5,
        "temperature_c",
        "not a number: 'warm'",
        id="temperature text",
    ),
    pytest.param(
        replaced(("x_mm,y_mm,z_mm", "x1_mm,y1_mm,z1_mm"), ("1001,1002", "1001,")),
        5,
        "y1_mm",
        "sphere partly empty: give all of x1_mm, y1_mm, z1_mm",
        id="partly empty sphere",
    ),
    pytest.param(replaced(("1001,1002,1003", ",,")), 5, "x_mm", "empty cell", id="plain sphere empty"),
    pytest.param(replaced(("z_mm\n", "z_mm,y2_mm,x2_mm,z2_mm\n")), 2, "x2_mm", "cannot be mixed", id="mixed spheres"),
    pytest.param(
        replaced(("x_mm,y_mm,z_mm", "x1_mm,y1_mm,z1_mm,x3_mm,y3_mm,z3_mm")),
        2,
        "x2_mm",
        r"sphere columns run x1_mm\.\.z3_mm",
        id="sphere gap",
    ),
    pytest.param(
        replaced(("x_mm,y_mm,z_mm", "x1_mm,y1_mm,z1_mm,x2_mm,z2_mm")),
        2,
        "y2_mm",
        "missing required column",
        id="incomplete sphere",
    ),
    pytest.param(
        lambda t: "# frame: world\n" + t, 1, "frame", "frame must be 'base' or 'tracker', got 'world'", id="bad frame"
    ),
    pytest.param(
        lambda t: "# frame: tracker\n" + t + "# frame: base\n",
        8,
        "frame",
        "frame 'base' contradicts frame 'tracker' of line 1",
        id="two frames",
    ),
    pytest.param(replaced(("P2,", '"P2"x",')), 5, None, "invalid CSV", id="bad quote"),
]
