"""Blocked passes over the poses (issue 24): the normal equations and the R factor against the whole stacked Jacobian,
and the batched forward kinematics against Pinocchio's one-configuration loop."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from mdhcal.identification import _blocked
from mdhcal.identification.problem import build_identification_problem
from mdhcal.model import _batch_kinematics
from mdhcal.model.robot import MdhRobot
from mdhcal.simulation import simulate_experiment

OFFSET = np.array([0.06, 0.04, 0.1])


def _problem(table, monkeypatch, block: int):
    monkeypatch.setattr(_blocked, "BLOCK_POSES", block)
    experiment = simulate_experiment(table, target_offset=OFFSET, seed=2)
    nominal = MdhRobot.from_table(table).with_target_offset(OFFSET)
    return build_identification_problem(nominal, experiment.identification)


def test_blocked_normal_equations_and_r_factor_match_the_whole_jacobian(table, monkeypatch) -> None:
    problem = _problem(table, monkeypatch, block=7)  # 50 poses in 8 blocks, the last one short
    x = np.full(len(problem.parameters), 1e-4)
    residual, jac = problem.stacked(x)  # the whole (K, P) at once
    equations, _ = _blocked._accumulate(problem, x, None)
    np.testing.assert_allclose(equations.normal, jac.T @ jac, rtol=1e-10, atol=1e-10 * np.abs(jac.T @ jac).max())
    np.testing.assert_allclose(
        equations.gradient, jac.T @ residual, rtol=1e-9, atol=1e-9 * np.abs(jac.T @ residual).max()
    )
    assert equations.cost == np.float64(residual @ residual) or abs(equations.cost / (residual @ residual) - 1) < 1e-12
    rms = np.sqrt(np.mean((residual * problem.row_sigma) ** 2))
    assert abs(equations.rms / rms - 1.0) < 1e-12 and equations.rows == len(residual)
    factor = _blocked.triangular_factor(problem, x)
    assert factor.shape == (jac.shape[1],) * 2 and np.allclose(np.tril(factor, -1), 0.0)
    np.testing.assert_allclose(factor.T @ factor, jac.T @ jac, rtol=1e-9, atol=1e-9 * np.abs(jac.T @ jac).max())
    singular = np.linalg.svd(jac, compute_uv=False)
    np.testing.assert_allclose(np.linalg.svd(factor, compute_uv=False), singular, rtol=1e-9, atol=1e-12 * singular[0])


def test_batched_forward_kinematics_is_pinocchios(robot, rng) -> None:
    q = rng.uniform(-3.0, 3.0, size=(40, robot.nq))
    batched = _batch_kinematics.joint_placements(robot.model, q)
    tips = {fid: _batch_kinematics.frame_placements(robot.model, q, fid) for fid in range(len(robot.model.frames))}
    for k, qk in enumerate(q):
        pin.forwardKinematics(robot.model, robot.data, qk)
        pin.updateFramePlacements(robot.model, robot.data)
        for j in range(robot.model.njoints - 1):
            np.testing.assert_allclose(batched[k, j], robot.data.oMi[j + 1].homogeneous, atol=1e-14)
        for fid, placements in tips.items():  # every frame, the flange and the sphere among them
            np.testing.assert_allclose(placements[k], robot.data.oMf[fid].homogeneous, atol=1e-14)


def test_batched_forward_kinematics_of_prismatic_and_x_y_axes(rng) -> None:
    model = pin.Model()
    parent = 0
    for k, joint in enumerate([pin.JointModelPZ(), pin.JointModelRX(), pin.JointModelRY(), pin.JointModelPX()]):
        placement = pin.SE3(pin.rpy.rpyToMatrix(*rng.uniform(-1, 1, 3)), rng.uniform(-0.5, 0.5, 3))
        parent = model.addJoint(parent, joint, placement, f"j{k}")
    data = model.createData()
    q = rng.uniform(-2.0, 2.0, size=(10, model.nq))
    batched = _batch_kinematics.joint_placements(model, q)
    for k, qk in enumerate(q):
        pin.forwardKinematics(model, data, qk)
        for j in range(4):
            np.testing.assert_allclose(batched[k, j], data.oMi[j + 1].homogeneous, atol=1e-14)
    assert _batch_kinematics.joint_placements(_spherical(), np.zeros((2, 4))) is None  # not a one-axis joint


def _spherical() -> pin.Model:
    model = pin.Model()
    model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    return model


def test_a_tall_r_by_slices_has_the_whole_matrixs_inner_products_and_singular_values(rng, monkeypatch) -> None:
    from mdhcal.identification import _linalg

    monkeypatch.setattr(_linalg, "QR_ROWS", 64)  # 1000 rows: 15 slices and a short rest
    columns = rng.normal(size=(1000, 6)) * np.logspace(0, -6, 6)
    matrix = np.column_stack([columns, columns[:, 1] - columns[:, 2]])  # rank 6 of 7
    factor = _linalg.tall_triangular_r(matrix)
    assert factor.shape == (7, 7) and np.allclose(np.tril(factor, -1), 0.0)
    gram = matrix.T @ matrix
    np.testing.assert_allclose(factor.T @ factor, gram, rtol=0, atol=1e-13 * np.abs(gram).max())
    singular = np.linalg.svd(matrix, compute_uv=False)
    np.testing.assert_allclose(np.linalg.svd(factor, compute_uv=False), singular, rtol=1e-9, atol=1e-13 * singular[0])
