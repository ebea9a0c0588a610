"""The command line end to end: every subcommand through main(argv), exit codes, bad input, the console script."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import re
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from mdhcal import MdhRobot, default_model_path, load_default_table
from mdhcal.cli import build_parser, main
from mdhcal.export import load_calibration
from mdhcal.jacobian import predict_points
from mdhcal.measurements import load_measurements, save_measurements
from mdhcal.parameters import PAPER_TABLE5_MM_DEG, ParameterSet, apply_errors
from mdhcal.simulate import in_tracker_frame, simulate_experiment, tracker_transform
from mdhcal.workflow import SIMULATED_MARK, OptionError, concatenate, select_parameters

COMMANDS = ("demo", "simulate", "identify", "validate", "compensate", "view")
OFFSET_M = np.array([0.06, 0.04, 0.1])  # the simulator's default sphere offset


def run(*argv: str) -> tuple[int, str, str]:
    """main(argv) with stdout and stderr captured: (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


def assert_one_line_error(err: str, *fragments: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("mdhcal: error: "), err
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in lines[0], (fragment, err)


@pytest.fixture(scope="module")
def data(tmp_path_factory) -> Path:
    """12 identification + 12 validation poses, Table 5 errors, 0.01 mm noise."""
    path = tmp_path_factory.mktemp("sim") / "data.csv"
    code, out, _ = run("simulate", "--poses", 12, "--split", "--seed", 7, "-o", path, "-q")
    assert code == 0 and "24 rows" in out
    return path


@pytest.fixture(scope="module")
def identified(data: Path, tmp_path_factory) -> tuple[Path, dict, str]:
    """(output folder, identify JSON, stderr) of one identification of ``data``."""
    out = tmp_path_factory.mktemp("calib") / "calib"
    code, stdout, stderr = run("identify", "--data", data, "--out", out, "--json", "-q")
    assert code == 0, stderr
    return out, json.loads(stdout), stderr


# --- parser and help ------------------------------------------------------------


@pytest.mark.parametrize("command", COMMANDS)
def test_every_subcommand_has_help_with_exit_codes(command: str) -> None:
    code, out, _ = run(command, "--help")
    assert code == 0
    assert out.startswith(f"usage: mdhcal {command}")
    assert "exit codes:" in out and "--debug" in out


def test_top_level_help_lists_the_commands_and_version() -> None:
    code, out, _ = run("--help")
    assert code == 0 and all(command in out for command in COMMANDS)
    code, out, _ = run("--version")
    assert code == 0 and out.startswith("mdhcal ")


@pytest.mark.parametrize(
    "argv",
    [
        ("identify", "--data", "x.csv", "--out", "o", "--bogus"),
        ("identify", "--out", "o"),  # --data missing
        ("simulate", "--poses", "0", "-o", "x.csv"),
        ("simulate", "--poses", "3", "--seed", "-1", "-o", "x.csv"),
        ("simulate", "--poses", "3", "--target-offset-mm", "1,2", "-o", "x.csv"),
        ("identify", "--data", "x.csv", "--out", "o", "--method", "newton"),
        ("frobnicate",),
        (),
    ],
)
def test_usage_errors_exit_with_2(argv: tuple[str, ...], tmp_path: Path) -> None:
    code, out, err = run(*argv)
    assert code == 2 and out == ""
    assert "usage: mdhcal" in err and "Traceback" not in err


def test_build_parser_accepts_global_flags_before_and_after_the_command() -> None:
    parser = build_parser()
    assert parser.parse_args(["--debug", "demo"]).debug is True
    assert parser.parse_args(["demo", "--debug"]).debug is True
    assert parser.parse_args(["demo"]).debug is False


# --- simulate -------------------------------------------------------------------


def test_simulate_writes_tracker_data_of_the_table5_robot(data: Path) -> None:
    lines = data.read_text().splitlines()
    assert lines[0].startswith(SIMULATED_MARK) and lines[1] == "# target_offset_mm: 60, 40, 100"
    table = load_default_table()
    ms = load_measurements(data, table)
    assert len(ms) == 24 and ms.sets.count("identification") == 12 and ms.sets.count("validation") == 12
    parameters = ParameterSet.kinematic(table)
    true = apply_errors(table, parameters, parameters.from_dict(PAPER_TABLE5_MM_DEG, display_units=True))
    noise = ms.single_point() - MdhRobot.from_table(true, OFFSET_M).measured_points(ms.q)
    nominal_error = ms.single_point() - MdhRobot.from_table(table, OFFSET_M).measured_points(ms.q)
    assert 0.005e-3 < np.sqrt(np.mean(noise**2)) < 0.015e-3  # sigma 0.01 mm per axis
    assert np.sqrt(np.mean(np.sum(nominal_error**2, axis=1))) > 1e-3  # Table 5 moves the points by mm


def test_simulate_errors_file_sets_exactly_those_errors(tmp_path: Path) -> None:
    errors = tmp_path / "errors.yaml"
    errors.write_text("dd2: 0.5\ndalpha3: -0.02\n")
    path = tmp_path / "exact.csv"
    code, _, err = run("simulate", "--poses", 5, "--errors", errors, "--noise-mm", 0, "-o", path, "-q")
    assert code == 0, err
    table = load_default_table()
    ms = load_measurements(path, table)
    parameters = ParameterSet.kinematic(table)
    true = apply_errors(table, parameters, parameters.from_dict({"dd2": 0.5, "dalpha3": -0.02}, display_units=True))
    expected = MdhRobot.from_table(true, OFFSET_M).measured_points(ms.q)
    np.testing.assert_allclose(ms.single_point(), expected, atol=1e-12)
    assert set(ms.sets) == {""} and ms.pose_ids[0] == "P001"


def test_simulate_bad_errors_file_names_file_line_and_key(tmp_path: Path) -> None:
    errors = tmp_path / "errors.yaml"
    errors.write_text("dd2: 0.5\ndq7: 1.0\n")
    code, _, err = run("simulate", "--poses", 3, "--errors", errors, "-o", tmp_path / "x.csv")
    assert code == 1
    assert_one_line_error(err, "errors.yaml", "line 2", "field 'dq7'")
    assert not (tmp_path / "x.csv").exists()


def test_simulate_never_replaces_a_file_it_did_not_write(tmp_path: Path) -> None:
    mine = tmp_path / "measured.csv"
    mine.write_text("pose,q1_deg\nreal data\n")
    code, _, err = run("simulate", "--poses", 3, "-o", mine)
    assert code == 1
    assert_one_line_error(err, "measured.csv", "refusing to overwrite")
    assert mine.read_text() == "pose,q1_deg\nreal data\n"
    assert run("simulate", "--poses", 3, "-o", mine, "--force", "-q")[0] == 0
    assert run("simulate", "--poses", 4, "-o", mine, "-q")[0] == 0  # now it is a simulated file
    assert len(load_measurements(mine, load_default_table())) == 4


# --- identify -------------------------------------------------------------------


def test_identify_json_is_the_only_stdout_and_holds_the_contract(identified) -> None:
    out, payload, stderr = identified
    for key in ("parameters", "identified", "held", "rank", "condition_number", "before", "after", "method"):
        assert key in payload
    assert payload["method"] == "damped" and payload["n_parameters"] == 25 and payload["rank"] <= 25
    assert set(payload["held"]) | set(payload["identified"]) == set(ParameterSet.kinematic(load_default_table()).names)
    assert payload["validation"]["n_points"] == 12
    assert payload["validation"]["after"]["rmse_mm"] < 0.05 < 1.0 < payload["validation"]["before"]["rmse_mm"]
    assert payload["validation"]["improvement_percent"]["rmse_mm"] > 95.0
    assert payload["data"] == {"file": str(payload["data"]["file"]), "n_identification": 12, "n_validation": 12,
                               "target_offsets_source": payload["data"]["target_offsets_source"]}  # fmt: skip
    assert "Table 6" in stderr and "Identifiability: rank r =" in stderr  # human text went to stderr
    for name in ("calibration.yaml", "corrected.mdh.yaml", "corrected.urdf", "report.html"):
        assert (out / name).is_file()
        assert payload["outputs"] and str(out / name) in payload["outputs"].values()


def test_identify_uses_the_offset_comment_of_the_data(identified) -> None:
    out, payload, _ = identified
    np.testing.assert_allclose(load_calibration(out / "calibration.yaml").target_offsets_mm, [[60.0, 40.0, 100.0]])
    assert "target_offset_mm" in payload["data"]["target_offsets_source"]


def test_validate_agrees_with_the_validation_of_identify(identified, data: Path) -> None:
    out, payload, _ = identified
    code, stdout, _ = run("validate", "--calibration", out / "calibration.yaml", "--data", data, "--json")
    assert code == 0
    report = json.loads(stdout)
    assert report["rows"] == "validation" and report["n_poses"] == 12
    for stage in ("before", "after"):
        assert report[stage]["rmse_mm"] == pytest.approx(payload["validation"][stage]["rmse_mm"], rel=1e-9)
    assert report["improvement_percent"]["x"]["max_mm"] == pytest.approx(
        (1 - report["after"]["x"]["max_mm"] / report["before"]["x"]["max_mm"]) * 100
    )
    calibration = load_calibration(out / "calibration.yaml")
    assert calibration.metadata["validation"]["after"]["rmse_mm"] == pytest.approx(report["after"]["rmse_mm"])


def test_validate_text_prints_tables_6_and_7_and_rows_all(identified, data: Path) -> None:
    out, _, _ = identified
    code, stdout, err = run("validate", "--calibration", out / "calibration.yaml", "--data", data, "--rows", "all")
    assert code == 0
    assert "Table 6" in stdout and "Table 7" in stdout and "Comprehensive RMSE" in stdout
    assert "the 24 poses" in stdout and "identification poses" in err  # the fit is part of "all"


def test_identify_text_output_and_params_option(data: Path, tmp_path: Path) -> None:
    code, out, err = run("identify", "--data", data, "--out", tmp_path, "--params=-link6", "--no-report", "-q")
    assert code == 0, err
    assert "rank r = " in out and "of P = 21 parameters" in out and "Table 7" in out
    assert not (tmp_path / "report.html").exists() and (tmp_path / "calibration.yaml").is_file()
    calibration = load_calibration(tmp_path / "calibration.yaml")
    assert "dtheta6" not in calibration.parameters.names and len(calibration.parameters) == 21


def test_select_parameters_groups_names_and_drops() -> None:
    table = load_default_table()
    kinematic = ParameterSet.kinematic(table)
    assert select_parameters("-link6", table, kinematic).names == [n for n in kinematic.names if not n.endswith("6")]
    assert len(select_parameters("kinematic,-dbeta2", table, kinematic)) == 24
    assert select_parameters("da2,dd3", table, kinematic).names == ["dd3", "da2"]  # Eq. (4) order
    assert select_parameters("alpha,target", table, kinematic).names[-3:] == ["target1_x", "target1_y", "target1_z"]
    assert "dbeta3" in select_parameters("kinematic,dbeta3", table, kinematic).names
    with pytest.raises(OptionError, match="unknown parameter or group 'dx9'"):
        select_parameters("dd2,dx9", table, kinematic)
    with pytest.raises(OptionError, match="dd7"):
        select_parameters("dd7", table, kinematic)
    with pytest.raises(OptionError, match="selects no parameter"):
        select_parameters("dd2,-dd2", table, kinematic)


def test_unknown_parameter_is_a_usage_error(data: Path, tmp_path: Path) -> None:
    code, _, err = run("identify", "--data", data, "--out", tmp_path, "--params", "dd2,dx9")
    assert code == 2 and "argument --params" in err and "Traceback" not in err


def test_bad_csv_exits_1_with_one_line_naming_file_line_and_field(data: Path, tmp_path: Path) -> None:
    lines = data.read_text().splitlines()
    header = lines[2].split(",")
    row = lines[5].split(",")
    row[header.index("y_mm")] = "12.5.3"
    lines[5] = ",".join(row)
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"
    code, stdout, err = run("identify", "--data", bad, "--out", out)
    assert code == 1 and stdout == ""
    assert_one_line_error(err, "bad.csv", "line 6", "field 'y_mm'")
    assert not out.exists()  # nothing written for bad data
    code, _, err = run("identify", "--data", bad, "--out", out, "--debug")
    assert code == 1 and "Traceback" in err and "InputError" in err


def test_missing_file_and_unwritable_output_exit_1(data: Path, tmp_path: Path) -> None:
    code, _, err = run("identify", "--data", tmp_path / "none.csv", "--out", tmp_path / "o")
    assert code == 1
    assert_one_line_error(err, "none.csv", "cannot read file")
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    code, _, err = run("identify", "--data", data, "--out", blocker / "sub", "-q")
    assert code == 1
    assert_one_line_error(err, "a-file/sub", "cannot create the output folder")


def test_identify_never_overwrites_its_input(data: Path, tmp_path: Path) -> None:
    inside = tmp_path / "report.html"  # the data sit where the report would go
    shutil.copy(data, inside)
    before = inside.read_bytes()
    code, _, err = run("identify", "--data", inside, "--out", tmp_path)
    assert code == 1
    assert_one_line_error(err, "report.html", "refusing to overwrite")
    assert inside.read_bytes() == before and not (tmp_path / "calibration.yaml").exists()


def test_identification_that_cannot_be_done_exits_1(data: Path, tmp_path: Path) -> None:
    few = tmp_path / "few.csv"
    lines = data.read_text().splitlines()
    few.write_text("\n".join(lines[:6]) + "\n")  # 3 poses: 9 equations for 25 parameters
    code, _, err = run("identify", "--data", few, "--out", tmp_path / "o", "-q")
    assert code == 1
    assert_one_line_error(err, "few.csv", "cannot identify from 3 poses", "fewer equations than parameters")


def test_identify_without_validation_rows_reports_the_fit(tmp_path: Path) -> None:
    path = tmp_path / "plain.csv"
    assert run("simulate", "--poses", 10, "-o", path, "-q")[0] == 0
    code, out, err = run("identify", "--data", path, "--out", tmp_path / "o", "--no-report", "-q", "--method", "ls")
    assert code == 0, err
    assert "no validation rows" in out and "the 10 identification poses" in out


def test_tracker_frame_data_identify_the_registration_and_validate_through_it(identified, tmp_path: Path) -> None:
    experiment = simulate_experiment(load_default_table(), n_identification=30, n_validation=10,
                                     target_offset=OFFSET_M, seed=1)  # fmt: skip
    transform = tracker_transform()
    data = concatenate(in_tracker_frame(experiment.identification, transform),
                       in_tracker_frame(experiment.validation, transform))  # fmt: skip
    path = tmp_path / "tracker.csv"
    save_measurements(replace(data, frame="tracker"), path)
    assert path.read_text().startswith("# frame: tracker")
    out = tmp_path / "o"
    code, stdout, err = run("identify", "--data", path, "--out", out, "--target-offset-mm", "60,40,100", "--json",
                            "--no-report", "-q")  # fmt: skip
    assert code == 0, err
    payload = json.loads(stdout)
    assert payload["frame"] == "tracker" and "base_rz" in payload["identified"] + payload["held"]
    assert payload["validation"]["after"]["rmse_mm"] < 0.05 < 1.0 < payload["validation"]["before"]["rmse_mm"]
    assert "tracker-to-base transform" in err
    calibration = load_calibration(out / "calibration.yaml")
    np.testing.assert_allclose(calibration.base_transform[:3, 3], transform[:3, 3], atol=2e-3)
    code, _, err = run("validate", "--calibration", identified[0] / "calibration.yaml", "--data", path)
    assert code == 1
    assert_one_line_error(err, "tracker.csv", "field 'frame'", "no tracker transform")


def test_model_urdf_needs_its_mdh_table_beside_it(tmp_path: Path) -> None:
    urdf = tmp_path / "robot.urdf"
    shutil.copy(default_model_path().with_name("kr210_r2700.urdf"), urdf)
    code, _, err = run("simulate", "--poses", 3, "--model", urdf, "-o", tmp_path / "d.csv")
    assert code == 1
    assert_one_line_error(err, "robot.urdf", "robot.mdh.yaml", "does not exist")
    shutil.copy(default_model_path(), tmp_path / "robot.mdh.yaml")
    code, _, err = run("simulate", "--poses", 10, "--model", urdf, "-o", tmp_path / "d.csv", "-q")
    assert code == 0, err
    code, _, err = run("identify", "--model", urdf, "--data", tmp_path / "d.csv", "--out", tmp_path / "o",
                       "--no-report", "-q")  # fmt: skip
    assert code == 0, err
    assert "smr_joint" in (tmp_path / "o" / "corrected.urdf").read_text()


# --- compensate -----------------------------------------------------------------


def _targets(data: Path, path: Path, extra: list[str]) -> Path:
    rows = list(csv.DictReader(line for line in data.read_text().splitlines() if not line.startswith("#")))
    lines = ["pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,payload_kg"]
    lines += [",".join([r["pose"], *(r[f"q{j}_deg"] for j in range(1, 7)), "120"]) for r in rows[:5]]
    path.write_text("\n".join(lines + extra) + "\n")
    return path


def test_compensate_commands_reach_the_nominal_poses_on_the_calibrated_arm(identified, data: Path, tmp_path) -> None:
    out, _, _ = identified
    targets = _targets(data, tmp_path / "targets.csv", ["WRIST,10,0,0,0,0,0,0"])  # q5 = 0: wrist singularity
    result = tmp_path / "sub" / "corrected.csv"
    code, stdout, err = run("compensate", "--calibration", out / "calibration.yaml", "--targets", targets, "-o", result)
    assert code == 0 and "6 rows, 5 ok" in stdout
    assert "1 of 6 rows are not ok (WRIST)" in err
    rows = list(csv.DictReader(result.open()))
    assert [r["pose"] for r in rows][-1] == "WRIST" and rows[0]["payload_kg"] == "120.0"
    assert rows[-1]["status"] != "ok" and rows[-1]["q1_deg"] == "" and rows[-1]["x_mm"] == ""
    calibration = load_calibration(out / "calibration.yaml")
    ok = [r for r in rows if r["status"] == "ok"]
    q_cmd = np.radians([[float(r[f"q{j}_deg"]) for j in range(1, 7)] for r in ok])
    q_nom = np.radians([[float(v) for v in line.split(",")[1:7]] for line in targets.read_text().splitlines()[1:6]])
    reached = calibration.corrected_robot().flange_poses(q_cmd)
    promised = calibration.nominal_robot().flange_poses(q_nom)
    np.testing.assert_allclose(reached[:, :3, 3], promised[:, :3, 3], atol=1e-6)
    # the Cartesian target is what the nominal controller computes for the command
    target = calibration.nominal_robot().flange_poses(q_cmd)[:, :3, 3] * 1e3
    np.testing.assert_allclose([[float(r[k]) for k in ("x_mm", "y_mm", "z_mm")] for r in ok], target, atol=1e-9)
    assert np.max(np.abs(q_cmd - q_nom)) > 1e-5  # the commands really differ from the targets


def test_compensate_bad_targets_and_no_row_ok(identified, data: Path, tmp_path: Path) -> None:
    out, _, _ = identified
    calibration = out / "calibration.yaml"
    bad = _targets(data, tmp_path / "bad.csv", ["HIGH,0,95,0,0,30,0,0"])
    code, _, err = run("compensate", "--calibration", calibration, "--targets", bad, "-o", tmp_path / "c.csv")
    assert code == 1
    assert_one_line_error(err, "bad.csv", "line 7", "field 'q2_deg'", "outside the limits")
    good = _targets(data, tmp_path / "good.csv", [])
    code, _, err = run("compensate", "--calibration", calibration, "--targets", good, "-o", tmp_path / "c.csv",
                       "--max-correction-deg", "1e-9")  # fmt: skip
    assert code == 1 and "no target could be corrected" in err
    assert all(r["status"].startswith("correction too large") for r in csv.DictReader((tmp_path / "c.csv").open()))
    code, _, err = run("compensate", "--calibration", calibration, "--targets", good, "-o", good)
    assert code == 1 and "refusing to overwrite" in err


# --- view -----------------------------------------------------------------------


def test_view_writes_a_self_contained_html_scene(identified, data: Path, tmp_path: Path) -> None:
    out, _, _ = identified
    html = tmp_path / "scene" / "scene.html"
    code, stdout, err = run("view", "--calibration", out / "calibration.yaml", "--data", data, "--pose", "V003",
                            "--html", html)  # fmt: skip
    assert code == 0, err
    assert stdout == f"wrote {html}\n"
    text = html.read_text()
    assert "<!DOCTYPE html>" in text[:200] and not re.search(r"<script[^>]*\bsrc\s*=", text, re.IGNORECASE)
    bare = tmp_path / "bare.html"
    assert run("view", "--calibration", out / "calibration.yaml", "--html", bare)[0] == 0
    assert len(text) > len(bare.read_text()) + 10_000  # the 24 points and their error arrows
    code, _, err = run("view", "--data", data, "--pose", "nope", "--html", bare)
    assert code == 2 and "no pose 'nope'" in err


def test_view_serves_until_ctrl_c(identified, monkeypatch: pytest.MonkeyPatch) -> None:
    import mdhcal.cli
    import mdhcal.viz

    calls: dict[str, object] = {}

    def fake_open(nominal, calibrated, q, *, open_browser=False, **scene):
        calls["q"], calls["scene"] = np.asarray(q), scene
        print("meshcat viewer: http://127.0.0.1:7000/static/")
        return "vis"

    def interrupt(_seconds: float) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(mdhcal.viz, "open_viewer", fake_open)
    monkeypatch.setattr(mdhcal.viz, "close_viewer", lambda vis: calls.setdefault("closed", vis))
    monkeypatch.setattr(mdhcal.cli.time, "sleep", interrupt)
    out, _, _ = identified
    code, stdout, err = run("view", "--calibration", out / "calibration.yaml")
    assert code == 0 and "http://127.0.0.1" in stdout and "Ctrl-C" in err
    assert calls["closed"] == "vis" and calls["scene"] == {}
    np.testing.assert_array_equal(calls["q"], np.zeros(6))  # the home pose without data
    code, _, err = run("view", "--calibration", out / "calibration.yaml", "--model", default_model_path())
    assert code == 2 and "--calibration" in err


# --- demo and the console script ------------------------------------------------


def test_demo_runs_the_papers_experiment_end_to_end(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    code, stdout, err = run("demo", "--out", out, "--seed", 0)
    assert code == 0, err
    for step in range(1, 7):
        assert f"[{step}/6] " in err
    assert "Table 6. Errors on the 50 validation poses" in stdout and "Table 7." in stdout
    assert "rank r = 23 of P = 25 parameters" in stdout and "condition number" in stdout
    for name in ("data.csv", "true_errors.yaml", "calibration.yaml", "corrected.mdh.yaml", "corrected.urdf",
                 "report.html", "scene.html"):  # fmt: skip
        assert (out / name).is_file(), name
        assert name in stdout
    calibration = load_calibration(out / "calibration.yaml")
    validation = calibration.metadata["validation"]
    assert validation["n_poses"] == 50
    assert validation["after"]["rmse_mm"] < 0.03 and validation["before"]["rmse_mm"] > 1.0
    table = load_default_table()
    ms = load_measurements(out / "data.csv", table)
    _, held_out = ms.split()
    predicted = predict_points(calibration.corrected_robot(), held_out.q, calibration.target_offsets)
    residual = held_out.points - predicted
    assert np.sqrt(np.mean(np.sum(residual**2, axis=2))) * 1e3 == pytest.approx(validation["after"]["rmse_mm"])
    code, stdout, _ = run("simulate", "--poses", 3, "--errors", out / "true_errors.yaml", "-o", out / "again.csv")
    assert code == 0


def test_console_script_and_python_m(data: Path, tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, "-m", "mdhcal", "identify", "--help"], capture_output=True, text=True)
    assert done.returncode == 0 and done.stdout.startswith("usage: mdhcal identify")
    bad = tmp_path / "bad.csv"
    bad.write_text("pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,x_mm,y_mm,z_mm\nP1,0,0,0,0,30,0,1,2,three\n")
    done = subprocess.run([sys.executable, "-m", "mdhcal", "validate", "--calibration", "c.yaml", "--data", bad],
                          capture_output=True, text=True, cwd=tmp_path)  # fmt: skip
    assert done.returncode == 1 and done.stdout == ""
    assert_one_line_error(done.stderr, "c.yaml")
    script = shutil.which("mdhcal") or shutil.which("mdhcal", path=str(Path(sys.executable).parent))
    if script is None:
        pytest.skip("no mdhcal console script on PATH or beside the interpreter")
    done = subprocess.run([script, "identify", "--data", bad, "--out", tmp_path / "o"], capture_output=True, text=True)
    assert done.returncode == 1
    assert_one_line_error(done.stderr, "bad.csv", "line 2", "field 'z_mm'")
    done = subprocess.run([script, "--version"], capture_output=True, text=True)
    assert done.returncode == 0 and done.stdout.startswith("mdhcal ")
