"""``evaluate``: "before" is the nominal model with its own registration, as in the identification."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from mdhcal import MdhRobot, MdhTable
from mdhcal.calibration.evaluation import evaluate
from mdhcal.calibration.files import Calibration
from mdhcal.identification.jacobian import predict_points
from mdhcal.identification.problem import build_identification_problem, rigid_fit
from mdhcal.identification.result import identify
from mdhcal.simulation import in_tracker_frame, sample_poses, simulate_measurements, tracker_transform, true_table

from ..helpers import run

OFFSET = np.array([[0.06, 0.04, 0.1]])


def _flat(metrics: dict, prefix: str = "") -> dict[str, float]:
    """Every number of a metrics dict, by its path."""
    out = {}
    for key, value in metrics.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[prefix + key] = float(value)
    return out


def test_before_with_known_offsets_is_the_rigid_fit_of_the_nominal_model(table: MdhTable) -> None:
    rng = np.random.default_rng(5)
    true, _, _ = true_table(table, "table5")
    q = sample_poses(table, 30, rng)
    base_from_tracker = tracker_transform(distance_m=4.0, yaw_deg=130.0, tilt_deg=2.0)
    data = in_tracker_frame(
        simulate_measurements(MdhRobot.from_table(true), q, rng, target_offsets=OFFSET), base_from_tracker
    )
    nominal = MdhRobot.from_table(table, OFFSET[0])
    result = identify(build_identification_problem(nominal, data, target_offsets=OFFSET))
    evaluation = evaluate(data, Calibration.from_result(result))
    # equal sigmas and known offsets: the best registration is the closed-form (Kabsch) fit
    predicted = predict_points(nominal, data.q, OFFSET)[:, 0]
    transform = rigid_fit(data.points[:, 0], predicted)
    expected = data.points[:, 0] @ transform[:3, :3].T + transform[:3, 3] - predicted
    np.testing.assert_allclose(evaluation.residuals_before, expected, atol=1e-9)
    assert abs(evaluation.before.total.rmse - result.before.total.rmse) < 1e-9
    assert evaluation.before.total.rmse > 10 * evaluation.after.total.rmse > 0


def test_validate_on_the_identification_poses_gives_identify_before(tmp_path: Path) -> None:
    data, out = tmp_path / "tracker.csv", tmp_path / "calib"
    assert run("simulate", "--poses", 25, "--frame", "tracker", "--spheres", 2, "--seed", 3, "-o", data, "-q")[0] == 0
    code, stdout, err = run(
        "identify", "--data", data, "--out", out, "--identify-targets", "--json", "-q", "--no-report"
    )
    assert code == 0, err
    identified = json.loads(stdout)
    assert {"base_tx", "target1_x", "target2_z"} <= set(identified["parameters"])  # registration and offsets fitted
    code, stdout, err = run("validate", "--calibration", out / "calibration.yaml", "--data", data, "--json")
    assert code == 0, err
    validated = json.loads(stdout)
    before, expected = _flat(validated["before"]), _flat(identified["before"])
    assert before.keys() == expected.keys()
    for key, value in expected.items():
        assert abs(before[key] - value) < 1e-6, key  # mm
    after = _flat(validated["after"])
    for key, value in _flat(identified["after"]).items():
        assert abs(after[key] - value) < 1e-6, key
    assert expected["rmse_mm"] > 5 * after["rmse_mm"]
