"""``mdhcal identify --select cv``: the candidates printed, the choice used, the CV estimate in every output."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from mdhcal._yaml import read_yaml
from mdhcal.calibration.files import load_calibration
from mdhcal.measurements import save_measurements
from mdhcal.model.robot import MdhRobot
from mdhcal.resources import load_default_table
from mdhcal.simulation import simulate_measurements, true_table
from mdhcal.units import DEG, MM_PER_M

from ..helpers import run

FAMILIES = (
    "geometric",
    "geometric + gravity",
    "geometric + scale",
    "geometric + gravity + scale",
    "geometric + harmonic",
    "geometric + gravity + harmonic",
)


@pytest.fixture(scope="module")
def data(tmp_path_factory) -> Path:
    """30 identification + 30 validation poses, Table 5 errors, 0.01 mm noise."""
    path = tmp_path_factory.mktemp("select") / "data.csv"
    code, _, _ = run("simulate", "--poses", 30, "--split", "--seed", 3, "-o", path, "-q")
    assert code == 0
    return path


@pytest.fixture(scope="module")
def selected(data, tmp_path_factory):
    out = tmp_path_factory.mktemp("calib") / "calib"
    code, stdout, stderr = run("identify", "--data", data, "--out", out, "--select", "cv", "--json", "--no-report")
    assert code == 0, stderr
    return out, json.loads(stdout), stderr


def test_every_candidate_is_printed_with_its_cv_rmse(selected) -> None:
    _, payload, text = selected  # with --json the human-readable text goes to stderr
    choice = payload["model_selection"]
    names = [c["name"] for c in choice["candidates"]]
    assert [n for n in names if "subset" not in n] == list(FAMILIES)
    assert "Model choice: 5-fold cross-validation on the 30 identification poses (whole poses, seed 0)" in text
    for candidate in choice["candidates"]:
        row = next(line for line in text.splitlines() if line.strip().startswith(candidate["name"] + " "))
        assert f" {candidate['n_parameters']} " in row
        if "failure" in candidate:  # more columns than a fold's 24 training poses give equations
            assert candidate["cv_rmse_mm"] is None and candidate["n_parameters"] > 3 * 24
            assert "fewer equations than parameters" in candidate["failure"]
        else:
            assert f"{candidate['cv_rmse_mm']:.4f}" in row
    subsets = {n.split(",")[0] for n in names if n.endswith(", forward subset")}
    if subsets != set(FAMILIES):  # a forward subset that repeats a model is named, not listed again
        left_out = ", ".join(f for f in FAMILIES if f not in subsets)
        assert f"(not listed: the forward subset of {left_out}: the columns of a model above, or no fit)" in text
    chosen = next(line for line in text.splitlines() if "<- chosen" in line)
    assert chosen.strip().startswith(choice["chosen"] + " ")
    chosen_family = next(c["family"] for c in choice["candidates"] if c["name"] == choice["chosen"])
    assert chosen_family == "geometric"  # the data are geometric
    lowest = min(c["cv_rmse_mm"] for c in choice["candidates"] if c["cv_rmse_mm"] is not None)
    assert choice["predicted_rmse_mm"] <= lowest + next(
        c["cv_rmse_se_mm"] for c in choice["candidates"] if c["cv_rmse_mm"] == lowest
    )


def test_the_chosen_model_is_identified_and_its_cv_estimate_recorded(selected) -> None:
    out, payload, text = selected
    choice = payload["model_selection"]
    assert sorted(payload["parameters"]) == sorted(choice["parameters"])  # the identified columns are the choice
    predicted = choice["predicted_rmse_mm"]
    assert f"predicted hold-out RMSE {predicted:.4f} mm" in text
    measured = payload["validation"]["after"]["rmse_mm"]
    assert "validation RMSE against the cross-validation estimate: measured" in text
    assert abs(predicted / measured - 1.0) < 0.3
    record = read_yaml(out / "calibration.yaml")["model_selection"]
    assert record["predicted_rmse_mm"] == pytest.approx(predicted, rel=1e-12)
    assert record["chosen"] == choice["chosen"] and record["n_folds"] == 5 and record["seed"] == 0
    assert [c["name"] for c in record["candidates"]] == [c["name"] for c in choice["candidates"]]
    calibration = load_calibration(out / "calibration.yaml")  # and it reads back
    assert calibration.identification.cross_validation.predicted_rmse * MM_PER_M == pytest.approx(predicted)


def test_a_seed_gives_the_same_choice_again(data, selected, tmp_path: Path) -> None:
    _, payload, _ = selected
    code, stdout, _ = run(
        "identify",
        "--data",
        data,
        "--out",
        tmp_path / "again",
        "--select",
        "cv",
        "--seed",
        0,
        "--json",
        "--no-report",
        "-q",
    )
    assert code == 0
    assert json.loads(stdout)["model_selection"] == payload["model_selection"]
    code, stdout, _ = run(
        "identify",
        "--data",
        data,
        "--out",
        tmp_path / "other",
        "--select",
        "cv",
        "--seed",
        5,
        "--folds",
        3,
        "--json",
        "--no-report",
        "-q",
    )
    assert code == 0
    other = json.loads(stdout)["model_selection"]
    assert other["seed"] == 5 and other["n_folds"] == 3
    fitted = [c for c in other["candidates"] if "failure" not in c]
    assert len(fitted) >= len(other["candidates"]) - 3 and [len(c["fold_rmse_mm"]) for c in fitted] == [3] * len(fitted)
    for failed in (c for c in other["candidates"] if "failure" in c):  # 61 or more columns on 20 training poses
        assert failed["cv_rmse_mm"] is None and "fewer equations than parameters" in failed["failure"]
        assert failed["n_parameters"] > 3 * 20


def test_select_refuses_given_parameters(data, tmp_path: Path) -> None:
    code, _, err = run("identify", "--data", data, "--out", tmp_path / "x", "--select", "cv", "--params", "theta")
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "--params" in err and "--select cv chooses the parameters itself" in err
    assert not (tmp_path / "x").exists()


def test_sweep_data_say_the_estimate_rests_on_extrapolation(tmp_path: Path) -> None:
    """Single-joint sweeps, joint 6's of 3 poses only: the warning names it, on stdout and in the file."""
    table = load_default_table()
    true, _, _ = true_table(table, "table5")
    nominal = MdhRobot.from_table(table, (0.06, 0.04, 0.1))
    rng = np.random.default_rng(4)
    home = np.array([10.0, 20.0, -30.0, 40.0, 50.0, 60.0]) * DEG  # each sweep +-40 deg stays inside the limits
    rows = []
    for joint, length in enumerate((8, 8, 8, 8, 8, 3)):
        for value in np.linspace(-40.0, 40.0, length) * DEG:
            q = home.copy()
            q[joint] += value
            rows.append(q)
    data = simulate_measurements(nominal.with_table(true), np.array(rows), rng, pose_prefix="S")
    save_measurements(data, tmp_path / "sweeps.csv")
    code, stdout, err = run(
        "identify",
        "--data",
        tmp_path / "sweeps.csv",
        "--out",
        tmp_path / "calib",
        "--select",
        "cv",
        "--target-offset-mm",
        "60,40,100",
        "--no-report",
    )
    assert code == 0, err
    assert "6 single-joint sweeps found (joints 1, 2, 3, 4, 5, 6), each dealt over all folds" in stdout
    warning = next(line for line in stdout.splitlines() if "warning: the CV estimate rests on extrapolation" in line)
    assert "2 of 43 held-out poses" in warning and "joint_6" in warning and "40.0 deg beyond" in warning
    record = read_yaml(tmp_path / "calib" / "calibration.yaml")["model_selection"]
    assert record["extrapolation"].startswith("the CV estimate rests on extrapolation: 2 of 43")


