"""End to end: identify from 50 simulated poses, then compensate 100 targets on the true robot."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from mdhcal import MdhRobot, MdhTable
from mdhcal.calibration.compensation import solve_joint_commands
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify
from mdhcal.simulation import sample_poses, simulate_measurements, true_table

OFFSETS = np.array([[0.06, 0.04, 0.1], [-0.08, 0.07, 0.05], [0.02, -0.09, 0.12]])


def test_identified_model_compensates_the_true_robot(table: MdhTable) -> None:
    rng = np.random.default_rng(21)
    true_tab = true_table(table, "table5")[0]
    nominal = MdhRobot.from_table(table, OFFSETS[0])
    true = MdhRobot.from_table(true_tab, OFFSETS[0])
    data = simulate_measurements(true, sample_poses(table, 50, rng), rng, target_offsets=OFFSETS)
    # a nest of three spheres at known offsets sees the flange orientation too
    result = identify(build_identification_problem(nominal, data, target_offsets=OFFSETS))
    calibrated = result.corrected_robot(nominal)
    q_targets = sample_poses(table, 100, rng, wrist_range_deg=150.0)
    commands = solve_joint_commands(nominal, calibrated, q_targets)
    ok = commands.ok
    assert ok.sum() >= 95, commands.status
    promise = nominal.flange_poses(q_targets[ok])
    reached = true.flange_poses(commands.q_commands[ok])
    point_promise = nominal.measured_points(q_targets[ok])
    point_reached = true.measured_points(commands.q_commands[ok])
    assert np.linalg.norm(point_reached - point_promise, axis=1).max() < 0.05e-3
    angles = [np.degrees(np.linalg.norm(pin.log3(a[:3, :3].T @ b[:3, :3]))) for a, b in zip(promise, reached)]
    assert max(angles) < 0.005
    # uncompensated, the same targets miss by millimetres
    missed = np.linalg.norm(true.measured_points(q_targets[ok]) - point_promise, axis=1)
    assert missed.mean() > 1e-3


def test_one_sphere_cannot_see_the_flange_roll(table: MdhTable) -> None:
    """One sphere: the point is compensated, but dtheta6 is held, so the flange orientation keeps its error."""
    rng = np.random.default_rng(21)
    nominal = MdhRobot.from_table(table, OFFSETS[0])
    true = MdhRobot.from_table(true_table(table, "table5")[0], OFFSETS[0])
    data = simulate_measurements(true, sample_poses(table, 50, rng), rng, target_offsets=OFFSETS[:1])
    result = identify(build_identification_problem(nominal, data, target_offsets=OFFSETS[:1]))
    assert "dtheta6" in result.held
    q_targets = sample_poses(table, 50, rng, wrist_range_deg=150.0)
    commands = solve_joint_commands(nominal, result.corrected_robot(nominal), q_targets)
    ok = commands.ok
    point = np.linalg.norm(
        true.measured_points(commands.q_commands[ok]) - nominal.measured_points(q_targets[ok]), axis=1
    )
    assert point.max() < 0.05e-3
    angles = [
        np.degrees(np.linalg.norm(pin.log3(a[:3, :3].T @ b[:3, :3])))
        for a, b in zip(nominal.flange_poses(q_targets[ok]), true.flange_poses(commands.q_commands[ok]))
    ]
    assert max(angles) > 0.01  # about the true dtheta6 of 0.023 deg: not observable from one point
