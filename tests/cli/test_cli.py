"""The command line end to end: every subcommand through main(argv), exit codes, bad input, the console script."""

from __future__ import annotations

import csv
import json
import re
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from mdhcal import MdhRobot, default_model_path, load_default_table
from mdhcal._runs import mark_markup, read_run_id
from mdhcal.calibration.files import corrected_urdf, load_calibration
from mdhcal.cli import build_parser
from mdhcal.identification.jacobian import predict_points
from mdhcal.identification.parameters import ParameterSet, apply_errors
from mdhcal.measurements import concatenate, load_measurements, save_measurements
from mdhcal.model.urdf import urdf_to_string
from mdhcal.simulation import PAPER_TABLE5_MM_DEG, in_tracker_frame, simulate_experiment, tracker_transform
from mdhcal.units import MM

from ..helpers import child_env, run

COMMANDS = ("demo", "simulate", "identify", "validate", "update", "compensate", "sensitivity", "plan-poses", "view")
OFFSET_M = np.array([0.06, 0.04, 0.1])  # the simulator's default sphere offset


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
        ("identify", "--data", "x.csv", "--out", "o", "--frame", "flange"),
        ("identify", "--data", "x.csv", "--out", "o", "--compliance", "0,2"),
        ("identify", "--data", "x.csv", "--out", "o", "--compliance", "two"),
        ("identify", "--data", "x.csv", "--out", "o", "--payload-com-mm", "1,2"),
        ("simulate", "--poses", "3", "--missing", "1.5", "-o", "x.csv"),
        ("simulate", "--poses", "3", "--outliers", "-1", "-o", "x.csv"),
        ("simulate", "--poses", "3", "--payloads", "0,-5", "-o", "x.csv"),
        ("simulate", "--poses", "3", "--frame", "flange", "-o", "x.csv"),
        ("simulate", "--poses", "3", "--tracker-yaw-deg", "north", "-o", "x.csv"),
        ("update", "--calibration", "c.yaml", "--data", "x.csv"),  # --out missing
        ("sensitivity", "--data", "x.csv", "--poses", "5"),
        ("sensitivity", "--poses", "0"),
        ("plan-poses", "--n", "0", "-o", "p.csv"),
        ("plan-poses", "--n", "5", "--criterion", "e", "-o", "p.csv"),
        ("plan-poses", "--n", "5"),  # -o missing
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
    assert lines[0].startswith("# simulated by mdhcal") and lines[1] == "# target_offset_mm: 60, 40, 100"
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
    assert 0.5 < payload["validation"]["predicted_rmse_mm"] / payload["validation"]["after"]["rmse_mm"] < 2.0
    assert payload["frame"] == "base" and payload["base_transform"] is None and payload["outliers"] == []
    assert payload["data"] == {
        "file": str(payload["data"]["file"]),
        "n_identification": 12,
        "n_validation": 12,
        "target_offsets_source": payload["data"]["target_offsets_source"],
    }
    assert "Table 6" in stderr and "Identifiability: rank r =" in stderr  # human text went to stderr
    for name in ("calibration.yaml", "corrected.mdh.yaml", "corrected.urdf", "report.html"):
        assert (out / name).is_file()
        assert payload["outputs"] and str(out / name) in payload["outputs"].values()


def test_identify_writes_the_corrected_urdf_the_library_writes(identified) -> None:
    out, _, _ = identified  # the command line writes it without yourdfpy; with the run comment of its set
    expected = urdf_to_string(corrected_urdf(load_calibration(out / "calibration.yaml")))
    run_id = read_run_id(out / "calibration.yaml")
    assert (out / "corrected.urdf").read_text(encoding="utf-8") == mark_markup(expected, run_id)


