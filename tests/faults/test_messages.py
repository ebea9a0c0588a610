"""Class L: messages that mislead. Each error names the real cause, in words the user can act on with the
data at hand: joints in radians under ``_deg`` names (not the x, y, z units), two URDFs of different arms
(not ``--magnify``, which was not given), no line of a file that does not exist, a value the user gave cut
short, a file separated by ';' or tabs, with old Mac line ends or in UTF-16 without a byte-order mark, the
folder the user gave (not a hidden temporary path), ``--out -`` refused for a set, and a rank refusal that
says which parameters these data cannot see and how to fit what they can (``--select cv``, ``--params``).
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

from mdhcal import calibrate, load_measurements, load_robot
from mdhcal._yaml import dump_yaml, parse_yaml
from mdhcal.calibration.files import calibration_from_data
from mdhcal.exceptions import InputError, UntrustedResult
from mdhcal.measurements import MeasurementSet
from mdhcal.measurements.writer import save_measurements
from mdhcal.model import MdhRobot
from mdhcal.model.compliance import SIMULATOR_COMPLIANCE
from mdhcal.simulation import simulate_measurements, true_table

from ..helpers import ROOT, one_error_line, run, snapshot

OFFSET = "60,40,100"


def _rewritten(data: Path, path: Path, edit) -> Path:
    """The data file with ``edit(cells) -> cells`` applied to each data row (comments and header kept)."""
    lines = data.read_text(encoding="utf-8").splitlines()
    header = next(k for k, line in enumerate(lines) if not line.startswith("#"))
    rows = [",".join(edit(line.split(","))) for line in lines[header + 1 :]]
    path.write_text("\n".join([*lines[: header + 1], *rows]) + "\n", encoding="utf-8")
    return path


# --- joints in radians under _deg names: the joints are named, not the x, y, z columns -----------------------------


@pytest.mark.parametrize("frame", ["base", "tracker"])
def test_joint_values_in_radians_under_deg_names_are_named_as_such(frame: str, tmp_path: Path) -> None:
    data = tmp_path / "data.csv"
    code, _, err = run("simulate", "--poses", 15, "--seed", 4, "--frame", frame, "-o", data, "-q")
    assert code == 0, err
    header = next(line for line in data.read_text(encoding="utf-8").splitlines() if not line.startswith("#"))
    header = header.split(",")
    joints = [k for k, name in enumerate(header) if re.fullmatch(r"q\d_deg", name)]

    def radians(cells: list[str]) -> list[str]:
        return [repr(math.radians(float(c))) if k in joints else c for k, c in enumerate(cells)]

    wrong = _rewritten(data, tmp_path / "radians.csv", radians)
    out = tmp_path / "calib"
    code, _, err = run("identify", "--data", wrong, "--out", out, "--no-report", "-q")
    assert code == 1, err
    line = one_error_line(err, str(wrong), "nothing written", "radians under _deg names", "q1_rad")
    assert "x, y, z" not in line
    assert not out.exists()


def test_data_in_degrees_are_not_taken_for_radians(data: Path, tmp_path: Path) -> None:
    """A small motion in degrees that fits as it is read is no radian finding (the data fixture's own run)."""
    code, _, err = run("identify", "--data", data, "--out", tmp_path / "calib", "--no-report", "-q")
    assert code == 0 and "radians" not in err, err


# --- view: two URDFs of different arms are named, not --magnify ---------------------------------------------------


def _urdf_in_mm(tmp_path: Path, factor: float = 1000.0) -> Path:
    """The shipped URDF with every origin in mm, as a URDF written in the wrong unit is (or times ``factor``)."""
    text = (ROOT / "urdf" / "kr210_r2700.urdf").read_text(encoding="utf-8")

    def mm(match: re.Match) -> str:
        return 'xyz="' + " ".join(repr(float(v) * factor) for v in match.group(1).split()) + '"'

    path = tmp_path / "mm.urdf"
    path.write_text(re.sub(r'xyz="([^"]*)"', mm, text), encoding="utf-8")
    return path


@pytest.mark.parametrize("magnify", [(), ("--magnify", "10")])
def test_view_of_two_urdfs_of_different_arms_blames_the_urdfs_not_magnify(
    magnify: tuple[str, ...], calibrated: Path, tmp_path: Path
) -> None:
    html, urdf = tmp_path / "scene.html", _urdf_in_mm(tmp_path, 50.0)  # in mm its origins are beyond 100 m: below
    calibration = calibrated / "calibration.yaml"
    argv = ("view", "--calibration", calibration, "--urdf", urdf, "--base-frame", "base_link", *magnify)
    code, _, err = run(*argv, "--html", html)
    assert code == 1, err
    line = one_error_line(err, "true to scale", "not of one arm", "another unit", urdf.name)
    assert "--magnify" not in line and "argument" not in line
    assert not html.exists()


def test_view_of_a_urdf_in_mm_names_its_line_and_the_unit(calibrated: Path, tmp_path: Path) -> None:
    html, urdf = tmp_path / "scene.html", _urdf_in_mm(tmp_path)
    argv = ("view", "--calibration", calibrated / "calibration.yaml", "--urdf", urdf, "--base-frame", "base_link")
    code, _, err = run(*argv, "--html", html)
    assert code == 1, err
    one_error_line(err, f"{urdf}, line ", "origin xyz", "is beyond +-100 m", "another unit")
    assert not html.exists()


# --- a line of no file is not named -------------------------------------------------------------------------------


def test_an_error_in_memory_names_the_field_but_no_line_of_a_file(calibrated: Path) -> None:
    """YAML text parsed in memory (no file) keeps its line numbers; an error about it names the field only."""
    text = (calibrated / "calibration.yaml").read_text(encoding="utf-8")
    data = parse_yaml(text)
    data["parameters"]["dd2"]["value"] = 2.0e6  # mm: far outside the physical range
    with pytest.raises(InputError) as caught:
        calibration_from_data(parse_yaml(dump_yaml(data)), None)
    assert caught.value.field == "dd2" and caught.value.line is not None  # the reader knows where it was
    assert str(caught.value).startswith("field 'dd2': ") and "line" not in str(caught.value)
    assert str(InputError("too large", line=439, field="pose")) == "field 'pose': too large"
    assert str(InputError("too large", path="a.csv", line=439)) == "a.csv, line 439: too large"


def test_a_row_of_a_set_made_in_memory_is_labelled_without_a_line() -> None:
    q = np.zeros((2, load_robot().table.n_joints))
    ms = MeasurementSet(q=q, points=np.zeros((2, 3)), pose_ids=("A", "B"), lines=(11, 12))
    assert ms.row_label(1) == "pose 'B'"


# --- a value the user gave is cut in a message --------------------------------------------------------------------


def _long_header(data: Path, path: Path) -> Path:
    lines = data.read_text(encoding="utf-8").splitlines()
    header = next(k for k, line in enumerate(lines) if not line.startswith("#"))
    lines[header] += "," + "A" * 60_000
    lines[header + 1 :] = [line + ",1" for line in lines[header + 1 :]]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _long_cell(data: Path, path: Path) -> Path:
    return _rewritten(data, path, lambda cells: [*cells[:7], "B" * 60_000, *cells[8:]])


@pytest.mark.parametrize(("make", "value"), [(_long_header, "A" * 40), (_long_cell, "B" * 40)])
def test_a_60_kb_name_or_cell_is_cut_in_the_message(make, value: str, data: Path, tmp_path: Path) -> None:
    bad = make(data, tmp_path / "long.csv")
    code, _, err = run("identify", "--data", bad, "--out", tmp_path / "calib", "--no-report", "-q")
    assert code == 1
    line = one_error_line(err, str(bad), value, " ...")
    assert len(line) < 400
    with pytest.raises(InputError) as caught:
        load_measurements(bad, load_robot())
    assert len(str(caught.value)) < 500, len(str(caught.value))


# --- a file that is no comma-separated UTF-8 text with LF line ends is named as what it is -------------------------


def _separated(separator: str):
    def make(text: str) -> bytes:
        return "\n".join(
            line if line.startswith("#") else line.replace(",", separator) for line in text.splitlines()
        ).encode()

    return make


ENCODINGS = {
    "semicolons": (_separated(";"), "line 3", "the file seems separated by ';'", "mdhcal reads commas"),
    "tabs": (_separated("\t"), "line 3", "the file seems separated by tabs", "mdhcal reads commas"),
    "cr-only": (lambda text: text.replace("\n", "\r").encode(), "", "carriage return alone", "old Mac"),
    "utf-16be": (lambda text: text.encode("utf-16-be"), "line 1", "UTF-16BE", "without a byte-order mark"),
    "utf-16le": (lambda text: text.encode("utf-16-le"), "line 1", "UTF-16LE", "without a byte-order mark"),
}


@pytest.mark.parametrize("case", sorted(ENCODINGS))
def test_a_file_of_another_format_is_named_as_such(case: str, data: Path, tmp_path: Path) -> None:
    encode, *fragments = ENCODINGS[case]
    bad = tmp_path / f"{case}.csv"
    bad.write_bytes(encode(data.read_text(encoding="utf-8")))
    out = tmp_path / "calib"
    code, _, err = run("identify", "--data", bad, "--out", out, "--no-report", "-q")
    assert code == 1
    line = one_error_line(err, str(bad), *[f for f in fragments if f])
    assert "unknown column" not in line and "no header row" not in line
    assert not out.exists()


def test_a_utf16_model_file_without_a_byte_order_mark_is_named_as_such(tmp_path: Path) -> None:
    model = tmp_path / "arm.mdh.yaml"
    model.write_bytes((ROOT / "urdf" / "kr210_r2700.mdh.yaml").read_text(encoding="utf-8").encode("utf-16-be"))
    code, _, err = run("simulate", "--poses", 3, "--model", model, "-o", tmp_path / "d.csv", "-q")
    assert code == 1
    one_error_line(err, str(model), "line 1", "not UTF-8 text", "UTF-16BE")


# --- a folder that cannot be written is the folder the user gave ----------------------------------------------------


@pytest.fixture
def read_only_folder(tmp_path: Path, monkeypatch) -> Path:
    """A folder in which no file can be created (as a read-only folder for a user who is not root)."""
    folder = tmp_path / "ro"
    folder.mkdir()
    real_mkdir, real_open = os.mkdir, os.open

    def refused(path) -> bool:
        return Path(path).parent == folder

    def mkdir(path, *args, **kwargs):
        if refused(path):
            raise PermissionError(13, "Permission denied", str(path))
        return real_mkdir(path, *args, **kwargs)

    def open_(path, flags, *args, **kwargs):
        if refused(path) and flags & os.O_CREAT:
            raise PermissionError(13, "Permission denied", str(path))
        return real_open(path, flags, *args, **kwargs)

    monkeypatch.setattr(os, "mkdir", mkdir)
    monkeypatch.setattr(os, "open", open_)
    return folder


def test_a_read_only_parent_is_named_not_the_hidden_temporary_folder(data: Path, read_only_folder: Path) -> None:
    out = read_only_folder / "calib"
    code, _, err = run("identify", "--data", data, "--out", out, "--no-report", "-q")
    assert code == 1
    line = one_error_line(err, f"cannot write in the folder {read_only_folder}", "Permission denied")
    assert ".tmp-" not in line
    assert list(read_only_folder.iterdir()) == []


def test_a_read_only_folder_of_a_file_is_named_not_the_hidden_temporary_file(read_only_folder: Path) -> None:
    out = read_only_folder / "data.csv"
    code, _, err = run("simulate", "--poses", 3, "-o", out, "-q")
    assert code == 1
    line = one_error_line(err, f"cannot write in the folder {read_only_folder}", "Permission denied")
    assert ".tmp-" not in line and ".data.csv" not in line
    assert list(read_only_folder.iterdir()) == []


# --- --out - for a set: refused, no folder named '-' ---------------------------------------------------------------


def test_out_dash_for_a_set_is_refused_and_makes_no_folder(data: Path, tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    before = snapshot(tmp_path)
    code, _, err = run("identify", "--data", data, "--out", "-", "--no-report", "-q")
    assert code == 2, err
    assert "standard output" in err and "--out" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "-").exists() and snapshot(tmp_path) == before


# --- a covariance symmetric to round-off is no covariance error ----------------------------------------------------


def test_a_covariance_symmetric_to_round_off_loads(calibrated: Path, data: Path, tmp_path: Path) -> None:
    """An entry small beside its variances, asymmetric in its 7th digit (round-off of an ill-conditioned
    inverse) is symmetric; the refusal of a real asymmetry shows digits that differ."""
    document = parse_yaml((calibrated / "calibration.yaml").read_text(encoding="utf-8"))
    matrix = np.array(document["covariance"]["matrix"])
    scale = np.sqrt(np.outer(np.diag(matrix), np.diag(matrix)))
    i, j = np.unravel_index(np.argmin(np.abs(matrix / scale) + np.eye(len(matrix))), matrix.shape)
    rows = document["covariance"]["matrix"]
    rows[j][i] = rows[i][j] + float(1e-8 * scale[i, j])  # round-off on the scale of the variances
    assert abs(rows[j][i] - rows[i][j]) > 1e-9 * abs(rows[i][j])  # beyond what the reader took for symmetric
    path = tmp_path / "calibration.yaml"
    path.write_text(dump_yaml(document), encoding="utf-8")
    code, _, err = run("validate", "--calibration", path, "--data", data)
    assert code == 0, err
    rows[j][i] = rows[i][j] + float(1e-3 * scale[i, j])  # a correlation off by 1e-3: not symmetric
    path.write_text(dump_yaml(document), encoding="utf-8")
    code, _, err = run("validate", "--calibration", path, "--data", data)
    assert code == 1
    line = one_error_line(err, "not symmetric")
    a, b = re.search(r"is (\S+) but matrix\[\d+\]\[\d+\] is (\S+):", line).groups()
    assert a != b


# --- the rank refusal: what can be done with these data ----------------------------------------------------------


@pytest.fixture(scope="module")
def two_wrist_postures(tmp_path_factory) -> Path:
    """24 poses whose wrist takes two postures only, at 0 and 165 kg, with joint deflection: every joint moves,
    yet the gravity columns of the wrist and some MD-H errors are unseen (rank 32 of 51 with --gravity 2,3)."""
    robot = load_robot()
    true, _, _ = true_table(robot.table, "table5")
    offset = np.array([0.06, 0.04, 0.1])
    rng = np.random.default_rng(1)
    n, deg = 24, np.radians
    arm = np.column_stack([rng.uniform(deg(-60), deg(60), n), rng.uniform(deg(-30), deg(50), n)])
    arm = np.column_stack([arm, rng.uniform(deg(-120), deg(0), n)])
    wrist = deg(np.array([[-30.0, 45.0, 0.0], [30.0, -45.0, 90.0]]))[rng.integers(0, 2, n)]
    payload = np.where(np.arange(n) % 2, 165.0, 0.0)
    measured = simulate_measurements(
        MdhRobot.from_table(true, offset),
        np.column_stack([arm, wrist]),
        rng,
        target_offsets=[offset],
        payload_kg=payload,
        compliance=SIMULATOR_COMPLIANCE,
    )
    path = tmp_path_factory.mktemp("wrist") / "data.csv"
    save_measurements(measured, path)
    return path


@pytest.mark.slow  # several seconds: the README's command leaves it to .ci/run's slow run
def test_the_rank_refusal_names_what_these_data_support(two_wrist_postures: Path, tmp_path: Path) -> None:
    out = tmp_path / "calib"
    argv = ("identify", "--data", two_wrist_postures, "--gravity", "2,3", "--target-offset-mm", OFFSET)
    code, _, err = run(*argv, "--out", out, "--no-report", "-q")
    assert code == 1
    line = one_error_line(err, "rank 32 of 51", "the data cannot see 19 parameters", "gravity", "--select cv")
    assert "fit without them or a cross-validated subset" in line and "--params=-NAME" in line
    assert "--accept-untrusted" in line and not out.exists()
    # the parameters named: dropping them leaves a problem these data identify (full rank, written)
    robot = load_robot()
    with pytest.raises(UntrustedResult) as caught:
        calibrate(
            robot, load_measurements(two_wrist_postures, robot), gravity=(2, 3), target_offsets=[[0.06, 0.04, 0.1]]
        )
    drop = caught.value.findings[0].details["drop"]
    assert len(drop) == 19 and any(name.startswith("g") for name in drop)
    assert set(drop) <= set(caught.value.result.parameters.names)
    params = ",".join(f"-{name}" for name in drop)
    code, _, err = run(*argv, f"--params={params}", "--out", out, "--no-report", "-q")
    assert code == 0, err
    assert "rank r = 32 of P = 32" in err or (out / "calibration.yaml").is_file()
    written = parse_yaml((out / "calibration.yaml").read_text(encoding="utf-8"))
    assert not set(drop) & {n for n, p in written["parameters"].items() if p["status"] == "identified"}


@pytest.mark.slow
def test_the_rank_refusal_advice_select_cv_finds_a_subset_of_the_same_data(
    two_wrist_postures: Path, tmp_path: Path
) -> None:
    out = tmp_path / "calib"
    argv = ("identify", "--data", two_wrist_postures, "--gravity", "2,3", "--target-offset-mm", OFFSET)
    code, _, err = run(*argv, "--select", "cv", "--out", out, "--no-report", "-q")
    assert code == 0, err
    assert (out / "calibration.yaml").is_file()


def test_still_joints_keep_their_advice_without_a_drop_list(tmp_path: Path) -> None:
    """Joints that barely move: moving them is the advice (dropping what they hide leaves little of the model)."""
    robot = load_robot()
    true, _, _ = true_table(robot.table, "table5")
    rng = np.random.default_rng(2)
    q = np.zeros((20, 6))
    q[:, 3:] = rng.uniform(-1.0, 1.0, (20, 3))
    measured = simulate_measurements(MdhRobot.from_table(true, np.array([0.06, 0.04, 0.1])), q, rng)
    path = tmp_path / "still.csv"
    save_measurements(measured, path)
    code, _, err = run("identify", "--data", path, "--target-offset-mm", OFFSET, "--out", tmp_path / "c", "-q")
    assert code == 1
    line = one_error_line(err, "the poses must move joints 1, 2, 3", "--accept-untrusted")
    assert "--select cv" not in line and "fit without them" not in line
