"""Pinocchio kinematics: FK against a plain numpy MD-H product, Jacobians, gravity."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from mdhcal import MdhRobot, MdhTable, ModelError, Robot
from mdhcal.model.urdf import table_to_urdf, write_urdf

from ..helpers import ROOT, example_robot_urdf, perturbed_table, random_configurations


def _numpy_fk(table: MdhTable, q: np.ndarray) -> np.ndarray:
    """Flange placement by an explicit loop of MD-H link matrices (no Pinocchio, no URDF)."""
    out = np.eye(4)
    for link, qi in zip(table.links, q):
        th, al, be = link.theta_offset + qi, link.alpha, link.beta or 0.0
        rz = np.array([[np.cos(th), -np.sin(th), 0, 0], [np.sin(th), np.cos(th), 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
        tz = np.eye(4)
        tz[2, 3] = link.d
        tx = np.eye(4)
        tx[0, 3] = link.a
        rx = np.array([[1, 0, 0, 0], [0, np.cos(al), -np.sin(al), 0], [0, np.sin(al), np.cos(al), 0], [0, 0, 0, 1]])
        ry = np.array([[np.cos(be), 0, np.sin(be), 0], [0, 1, 0, 0], [-np.sin(be), 0, np.cos(be), 0], [0, 0, 0, 1]])
        out = out @ rz @ tz @ tx @ rx @ ry
    return out


def _assert_fk_matches(robot: MdhRobot, table: MdhTable, qs: np.ndarray) -> None:
    poses = robot.flange_poses(qs)
    expected = np.array([_numpy_fk(table, q) for q in qs])
    assert np.abs(poses[:, :3, 3] - expected[:, :3, 3]).max() < 1e-9
    # rotation error as an angle
    relative = np.einsum("nji,njk->nik", expected[:, :3, :3], poses[:, :3, :3])
    angles = np.array([np.linalg.norm(pin.log3(r)) for r in relative])  # log3 is exact near identity
    assert angles.max() < 1e-9


def test_pinocchio_fk_of_committed_urdf_matches_numpy(table: MdhTable, rng) -> None:
    robot = Robot.from_urdf(ROOT / "urdf" / "kr210_r2700.urdf")
    qs = random_configurations(table, rng, 1000)
    poses = robot.frame_placements(qs, "flange")
    expected = np.array([_numpy_fk(table, q) for q in qs])
    np.testing.assert_allclose(poses, expected, atol=1e-9)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_pinocchio_fk_of_perturbed_tables_with_betas(table: MdhTable, seed: int, tmp_path) -> None:
    rng = np.random.default_rng(seed)
    perturbed = perturbed_table(table, rng, beta_links=(1, 2, 3, 5, 6))
    qs = random_configurations(perturbed, rng, 1000)
    _assert_fk_matches(MdhRobot.from_table(perturbed), perturbed, qs)
    # the calibration layer: nominal model, placements replaced in place
    _assert_fk_matches(MdhRobot.from_table(table).with_table(perturbed), perturbed, qs)
    # and through a written file
    path = tmp_path / "p.urdf"
    write_urdf(table_to_urdf(perturbed), path)
    np.testing.assert_allclose(
        Robot.from_urdf(path).frame_placements(qs[:100], "flange"),
        MdhRobot.from_table(perturbed).flange_poses(qs[:100]),
        atol=1e-12,
    )


def test_measured_point_follows_target_offset(table: MdhTable, rng) -> None:
    offset = np.array([0.06, 0.04, 0.1])
    robot = MdhRobot.from_table(table).with_target_offset(offset)
    perturbed = robot.with_table(perturbed_table(table, rng))
    qs = random_configurations(table, rng, 20)
    for r in (robot, perturbed):
        flange = np.array([_numpy_fk(r.table, q) for q in qs])
        expected = flange[:, :3, 3] + flange[:, :3, :3] @ offset
        np.testing.assert_allclose(r.measured_points(qs), expected, atol=1e-12)
        np.testing.assert_allclose(r.point_positions(qs, "smr"), expected, atol=1e-12)


def _fd_point_jacobian(robot: Robot, q: np.ndarray, frame: str, offset: np.ndarray, h: float = 1e-6) -> np.ndarray:
    jac = np.empty((3, robot.nq))
    for j in range(robot.nq):
        dq = np.zeros(robot.nq)
        dq[j] = h
        plus = robot.point_positions(q + dq, frame, offset)[0]
        minus = robot.point_positions(q - dq, frame, offset)[0]
        jac[:, j] = (plus - minus) / (2 * h)
    return jac


def _fd_angular_jacobian(robot: Robot, q: np.ndarray, frame: str, h: float = 1e-6) -> np.ndarray:
    jac = np.empty((3, robot.nq))
    rot = robot.frame_placement(q, frame)[:3, :3]
    for j in range(robot.nq):
        dq = np.zeros(robot.nq)
        dq[j] = h
        plus = robot.frame_placement(q + dq, frame)[:3, :3]
        minus = robot.frame_placement(q - dq, frame)[:3, :3]
        jac[:, j] = (pin.log3(plus @ rot.T) - pin.log3(minus @ rot.T)) / (2 * h)
    return jac


def test_frame_and_point_jacobians_match_finite_differences(table: MdhTable, rng) -> None:
    robot = MdhRobot.from_table(perturbed_table(table, rng))
    offset = np.array([0.1, -0.05, 0.2])
    for q in random_configurations(table, rng, 10):
        np.testing.assert_allclose(
            robot.point_jacobians(q, "flange", offset)[0], _fd_point_jacobian(robot, q, "flange", offset), atol=1e-7
        )
        jac = robot.frame_jacobian(q, "flange")
        np.testing.assert_allclose(jac[:3], _fd_point_jacobian(robot, q, "flange", np.zeros(3)), atol=1e-7)
        np.testing.assert_allclose(jac[3:], _fd_angular_jacobian(robot, q, "flange"), atol=1e-7)


def test_gravity_torques_with_payload_match_a_model_that_carries_it(table: MdhTable, rng) -> None:
    robot = MdhRobot.from_table(table)
    mass, com = 210.0, np.array([0.05, 0.0, 0.25])
    # independent: add the payload as a point inertia to joint 6 and ask Pinocchio
    model = pin.Model(robot.model)
    flange = model.frames[model.getFrameId("flange")].placement
    model.appendBodyToJoint(6, pin.Inertia(mass, com, np.zeros((3, 3))), flange)
    data = model.createData()
    qs = random_configurations(table, rng, 20)
    ours = robot.gravity_torques(qs, payload_kg=mass, payload_frame="flange", payload_com=com)
    for q, tau in zip(qs, ours):
        np.testing.assert_allclose(tau, pin.computeGeneralizedGravity(model, data, q), atol=1e-8)
    # finite differences of the potential energy, without payload
    q = qs[0]
    tau = robot.gravity_torques(q)[0]
    for j in range(6):
        dq = np.zeros(6)
        dq[j] = 1e-6
        potential = [pin.computePotentialEnergy(robot.model, robot.data, q + s * dq) for s in (1, -1)]
        assert tau[j] == pytest.approx((potential[0] - potential[1]) / 2e-6, abs=1e-4)
    assert abs(ours[:, 1]).max() > 1000.0  # a heavy arm: kN m at the shoulder


@pytest.mark.parametrize(
    ("relative", "tip"),
    [("ur_description/urdf/ur10_robot.urdf", "tool0"), ("panda_description/urdf/panda.urdf", "panda_hand")],
)
def test_any_serial_arm_from_example_robot_data(relative: str, tip: str, rng) -> None:
    robot = Robot.from_urdf(example_robot_urdf(relative))
    lower = np.maximum(robot.lower_limits, -np.pi)
    upper = np.minimum(robot.upper_limits, np.pi)
    for q in rng.uniform(lower, upper, size=(5, robot.nq)):
        placement = robot.frame_placement(q, tip)
        assert np.allclose(placement[:3, :3].T @ placement[:3, :3], np.eye(3), atol=1e-12)
        offset = np.array([0.0, 0.0, 0.1])
        np.testing.assert_allclose(
            robot.point_jacobians(q, tip, offset)[0], _fd_point_jacobian(robot, q, tip, offset), atol=1e-7
        )
        np.testing.assert_allclose(robot.frame_jacobian(q, tip)[3:], _fd_angular_jacobian(robot, q, tip), atol=1e-7)
    assert robot.gravity_torques(q).shape == (1, robot.model.nv)


def test_unknown_frame_is_a_clear_error(robot: MdhRobot) -> None:
    with pytest.raises(ModelError, match="no frame 'tcp'"):
        robot.frame_placement(np.zeros(6), "tcp")
    with pytest.raises(ValueError, match=r"shape \(N, 6\)"):
        robot.flange_poses(np.zeros(5))
