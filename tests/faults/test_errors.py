"""Errors, not crashes: user input that crashed or printed badly gives exit 1, one short line, no output.

Each test reproduces one case and asserts the exit code, the message (file,
line, field) and the state of the output folder. Continuous joints, which were
refused past 180 deg, identify and stay continuous.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from mdhcal import default_model_path
from mdhcal._yaml import dump_yaml, parse_yaml

from ..helpers import ROOT, one_error_line, run, snapshot

KR210_URDF = ROOT / "urdf" / "kr210_r2700.urdf"
URDF_CHAIN = ("--base-frame", "base_link", "--tip-frame", "flange")


def _short(line: str) -> str:
    assert len(line) <= 300, f"{len(line)} characters: {line[:120]}..."
    return line


def _line_of(text: str, pattern: str) -> int:
    """1-based line of the first line that matches ``pattern``."""
    return next(k for k, line in enumerate(text.splitlines(), start=1) if re.search(pattern, line))


def _edited_calibration(calibrated: Path, tmp_path: Path, edit) -> tuple[Path, str]:
    """The calibration file after ``edit(data)`` on its parsed YAML, written again; (path, text)."""
    data = parse_yaml((calibrated / "calibration.yaml").read_text(encoding="utf-8"))
    edit(data)
    text = dump_yaml(data)
    path = tmp_path / "calibration.yaml"
    path.write_text(text, encoding="utf-8")
    return path, text


# --- 1. a covariance that is no covariance: refused on load --------------------------------------------------


def _nan(cov: dict) -> None:
    cov["matrix"][3][4] = cov["matrix"][4][3] = float("nan")


def _negated(cov: dict) -> None:  # negative definite
    cov["matrix"] = [[-v for v in row] for row in cov["matrix"]]


def _asymmetric(cov: dict) -> None:
    cov["matrix"][1][5] += 1e-3 * abs(cov["matrix"][1][1])


def _indefinite(cov: dict) -> None:  # positive variances, a correlation of 2
    m = cov["matrix"]
    m[0][1] = m[1][0] = 2.0 * float(np.sqrt(m[0][0] * m[1][1]))


def _twice(cov: dict) -> None:
    cov["parameters"][1] = cov["parameters"][0]


def _held(cov: dict) -> None:
    cov["parameters"][2] = "dd3"  # held at nominal: it has no variance


COVARIANCES = {
    "nan": (_nan, r"^  matrix:", "matrix[3][4] is nan"),
    "negative definite": (_negated, r"^  matrix:", "matrix[0][0], the variance of dtheta1, is -"),
    "asymmetric": (_asymmetric, r"^  matrix:", "matrix[1][5] is"),
    "indefinite": (_indefinite, r"^  matrix:", "not positive semi-definite"),
    "a name twice": (_twice, r"^covariance:", "names 'dtheta1' twice"),
    "a held parameter": (_held, r"^covariance:", "names 'dd3', which is held"),
}


@pytest.mark.parametrize("case", sorted(COVARIANCES))
def test_a_covariance_that_is_no_covariance_is_refused_on_load(
    case: str, calibrated: Path, data: Path, tmp_path: Path
) -> None:
    edit, where, words = COVARIANCES[case]
    path, text = _edited_calibration(calibrated, tmp_path, lambda d: edit(d["covariance"]))
    code, _, err = run("validate", "--calibration", path, "--data", data)
    assert code == 1
    _short(one_error_line(err, str(path), f"line {_line_of(text, where)}", "field 'covariance", words))
    out = tmp_path / "updated"
    code, _, err = run("update", "--calibration", path, "--data", data, "--out", out, "--no-report", "-q")
    assert code == 1
    _short(one_error_line(err, str(path), "covariance", words))
    assert snapshot(out) == {}


# --- 1. a parameter for a joint the robot does not have -------------------------------------------------------


@pytest.mark.parametrize("name", ["dd9", "dbeta7", "c9"])
def test_params_naming_a_joint_past_the_robot_say_its_joint_count(name: str, data: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    code, _, err = run("identify", "--data", data, "--out", out, "--params", f"kinematic,{name}", "-q")
    assert code == 2  # a bad option value is a usage error
    lines = err.strip().splitlines()
    assert lines == [
        f"mdhcal identify: error: argument --params: {name} is for joint {name[-1]}, but the robot has 6 joints"
    ]
    assert snapshot(out) == {}


def test_params_dd0_is_refused_not_ignored(data: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    code, _, err = run("identify", "--data", data, "--out", out, "--params", "kinematic,dd0", "-q", "--no-report")
    assert code == 2, err  # was accepted, and dd0 dropped in silence
    assert "unknown parameter or group 'dd0'" in err and len(err.strip().splitlines()) == 1
    assert snapshot(out) == {}


def test_a_calibration_with_dd9_on_a_6_joint_robot_names_the_line(calibrated: Path, data: Path, tmp_path: Path) -> None:
    def to_dd9(d: dict) -> None:
        d["parameters"] = {("dd9" if k == "dd6" else k): v for k, v in d["parameters"].items()}
        d["covariance"]["parameters"] = ["dd9" if k == "dd6" else k for k in d["covariance"]["parameters"]]

    path, text = _edited_calibration(calibrated, tmp_path, to_dd9)
    fragments = (str(path), f"line {_line_of(text, r'^  dd9:')}", "field 'dd9'", "dd9 is for joint 9", "6 joints")
    code, _, err = run("validate", "--calibration", path, "--data", data)
    assert code == 1
    one_error_line(err, *fragments)
    commands = tmp_path / "commands.csv"
    code, _, err = run("compensate", "--calibration", path, "--targets", data, "-o", commands)
    assert code == 1
    one_error_line(err, *fragments)
    assert not commands.exists()


# --- 1. two joints with one name in an MD-H YAML --------------------------------------------------------------


def _model_with(tmp_path: Path, old: str, new: str, count: int = 1) -> tuple[Path, str]:
    text = default_model_path().read_text(encoding="utf-8")
    assert old in text
    text = text.replace(old, new, count)
    path = tmp_path / "robot.mdh.yaml"
    path.write_text(text, encoding="utf-8")
    return path, text


def test_two_joints_with_one_name_name_file_line_and_field(data: Path, tmp_path: Path) -> None:
    model, text = _model_with(tmp_path, "joint: joint_2", "joint: joint_1")
    first, second = (k for k, line in enumerate(text.splitlines(), start=1) if "joint: joint_1" in line)
    out = tmp_path / "out"
    code, _, err = run("identify", "--model", model, "--data", data, "--out", out, "-q")
    assert code == 1
    one_error_line(err, str(model), f"line {second}", "field 'joint'", "'joint_1' is used twice", f"line {first}")
    assert snapshot(out) == {}


MODEL_EDITS = {
    "reserved joint name": (("joint: joint_6", "joint: flange_joint"), r"^- joint: flange_joint", "reserved"),
    "control character": (("joint: joint_3", 'joint: "joint\\x013"'), r"^- joint: .joint", "printable"),
    "unknown key": (("links:\n", "tol: {xyz_mm: [0, 0, 100]}\nlinks:\n"), r"^tol:", "unknown key"),
    "robot name": (("name: kr210_r2700", 'name: "arm\\x07"'), r"^name:", "printable"),
    "huge whole number": (("d_mm: 675.0", "d_mm: 1" + "0" * 400), r"d_mm: 10000", "not finite"),
}


@pytest.mark.parametrize("case", sorted(MODEL_EDITS))
def test_a_bad_model_file_is_one_error_line(case: str, data: Path, tmp_path: Path) -> None:
    (old, new), where, words = MODEL_EDITS[case]
    model, text = _model_with(tmp_path, old, new)
    out = tmp_path / "out"
    code, _, err = run("identify", "--model", model, "--data", data, "--out", out, "-q")
    assert code == 1
    one_error_line(err, str(model), f"line {_line_of(text, where)}", words)
    assert snapshot(out) == {}


def test_an_arm_without_a_wrist_cannot_plan_poses_and_says_why(tmp_path: Path) -> None:
    data = parse_yaml(default_model_path().read_text(encoding="utf-8"))
    data["links"] = data["links"][:1]
    model = tmp_path / "one.mdh.yaml"
    model.write_text(dump_yaml(data), encoding="utf-8")
    out = tmp_path / "poses.csv"
    code, _, err = run("plan-poses", "--model", model, "--n", 5, "--pool", 50, "-o", out, "-q")
    assert code == 1
    one_error_line(err, "3-joint wrist", "1 joints")
    assert not out.exists()


# --- 1. more hand-edited calibration files and data files -----------------------------------------------------


def _hugeint(d: dict) -> None:
    d["parameters"]["dd1"]["value"] = 10**400


def _int_key(d: dict) -> None:
    d["parameters"] = {(5 if k == "dd1" else k): v for k, v in d["parameters"].items()}
    d["covariance"]["parameters"] = [k for k in d["covariance"]["parameters"] if k != "dd1"]
    d["covariance"]["matrix"] = [row[:6] + row[7:] for k, row in enumerate(d["covariance"]["matrix"]) if k != 6]


def _payload_rows(d: dict) -> None:
    d["payload_com_mm"] = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]


def _registration_rows(d: dict) -> None:
    d["base_transform"] = {"xyz_mm": [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]], "rpy_deg": [0.0, 0.0, 0.0]}


CALIBRATION_EDITS = {
    "huge whole number": (_hugeint, r"^  dd1:", "field 'dd1'", "finite number"),
    "number as a name": (_int_key, r"^  5:", "field '5'", "a parameter name is text"),
    "payload com of two rows": (_payload_rows, r"^payload_com_mm:", "field 'payload_com_mm'", "one row of 3"),
    "registration of two rows": (_registration_rows, r"^  xyz_mm:$", "base_transform.xyz_mm", "one row of 3"),
}


@pytest.mark.parametrize("case", sorted(CALIBRATION_EDITS))
def test_a_bad_calibration_file_is_one_error_line(case: str, calibrated: Path, data: Path, tmp_path: Path) -> None:
    edit, where, field, words = CALIBRATION_EDITS[case]
    path, text = _edited_calibration(calibrated, tmp_path, edit)
    code, _, err = run("validate", "--calibration", path, "--data", data)
    assert code == 1
    one_error_line(err, str(path), f"line {_line_of(text, where)}", field, words)


def _cell(data: Path, tmp_path: Path, column: str, value: str, row: int = 2) -> tuple[Path, int]:
    """The data file with ``column`` of data row ``row`` set to ``value``; (path, its line)."""
    lines = data.read_text(encoding="utf-8").splitlines()
    header = next(k for k, line in enumerate(lines) if line.startswith("pose,"))
    names = lines[header].split(",")
    cells = lines[header + row].split(",")
    cells[names.index(column)] = value
    lines[header + row] = ",".join(cells)
    path = tmp_path / "edited.csv"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path, header + row + 1


@pytest.mark.parametrize(
    ("column", "value", "words"),
    [("x_mm", "1e308", "not a tracker reading"), ("sigma_mm", "1e-300", "sigma must be at least")],
)
def test_a_data_cell_the_solver_cannot_take_is_refused(
    column: str, value: str, words: str, data: Path, tmp_path: Path
) -> None:
    path, line = _cell(data, tmp_path, column, value)
    out = tmp_path / "out"
    code, _, err = run("identify", "--data", path, "--out", out, "-q")
    assert code == 1
    one_error_line(err, str(path), f"line {line}", f"field '{column}'", words)
    assert snapshot(out) == {}


def test_a_targets_file_that_is_not_utf8_names_the_line(calibrated: Path, data: Path, tmp_path: Path) -> None:
    targets = tmp_path / "targets.csv"
    targets.write_bytes(("# café\n" + data.read_text(encoding="utf-8")).encode("latin-1"))
    out = tmp_path / "commands.csv"
    code, _, err = run("compensate", "--calibration", calibrated / "calibration.yaml", "--targets", targets, "-o", out)
    assert code == 1
    one_error_line(err, str(targets), "line 1", "not UTF-8")
    assert not out.exists()


def test_a_huge_whole_number_in_an_errors_file(tmp_path: Path) -> None:
    errors = tmp_path / "errors.yaml"
    errors.write_text("dd1: 1" + "0" * 400 + "\n", encoding="utf-8")
    out = tmp_path / "data.csv"
    code, _, err = run("simulate", "--poses", 3, "--errors", errors, "-o", out, "-q")
    assert code == 1
    one_error_line(err, str(errors), "line 1", "field 'dd1'", "finite number")
    assert not out.exists()


# --- 2. stderr: one line per error, of bounded length ---------------------------------------------------------


def test_a_long_value_is_cut_and_the_prefix_kept(calibrated: Path, data: Path, tmp_path: Path) -> None:
    def long_frame(d: dict) -> None:
        d["frame"] = [1] * 3000

    path, text = _edited_calibration(calibrated, tmp_path, long_frame)
    code, _, err = run("validate", "--calibration", path, "--data", data)
    assert code == 1
    line = _short(one_error_line(err, str(path), f"line {_line_of(text, r'^frame:')}", "field 'frame'", "frame must"))
    assert line.endswith("...")


def test_one_line_collapses_whitespace_and_cuts_long_text_keeping_the_head() -> None:
    from mdhcal.cli._stderr import one_line

    assert one_line("mdhcal: error: a.yaml, line 3: ", "two\nlines\tand  spaces") == (
        "mdhcal: error: a.yaml, line 3: two lines and spaces"
    )
    head = "mdhcal: error: " + "/very/long/path/" * 20 + "a.yaml, line 3, field 'x': "
    line = one_line(head, "word " * 400)
    assert line.startswith(head) and line.endswith(" ...") and len(head) + 200 < len(line) <= len(head) + 300
    assert len(one_line("mdhcal: error: ", "word " * 400)) <= len("mdhcal: error: ") + 300


def test_a_broken_urdf_is_one_error_line_without_yourdfpy_log(data: Path, tmp_path: Path, monkeypatch) -> None:
    import logging

    monkeypatch.setattr(logging.root, "handlers", [])  # as outside pytest: Python prints unhandled records on stderr
    text = KR210_URDF.read_text(encoding="utf-8")
    broken = tmp_path / "broken.urdf"
    broken.write_text(text[:3000], encoding="utf-8")  # cut inside an element
    out = tmp_path / "out"
    code, _, err = run("identify", "--urdf", broken, *URDF_CHAIN, "--data", data, "--out", out, "-q")
    assert code == 1
    line = one_error_line(err, str(broken), "line ")
    assert "Using different parsing approach" not in err and "yourdfpy" not in line
    assert snapshot(out) == {}


def test_library_log_records_and_warnings_print_as_one_line_warnings(capsys) -> None:
    import logging
    import warnings

    from mdhcal.cli._stderr import library_warnings

    logger = logging.getLogger("yourdfpy.urdf")
    with library_warnings():
        logger.warning("Unable to resolve\nfilename: %s", "x.stl")
        logger.debug("not shown")
        warnings.warn("overflow\nencountered", RuntimeWarning, stacklevel=1)
    assert capsys.readouterr().err.splitlines() == [
        "mdhcal: warning: yourdfpy.urdf: Unable to resolve filename: x.stl",
        "mdhcal: warning: RuntimeWarning: overflow encountered",
    ]
    assert not any(
        getattr(h, "emit", None) and type(h).__name__ == "_WarningLines" for h in logging.getLogger("yourdfpy").handlers
    )


# --- 3. continuous joints have no limit -----------------------------------------------------------------------


def _continuous_urdf(tmp_path: Path, joint: str) -> Path:
    text = KR210_URDF.read_text(encoding="utf-8")
    start = text.index(f'<joint name="{joint}"')
    end = text.index("</joint>", start)
    block = text[start:end].replace('type="revolute"', 'type="continuous"')
    block = re.sub(r' (lower|upper)="[^"]*"', "", block)
    path = tmp_path / "continuous.urdf"
    path.write_text(text[:start] + block + text[end:], encoding="utf-8")
    return path


def _joint_element(urdf_text: str, joint: str) -> str:
    start = urdf_text.index(f'<joint name="{joint}"')
    return urdf_text[start : urdf_text.index("</joint>", start)]


def test_a_urdf_continuous_joint_reads_past_180_deg_and_stays_continuous(data: Path, tmp_path: Path) -> None:
    urdf = _continuous_urdf(tmp_path, "joint_6")
    lines = data.read_text(encoding="utf-8").splitlines()
    header = next(k for k, line in enumerate(lines) if line.startswith("pose,"))
    column = lines[header].split(",").index("q6_deg")
    rows = [k for k in range(header + 1, len(lines)) if lines[k].split(",")[1] == "identification"]
    k = max(rows, key=lambda r: abs(float(lines[r].split(",")[column])))  # the reading nearest +-180 after a turn
    cells = lines[k].split(",")
    q6 = float(cells[column])
    cells[column] = repr(q6 - float(np.copysign(360.0, q6)))  # the same pose, one turn on
    assert 180.0 < abs(float(cells[column])) < 360.0
    lines[k] = ",".join(cells)
    turned = tmp_path / "turned.csv"
    turned.write_text("\n".join(lines) + "\n", encoding="utf-8")

    out = tmp_path / "out"
    code, stdout, err = run("identify", "--urdf", urdf, *URDF_CHAIN, "--data", turned, "--out", out, "--json", "-q")
    assert code == 0, err
    result = json.loads(stdout)
    code, stdout, err = run(
        "identify", "--urdf", KR210_URDF, *URDF_CHAIN, "--data", data, "--out", tmp_path / "plain", "--json", "-q"
    )
    assert code == 0, err
    plain = json.loads(stdout)
    for name, value in plain["parameters"].items():  # one turn of joint 6 changes nothing (to the solver's
        # stopping tolerance, 1e-4 sigma = 1e-6 mm: the round-off of sin and cos moves the fit by ~1e-8 mm)
        assert result["parameters"][name] == pytest.approx(value, abs=1e-7), name
    joint = _joint_element((out / "corrected.urdf").read_text(encoding="utf-8"), "joint_6")
    assert 'type="continuous"' in joint and "lower=" not in joint and "upper=" not in joint


def _continuous_model(tmp_path: Path) -> Path:
    model, _ = _model_with(tmp_path, "  q_min_deg: -185.0\n  q_max_deg: 185.0\n", "  continuous: true\n")
    return model


def test_an_mdh_continuous_joint_identifies_compensates_and_is_written_continuous(tmp_path: Path) -> None:
    model = _continuous_model(tmp_path)  # joint_1 without limits
    data = tmp_path / "data.csv"
    code, _, err = run("simulate", "--model", model, "--poses", 20, "--split", "--seed", 5, "-o", data, "-q")
    assert code == 0, err
    lines = [line for line in data.read_text(encoding="utf-8").splitlines() if not line.startswith("#")]
    q1 = np.array([float(line.split(",")[2]) for line in lines[1:]])
    assert -180.0 <= q1.min() < -90.0 and 90.0 < q1.max() <= 180.0  # drawn in [-180, 180]

    out = tmp_path / "calib"
    code, _, err = run("identify", "--model", model, "--data", data, "--out", out, "--no-report", "-q")
    assert code == 0, err
    table = (out / "corrected.mdh.yaml").read_text(encoding="utf-8")
    first_link = table[table.index("- joint: joint_1") : table.index("- joint: joint_2")]
    assert "continuous: true" in first_link and "q_min_deg" not in first_link and "q_max_deg" not in first_link
    joint = _joint_element((out / "corrected.urdf").read_text(encoding="utf-8"), "joint_1")
    assert 'type="continuous"' in joint and "lower=" not in joint

    targets = tmp_path / "targets.csv"
    targets.write_text(
        "pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\nA,182.6,-20,50,10,60,10\nB,-270,-20,50,10,60,10\n",
        encoding="utf-8",
    )
    commands = tmp_path / "commands.csv"
    code, _, err = run("compensate", "--calibration", out / "calibration.yaml", "--targets", targets, "-o", commands)
    assert code == 0, err
    rows = [line.split(",") for line in commands.read_text(encoding="utf-8").splitlines()[1:]]
    assert [row[-1] for row in rows] == ["ok", "ok"]
    assert float(rows[0][1]) == pytest.approx(182.6, abs=1.0) and float(rows[1][1]) == pytest.approx(-270.0, abs=1.0)