def test_identify_uses_the_offset_comment_of_the_data(identified) -> None:
    out, payload, _ = identified
    np.testing.assert_allclose(load_calibration(out / "calibration.yaml").target_offsets, [[0.06, 0.04, 0.1]])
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
    assert calibration.validation.after.total.rmse / MM == pytest.approx(report["after"]["rmse_mm"])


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
    experiment = simulate_experiment(
        load_default_table(), n_identification=30, n_validation=10, target_offset=OFFSET_M, seed=1
    )
    transform = tracker_transform()
    data = concatenate(
        in_tracker_frame(experiment.identification, transform), in_tracker_frame(experiment.validation, transform)
    )
    path = tmp_path / "tracker.csv"
    save_measurements(replace(data, frame="tracker"), path)
    assert path.read_text().startswith("# frame: tracker")
    out = tmp_path / "o"
    code, stdout, err = run(
        "identify", "--data", path, "--out", out, "--target-offset-mm", "60,40,100", "--json", "--no-report", "-q"
    )
    assert code == 0, err
    payload = json.loads(stdout)
    assert payload["frame"] == "tracker" and "base_rz" in payload["identified"] + payload["held"]
    assert payload["validation"]["after"]["rmse_mm"] < 0.05 < 1.0 < payload["validation"]["before"]["rmse_mm"]
    assert "tracker-to-base transform" in err
    calibration = load_calibration(out / "calibration.yaml")
    np.testing.assert_allclose(calibration.transform_tracker_to_base[:3, 3], transform[:3, 3], atol=2e-3)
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
    code, _, err = run(
        "identify", "--model", urdf, "--data", tmp_path / "d.csv", "--out", tmp_path / "o", "--no-report", "-q"
    )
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
    # a target past a limit (q2 <= 85 deg) is refused in its row, not with the whole file
    bad = _targets(data, tmp_path / "bad.csv", ["HIGH,0,95,0,0,30,0,0"])
    code, _, err = run("compensate", "--calibration", calibration, "--targets", bad, "-o", tmp_path / "c.csv")
    assert code == 0 and "1 of 6 rows are not ok (HIGH)" in err
    high = list(csv.DictReader((tmp_path / "c.csv").open()))[-1]
    assert high["status"].startswith("target outside joint limits: joint_2 = 95.000 deg > 85.000 deg")
    assert high["q2_deg"] == "" and high["x_mm"] == ""
    bad.write_text(bad.read_text().replace("HIGH,0,95,", "HIGH,0,x,"))
    code, _, err = run("compensate", "--calibration", calibration, "--targets", bad, "-o", tmp_path / "d.csv")
    assert code == 1
    assert_one_line_error(err, "bad.csv", "line 7", "field 'q2_deg'", "not a number")
    good = _targets(data, tmp_path / "good.csv", [])
    code, _, err = run(
        "compensate",
        "--calibration",
        calibration,
        "--targets",
        good,
        "-o",
        tmp_path / "c.csv",
        "--max-correction-deg",
        "1e-9",
    )
    assert code == 1 and "no target could be corrected" in err
    assert all(r["status"].startswith("correction too large") for r in csv.DictReader((tmp_path / "c.csv").open()))
    code, _, err = run("compensate", "--calibration", calibration, "--targets", good, "-o", good)
    assert code == 1 and "refusing to overwrite" in err


# --- demo and the console script ------------------------------------------------


def test_demo_runs_the_papers_experiment_end_to_end(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    code, stdout, err = run("demo", "--out", out, "--seed", 0)
    assert code == 0, err
    for step in range(1, 7):
        assert f"[{step}/6] " in err
    assert "Table 6. Errors on the 50 validation poses" in stdout and "Table 7." in stdout
    assert "rank r = 23 of P = 25 parameters" in stdout and "condition number" in stdout
    outliers = [line for line in stdout.splitlines() if line.startswith("outliers:")]
    assert outliers == ["outliers: none flagged (linear loss; false-alarm rate 1 % over all 50 poses)"]
    report = (out / "report.html").read_text()
    assert "Base joint angle error" in report and "The paper&#x27;s claim does not hold." in report
    for name in (
        "data.csv",
        "true_errors.yaml",
        "calibration.yaml",
        "corrected.mdh.yaml",
        "corrected.urdf",
        "report.html",
        "scene.html",
    ):
        assert (out / name).is_file(), name
        assert name in stdout
    calibration = load_calibration(out / "calibration.yaml")
    # the directions the data cannot see: printed, explained, and written to the file as the same text
    blind = [line.split(": ", 1)[1] for line in stdout.splitlines() if line.startswith("  not separable (mm, deg): ")]
    assert blind == list(calibration.identification.unidentifiable) and "dd3 - dd2" in blind  # dd2 comes first
    assert "d2/d3: joint axes 2 and 3 are parallel" in stdout and "link 6: one sphere gives 3 coordinates" in stdout
    validation = calibration.validation
    assert validation.n_poses == 50
    assert validation.after.total.rmse < 0.03 * MM and validation.before.total.rmse > 1.0 * MM
    table = load_default_table()
    ms = load_measurements(out / "data.csv", table)
    _, held_out = ms.split()
    predicted = predict_points(calibration.corrected_robot(), held_out.q, calibration.target_offsets)
    residual = held_out.points - predicted
    assert np.sqrt(np.mean(np.sum(residual**2, axis=2))) == pytest.approx(validation.after.total.rmse)
    code, stdout, _ = run(
        "simulate", "--poses", 3, "--errors", out / "true_errors.yaml", "-o", out.parent / "again.csv"
    )  # beside the set: nothing joins one
    assert code == 0


def test_console_script_and_python_m(data: Path, tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "mdhcal", "identify", "--help"], capture_output=True, text=True, env=child_env()
    )
    assert done.returncode == 0 and done.stdout.startswith("usage: mdhcal identify")
    bad = tmp_path / "bad.csv"
    bad.write_text("pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,x_mm,y_mm,z_mm\nP1,0,0,0,0,30,0,1,2,three\n")
    done = subprocess.run(
        [sys.executable, "-m", "mdhcal", "validate", "--calibration", "c.yaml", "--data", bad],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=child_env(),
    )
    assert done.returncode == 1 and done.stdout == ""
    assert_one_line_error(done.stderr, "c.yaml")
    script = shutil.which("mdhcal") or shutil.which("mdhcal", path=str(Path(sys.executable).parent))
    if script is None:
        pytest.skip("no mdhcal console script on PATH or beside the interpreter")
    done = subprocess.run(
        [script, "identify", "--data", bad, "--out", tmp_path / "o"], capture_output=True, text=True, env=child_env()
    )
    assert done.returncode == 1
    assert_one_line_error(done.stderr, "bad.csv", "line 2", "field 'z_mm'")
    done = subprocess.run([script, "--version"], capture_output=True, text=True, env=child_env())
    assert done.returncode == 0 and done.stdout.startswith("mdhcal ")


