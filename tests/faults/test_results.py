"""Harmful results are errors, not successes: exit 1, one line saying what is wrong, nothing written.

Each test reproduces one class of result that used to be written under a green
headline: poses that cannot identify the model, data in the wrong unit or frame,
a bad row, residuals far above sigma, no convergence, values outside physical
ranges, and updates from another arm or with a broken prior.
"""

from __future__ import annotations

import functools
import json
import re
from pathlib import Path

import numpy as np
import pytest

from mdhcal import default_model_path
from mdhcal.calibration.files import load_calibration
from mdhcal.measurements.writer import save_measurements
from mdhcal.model.mdh_yaml import load_mdh_yaml
from mdhcal.model.robot import MdhRobot
from mdhcal.simulation import PAPER_TABLE5_MM_DEG, sample_poses, simulate_measurements, true_table

from ..helpers import one_error_line, run, snapshot

OFFSET_M = (0.06, 0.04, 0.1)  # the sphere simulate puts on the flange by default
TABLE = load_mdh_yaml(default_model_path())


def _measure(path: Path, q: np.ndarray, seed: int = 0) -> Path:
    """Data of the Table 5 robot at joint values ``q`` [rad], with the target offset comment simulate writes."""
    true = MdhRobot.from_table(true_table(TABLE)[0], OFFSET_M)
    save_measurements(simulate_measurements(true, q, np.random.default_rng(seed)), path, table=TABLE)
    path.write_text("# target_offset_mm: 60, 40, 100\n" + path.read_text(encoding="utf-8"), encoding="utf-8")
    return path


def _simulate(path: Path, *options: object) -> Path:
    code, _, err = run("simulate", "-o", path, "-q", *options)
    assert code == 0, err
    return path


@pytest.fixture(scope="module")
def general(tmp_path_factory) -> Path:
    """30 well-spread poses of the same robot, to judge a calibration away from its own poses."""
    return _simulate(tmp_path_factory.mktemp("general") / "general.csv", "--poses", 30, "--seed", 7)


@pytest.fixture(scope="module")
def previous(tmp_path_factory) -> Path:
    """A calibration of the Table 5 robot from 30 poses, the prior of the updates below."""
    root = tmp_path_factory.mktemp("previous")
    data = _simulate(root / "data.csv", "--poses", 30, "--seed", 11)
    code, _, err = run("identify", "--data", data, "--out", root / "calib", "--no-report", "-q")
    assert code == 0, err
    return root / "calib" / "calibration.yaml"


def _rmse_mm(calibration: Path, data: Path) -> tuple[float, float]:
    code, out, err = run("validate", "--calibration", calibration, "--data", data, "--json")
    assert code == 0, err
    payload = json.loads(out)
    return payload["before"]["rmse_mm"], payload["after"]["rmse_mm"]


# --- 1. degenerate poses --------------------------------------------------------------------------------------------

DEGENERATE = {
    "all at q = 0": lambda: np.zeros((30, 6)),
    "only joint 1 moves": lambda: np.column_stack([np.linspace(-2.0, 2.0, 30), np.zeros((30, 5))]),
    "50 copies of one pose": lambda: np.repeat(sample_poses(TABLE, 1, np.random.default_rng(5)), 50, axis=0),
}


@pytest.mark.parametrize("case", sorted(DEGENERATE))
def test_degenerate_poses_are_not_written(case: str, tmp_path: Path) -> None:
    q = DEGENERATE[case]()
    data = _measure(tmp_path / "data.csv", q)
    # One distinct point (or one circle about joint 1) shows 3 numbers: the rank is 3 whatever the model.
    still = [j + 1 for j in range(6) if np.ptp(q[:, j]) == 0.0]
    out = tmp_path / "out"
    code, _, err = run("identify", "--data", data, "--out", out, "-q")
    assert code == 1
    one_error_line(
        err,
        str(data),
        "calibration not written, not trustworthy",
        "rank 3 of 25",
        "well-spread poses reach 23",
        "the data cannot see 22 parameters",
        f"the poses must move joints {', '.join(map(str, still))} ",
        "--accept-untrusted",
    )
    assert snapshot(out) == {}


