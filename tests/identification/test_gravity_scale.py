"""Gravity without masses and joint scale: the lumping is exact, the columns are the simulator's derivatives,
and the issue's acceptance (sigma 0.01 mm): gravity validates below 0.03 mm at 0 and 210 kg with masses 30 %
off and the payload centre of mass not given; scale errors of 2e-4 come back within 5 %."""

from __future__ import annotations

import numpy as np
import pytest

from mdhcal.calibration.calibration import Calibration
from mdhcal.identification.deflection import combined_payload_com, joint_deflection, payload_com_estimates
from mdhcal.identification.parameters import GRAVITY, SCALE, ParameterSet, gravity_parameters, scale_parameters
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify
from mdhcal.model.compliance import deflection
from mdhcal.model.extract import extract_mdh
from mdhcal.model.gravity import gravity_base, with_mass_factors
from mdhcal.model.robot import MdhRobot
from mdhcal.resources import load_default_table
from mdhcal.simulation import sample_poses, simulate_measurements, true_table
from tests import tiago

FACTORS = (1.3, 0.7, 1.3, 0.7, 1.3, 0.7)  # the true masses, 30 % off the model file's
COMPLIANCE = {2: 5e-8, 3: 1e-7}  # [rad/(N m)]
COM = np.array([0.05, -0.03, 0.15])  # [m] the true payload centre of mass; identify is not told
OFFSET = np.array([0.06, 0.04, 0.1])


@pytest.fixture(scope="module")
def cell():
    table = load_default_table()
    true, _, _ = true_table(table, "table5")
    nominal = MdhRobot.from_table(table, OFFSET)
    heavy = MdhRobot.from_table(with_mass_factors(true, FACTORS), OFFSET)
    return table, nominal, heavy


def _data(cell, n: int, seed: int, sets: str, **truth):
    table, nominal, heavy = cell
    rng = np.random.default_rng(seed)
    q = sample_poses(table, n, rng, robot=nominal)
    payload = np.array([0.0, 210.0])[np.arange(n) % 2]
    return simulate_measurements(heavy, q, rng, payload_kg=payload, sets=sets, **truth)


def _true_lumped(robot: MdhRobot, parameters: ParameterSet, joints=(2, 3)) -> np.ndarray:
    """c_j times the QR combination of the true barycentric parameters, from the table's inertias; c_j com for pm."""
    pi = {}
    for k, link in enumerate(robot.table.links, start=1):
        pi[f"m{k}"] = link.inertia.mass
        for axis, value in zip("xyz", link.inertia.com):
            pi[f"m{axis}{k}"] = link.inertia.mass * value
    pi.update({"pm": 1.0, "pmx": COM[0], "pmy": COM[1], "pmz": COM[2]})
    values = np.zeros(len(parameters))
    for joint in joints:
        for column in gravity_base(robot, joint, payload=True):
            name = f"g{joint}_{column.label}"
            if name in parameters.names:
                lumped = sum(c * pi[label] for label, c in column.combination)
                values[parameters.index(name)] = COMPLIANCE[joint] * lumped
    return values


def test_lumped_gravity_is_the_compliance_of_the_true_masses(cell) -> None:
    """dq of the g parameters at the true lumped values == -c tau with the true masses and payload (no fit)."""
    _, _, heavy = cell
    parameters = gravity_parameters(heavy, (2, 3), payload="identified")
    q = np.random.default_rng(5).uniform(-np.pi, np.pi, size=(25, 6))
    payload = np.random.default_rng(6).uniform(0.0, 250.0, size=25)
    expected = deflection(heavy, q, COMPLIANCE, payload, COM)
    got = joint_deflection(heavy, parameters, _true_lumped(heavy, parameters), q, payload)
    assert np.abs(expected).max() > 1e-5
    np.testing.assert_allclose(got, expected, atol=1e-7 * np.abs(expected).max())


def test_gravity_columns_are_the_simulators_derivative_in_the_compliance(cell) -> None:
    """sum_b (beta_b / c_j) dp/dbeta_b == d(simulated point)/d c_j, by central differences of the simulator."""
    _, _, heavy = cell
    data = _data(cell, 12, 1, "identification", noise_mm=0.0, compliance=COMPLIANCE, payload_com=COM)
    parameters = gravity_parameters(heavy, (2, 3), payload="identified")
    problem = build_identification_problem(heavy, data, parameters, target_offsets=OFFSET[None, :])
    values = _true_lumped(heavy, parameters)
    _, jac = problem.evaluate(values)
    for joint in (2, 3):
        step = 1e-3 * COMPLIANCE[joint]
        points = []
        for sign in (1, -1):
            bent = {**COMPLIANCE, joint: COMPLIANCE[joint] + sign * step}
            points.append(
                simulate_measurements(
                    heavy,
                    data.q,
                    np.random.default_rng(0),
                    noise_mm=0.0,
                    payload_kg=data.payload_kg,
                    compliance=bent,
                    payload_com=COM,
                ).points
            )
        numeric = ((points[0] - points[1]) / (2 * step))[:, 0]
        ours = [k for k, p in enumerate(parameters) if p.index == joint]
        analytic = np.einsum("msik,k->mi", jac[..., ours], values[ours] / COMPLIANCE[joint])
        np.testing.assert_allclose(analytic, numeric, atol=1e-6 * np.abs(numeric).max())