# --- real-cell data: tracker frame, several spheres, empty cells, outliers ----------


def _comment(path: Path, key: str) -> str:
    """The value of the ``# key: value`` comment of a file."""
    for line in path.read_text().splitlines():
        if line.startswith(f"# {key}:"):
            return line.split(":", 1)[1].strip()
    raise AssertionError(f"no '# {key}:' comment in {path}")


@pytest.fixture(scope="module")
def cell(tmp_path_factory) -> Path:
    """Tracker frame, 3 spheres, 10 % empty cells, 3 outlier poses: 30 + 30 poses."""
    path = tmp_path_factory.mktemp("cell") / "cell.csv"
    code, out, err = run(
        "simulate",
        "--poses",
        30,
        "--split",
        "--frame",
        "tracker",
        "--spheres",
        3,
        "--missing",
        0.1,
        "--outliers",
        3,
        "--seed",
        3,
        "-o",
        path,
    )
    assert code == 0, err
    assert "3 spheres" in out and "tracker frame" in out and "3 outlier poses" in out
    return path


@pytest.fixture(scope="module")
def cell_identified(cell: Path, tmp_path_factory) -> tuple[Path, dict, str]:
    out = tmp_path_factory.mktemp("cellcal") / "calib"
    code, stdout, stderr = run(
        "identify", "--data", cell, "--out", out, "--loss", "huber", "--identify-targets", "--json", "-q"
    )
    assert code == 0, stderr
    return out, json.loads(stdout), stderr


def test_simulate_tracker_frame_spheres_missing_and_outliers(cell: Path) -> None:
    text = cell.read_text()
    assert "# frame: tracker" in text and "# target_offset_mm: 60, 40, 100; -80, 50, 60; 30, -90, 80" in text
    outliers = _comment(cell, "outliers").split(", ")
    assert len(outliers) == 3 and all(pid.startswith("I") for pid in outliers)
    table = load_default_table()
    ms = load_measurements(cell, table)
    assert ms.frame == "tracker" and ms.n_targets == 3 and len(ms) == 60
    assert ms.visible.any(axis=1).all()  # every pose keeps a sphere
    assert 0.04 < 1.0 - ms.visible.mean() < 0.15  # about 10 % of the cells are empty
    # through the true transform the points are the Table 5 robot's, to the noise; outliers by 1-3 mm
    transform = tracker_transform()
    assert "xyz_mm -3758.77, 1368.08, 500" in _comment(cell, "true tracker transform (p_base = R p_tracker + t)")
    parameters = ParameterSet.kinematic(table)
    true = apply_errors(table, parameters, parameters.from_dict(PAPER_TABLE5_MM_DEG, display_units=True))
    offsets = np.array([[60, 40, 100], [-80, 50, 60], [30, -90, 80]]) * 1e-3
    base = ms.points @ transform[:3, :3].T + transform[:3, 3]
    miss = np.nanmax(np.linalg.norm(base - predict_points(MdhRobot.from_table(true), ms.q, offsets), axis=2), axis=1)
    bad = np.isin(ms.pose_ids, outliers)
    assert np.all((miss[bad] > 0.9e-3) & (miss[bad] < 3.1e-3)) and np.all(miss[~bad] < 0.06e-3)


def test_identify_tracker_cell_reports_transform_offsets_outliers_and_predicted_rmse(cell, cell_identified) -> None:
    out, payload, text = cell_identified
    assert payload["frame"] == "tracker" and payload["loss"] == "huber"
    transform = tracker_transform()
    summary = payload["base_transform"]
    # dd1 and base_tz are one direction: the held dd1 (0.626 mm in Table 5) moves into the registration
    expected = transform[:3, 3] * 1e3 - [0.0, 0.0, PAPER_TABLE5_MM_DEG["dd1"]]
    np.testing.assert_allclose(summary["xyz_mm"], expected, atol=0.05)
    assert all(0 < s < 0.05 for s in summary["xyz_std_mm"]) and all(0 < s < 1e-3 for s in summary["rpy_std_deg"])
    true_offsets = [[60, 40, 100], [-80, 50, 60], [30, -90, 80]]
    for sphere, truth in zip(payload["target_offsets_mm"], true_offsets, strict=True):
        np.testing.assert_allclose(sphere["xyz_mm"], truth, atol=0.5)  # link-6 errors trade with the offsets
        assert all(0 < s < 0.05 for s in sphere["std_mm"])
    flagged = {entry["pose"] for entry in payload["outliers"]}
    assert flagged == set(_comment(cell, "outliers").split(", "))
    assert all(0.9 < entry["residual_mm"] < 3.1 for entry in payload["outliers"])
    validation = payload["validation"]
    assert validation["after"]["rmse_mm"] < 0.05
    assert 0.5 < validation["predicted_rmse_mm"] / validation["after"]["rmse_mm"] < 2
    assert "tracker-to-base transform (identified" in text and " ± " in text and "sphere 3: (" in text
    assert "outliers: 3 flagged" in text and "'# outliers' comment names 3: 3 flagged" in text
    assert re.search(r"validation RMSE: measured 0\.0\d+ mm, predicted 0\.0\d+ mm", text)
    report = (out / "report.html").read_text()
    assert "Flagged outlier poses (3)" in report and all(pid in report for pid in flagged)
    assert "Base joint angle error" in report and "paper&#x27;s claim" in report  # Table 8 with the verdict
    calibration = load_calibration(out / "calibration.yaml")
    assert calibration.validation.predicted_rmse / MM == pytest.approx(validation["predicted_rmse_mm"])


