"""Hostile and broken input: each case gives exit 1, one line naming the file and line, and no output.

Every test reproduces one class of defect and asserts three things: the exit
code, the message (file, line or field), and the state of the output folder
(untouched, or a complete new set).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mdhcal import default_model_path

from ..helpers import one_error_line, run, snapshot

# --- encodings ---------------------------------------------------------------------------------------------------

ENCODINGS = {
    "utf-16": lambda text: text.encode("utf-16"),
    "latin-1": lambda text: ("# café\n" + text).encode("latin-1"),
    "binary": lambda text: b"\x00\x01\x02\xff\xfe" + text.encode(),
}


@pytest.mark.parametrize("kind", sorted(ENCODINGS))
def test_a_data_file_that_is_not_utf8_names_file_and_line(kind: str, data: Path, tmp_path: Path) -> None:
    text = data.read_text(encoding="utf-8")
    bad = tmp_path / f"{kind}.csv"
    bad.write_bytes(ENCODINGS[kind](text))
    out = tmp_path / "out"
    code, _, err = run("identify", "--data", bad, "--out", out, "-q")
    assert code == 1
    line = one_error_line(err, str(bad), "line ", "not UTF-8")
    if kind == "latin-1":
        assert "line 1:" in line  # the é is on the first line
    assert snapshot(out) == {}


@pytest.mark.parametrize("kind", sorted(ENCODINGS))
def test_a_model_or_calibration_file_that_is_not_utf8_names_the_file(
    kind: str, calibrated: Path, data: Path, tmp_path: Path
) -> None:
    model = tmp_path / "model.mdh.yaml"
    model.write_bytes(ENCODINGS[kind](default_model_path().read_text(encoding="utf-8")))
    code, _, err = run("identify", "--model", model, "--data", data, "--out", tmp_path / "out", "-q")
    assert code == 1
    one_error_line(err, str(model), "not UTF-8")
    assert snapshot(tmp_path / "out") == {}

    calibration = tmp_path / "calibration.yaml"
    calibration.write_bytes(ENCODINGS[kind]((calibrated / "calibration.yaml").read_text(encoding="utf-8")))
    code, _, err = run("validate", "--calibration", calibration, "--data", data)
    assert code == 1
    one_error_line(err, str(calibration), "not UTF-8")


# --- YAML keys and nesting ---------------------------------------------------------------------------------------


def test_a_duplicate_yaml_key_is_refused_with_both_lines(data: Path, tmp_path: Path) -> None:
    lines = default_model_path().read_text(encoding="utf-8").splitlines()
    at = next(k for k, line in enumerate(lines) if line.strip().startswith("d_mm:"))
    lines.insert(at + 1, lines[at].replace(lines[at].strip(), "d_mm: 1200.0"))  # a second d_mm in the same link
    model = tmp_path / "dup.mdh.yaml"
    model.write_text("\n".join(lines) + "\n", encoding="utf-8")
    out = tmp_path / "out"
    code, _, err = run("identify", "--model", model, "--data", data, "--out", out, "-q")
    assert code == 1
    one_error_line(err, str(model), f"line {at + 2}", "duplicate key 'd_mm'", f"first on line {at + 1}")
    assert snapshot(out) == {}


@pytest.mark.slow  # several seconds: the README's command leaves it to .ci/run's slow run
def test_yaml_nested_20000_deep_is_an_error_not_a_crash(data: Path, tmp_path: Path) -> None:
    deep = tmp_path / "deep.yaml"
    deep.write_text("[" * 20000 + "]" * 20000 + "\n", encoding="utf-8")
    code, _, err = run("validate", "--calibration", deep, "--data", data)
    assert code == 1
    one_error_line(err, str(deep), "nest")
    code, _, err = run("identify", "--model", deep, "--data", data, "--out", tmp_path / "out", "-q")
    assert code == 1
    one_error_line(err, str(deep), "nest")
    assert snapshot(tmp_path / "out") == {}


def test_a_good_calibration_still_validates(calibrated: Path, data: Path) -> None:
    """The checks above refuse only broken files: the same calibration, intact, validates."""
    code, out, err = run("validate", "--calibration", calibrated / "calibration.yaml", "--data", data, "--json")
    assert code == 0, err
    assert json.loads(out)["after"]["rmse_mm"] < 0.05


@pytest.mark.parametrize(
    "argv",
    [
        ("export-urdf", "--calibration", "{folder}", "-o", "{tmp}/x.urdf"),
        ("validate", "--calibration", "{folder}", "--data", "{folder}"),
        ("identify", "--data", "{folder}", "--out", "{tmp}/out"),
        ("compensate", "--calibration", "{folder}", "--targets", "{folder}", "-o", "{tmp}/c.csv"),
        ("identify", "--model", "{folder}/x.mdh.yaml", "--data", "{folder}", "--out", "{tmp}/out"),
    ],
    ids=["export-urdf", "validate", "identify", "compensate", "model"],
)
def test_a_folder_given_for_a_file_is_named_as_a_folder(tmp_path, argv) -> None:
    """`--calibration calib` (the folder identify writes) says it is a folder, not 'Is a directory'."""
    folder = tmp_path / "calib"
    folder.mkdir()
    (folder / "x.mdh.yaml").mkdir()  # a folder with a model file's name
    before = snapshot(tmp_path)
    code, _, err = run(*(a.format(folder=folder, tmp=tmp_path) for a in argv))
    assert code == 1, err
    line = one_error_line(err, "is a folder, not a file")
    assert "Is a directory" not in line
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("content", [b"", b"\xef\xbb\xbf"], ids=["empty", "bom-only"])
@pytest.mark.parametrize(
    "argv",
    [
        ("identify", "--data", "{bad}", "--out", "{tmp}/out", "--no-report"),
        ("validate", "--calibration", "{calib}/calibration.yaml", "--data", "{bad}"),
        ("compensate", "--calibration", "{calib}/calibration.yaml", "--targets", "{bad}", "-o", "{tmp}/c.csv"),
        ("compensate", "--calibration", "{calib}/calibration.yaml", "--poses", "{bad}", "-o", "{tmp}/c.csv"),
        ("import-tracker", "{bad}", "--joints", "{bad}", "-o", "{tmp}/i.csv"),
    ],
    ids=["identify", "validate", "targets", "poses", "import-tracker"],
)
def test_an_empty_csv_file_is_named_as_empty(content: bytes, argv, calibrated: Path, tmp_path: Path) -> None:
    """An empty CSV (or a byte-order mark alone) was an internal IndexError of the line scanner."""
    bad = tmp_path / "empty.csv"
    bad.write_bytes(content)
    before = snapshot(tmp_path)
    code, _, err = run(*(a.format(bad=bad, calib=calibrated, tmp=tmp_path) for a in argv))
    assert code == 1, err
    one_error_line(err, str(bad), "empty")
    assert snapshot(tmp_path) == before