def test_an_expert_writes_a_degenerate_calibration_marked_in_every_output(general: Path, tmp_path: Path) -> None:
    data = _measure(tmp_path / "zero.csv", np.zeros((30, 6)))
    out = tmp_path / "out"
    code, stdout, err = run("identify", "--data", data, "--out", out, "--accept-untrusted", "--json", "-q")
    assert code == 0, err
    payload = json.loads(stdout)
    (problem,) = payload["problems"]
    assert (problem["code"], problem["rank"], problem["generic_rank"], problem["n_parameters"]) == (
        "rank_deficient",
        3,
        23,
        25,
    )
    assert payload["warnings"][0] == f"not trustworthy: {problem['message']}"
    assert f"WARNING: not trustworthy: {problem['message']}" in err and "--accept-untrusted: writing" in err
    calibration = load_calibration(out / "calibration.yaml")
    assert calibration.identification.warnings == (f"not trustworthy: {problem['message']}",)
    assert 'id="untrusted"' in (out / "report.html").read_text(encoding="utf-8")
    # The fit is at the noise floor, yet on general poses it is worse than the nominal model: why it is refused.
    fit = payload["after"]["rmse_mm"] / payload["before"]["rmse_mm"]
    before, after = _rmse_mm(out / "calibration.yaml", general)
    assert fit < 0.01 and after > 1.1 * before
    # validate and compensate, reading it, repeat the warning on stderr (and still do their work)
    code, _, err = run("validate", "--calibration", out / "calibration.yaml", "--data", general)
    assert code == 0, err
    line = f"mdhcal: warning: {out / 'calibration.yaml'}: this calibration was written with --accept-untrusted: "
    assert line + "not trustworthy: " in err, err
    targets = tmp_path / "targets.csv"
    targets.write_text("pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\nT1,10,20,-30,40,50,60\n", encoding="utf-8")
    code, _, err = run(
        "compensate", "--calibration", out / "calibration.yaml", "--targets", targets, "-o", tmp_path / "commands.csv"
    )
    assert line in err, err


def test_one_joint_held_still_is_refused_two_values_of_joint_6_are_a_warning(tmp_path: Path) -> None:
    """The threshold, 0.9 of the generic rank: joint 3 still costs 4 of the 23, joint 6 at two values 1."""
    rng = np.random.default_rng(2)
    q = sample_poses(TABLE, 40, rng)
    q[:, 2] = q[0, 2]
    still = _measure(tmp_path / "still.csv", q)
    code, _, err = run("identify", "--data", still, "--out", tmp_path / "still", "-q")
    assert code == 1
    one_error_line(err, str(still), "rank 19 of 25", "the poses must move joint 3 ")
    assert snapshot(tmp_path / "still") == {}
    q = sample_poses(TABLE, 40, rng)
    q[:, 5] = np.where(np.arange(40) % 2, -1.0, 1.0)
    two = _measure(tmp_path / "two.csv", q)
    code, out, err = run("identify", "--data", two, "--out", tmp_path / "two", "--no-report", "-q")
    assert code == 0, err
    assert "WARNING: rank 22 of 25 (well-spread poses reach 23)" in out
    assert load_calibration(tmp_path / "two" / "calibration.yaml").identification.warnings == ()


def test_no_convergence_is_refused(monkeypatch, tmp_path: Path) -> None:
    import mdhcal.workflow.calibrating as _identification
    from mdhcal.identification.result import identify

    monkeypatch.setattr(_identification, "identify", functools.partial(identify, max_iterations=1))
    data = _simulate(tmp_path / "data.csv", "--poses", 30, "--seed", 3)
    out = tmp_path / "out"
    code, _, err = run("identify", "--data", data, "--out", out, "-q")
    assert code == 1
    one_error_line(err, str(data), "not trustworthy: not converged (max_iterations)", "iteration cap")
    assert snapshot(out) == {}


# --- 2. data that cannot be right --------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def base(tmp_path_factory) -> Path:
    return _simulate(tmp_path_factory.mktemp("base") / "base.csv", "--poses", 30, "--seed", 2)


def _edit_row(source: Path, target: Path, row: int, column: str, change) -> tuple[Path, str, int]:
    """``source`` with ``column`` of data row ``row`` (0-based) changed: (file, pose id, file line)."""
    lines = source.read_text(encoding="utf-8").splitlines()
    header = next(k for k, line in enumerate(lines) if line.startswith("pose,"))
    names = lines[header].split(",")
    cells = lines[header + 1 + row].split(",")
    cells[names.index(column)] = change(cells[names.index(column)])
    lines[header + 1 + row] = ",".join(cells)
    target.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return target, cells[0], header + 2 + row


def test_positions_in_mm_labelled_metres_are_refused_as_units(base: Path, tmp_path: Path) -> None:
    data = tmp_path / "metres.csv"
    data.write_text(base.read_text(encoding="utf-8").replace("x_mm,y_mm,z_mm", "x_m,y_m,z_m"), encoding="utf-8")
    out = tmp_path / "out"
    code, _, err = run("identify", "--data", data, "--out", out, "-q")
    assert code == 1
    one_error_line(
        err,
        str(data),
        "nothing written",
        "spread 1000 times as far as the model's",
        "likely in mm, read as metres",
        "x, y, z columns",
    )
    assert snapshot(out) == {}


