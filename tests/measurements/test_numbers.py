"""The number rule on whole columns: every cell read to the last bit of float(), across the row slices the
reader converts at once, and a set read from a file equal to the one the public constructor builds."""

from __future__ import annotations

import re
from dataclasses import fields
from decimal import Decimal, getcontext

import numpy as np
import pytest

from mdhcal import InputError, MdhTable
from mdhcal.measurements import MeasurementSet, load_measurements
from mdhcal.units import MM

HEADER = "pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,x_mm,y_mm,z_mm,payload_kg"


def _midpoints(values: np.ndarray) -> list[str]:
    """Decimals exactly between two neighbouring doubles, and a hair either side: the hard cases of rounding."""
    getcontext().prec = 60
    cells = []
    for value in values:
        middle = (Decimal(float(value)) + Decimal(float(np.nextafter(value, np.inf)))) / 2
        cells += [format(middle, "f"), format(middle + Decimal("1e-30"), "f"), format(middle - Decimal("1e-30"), "f")]
    return cells


def _signed_cells(rng: np.random.Generator) -> list[str]:
    """Cells of a coordinate column [mm]: what repr, %g and %e write, short ones, and rounding's hard cases."""
    values = np.concatenate([rng.normal(0.0, 1500.0, 3000), rng.normal(0.0, 1e-3, 500)])
    cells = [repr(float(v)) for v in values] + [f"{v:.6e}" for v in values[:500]] + [f"{v:.3f}" for v in values[:500]]
    cells += [f"{v:.17g}" for v in values[:500]] + _midpoints(rng.normal(0.0, 1000.0, 200))
    powers = [2.0**k for k in range(-40, 20)]
    cells += [repr(p) for p in powers] + [repr(float(np.nextafter(p, 0.0))) for p in powers]
    cells += ["0", "-0", "+0", "0.0", "-0.0", ".5", "5.", "-.5e3", "1E+05", "+1", "1e-999", "9007199.254740993"]
    cells += ["0.000000000000000000000000001", "00000000000000000000000001.5", "1234567.89012345678", "1e0005"]
    cells += ["1234567.890123456789", "-1234567.890123456789012", "-9999999.999999999"]
    # each side of 2^53 digits and of 10^22 after the dot (where a fast exact path would end)
    cells += ["9007199.254740991", "9007199.254740992", "-900719.9254740993", "90071.99254740993", ".9007199254740993"]
    cells += ["0." + "0" * 21 + "7", "0." + "0" * 22 + "7", "-4." + "5" * 14, "4." + "5" * 15, "000000000000000.1"]
    return cells


def _positive_cells(rng: np.random.Generator, n: int) -> list[str]:
    """Cells of a column without a bound: magnitudes from 1e-300 to 1e300."""
    values = 10.0 ** rng.uniform(-300.0, 300.0, n - 6)
    cells = [repr(float(v)) if i % 2 else f"{v:.8e}" for i, v in enumerate(values)]
    cells += ["9007199254740991", "9007199254740992", "9007199254740993"]  # each side of 2^53
    return cells + ["123456789012345678", "1234567890123456789", "12345678901234567890"]


@pytest.fixture(scope="module")
def cells() -> tuple[list[str], list[str]]:
    rng = np.random.default_rng(24)
    signed = _signed_cells(rng)
    return signed, _positive_cells(rng, len(signed))


def _text(x: list[str], payload: list[str], rows: int | None = None) -> str:
    n = len(x) if rows is None else rows
    lines = [
        f"P{i},0,0,0,0,10,0,{x[i % len(x)]},{x[(i + 1) % len(x)]},1000,{payload[i % len(payload)]}" for i in range(n)
    ]
    return HEADER + "\n" + "\n".join(lines) + "\n"


def test_every_cell_reads_as_float_reads_it(cells: tuple[list[str], list[str]], table: MdhTable) -> None:
    x, payload = cells
    data = load_measurements("cells.csv", table, text=_text(x, payload))
    expected_x = np.array([float(cell) for cell in x]) * MM  # float() and the unit factor: the reader's rule
    np.testing.assert_array_equal(data.points[:, 0, 0], expected_x)
    assert np.array_equal(np.signbit(data.points[:, 0, 0]), np.signbit(expected_x))  # -0 stays -0
    np.testing.assert_array_equal(data.payload_kg, [float(cell) for cell in payload])


LONG = 34_000  # rows: beyond two of the reader's row slices


@pytest.fixture(scope="module")
def long_text(cells: tuple[list[str], list[str]]) -> str:
    return _text(*cells, LONG)


