"""Controller joint conventions: the affine map from controller joints to model joints."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from mdhcal import InputError, MdhRobot, MdhTable, load_mdh_yaml, save_mdh_yaml
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify
from mdhcal.measurements import load_measurements, save_measurements
from mdhcal.model.joints import JointMap
from mdhcal.simulation import sample_poses, simulate_measurements, true_table

OFFSET = np.array([[0.06, 0.04, 0.1]])


def _fanuc_map() -> JointMap:
    """J3 reported against the horizontal: q3_model = J3 - J2 - 90 deg; J5 flipped."""
    matrix = np.eye(6)
    matrix[2, 1] = -1.0
    matrix[4, 4] = -1.0
    offset = np.zeros(6)
    offset[2] = np.radians(-90.0)
    return JointMap(matrix, offset)


def test_map_round_trips_and_yaml(table: MdhTable, tmp_path, rng) -> None:
    mapping = _fanuc_map()
    q_controller = rng.uniform(-1, 1, (20, 6))
    q_model = mapping.to_model(q_controller)
    np.testing.assert_allclose(q_model[:, 2], q_controller[:, 2] - q_controller[:, 1] - np.pi / 2)
    np.testing.assert_allclose(q_model[:, 4], -q_controller[:, 4])
    np.testing.assert_allclose(mapping.to_controller(q_model), q_controller, atol=1e-15)
    mapped = replace(table, controller_map=mapping)
    save_mdh_yaml(mapped, tmp_path / "fanuc.mdh.yaml")
    text = (tmp_path / "fanuc.mdh.yaml").read_text()
    assert "controller_map:" in text and "-90.0" in text
    again = load_mdh_yaml(tmp_path / "fanuc.mdh.yaml")
    np.testing.assert_allclose(again.controller_map.matrix, mapping.matrix)
    np.testing.assert_allclose(again.controller_map.offset, mapping.offset, atol=1e-15)
    with pytest.raises(ValueError, match="invertible"):
        JointMap(np.zeros((6, 6)), np.zeros(6))


def test_bad_map_in_the_model_file_names_the_line(table: MdhTable, tmp_path) -> None:
    save_mdh_yaml(replace(table, controller_map=_fanuc_map()), tmp_path / "m.mdh.yaml")
    text = (tmp_path / "m.mdh.yaml").read_text()
    bad = tmp_path / "bad.mdh.yaml"
    bad.write_text(text.replace("matrix:", "matrix: [[1, 2]]\n  old_matrix:", 1))
    with pytest.raises(InputError, match="controller_map.*bad controller map") as info:
        load_mdh_yaml(bad)
    assert info.value.line is not None


def test_coupled_j2_j3_arm_gives_the_same_calibration_either_way(table: MdhTable, tmp_path) -> None:
    rng = np.random.default_rng(4)
    mapped = replace(table, controller_map=_fanuc_map())
    true = MdhRobot.from_table(true_table(table, "table5")[0], OFFSET[0])
    data = simulate_measurements(true, sample_poses(table, 50, rng), rng, target_offsets=OFFSET)
    # once as the controller reports it (with the map in the model), once pre-converted
    save_measurements(data, tmp_path / "controller.csv", table=mapped)
    save_measurements(data, tmp_path / "model.csv")
    header = (tmp_path / "controller.csv").read_text().splitlines()[0]
    assert header.startswith("pose,q1_deg")
    in_controller = load_measurements(tmp_path / "controller.csv", mapped)
    pre_converted = load_measurements(tmp_path / "model.csv", table)
    np.testing.assert_allclose(in_controller.q, pre_converted.q, atol=1e-12)
    # the controller file really holds other numbers
    raw = np.loadtxt(tmp_path / "controller.csv", delimiter=",", skiprows=1, usecols=range(1, 7))
    assert np.abs(np.radians(raw[:, 2]) - pre_converted.q[:, 2]).max() > 0.1
    results = [
        identify(build_identification_problem(MdhRobot.from_table(t, OFFSET[0]), d, target_offsets=OFFSET))
        for t, d in ((mapped, in_controller), (table, pre_converted))
    ]
    np.testing.assert_allclose(results[0].values, results[1].values, atol=1e-10)
