"""The '#' comments of a measurement file that carry data: sphere offsets, simulated outliers, the text's hash."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

import mdhcal
from mdhcal.exceptions import InputError

HEADER = "pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,x_mm,y_mm,z_mm\n"
ROWS = "P1,0,-30,40,0,10,0,1500,0,2000\nP2,10,-20,30,5,20,5,1400,200,1900\n"


def test_offsets_and_outliers_come_with_the_set(tmp_path: Path) -> None:
    text = "# target_offset_mm: 60, 40, 100\n# outliers: P2\n" + HEADER + ROWS
    path = tmp_path / "data.csv"
    path.write_text(text, encoding="utf-8")
    data = mdhcal.load_measurements(path, mdhcal.load_robot())
    np.testing.assert_allclose(data.target_offsets, [[0.060, 0.040, 0.100]], rtol=1e-12)
    assert data.outliers == ("P2",) and data.text_sha256 is None
    fit, held_out = data.split()
    assert fit.target_offsets is data.target_offsets and len(held_out) == 0
    given = mdhcal.load_measurements("<stdin>", mdhcal.load_default_table(), text=text)  # the table form
    assert given.text_sha256 == hashlib.sha256(text.encode("utf-8")).hexdigest()
    np.testing.assert_array_equal(given.target_offsets, data.target_offsets)


def test_offsets_for_other_spheres_name_the_comment_line(tmp_path: Path) -> None:
    path = tmp_path / "data.csv"
    path.write_text("# a note\n# target_offset_mm: 60, 40, 100; 0, 0, 50\n" + HEADER + ROWS, encoding="utf-8")
    with pytest.raises(InputError, match="1 spheres but the comment gives 2") as caught:
        mdhcal.load_measurements(path, mdhcal.load_robot())
    assert (caught.value.line, caught.value.field) == (2, "target_offset_mm")