def test_identify_frame_option_overrides_the_file(cell: Path, tmp_path: Path) -> None:
    bare = tmp_path / "bare.csv"
    bare.write_text("".join(line + "\n" for line in cell.read_text().splitlines() if line != "# frame: tracker"))
    assert load_measurements(bare, load_default_table()).frame == "base"
    code, stdout, err = run(
        "identify",
        "--data",
        bare,
        "--out",
        tmp_path / "o",
        "--frame",
        "tracker",
        "--loss",
        "huber",
        "--json",
        "--no-report",
        "-q",
    )
    assert code == 0, err
    payload = json.loads(stdout)
    assert payload["frame"] == "tracker" and payload["validation"]["after"]["rmse_mm"] < 0.05
    assert "--frame tracker: the points are taken as tracker-frame" in err


def test_simulate_tracker_options_and_their_checks(tmp_path: Path) -> None:
    base, moved = tmp_path / "base.csv", tmp_path / "moved.csv"
    assert run("simulate", "--poses", 4, "--noise-mm", 0, "-o", base, "-q")[0] == 0
    code, _, err = run(
        "simulate",
        "--poses",
        4,
        "--noise-mm",
        0,
        "--frame",
        "tracker",
        "--tracker-mm",
        "-1000,2500,300",
        "--tracker-yaw-deg",
        45,
        "--tracker-tilt-deg",
        0,
        "-o",
        moved,
    )
    assert code == 0, err
    table = load_default_table()
    in_base, in_tracker = load_measurements(base, table), load_measurements(moved, table)
    yaw = np.radians(45.0)
    rotation = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    mapped = in_tracker.points @ rotation.T + np.array([-1.0, 2.5, 0.3])
    np.testing.assert_allclose(mapped, in_base.points, atol=1e-9)
    for argv, option in [
        (("--tracker-mm", "1,2,3"), "--tracker-mm"),  # without --frame tracker
        (("--missing", "0.2"), "--missing"),  # one sphere
        (("--outliers", "5"), "--outliers"),  # more than the poses
        (("--spheres", "2", "--target-offset-mm", "1,2,3"), "--target-offset-mm"),
        (("--spheres", "7"), "--spheres"),
        (("--payload-com-mm", "0,0,100"), "--payload-com-mm"),  # without --compliance
    ]:
        code, out, err = run("simulate", "--poses", 4, *argv, "-o", tmp_path / "x.csv")
        assert code == 2 and option in err and "Traceback" not in err, (argv, err)
    assert not (tmp_path / "x.csv").exists()


# --- payload and joint compliance -----------------------------------------------------


@pytest.fixture(scope="module")
def loaded(tmp_path_factory) -> Path:
    """Poses spread over 0, 105, 210 kg, joints 2 and 3 bending with the simulator's compliance."""
    path = tmp_path_factory.mktemp("load") / "load.csv"
    code, out, err = run(
        "simulate", "--poses", 30, "--split", "--payloads", "0,105,210", "--compliance", "--seed", 4, "-o", path
    )
    assert code == 0, err
    return path


@pytest.fixture(scope="module")
def compliant(loaded: Path, tmp_path_factory) -> tuple[Path, dict, str]:
    out = tmp_path_factory.mktemp("compliant") / "calib"
    code, stdout, stderr = run(
        "identify", "--data", loaded, "--out", out, "--compliance", "2,3", "--json", "--no-report", "-q"
    )
    assert code == 0, stderr
    return out, json.loads(stdout), stderr


def test_simulate_payloads_and_compliance(loaded: Path, tmp_path: Path) -> None:
    from mdhcal.model.compliance import SIMULATOR_COMPLIANCE, deflection

    assert SIMULATOR_COMPLIANCE == {2: 5e-8, 3: 1e-7}
    code, helptext, _ = run("simulate", "--help")
    assert code == 0 and "c2 = 5e-08, c3 = 1e-07" in helptext and "rad/(N m)" in helptext
    table = load_default_table()
    ms = load_measurements(loaded, table)
    np.testing.assert_array_equal(ms.payload_kg[:6], [0, 105, 210, 0, 105, 210])
    exact = tmp_path / "exact.csv"
    code, _, err = run(
        "simulate",
        "--poses",
        6,
        "--payloads",
        "50,200",
        "--compliance",
        "--payload-com-mm",
        "0,0,150",
        "--noise-mm",
        0,
        "-o",
        exact,
    )
    assert code == 0, err
    assert "true compliance: c2 = 5e-08, c3 = 1e-07" in exact.read_text()
    ms = load_measurements(exact, table)
    np.testing.assert_array_equal(ms.payload_kg, [50, 200, 50, 200, 50, 200])
    parameters = ParameterSet.kinematic(table)
    true = apply_errors(table, parameters, parameters.from_dict(PAPER_TABLE5_MM_DEG, display_units=True))
    robot = MdhRobot.from_table(true, OFFSET_M)
    bent = ms.q + deflection(robot, ms.q, SIMULATOR_COMPLIANCE, ms.payload_kg, (0.0, 0.0, 0.15))
    np.testing.assert_allclose(ms.single_point(), robot.measured_points(bent), atol=1e-12)
    assert np.max(np.linalg.norm(ms.single_point() - robot.measured_points(ms.q), axis=1)) > 0.2e-3