def test_scale_columns_are_the_simulators_derivative(cell) -> None:
    _, _, heavy = cell
    scale = {1: 2e-4, 2: -1e-4, 3: 3e-4}
    data = _data(cell, 10, 2, "identification", noise_mm=0.0, scale=scale)
    parameters = scale_parameters(range(1, 7))
    problem = build_identification_problem(heavy, data, parameters, target_offsets=OFFSET[None, :])
    x = np.array([scale.get(j, 0.0) for j in range(1, 7)])
    residual, jac = problem.evaluate(x)
    assert np.abs(residual).max() < 1e-12  # the model is the simulator's at the true values
    for j in range(1, 7):
        step = 1e-6
        points = [
            simulate_measurements(
                heavy,
                data.q,
                np.random.default_rng(0),
                noise_mm=0.0,
                scale={**scale, j: scale.get(j, 0.0) + sign * step},
            ).points
            for sign in (1, -1)
        ]
        numeric = ((points[0] - points[1]) / (2 * step))[:, 0]
        np.testing.assert_allclose(jac[:, 0, :, j - 1], numeric, atol=1e-6 * np.abs(numeric).max())


def _hold_out_rmse(calibration: Calibration, data, payload: float) -> float:
    rows = data.payload_kg == payload
    norms = np.linalg.norm(calibration.residuals(data), axis=2)[rows]
    return float(np.sqrt(np.mean(norms**2)))


def test_acceptance_gravity_without_masses(cell) -> None:
    _, nominal, _ = cell
    truth = {"compliance": COMPLIANCE, "payload_com": COM}
    ident, validation = _data(cell, 60, 11, "identification", **truth), _data(cell, 60, 12, "validation", **truth)
    problem = build_identification_problem(nominal, ident, gravity=(2, 3), target_offsets=OFFSET[None, :])
    assert {p.group for p in problem.parameters} >= {GRAVITY} and "g2_pmz" in problem.parameters.names
    result = identify(problem)
    calibration = Calibration.from_result(result)
    for payload in (0.0, 210.0):
        assert _hold_out_rmse(calibration, validation, payload) < 0.03e-3
    com, std = combined_payload_com(
        payload_com_estimates(result.parameters, result.values, result.identified, result.covariance)
    )
    assert np.all(np.abs(com - COM) < 4 * std) and np.all(std < 0.1)


def test_acceptance_scale_errors_recovered_within_5_percent(cell) -> None:
    _, nominal, _ = cell
    scale = {1: 2e-4, 2: 2e-4, 3: 2e-4}
    ident = _data(cell, 50, 21, "identification", scale=scale)
    parameters = ParameterSet.kinematic(nominal.table) + scale_parameters(range(1, 7))
    result = identify(build_identification_problem(nominal, ident, parameters, target_offsets=OFFSET[None, :]))
    assert [p.group for p in result.parameters].count(SCALE) == 6
    for j in (1, 2, 3):
        assert result.value(f"s{j}") == pytest.approx(2e-4, rel=0.05)
    for j in (4, 5, 6):
        assert abs(result.value(f"s{j}")) < 0.1 * 2e-4


@pytest.mark.skipif(not tiago.available(), reason="the TIAGo data set is not in tests/data/tiago")
def test_columns_on_a_robot_with_a_prismatic_joint_match_central_differences() -> None:
    """TIAGo's torso slides: its own column is dd1. Every gravity and scale column against central differences."""
    table = extract_mdh(tiago.DATA / tiago.URDF, tiago.BASE_FRAME, tiago.TIP_FRAME).table
    robot = MdhRobot.from_table(table, (0.05, 0.0, 0.1))
    rng = np.random.default_rng(3)
    q = sample_poses(table, 8, rng, robot=robot)
    data = simulate_measurements(
        robot, q, rng, noise_mm=0.0, payload_kg=np.array([0.0, 3.0] * 4), scale={1: 1e-3, 4: 2e-4}
    )
    joints = range(1, table.n_joints + 1)
    parameters = gravity_parameters(robot, joints, payload="identified") + scale_parameters(joints)
    problem = build_identification_problem(robot, data, parameters, target_offsets=np.array([[0.05, 0.0, 0.1]]))
    x = np.where([p.group == SCALE for p in parameters], 1e-4, 0.0)
    x[[p.group == GRAVITY for p in parameters]] = 1e-6
    _, jac = problem.evaluate(x)
    scale = np.abs(problem.joint_terms).max(axis=0)
    for k, p in enumerate(parameters):
        step = 1e-7 / scale[k]
        plus, minus = x.copy(), x.copy()
        plus[k] += step
        minus[k] -= step
        numeric = -(problem.evaluate(plus)[0] - problem.evaluate(minus)[0]) / (2 * step)  # residual = measured - model
        assert np.abs(numeric).max() > 0.0, p.name
        np.testing.assert_allclose(jac[..., k], numeric, atol=1e-6 * np.abs(numeric).max(), err_msg=p.name)
    torso = simulate_measurements(robot, q, np.random.default_rng(0), noise_mm=0.0, scale={1: 1e-3 + 1e-6, 4: 2e-4})
    numeric = (torso.points - data.points) / 1e-6
    _, jac = problem.evaluate(
        np.where([p.name == "s1" for p in parameters], 1e-3, 0.0)
        + np.where([p.name == "s4" for p in parameters], 2e-4, 0.0)
    )
    np.testing.assert_allclose(jac[:, 0, :, parameters.index("s1")], numeric[:, 0], atol=1e-4 * np.abs(numeric).max())
