"""Gravity and scale calibrations: the file round trip (units named), and compensation per payload on the true arm."""

from __future__ import annotations

import numpy as np
import pytest

from mdhcal._yaml import dump_yaml, parse_yaml
from mdhcal.calibration.calibration import Calibration
from mdhcal.calibration.files import calibration_from_data, calibration_to_dict, load_calibration, save_calibration
from mdhcal.calibration.payloads import compensate
from mdhcal.exceptions import InputError
from mdhcal.identification.parameters import ParameterSet, gravity_parameters, scale_parameters
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify
from mdhcal.measurements.targets import Targets
from mdhcal.model.compliance import deflection
from mdhcal.model.gravity import with_mass_factors
from mdhcal.model.robot import MdhRobot
from mdhcal.resources import load_default_table
from mdhcal.simulation import sample_poses, simulate_measurements, true_table

OFFSET = np.array([0.06, 0.04, 0.1])
COMPLIANCE, COM, SCALE = {2: 5e-8, 3: 1e-7}, np.array([0.05, -0.03, 0.15]), {1: 2e-4, 2: -1e-4, 3: 2e-4}


@pytest.fixture(scope="module")
def cell():
    table = load_default_table()
    true = with_mass_factors(true_table(table, "table5")[0], (1.3, 0.7, 1.3, 0.7, 1.3, 0.7))
    nominal, heavy = MdhRobot.from_table(table, OFFSET), MdhRobot.from_table(true, OFFSET)
    rng = np.random.default_rng(31)
    q = sample_poses(table, 60, rng, robot=nominal)
    payload = np.array([0.0, 210.0])[np.arange(60) % 2]
    data = simulate_measurements(heavy, q, rng, payload_kg=payload, compliance=COMPLIANCE, payload_com=COM, scale=SCALE)
    parameters = (
        ParameterSet.kinematic(table)
        + gravity_parameters(nominal, (2, 3), payload="identified")
        + scale_parameters(range(1, 7))
    )
    result = identify(build_identification_problem(nominal, data, parameters, target_offsets=OFFSET[None, :]))
    return table, nominal, heavy, data, Calibration.from_result(result)


def test_file_round_trip_keeps_the_new_groups(cell, tmp_path) -> None:
    *_, data, calibration = cell
    path = save_calibration(calibration, tmp_path / "calibration.yaml")
    text = path.read_text(encoding="utf-8")
    raw = parse_yaml(text)["parameters"]
    assert raw["g2_pm"]["unit"] == "urad/(kN m)" and raw["g3_pmz"]["unit"] == "urad m/(kN m)"
    assert raw["g3_m6"]["unit"] == "urad kg/(kN m)" and raw["g2_mz4"]["unit"] == "urad kg m/(kN m)"
    assert raw["s1"]["unit"] == "ppm" and raw["s1"]["value"] == pytest.approx(
        calibration.values[calibration.parameters.index("s1")] * 1e6, rel=1e-14
    )
    assert "gravity_columns" in parse_yaml(text) and "c3 * (m6" in parse_yaml(text)["gravity_columns"]["g3_m6"]
    loaded = load_calibration(path)
    assert loaded.parameters.names == calibration.parameters.names
    np.testing.assert_array_equal(loaded.values, calibration.values)  # from_result holds the file's numbers
    np.testing.assert_array_equal(loaded.residuals(data), calibration.residuals(data))
    assert save_calibration(loaded, tmp_path / "again.yaml").read_text(encoding="utf-8") == text


def test_a_wrong_unit_or_an_unknown_column_is_refused(cell) -> None:
    *_, calibration = cell
    record = calibration_to_dict(calibration)
    record["parameters"]["g2_pm"]["unit"] = "rad/(N m)"
    with pytest.raises(InputError, match="unit must be 'urad/\\(kN m\\)'"):
        calibration_from_data(parse_yaml(dump_yaml(record)), None)
    record = calibration_to_dict(calibration)
    record["parameters"]["g2_m9"] = dict(record["parameters"]["g2_pm"], unit="urad kg/(kN m)")
    with pytest.raises(InputError, match="body 9"):
        calibration_from_data(parse_yaml(dump_yaml(record)), None)


def test_validation_of_the_identified_model_is_at_the_noise(cell) -> None:
    table, nominal, heavy, _, calibration = cell
    rng = np.random.default_rng(32)
    q = sample_poses(table, 40, rng, robot=nominal)
    payload = np.array([0.0, 210.0])[np.arange(40) % 2]
    held_out = simulate_measurements(
        heavy, q, rng, payload_kg=payload, compliance=COMPLIANCE, payload_com=COM, scale=SCALE
    )
    norms = np.linalg.norm(calibration.residuals(held_out), axis=2)
    assert np.sqrt(np.mean(norms**2)) < 0.03e-3
    for j, s in SCALE.items():
        assert calibration.values[calibration.parameters.index(f"s{j}")] == pytest.approx(s, rel=0.05)


def test_compensation_makes_the_true_arm_reach_the_targets_at_each_payload(cell) -> None:
    table, nominal, heavy, _, calibration = cell
    rng = np.random.default_rng(33)
    q_targets = sample_poses(table, 20, rng, robot=nominal)
    payload = np.array([0.0, 210.0])[np.arange(20) % 2]
    targets = Targets(
        q=q_targets, pose_ids=tuple(str(k) for k in range(20)), payload_kg=payload, lines=tuple(range(2, 22))
    )
    out = compensate(calibration, targets)
    assert out.payloads_kg == (0.0, 210.0) and out.result.ok.all()
    commands = out.result.q_commands
    # the true arm (true masses, compliance, scale) at the commands: independent of the calibration's model
    q_arm = commands + deflection(heavy, commands, COMPLIANCE, payload, COM)
    scale = np.array([SCALE.get(j, 0.0) for j in range(1, 7)])
    q_arm = q_arm + scale * commands
    reached, promised = heavy.measured_points(q_arm), nominal.measured_points(q_targets)
    assert np.linalg.norm(reached - promised, axis=1).max() < 0.05e-3
    # commands made for 0 kg everywhere: the loaded rows then miss by far more
    light = compensate(
        calibration, Targets(q=q_targets, pose_ids=targets.pose_ids, payload_kg=np.zeros(20), lines=targets.lines)
    ).result.q_commands
    q_light = light + deflection(heavy, light, COMPLIANCE, payload, COM) + scale * light
    assert np.linalg.norm(heavy.measured_points(q_light) - promised, axis=1)[payload > 0].mean() > 0.2e-3