def test_identify_compliance_from_payload_column(compliant, loaded: Path, tmp_path: Path) -> None:
    out, payload, text = compliant
    c2, c3 = payload["parameters"]["c2"], payload["parameters"]["c3"]
    assert c2["unit"] == "urad/(kN m)" and c2["value"] == pytest.approx(50.0, rel=0.05)
    assert c3["value"] == pytest.approx(100.0, rel=0.05) and 0 < c3["std"] < 5
    assert payload["validation"]["after"]["rmse_mm"] < 0.04
    assert re.search(r"joint compliance c2 = 5\.\d+e-08 ± [\d.e-]+ rad/\(N m\); stiffness (19|20)\.\d MN m/rad", text)
    assert load_calibration(out / "calibration.yaml").compliance.keys() == {2, 3}
    code, stdout, _ = run("identify", "--data", loaded, "--out", tmp_path / "rigid", "--json", "--no-report", "-q")
    assert code == 0 and json.loads(stdout)["validation"]["after"]["rmse_mm"] > 0.2  # the rigid model misses it
    code, _, err = run("identify", "--data", loaded, "--out", tmp_path / "o", "--compliance", "2,7")
    assert code == 2 and "joint 7 does not exist" in err
    code, _, err = run("identify", "--data", loaded, "--out", tmp_path / "o", "--payload-com-mm", "0,0,100")
    assert code == 2 and "--payload-com-mm" in err and "needs --compliance" in err


def test_a_compliance_not_above_zero_by_two_sigma_gets_no_stiffness(tmp_path: Path) -> None:
    """Data of a rigid arm: c2, c3 are 0 within their sigma, so no finite stiffness (it printed 4150 MN m/rad)."""
    data = tmp_path / "rigid.csv"
    assert run("simulate", "--poses", 50, "--split", "--seed", 7, "-o", data, "-q")[0] == 0
    assert "compliance" not in data.read_text(encoding="utf-8")  # the truth has none: its stiffness is infinite
    out = tmp_path / "c"
    code, text, err = run("identify", "--data", data, "--out", out, "--compliance", "2,3", "--no-report")
    assert code == 0, err
    saved = yaml.safe_load((out / "calibration.yaml").read_text(encoding="utf-8"))["parameters"]
    for name in ("c2", "c3"):
        value, std = saved[name]["value"], saved[name]["std"]  # urad/(kN m)
        assert abs(value) < 2 * std  # the file: not resolved from 0
        line = next(x for x in text.splitlines() if x.startswith(f"joint compliance {name} = "))
        assert line.endswith("; no stiffness: c is not above 0 by two sigma"), line


@pytest.mark.slow  # several seconds: the README's command leaves it to .ci/run's slow run
def test_identify_payload_com_is_used_and_recorded(tmp_path: Path) -> None:
    path = tmp_path / "com.csv"
    assert (
        run(
            "simulate",
            "--poses",
            25,
            "--split",
            "--payloads",
            "210",
            "--compliance",
            "--payload-com-mm",
            "0,0,400",
            "-o",
            path,
            "-q",
        )[0]
        == 0
    )
    results = {}
    for com in ("0,0,400", "0,0,0"):
        code, stdout, err = run(
            "identify",
            "--data",
            path,
            "--out",
            tmp_path / com,
            "--compliance",
            "2,3",
            "--payload-com-mm",
            com,
            "--json",
            "--no-report",
            "-q",
        )
        assert code == 0, err
        results[com] = json.loads(stdout)
    assert results["0,0,400"]["parameters"]["c3"]["value"] == pytest.approx(100.0, rel=0.05)
    com = load_calibration(tmp_path / "0,0,400" / "calibration.yaml").payload_com
    np.testing.assert_array_equal(com, [0.0, 0.0, 400.0 * MM])
    right, wrong = (results[c]["parameters"]["c2"]["value"] for c in ("0,0,400", "0,0,0"))
    assert abs(right - 50.0) < abs(wrong - 50.0)


def test_bad_payload_cell_exits_1_naming_line_and_field(loaded: Path, tmp_path: Path) -> None:
    lines = loaded.read_text().splitlines()
    header = next(k for k, line in enumerate(lines) if line.startswith("pose,"))
    row = lines[header + 2].split(",")
    row[lines[header].split(",").index("payload_kg")] = "-3"
    lines[header + 2] = ",".join(row)
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    code, stdout, err = run("identify", "--data", bad, "--out", tmp_path / "o", "--compliance", "2,3")
    assert code == 1 and stdout == ""
    assert_one_line_error(err, "bad.csv", f"line {header + 3}", "field 'payload_kg'")