def test_one_x_of_1e9_mm_is_a_bad_row_named_with_its_line(base: Path, tmp_path: Path) -> None:
    data, pose, line = _edit_row(base, tmp_path / "typo.csv", 6, "x_mm", lambda _: "1e9")
    out = tmp_path / "out"
    code, _, err = run("identify", "--data", data, "--out", out, "-q")
    assert code == 1
    # the reader refuses the cell itself: 1e9 mm = 1000 km cannot be a tracker reading
    one_error_line(err, str(data), f"line {line}", "field 'x_mm'", "1e+09 mm", "not a tracker reading")
    assert snapshot(out) == {}


def test_a_bad_row_within_reach_is_named_after_the_fit(base: Path, tmp_path: Path) -> None:
    data, pose, line = _edit_row(base, tmp_path / "off.csv", 6, "x_mm", lambda x: repr(float(x) + 500.0))
    out = tmp_path / "out"
    code, _, err = run("identify", "--data", data, "--out", out, "-q")
    assert code == 1
    one_error_line(
        err,
        str(data),
        "calibration not written",
        f"after the fit, pose '{pose}' misses by",
        "a bad row",
        f"(line {line})",
    )
    assert snapshot(out) == {}
    # a robust loss down-weights it: the same data then calibrate
    code, _, err = run("identify", "--data", data, "--out", out, "--loss", "huber", "--no-report", "-q")
    assert code == 0, err


def test_tracker_frame_data_read_as_base_frame_are_refused_as_frame(tmp_path: Path) -> None:
    data = _simulate(tmp_path / "tracker.csv", "--poses", 30, "--seed", 2, "--frame", "tracker")
    out = tmp_path / "out"
    code, _, err = run("identify", "--data", data, "--frame", "base", "--out", out, "-q")
    assert code == 1
    text = one_error_line(err, str(data), "nothing written", "likely in the tracker's frame", "(--frame tracker)")
    # the tracker stands about 4 m from the arm (simulate's default): the points are meters off, a rigid fit mm
    off_m, fitted_mm = (float(v) for v in re.search(r"lie ([\d.]+) m .* within ([\d.]+) mm", text).groups())
    assert off_m > 2.0 and fitted_mm < 10.0
    assert snapshot(out) == {}


def test_residuals_far_above_sigma_are_refused(tmp_path: Path) -> None:
    """2 mm of noise stated as 0.01 mm: residuals about 200 sigma."""
    noisy = _simulate(tmp_path / "noisy.csv", "--poses", 30, "--seed", 4, "--noise-mm", 2)
    data = tmp_path / "stated.csv"
    data.write_text(re.sub(r",2\.0$", ",0.01", noisy.read_text(encoding="utf-8"), flags=re.M), encoding="utf-8")
    out = tmp_path / "out"
    code, _, err = run("identify", "--data", data, "--out", out, "-q")
    assert code == 1
    text = one_error_line(err, str(data), "calibration not written", "times the measurement sigma (above 100)")
    ratio = float(re.search(r"are ([\d.]+) times the measurement sigma", text).group(1))
    assert 150 < ratio < 250
    assert snapshot(out) == {}


# --- 3. values outside physical ranges -------------------------------------------------------------------------------

MODEL_EDITS = {  # key in the first link -> a value outside its physical range
    "d_mm": "1e300",
    "alpha_deg": "400.0",
    "q_max_deg": "1e6",
    "radius_mm": "-5.0",
    "effort_nm": "-1.0",
}


@pytest.mark.parametrize("key", sorted(MODEL_EDITS))
def test_a_model_value_outside_its_physical_range_is_refused(key: str, base: Path, tmp_path: Path) -> None:
    lines = default_model_path().read_text(encoding="utf-8").splitlines()
    at = next(k for k, line in enumerate(lines) if line.strip().startswith(f"{key}:"))
    lines[at] = lines[at].split(":")[0] + f": {MODEL_EDITS[key]}"
    model = tmp_path / "bad.mdh.yaml"
    model.write_text("\n".join(lines) + "\n", encoding="utf-8")
    out = tmp_path / "out"
    code, _, err = run("identify", "--model", model, "--data", base, "--out", out, "-q")
    assert code == 1
    one_error_line(err, str(model), f"line {at + 1}", f"field '{key}'", "outside the physical range")
    assert snapshot(out) == {}


CALIBRATION_EDITS = {  # (parameter, key, value): an error over 1 m or 180 deg, a std beyond them
    "da2 value": ("da2", "value", "2000.0"),
    "dtheta2 value": ("dtheta2", "value", "-500.0"),
    "dd4 std": ("dd4", "std", "1e9"),
}