def test_a_file_of_many_row_slices_reads_every_slice(
    cells: tuple[list[str], list[str]], long_text: str, table: MdhTable
) -> None:
    x, n = cells[0], LONG
    data = load_measurements("long.csv", table, text=long_text)
    np.testing.assert_array_equal(data.points[:, 0, 1], [float(x[(i + 1) % len(x)]) * MM for i in range(n)])
    assert data.lines == tuple(range(2, n + 2)) and data.pose_ids[-1] == f"P{n - 1}"


@pytest.mark.parametrize("row", [5, 20_000, LONG - 1])
def test_a_bad_cell_in_any_slice_names_its_line(row: int, long_text: str, table: MdhTable) -> None:
    lines = long_text.split("\n")
    lines[row + 1] = lines[row + 1].replace(",1000,", ",1.0.0,")
    with pytest.raises(InputError, match=r"not a number: '1\.0\.0'") as info:
        load_measurements("long.csv", table, text="\n".join(lines))
    assert (info.value.line, info.value.field) == (row + 2, "z_mm")


def test_a_set_read_is_the_set_its_fields_build(tmp_path, table: MdhTable) -> None:
    text = (
        "# target_offset_mm: 60, 40, 100\n# outliers: B\n# frame: base\n"
        "pose,set,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,x_mm,y_mm,z_mm,sigma_mm,payload_kg,temp_c\n"
        "A,identification,0,0,0,0,10,0,1500,0,2000,0.02,5,21.5\n"
        "B,validation,10, 20,-30,40,50,60,1400,200,1900,0.03,0,22\n"
        '"C",,1,2,3,4,5,6,1.5e3,-2.5,0.001,0.01,2.5,20\n'
    )
    path = tmp_path / "set.csv"
    path.write_text(text, encoding="utf-8")
    read = load_measurements(path, table)
    built = MeasurementSet(**{item.name: getattr(read, item.name) for item in fields(MeasurementSet)})
    for item in fields(MeasurementSet):
        mine, theirs = getattr(read, item.name), getattr(built, item.name)
        if isinstance(theirs, np.ndarray):
            assert isinstance(mine, np.ndarray) and mine.dtype == theirs.dtype and not mine.flags.writeable
            np.testing.assert_array_equal(mine, theirs)
        else:
            assert type(mine) is type(theirs) and mine == theirs, item.name
    assert read.pose_ids == ("A", "B", "C") and read.sets == ("identification", "validation", "")
    assert all(type(line) is int for line in read.lines) and read.lines == (5, 6, 7)


def _random_cells(rng: np.random.Generator, n: int) -> list[str]:
    """Short cells of digits, signs, dots, exponents, underscores, words and blanks: most break the rule."""
    alphabet = np.array(list("0123456789.eE+-_ xnaifINFtyd\t"))
    cells = {"".join(rng.choice(alphabet, size=int(rng.integers(1, 8)))).strip(" \t") for _ in range(n)}
    cells |= {"1_0", "1e", ".e5", "1.e5", "+.", "0x10", "1d3", "nan", "-inf", "Infinity", "1e999", "-1e999", "1e-999"}
    return sorted(cell for cell in cells if cell)


def test_the_reader_accepts_exactly_the_cells_of_the_number_rule() -> None:
    from mdhcal.measurements._cells import Problems, read_csv

    cells = _random_cells(np.random.default_rng(8), 40_000)
    table = read_csv(("x_mm\n" + "\n".join(cells) + "\n").encode(), None)
    values, _ = table.numbers(0, Problems(table), required=False)
    rule = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")  # the rule, written out again
    expected = np.array([float(cell) if rule.fullmatch(cell) else np.nan for cell in cells])
    expected[~np.isfinite(expected)] = np.nan  # a number beyond the largest double is refused as not finite
    accepted = ~np.isnan(values)
    assert accepted.tolist() == (~np.isnan(expected)).tolist()
    np.testing.assert_array_equal(values[accepted], expected[accepted])
    assert 500 < accepted.sum() < len(cells) - 500  # both kinds, many of each


@pytest.mark.parametrize("cell", ["1\x1f", "\x1c1", "1\u00a0", "\u30001", "1\x85"])
def test_a_quoted_row_strips_the_blanks_a_plain_row_strips(cell: str) -> None:
    from mdhcal.measurements._cells import Problems, read_csv

    for row in (f"P1,{cell}", f'"P1","{cell}"'):  # plain, and cut by the csv module
        table = read_csv(f"pose,x_mm\n{row}\n".encode(), None)
        problems = Problems(table)
        values, _ = table.numbers(1, problems)
        assert np.isnan(values[0])
        with pytest.raises(InputError, match="not a number") as info:
            problems.raise_first()
        assert (info.value.line, info.value.field) == (2, "x_mm")