def test_compensate_makes_up_for_the_deflection_per_payload(compliant, loaded: Path, tmp_path: Path) -> None:
    from mdhcal.model.compliance import deflection

    out, _, _ = compliant
    calibration = load_calibration(out / "calibration.yaml")
    rows = [r for r in csv.DictReader(line for line in loaded.read_text().splitlines() if not line.startswith("#"))]
    lines = ["pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,payload_kg"]
    lines += [
        ",".join([r["pose"], *(r[f"q{j}_deg"] for j in range(1, 7)), kg])
        for r, kg in zip(rows[:7], ["0", "105", "210", "105", "0", "0", "210"], strict=True)
    ]
    targets = tmp_path / "targets.csv"
    targets.write_text("\n".join(lines) + "\n")
    result = tmp_path / "corrected.csv"
    code, stdout, err = run("compensate", "--calibration", out / "calibration.yaml", "--targets", targets, "-o", result)
    assert code == 0, err
    assert "7 rows, 7 ok" in stdout and "at payloads 0, 105, 210 kg" in stdout
    written = list(csv.DictReader(result.open()))
    payload = np.array([float(r["payload_kg"]) for r in written])
    q_cmd = np.radians([[float(r[f"q{j}_deg"]) for j in range(1, 7)] for r in written])
    q_nom = np.radians([[float(v) for v in line.split(",")[1:7]] for line in targets.read_text().splitlines()[1:]])
    robot = calibration.corrected_robot()
    reached = robot.flange_poses(q_cmd + deflection(robot, q_cmd, calibration.compliance, payload))
    promised = calibration.nominal_robot().flange_poses(q_nom)
    np.testing.assert_allclose(reached[:, :3, 3], promised[:, :3, 3], atol=1e-6)
    assert np.max(np.abs(robot.flange_poses(q_cmd)[:, :3, 3] - promised[:, :3, 3])) > 0.2e-3  # deflection matters
    bare = tmp_path / "bare.csv"
    bare.write_text("q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\n10,-20,30,40,50,60\n")
    code, stdout, _ = run(
        "compensate", "--calibration", out / "calibration.yaml", "--targets", bare, "-o", tmp_path / "c.csv"
    )
    assert code == 0 and "no payload_kg column: 0 kg" in stdout


# --- sensitivity (Table 8) ------------------------------------------------------------


def test_sensitivity_prints_table8_ranking_and_the_verdict() -> None:
    code, out, err = run("sensitivity", "--poses", 20, "--seed", 2)
    assert code == 0, err
    assert "Table 8." in out and "Base joint angle error" in out and "Wrist joint errors" in out
    assert "Rank  Parameter  RMS (mm)" in out and "20 sampled poses (seed 2)" in out
    verdict = [line for line in out.splitlines() if line.startswith("Verdict on the paper's claim:")]
    assert len(verdict) == 1 and verdict[0].startswith("Verdict on the paper's claim: does not hold. Claim:")


def test_sensitivity_json_is_the_sensitivity_of_those_poses(identified, data: Path) -> None:
    from mdhcal.analysis.sensitivity import compute_sensitivity
    from mdhcal.simulation import sample_poses

    table = load_default_table()
    code, out, _ = run("sensitivity", "--poses", 15, "--seed", 4, "--target-offset-mm", "10,-20,150", "--json")
    assert code == 0
    payload = json.loads(out)
    expected = compute_sensitivity(
        MdhRobot.from_table(table),
        sample_poses(table, 15, np.random.default_rng(4)),
        target_offsets=[[0.01, -0.02, 0.15]],
    )
    assert payload == json.loads(json.dumps(expected.to_dict()))
    assert payload["paper_claim"]["holds"] is False
    code, out, _ = run("sensitivity", "--data", data, "--calibration", identified[0] / "calibration.yaml", "--json")
    assert code == 0
    payload = json.loads(out)
    assert payload["n_poses"] == 24 and payload["n_targets"] == 1
    code, out, _ = run("sensitivity", "--data", data)
    assert code == 0 and "the 24 poses of" in out and "from the '# target_offset_mm' comment" in out


def test_sensitivity_usage_and_bad_input(identified, data: Path, tmp_path: Path) -> None:
    code, _, err = run(
        "sensitivity", "--calibration", identified[0] / "calibration.yaml", "--model", default_model_path()
    )
    assert code == 2 and "--calibration" in err
    code, _, err = run("sensitivity", "--data", data, "--seed", 3)
    assert code == 2 and "--seed" in err
    bad = tmp_path / "poses.csv"
    bad.write_text("pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\nA,0,0,0,0,30,0\nB,0,0,zero,0,30,0\n")
    code, out, err = run("sensitivity", "--data", bad)
    assert code == 1 and out == ""
    assert_one_line_error(err, "poses.csv", "line 3", "field 'q3_deg'")


# --- update ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def previous(tmp_path_factory) -> Path:
    """A 30-pose calibration of the Table 5 robot."""
    root = tmp_path_factory.mktemp("previous")
    assert run("simulate", "--poses", 30, "--seed", 21, "-o", root / "d.csv", "-q")[0] == 0
    code, _, err = run("identify", "--data", root / "d.csv", "--out", root / "calib", "--no-report", "-q")
    assert code == 0, err
    return root / "calib" / "calibration.yaml"


def _drifted(path: Path, poses: int, seed: int) -> Path:
    """Data of the Table 5 robot after dtheta2 drifted by 0.01 deg and da2 by 0.05 mm."""
    errors = dict(PAPER_TABLE5_MM_DEG)
    errors["dtheta2"] = errors.get("dtheta2", 0.0) + 0.01
    errors["da2"] = errors.get("da2", 0.0) + 0.05
    errors_file = path.with_suffix(".errors.yaml")
    errors_file.write_text("".join(f"{k}: {v!r}\n" for k, v in errors.items()))
    code, _, err = run(
        "simulate", "--poses", poses, "--split", "--errors", errors_file, "--seed", seed, "-o", path, "-q"
    )
    assert code == 0, err
    return path