@pytest.mark.parametrize("case", sorted(CALIBRATION_EDITS))
def test_a_calibration_value_outside_its_physical_range_is_refused(
    case: str, previous: Path, base: Path, tmp_path: Path
) -> None:
    name, key, value = CALIBRATION_EDITS[case]
    lines = previous.read_text(encoding="utf-8").splitlines()
    at = next(k for k, line in enumerate(lines) if line.strip().startswith(f"{name}: {{"))
    lines[at] = re.sub(rf"{key}: [^,]+,", f"{key}: {value},", lines[at])
    calibration = tmp_path / "calibration.yaml"
    calibration.write_text("\n".join(lines) + "\n", encoding="utf-8")
    code, _, err = run("validate", "--calibration", calibration, "--data", base)
    assert code == 1
    one_error_line(
        err,
        str(calibration),
        f"line {at + 1}",
        f"field '{name}'",
        f"'{key}' {float(value):g}",
        "outside the physical range",
    )


def test_target_offsets_beyond_10_m_are_refused(previous: Path, base: Path, tmp_path: Path) -> None:
    text = previous.read_text(encoding="utf-8")
    calibration = tmp_path / "calibration.yaml"
    calibration.write_text(text.replace("target_offsets_mm:\n- [60.0,", "target_offsets_mm:\n- [6.0e7,"), "utf-8")
    assert calibration.read_text(encoding="utf-8") != text
    code, _, err = run("validate", "--calibration", calibration, "--data", base)
    assert code == 1
    one_error_line(err, str(calibration), "field 'target_offsets_mm'", "6e+07 is outside the physical range")


# --- 4. update -----------------------------------------------------------------------------------------------------


def test_an_update_from_another_arm_is_refused(previous: Path, tmp_path: Path) -> None:
    """The new poses are of an arm whose a2 is 950 mm longer: no drift explains that."""
    errors = tmp_path / "other.yaml"
    errors.write_text("".join(f"{k}: {v!r}\n" for k, v in {**PAPER_TABLE5_MM_DEG, "da2": 950.0}.items()))
    data = _simulate(tmp_path / "other.csv", "--poses", 12, "--seed", 5, "--errors", errors)
    out = tmp_path / "out"
    code, _, err = run("update", "--calibration", previous, "--data", data, "--out", out, "-q")
    assert code == 1
    text = one_error_line(
        err, str(data), "calibration not written", "times its prior sigma", "not a drift", "--accept-untrusted"
    )
    change = float(re.search(r"da2 changed by \+([\d.]+) mm", text).group(1))
    assert change == pytest.approx(950.0 - PAPER_TABLE5_MM_DEG.get("da2", 0.0), abs=5.0)
    assert snapshot(out) == {}
    code, stdout, err = run(
        "update", "--calibration", previous, "--data", data, "--out", out, "--accept-untrusted", "--json"
    )
    assert code == 0, err
    warnings = load_calibration(out / "calibration.yaml").identification.warnings
    (warning,) = [w for w in warnings if "changed by" in w]
    assert all("gross model error" in w for w in warnings if w != warning), warnings  # +950 mm: no manufacturing error
    assert warning.startswith("not trustworthy: da2 changed by +9") and "WARNING: " + warning in err
    payload = json.loads(stdout)
    drifts = [p for p in payload["problems"] if p["code"] != "gross_model_error"]
    assert [(p["code"], p["parameter"]) for p in drifts] == [("drift_beyond_prior", "da2")]
    assert warning in payload["warnings"] and drifts[0]["sigmas"] > 10
    assert "da2 changed by +9" in (out / "report.html").read_text(encoding="utf-8")


def test_an_update_from_degenerate_poses_is_refused(previous: Path, tmp_path: Path) -> None:
    data = _measure(tmp_path / "zero.csv", np.zeros((12, 6)))
    out = tmp_path / "out"
    code, _, err = run("update", "--calibration", previous, "--data", data, "--out", out, "-q")
    assert code == 1
    one_error_line(err, str(data), "calibration not written", "rank 3 of 25", "the poses must move joints 1, 2, 3")
    assert snapshot(out) == {}


def test_an_update_refuses_a_covariance_that_is_not_positive_definite(
    previous: Path, base: Path, tmp_path: Path
) -> None:
    from mdhcal._yaml import dump_yaml, parse_yaml

    data = parse_yaml(previous.read_text(encoding="utf-8"))
    matrix = np.array(data["covariance"]["matrix"])
    matrix[0, 1] = matrix[1, 0] = 3.0 * np.sqrt(matrix[0, 0] * matrix[1, 1])  # a correlation of 3
    assert np.linalg.eigvalsh(matrix).min() < 0.0
    data["covariance"]["matrix"] = matrix.tolist()
    calibration = tmp_path / "calibration.yaml"
    calibration.write_text(dump_yaml(data), encoding="utf-8")
    out = tmp_path / "out"
    code, _, err = run("update", "--calibration", calibration, "--data", base, "--out", out, "-q")
    assert code == 1
    one_error_line(err, str(calibration), "covariance", "definite")
    assert snapshot(out) == {}
