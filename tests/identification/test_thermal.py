"""The thermal group: its exact prediction, its Jacobian columns, its identifiable base, its selection.

The independent computation is the plain numpy MD-H product (``MdhTable.flange_transform``) of a
table whose links were changed by hand for each row's temperatures.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from mdhcal.exceptions import IdentificationError
from mdhcal.identification import (
    ParameterSet,
    ThermalModel,
    build_identification_problem,
    identify,
    select_parameters,
    thermal_parameters,
)
from mdhcal.measurements import MeasurementSet
from mdhcal.model.robot import MdhRobot
from mdhcal.resources import load_default_table
from tests.helpers import random_configurations

REFERENCE_C = 20.0


@pytest.fixture(scope="module")
def table():
    return load_default_table()


def _truth(table, rng) -> ThermalModel:
    parameters = thermal_parameters(table)
    values = np.array(
        [rng.uniform(-20e-6, 20e-6) if p.kind == "theta" else rng.uniform(8e-6, 15e-6) for p in parameters]
    )
    return ThermalModel(parameters, values, REFERENCE_C, table)


def _hand_table(table, model: ThermalModel, temperatures) -> object:
    """The table at one row's per-joint temperatures, each link changed by hand."""
    links = list(table.links)
    for p, v in zip(model.parameters, model.values):
        k = p.index - 1
        delta = temperatures[k] - model.reference_c
        link, nominal = links[k], model.nominal_table.links[k]
        if p.kind == "theta":
            links[k] = replace(link, theta_offset=link.theta_offset + v * delta)
        elif p.kind == "a":
            links[k] = replace(link, a=link.a + v * nominal.a * delta)
        else:
            links[k] = replace(link, d=link.d + v * nominal.d * delta)
    return replace(table, links=tuple(links))


def test_the_group_has_each_revolute_offset_and_every_length_of_50_mm_or_more(table):
    names = thermal_parameters(table).names
    lengths = [
        f"thermal_{kind}{k}"
        for kind in "da"
        for k, link in enumerate(table.links, 1)
        if abs(getattr(link, kind)) >= 0.05
    ]
    assert names == [f"thermal_theta{j}" for j in range(1, 7)] + lengths
    assert "thermal_a3" not in names  # the shipped arm's 41 mm a3 expands by < 0.01 mm in 10 K
    units = {p.name: p.display_unit for p in thermal_parameters(table)}
    assert units["thermal_theta2"] == "urad/K" and units["thermal_a2"] == "ppm/K"


def test_flange_poses_are_the_tables_of_each_rows_temperatures(table):
    rng = np.random.default_rng(3)
    model = _truth(table, rng)
    q = random_configurations(table, rng, 12)
    temperatures = rng.uniform(-5.0, 45.0, size=(12, 6))  # one per joint: each link its own
    poses = model.flange_poses(MdhRobot.from_table(table), q, temperatures)
    for row in range(len(q)):
        expected = _hand_table(table, model, temperatures[row]).flange_transform(q[row])
        np.testing.assert_allclose(poses[row], expected, atol=1e-12)
    one = model.flange_poses(MdhRobot.from_table(table), q, temperatures[:, 0])  # temp_c drives every link
    expected = _hand_table(table, model, np.full(6, temperatures[0, 0])).flange_transform(q[0])
    np.testing.assert_allclose(one[0], expected, atol=1e-12)


def test_table_at_a_temperature_is_the_hand_made_table(table):
    model = _truth(table, np.random.default_rng(5))
    q = random_configurations(table, np.random.default_rng(6), 1)[0]
    np.testing.assert_allclose(
        model.table_at(table, 32.0).flange_transform(q),
        _hand_table(table, model, np.full(6, 32.0)).flange_transform(q),
        atol=1e-12,
    )