def test_gravity_joints_default_to_the_axes_off_gravity_and_gravity_fixes_them(data, selected, tmp_path: Path) -> None:
    """Default: joints 2 to 6 (joint 1 turns about the vertical); ``--gravity 2,3`` keeps those two alone."""
    from mdhcal.identification.parameters import gravity_parameters

    nominal = MdhRobot.from_table(load_default_table())
    _, payload, _ = selected
    sizes = {c["name"]: c["n_parameters"] for c in payload["model_selection"]["candidates"]}
    offered = sizes["geometric + gravity"] - sizes["geometric"]
    assert offered == len(gravity_parameters(nominal, (2, 3, 4, 5, 6)))  # one payload: no payload columns
    code, stdout, err = run(
        "identify",
        "--data",
        data,
        "--out",
        tmp_path / "calib",
        "--select",
        "cv",
        "--gravity",
        "2,3",
        "--json",
        "--no-report",
        "-q",
    )
    assert code == 0, err
    fixed = {c["name"]: c["n_parameters"] for c in json.loads(stdout)["model_selection"]["candidates"]}
    assert fixed["geometric + gravity"] - fixed["geometric"] == len(gravity_parameters(nominal, (2, 3)))
    for candidate in json.loads(stdout)["model_selection"]["candidates"]:  # a subset's family: the groups it holds
        assert candidate["family"] in FAMILIES and candidate["name"].startswith(candidate["name"].split(",")[0])
