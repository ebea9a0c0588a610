"""`mdhcal plan-poses --working FILE`: the rmse criterion through the command line."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from mdhcal import MdhRobot, load_default_table
from mdhcal.analysis.sampling import MIN_DEXTERITY
from mdhcal.measurements.targets import load_targets, targets_csv
from mdhcal.simulation import sample_poses
from mdhcal.units import MM
from mdhcal.workflow import plan_poses

from ..helpers import one_error_line, run

OFFSET = np.array([0.060, 0.040, 0.100])  # [m] the default sphere of plan-poses


def _scores(out: str) -> dict[str, tuple[float, float]]:
    rows = re.finditer(r"^(predicted RMSE/axis \[mm\]|least flange dexterity)\s+([\d.]+)\s+([\d.]+)$", out, re.M)
    return {m.group(1): (float(m.group(2)), float(m.group(3))) for m in rows}


def test_working_file_plans_for_its_poses(tmp_path: Path) -> None:
    table = load_default_table()
    work = sample_poses(table, 25, np.random.default_rng(8), robot=MdhRobot.from_table(table, OFFSET))
    working = tmp_path / "cell.csv"
    working.write_text(targets_csv(table, work, [f"W{k:02d}" for k in range(25)]))
    out_file = tmp_path / "poses.csv"
    code, out, err = run("plan-poses", "--n", 12, "--pool", 150, "--seed", 2, "--working", working, "-o", out_file)
    assert code == 0, err
    assert "criterion rmse" in out and f"the 25 working poses of {working}" in out
    scores = _scores(out)
    planned, random = scores["predicted RMSE/axis [mm]"]
    assert planned < random
    assert scores["least flange dexterity"][0] >= MIN_DEXTERITY
    plan = plan_poses(
        table,
        12,
        pool_size=150,
        criterion="rmse",
        seed=2,
        target_offsets=[OFFSET],
        working=load_targets(working, table).q,
    ).plan
    assert planned == pytest.approx(plan.predicted_rmse / MM, abs=1e-5)
    np.testing.assert_allclose(load_targets(out_file, table).q, plan.q, atol=1e-12)
    assert "predicted validation RMSE" in out_file.read_text().splitlines()[2]


def test_without_a_working_file_the_workspace_sample_is_used(tmp_path: Path) -> None:
    code, out, err = run(
        "plan-poses",
        "--n",
        12,
        "--pool",
        150,
        "--criterion",
        "rmse",
        "--working-poses",
        40,
        "--sigma-mm",
        0.02,
        "-o",
        tmp_path / "p.csv",
        "-q",
    )
    assert code == 0, err
    assert "40 workspace poses (seed 0), tracker sigma 0.02 mm" in out
    plan = plan_poses(
        load_default_table(),
        12,
        pool_size=150,
        criterion="rmse",
        target_offsets=[OFFSET],
        n_working=40,
        sigma=0.02 * MM,
    ).plan
    assert _scores(out)["predicted RMSE/axis [mm]"][0] == pytest.approx(plan.predicted_rmse / MM, abs=1e-5)


def test_a_bad_working_file_is_one_error_line(tmp_path: Path) -> None:
    bad = tmp_path / "cell.csv"
    bad.write_text("pose,q1_deg,q2_deg\nW1,0,0\n")
    code, _, err = run("plan-poses", "--n", 5, "--pool", 50, "--working", bad, "-o", tmp_path / "p.csv", "-q")
    assert code == 1
    one_error_line(err, "cell.csv")