def test_update_learns_the_drift_and_records_its_parent(previous: Path, tmp_path: Path) -> None:
    import hashlib

    new = _drifted(tmp_path / "new.csv", 12, 31)
    out = tmp_path / "updated"
    code, stdout, err = run("update", "--calibration", previous, "--data", new, "--out", out, "--json")
    assert code == 0, err
    payload = json.loads(stdout)
    drift = payload["update"]["drift_learnt"]
    assert drift["dtheta2"] > 0.005 and drift["da2"] > 0.025  # [deg], [mm]: the two that moved get room
    changes = payload["update"]["changes"]
    assert changes["dtheta2"] == pytest.approx(0.01, abs=0.003) and changes["da2"] == pytest.approx(0.05, abs=0.015)
    others = [abs(v) for n, v in changes.items() if n not in ("dtheta2", "da2")]
    assert max(others) < 0.3 * changes["da2"] and sum(v > 0.01 for v in others) <= 1  # the others hardly move
    for where in ("new_poses", "validation"):
        compared = payload["update"][where]
        assert compared["previous"]["rmse_mm"] > 0.15 > 0.04 > compared["updated"]["rmse_mm"]
    calibration = load_calibration(out / "calibration.yaml")
    parent = calibration.provenance.parent
    assert parent.sha256 == hashlib.sha256(previous.read_bytes()).hexdigest() and parent.file == str(previous)
    assert parent.created == load_calibration(previous).provenance.created
    to_display = {p.name: p.to_display for p in calibration.parameters}
    learnt = calibration.provenance.update.drift_learnt  # [SI]
    assert {n: v * to_display[n] for n, v in learnt.items()} == pytest.approx(drift)
    for name in ("corrected.mdh.yaml", "corrected.urdf", "report.html"):
        assert (out / name).is_file() and str(out / name) in payload["outputs"].values()
    expected = mark_markup(urdf_to_string(corrected_urdf(calibration)), read_run_id(out / "calibration.yaml"))
    assert (out / "corrected.urdf").read_text(encoding="utf-8") == expected
    assert "Update of the previous calibration" in (out / "report.html").read_text()
    assert "drift learnt since the previous calibration (one sigma): " in err and "dtheta2" in err
    assert re.search(r"on the 12 new poses \(the fit\): comprehensive RMSE previous 0\.\d+ -> updated 0\.0\d+ mm", err)


def test_update_refuses_bad_combinations(previous: Path, cell: Path, data: Path, tmp_path: Path) -> None:
    code, _, err = run("update", "--calibration", previous, "--data", data, "--out", previous.parent)
    assert code == 1
    assert_one_line_error(err, "calibration.yaml", "refusing to overwrite")
    code, _, err = run("update", "--calibration", previous, "--data", cell, "--out", tmp_path / "o")
    assert code == 1
    assert_one_line_error(err, "cell.csv", "the data have 6 joints and 3 spheres, calibration.yaml 6 and 1")
    lines = data.read_text().splitlines()
    lines[4] = lines[4].replace("identification", "calibration")
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    code, _, err = run("update", "--calibration", previous, "--data", bad, "--out", tmp_path / "o")
    assert code == 1
    assert_one_line_error(err, "bad.csv", "line 5", "field 'set'")
    assert not (tmp_path / "o").exists()


# --- plan-poses --------------------------------------------------------------------------


def test_plan_poses_writes_targets_and_beats_a_random_set(identified, tmp_path: Path) -> None:
    from mdhcal.measurements.targets import load_targets
    from mdhcal.workflow import plan_poses

    path = tmp_path / "plan" / "poses.csv"
    code, out, err = run(
        "plan-poses", "--n", 15, "--pool", 300, "--seed", 5, "--tracker-mm", "-3759,1368,500", "-o", path
    )
    assert code == 0, err
    assert "[1/3] drawing 300 candidate poses" in err and "[2/3] choosing 15 poses" in err and "100 %" in err
    assert "tracker frame" in out
    scores = {
        m.group(1): (float(m.group(2)), float(m.group(3)))
        for m in re.finditer(r"^(D index|O1 index|condition number)\D*\s+([\d.]+)\s+([\d.]+)$", out, re.M)
    }
    assert scores["D index"][0] > scores["D index"][1] and scores["O1 index"][0] > scores["O1 index"][1]
    table = load_default_table()
    targets = load_targets(path, table)
    assert targets.pose_ids[0] == "M001" and len(targets.pose_ids) == 15 and targets.payload_kg is None
    plan = plan_poses(
        table,
        15,
        pool_size=300,
        seed=5,
        tracker_position=(-3.759, 1.368, 0.5),
        target_offsets=[OFFSET_M],
        frame="tracker",
    ).plan
    np.testing.assert_allclose(targets.q, plan.q, atol=1e-12)
    assert scores["D index"][0] == pytest.approx(plan.log_det, abs=0.01)
    # the documented round trip: add the measured columns and it is a measurement CSV
    lines = path.read_text().splitlines()
    measured = tmp_path / "measured.csv"
    body = [
        line if line.startswith("#") else line + (",x_mm,y_mm,z_mm" if line.startswith("pose") else ",1,2,3")
        for line in lines
    ]
    measured.write_text("\n".join(body) + "\n")
    assert len(load_measurements(measured, table)) == 15
    code, out, _ = run(
        "compensate",
        "--calibration",
        identified[0] / "calibration.yaml",
        "--targets",
        path,
        "-o",
        tmp_path / "commands.csv",
    )
    assert code == 0 and "15 rows" in out