def _data(table, n, rng, temperatures, model=None):
    q = random_configurations(table, rng, n)
    robot = MdhRobot.from_table(table, (0.06, 0.04, 0.1))
    if model is None:
        flange = robot.flange_poses(q)
    else:
        flange = model.flange_poses(robot, q, temperatures)
    points = flange[:, :3, 3] + flange[:, :3, :3] @ np.array([0.06, 0.04, 0.1])
    return MeasurementSet(q=q, points=points, temperature_c=temperatures), robot


def test_jacobian_columns_match_finite_differences_of_the_hand_made_tables(table):
    rng = np.random.default_rng(7)
    temperatures = rng.uniform(15.0, 30.0, size=(8, 6))
    data, nominal = _data(table, 8, rng, temperatures)
    parameters = select_parameters("kinematic,thermal", table, ParameterSet.kinematic(table))
    problem = build_identification_problem(nominal, data, parameters, reference_temperature_c=REFERENCE_C)
    x = rng.normal(0.0, 1e-5, size=len(parameters))
    _, jac = problem.evaluate(x)
    thermal = [k for k, p in enumerate(parameters) if p.group == "thermal"]

    def points(values):
        from mdhcal.identification import apply_errors

        corrected = apply_errors(table, parameters, values)
        model = ThermalModel(
            parameters.select([parameters.names[k] for k in thermal]), values[thermal], REFERENCE_C, table
        )
        out = []
        for row in range(len(data.q)):
            flange = _hand_table(corrected, model, temperatures[row]).flange_transform(data.q[row])
            out.append(flange[:3, 3] + flange[:3, :3] @ np.array([0.06, 0.04, 0.1]))
        return np.array(out)

    for k in thermal:
        step = np.zeros(len(x))
        step[k] = 1e-3 if parameters.parameters[k].kind != "theta" else 1e-4
        numeric = (points(x + step) - points(x - step)) / (2 * step[k])
        # a length's column is exact; a joint offset's neglects the lever of the length changes after it
        # (|x_length L dT| ~ 1e-4 m on a 1 m lever): a relative 1e-4, which only slows Gauss-Newton unseen
        relative = 1e-10 if parameters.parameters[k].kind != "theta" else 3e-4
        np.testing.assert_allclose(jac[:, 0, :, k], numeric, atol=relative * np.abs(numeric).max())
    residual = problem.residuals(x)[:, 0]
    np.testing.assert_allclose(residual, data.points[:, 0] - points(x), atol=1e-12)


def test_identified_drift_predicts_a_warmer_arm(table):
    rng = np.random.default_rng(11)
    model = _truth(table, rng)
    ident, nominal = _data(table, 120, rng, rng.uniform(18.0, 24.0, size=120), model)
    check, _ = _data(table, 40, rng, np.full(40, 32.0), model)
    parameters = select_parameters("kinematic,thermal", table, ParameterSet.kinematic(table))
    result = identify(build_identification_problem(nominal, ident, parameters, default_sigma=1e-5))
    assert result.reference_temperature_c == pytest.approx(np.mean(ident.temperature_c))
    from mdhcal.calibration import Calibration

    error = np.linalg.norm(Calibration.from_result(result).residuals(check), axis=-1)
    assert error.max() < 1e-6  # noise-free data: the drift is exact, 12 K beyond the fit's mean


def test_a_constant_temperature_leaves_the_group_unidentifiable(table):
    rng = np.random.default_rng(2)
    data, nominal = _data(table, 60, rng, np.full(60, 21.0))
    parameters = select_parameters("kinematic,thermal", table, ParameterSet.kinematic(table))
    result = identify(build_identification_problem(nominal, data, parameters, reference_temperature_c=REFERENCE_C))
    assert {n for n in result.held if n.startswith("thermal")} == set(thermal_parameters(table).names)


def test_thermal_parameters_need_temperatures(table):
    rng = np.random.default_rng(1)
    data, nominal = _data(table, 10, rng, None)
    parameters = select_parameters("kinematic,thermal", table, ParameterSet.kinematic(table))
    with pytest.raises(IdentificationError, match="temp_c column"):
        build_identification_problem(nominal, data, parameters)