def test_plan_poses_checks(tmp_path: Path) -> None:
    code, _, err = run("plan-poses", "--n", 50, "--pool", 20, "-o", tmp_path / "p.csv")
    assert code == 2 and "pool of 20" in err
    mine = tmp_path / "mine.csv"
    mine.write_text("pose,q1_deg\n")
    code, _, err = run("plan-poses", "--n", 5, "--pool", 50, "-o", mine)
    assert code == 1
    assert_one_line_error(err, "mine.csv", "refusing to overwrite")
    code, out, _ = run("plan-poses", "--n", 8, "--pool", 60, "--criterion", "o1", "-o", tmp_path / "p.csv", "-q")
    assert code == 0 and "criterion o1" in out and "base frame" in out
    assert run("plan-poses", "--n", 8, "--pool", 60, "-o", tmp_path / "p.csv", "-q")[0] == 0  # replaces its own file


def test_controller_joint_map_goes_through_simulate_plan_and_compensate(tmp_path: Path) -> None:
    """A FANUC-like controller (J3 against the horizontal, J5 flipped): every joint column is a controller value."""
    from mdhcal import save_mdh_yaml
    from mdhcal.measurements.targets import load_targets
    from mdhcal.model.joints import JointMap

    table = load_default_table()
    matrix, offset = np.eye(6), np.zeros(6)
    matrix[2, 1], matrix[4, 4], offset[2] = -1.0, -1.0, np.radians(-90.0)
    mapped = replace(table, controller_map=JointMap(matrix, offset))
    model = tmp_path / "fanuc.mdh.yaml"
    save_mdh_yaml(mapped, model)
    data = tmp_path / "d.csv"
    assert run("simulate", "--poses", 20, "--model", model, "-o", data, "-q")[0] == 0
    code, _, err = run("identify", "--model", model, "--data", data, "--out", tmp_path / "c", "--no-report", "-q")
    assert code == 0, err
    poses = tmp_path / "poses.csv"
    assert run("plan-poses", "--n", 10, "--pool", 80, "--model", model, "-o", poses, "-q")[0] == 0
    raw = np.radians(np.loadtxt(poses, delimiter=",", comments="#", skiprows=4, usecols=range(1, 7)))
    planned = load_targets(poses, mapped)
    np.testing.assert_allclose(mapped.controller_map.to_model(raw), planned.q, atol=1e-12)
    assert np.abs(raw[:, 2] - planned.q[:, 2]).max() > 0.1  # the file holds controller values
    commands = tmp_path / "commands.csv"
    code, out, err = run(
        "compensate", "--calibration", tmp_path / "c" / "calibration.yaml", "--targets", poses, "-o", commands
    )
    assert code == 0, err
    rows = [r for r in csv.DictReader(commands.open()) if r["status"] == "ok"]
    assert rows
    q_cmd = mapped.controller_map.to_model(np.radians([[float(r[f"q{j}_deg"]) for j in range(1, 7)] for r in rows]))
    q_nom = planned.q[[planned.pose_ids.index(r["pose"]) for r in rows]]
    calibration = load_calibration(tmp_path / "c" / "calibration.yaml")
    reached = calibration.corrected_robot().flange_poses(q_cmd)[:, :3, 3]
    np.testing.assert_allclose(reached, calibration.nominal_robot().flange_poses(q_nom)[:, :3, 3], atol=1e-6)


def test_plan_poses_acceptance_angle(tmp_path: Path) -> None:
    from mdhcal.measurements.targets import load_targets

    # A tracker 1 m above the base sees the sphere within 30 deg of its axis in 0.2 % of the samples: about 60
    # of the 30,000 a pool of 100 may draw (a pool of 500 drew 110,000, 3.6 times as long, to show the same).
    narrow = ("plan-poses", "--n", 50, "--tracker-mm", "0,0,1000", "--pool", 100, "-o", tmp_path / "p.csv", "-q")
    code, _, err = run(*narrow)
    assert code == 1
    assert_one_line_error(err, "cannot plan 50 poses: only ", "of 100 poses pass", "--acceptance-deg", "--pool")
    assert not (tmp_path / "p.csv").exists()
    code, _, err = run(
        "plan-poses",
        "--n",
        10,
        "--tracker-mm",
        "0,0,1000",
        "--pool",
        100,
        "--acceptance-deg",
        90,
        "-o",
        tmp_path / "p.csv",
        "-q",
    )
    assert code == 0, err
    assert len(load_targets(tmp_path / "p.csv", load_default_table()).pose_ids) == 10
    for bad in ("0", "181", "wide"):
        code, _, err = run("plan-poses", "--n", 5, "--acceptance-deg", bad, "-o", tmp_path / "q.csv")
        assert code == 2 and "--acceptance-deg" in err
