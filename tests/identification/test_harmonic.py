"""Harmonic joint errors: the terms, their Jacobian against finite differences, the base beside gravity, the
issue's acceptance in simulation (20 to 60 urad back within 10 %, ``--select cv`` choosing the group only when
the truth has it), the file round trip and the compensation on the true arm."""

from __future__ import annotations

import numpy as np
import pytest

from mdhcal._yaml import parse_yaml
from mdhcal.calibration.calibration import Calibration
from mdhcal.calibration.files import load_calibration, save_calibration
from mdhcal.calibration.payloads import compensate
from mdhcal.exceptions import InputError
from mdhcal.identification import IdentificationOptions
from mdhcal.identification.harmonic import harmonic_columns, harmonic_deflection, harmonic_parameters
from mdhcal.identification.parameters import ParameterSet, gravity_parameters
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify
from mdhcal.measurements.targets import Targets
from mdhcal.model.gravity import gravity_regressor
from mdhcal.model.robot import MdhRobot
from mdhcal.resources import load_default_table
from mdhcal.simulation import sample_poses, simulate_measurements, true_table
from mdhcal.workflow import choose_parameters

OFFSET = np.array([0.06, 0.04, 0.1])  # [m]
TRUTH = {"h1_s1": 38e-6, "h1_c2": -52e-6, "h2_s2": 27e-6, "h2_c2": -41e-6, "h3_c1": 45e-6, "h3_s2": -22e-6}  # [rad]


def _plain_dq(values: dict[str, float], q: np.ndarray) -> np.ndarray:
    """dq [rad] of the issue's formula, written out."""
    dq = np.zeros_like(q)
    for name, value in values.items():
        joint, term = int(name[1]), name[3:]
        angle = q[:, joint - 1] * (2.0 if term[1] == "2" else 1.0)
        dq[:, joint - 1] += value * (np.sin(angle) if term[0] == "s" else np.cos(angle))
    return dq


@pytest.fixture(scope="module")
def cell():
    table = load_default_table()
    nominal = MdhRobot.from_table(table, OFFSET)
    return table, nominal, nominal.with_table(true_table(table, "table5")[0])


def _data(cell, n: int, seed: int, harmonic=TRUTH):
    table, nominal, true = cell
    rng = np.random.default_rng(seed)
    return simulate_measurements(true, sample_poses(table, n, rng, robot=nominal), rng, harmonic=harmonic)


def _recovered_columns(table) -> ParameterSet:
    """Eq. (4)'s, the terms of joints 1 and 3, and joint 2's second harmonic (its first is its gravity's own)."""
    return ParameterSet.kinematic(table) + harmonic_parameters((1, 3)) + harmonic_parameters((2,), ("s2", "c2"))


def test_the_terms_are_the_issue_formula() -> None:
    q = np.random.default_rng(1).uniform(-np.pi, np.pi, size=(20, 6))
    np.testing.assert_allclose(harmonic_deflection(TRUTH, q), _plain_dq(TRUTH, q), rtol=0, atol=1e-18)
    with pytest.raises(InputError, match="h9_s1 is for joint 9, but the robot has 6 joints"):
        harmonic_deflection({"h9_s1": 1e-5}, q)
    with pytest.raises(InputError, match="s2 is no harmonic term"):
        harmonic_deflection({"s2": 1e-5}, q)


def test_jacobian_columns_are_the_finite_differences(cell) -> None:
    table, nominal, _ = cell
    problem = build_identification_problem(
        nominal, _data(cell, 8, 2), ParameterSet.kinematic(table) + harmonic_parameters(range(1, 7))
    )
    x = np.random.default_rng(3).normal(0.0, 1e-4, len(problem.parameters))
    jacobian = problem.evaluate(x)[1]
    for k in problem.parameters.group_indices("harmonic"):
        step = np.zeros_like(x)
        step[k] = 1e-6
        numeric = (
            -(problem.residuals(x + step) - problem.residuals(x - step)) / 2e-6
        )  # the residual is measured - model
        np.testing.assert_allclose(jacobian[..., k], numeric, rtol=0, atol=1e-9)


def test_the_first_harmonic_of_joint_2_is_its_gravity_columns_own(cell) -> None:
    _, nominal, _ = cell
    assert harmonic_columns(nominal, (2,)).names == ["h2_s1", "h2_c1", "h2_s2", "h2_c2"]
    gravity = gravity_parameters(nominal, (2, 3))
    assert harmonic_columns(nominal, (2, 3), gravity).names == ["h2_s2", "h2_c2", "h3_s1", "h3_c1", "h3_s2", "h3_c2"]
    # independently: sin q2 is a combination of joint 2's gravity regressor row (plus a constant), sin 2q2 is not
    q = np.random.default_rng(4).uniform(-np.pi, np.pi, size=(300, 6))
    row = np.column_stack([np.ones(300), gravity_regressor(nominal, q)[:, 1, :]])
    for target, fits in ((np.sin(q[:, 1]), True), (np.sin(2 * q[:, 1]), False)):
        residual = target - row @ np.linalg.lstsq(row, target, rcond=None)[0]
        assert (np.linalg.norm(residual) / np.linalg.norm(target) < 1e-9) == fits


def test_harmonic_errors_of_20_to_60_urad_come_back_within_10_percent(cell) -> None:
    """The issue's recovery on one seed; scripts/bench_harmonic.py prints 10 (800 poses)."""
    table, nominal, _ = cell
    result = identify(build_identification_problem(nominal, _data(cell, 600, 5), _recovered_columns(table)))
    for name, value in TRUTH.items():
        assert result.values[result.parameters.index(name)] == pytest.approx(value, rel=0.1), name


@pytest.fixture(scope="module")
def harmonic_choice(cell):
    _, nominal, _ = cell
    return choose_parameters(nominal, _data(cell, 50, 6), IdentificationOptions())


def test_select_cv_chooses_the_harmonic_group_when_the_truth_has_it(harmonic_choice) -> None:
    chosen = harmonic_choice.best.parameters
    assert {"geometric + harmonic", "geometric + gravity + harmonic"} <= {c.name for c in harmonic_choice.candidates}
    assert len(chosen.group("harmonic")) >= 3 and not len(chosen.group("gravity"))
    assert set(chosen.group("harmonic").names) & set(TRUTH)


def test_a_harmonic_calibration_keeps_its_terms_in_the_file_and_compensates_the_true_arm(cell, tmp_path) -> None:
    table, nominal, true = cell
    columns = ParameterSet.kinematic(table) + harmonic_parameters((1, 2, 3))
    calibration = Calibration.from_result(identify(build_identification_problem(nominal, _data(cell, 80, 7), columns)))
    path = save_calibration(calibration, tmp_path / "calibration.yaml")
    raw = parse_yaml(path.read_text(encoding="utf-8"))
    assert raw["parameters"]["h1_s1"]["unit"] == "urad" and "payload_com_mm" not in raw
    assert raw["parameters"]["h1_s1"]["value"] == pytest.approx(calibration.values[columns.index("h1_s1")] * 1e6)
    loaded = load_calibration(path)
    assert loaded.parameters.names == calibration.parameters.names and loaded.moves_joints
    np.testing.assert_array_equal(loaded.values, calibration.values)
    rng = np.random.default_rng(8)
    q_targets = sample_poses(table, 15, rng, robot=nominal)
    targets = Targets(q=q_targets, pose_ids=tuple(map(str, range(15))), payload_kg=np.zeros(15), lines=tuple(range(15)))
    commands = compensate(loaded, targets).result.q_commands
    reached = true.measured_points(commands + _plain_dq(TRUTH, commands))  # the true arm, written out
    assert np.linalg.norm(reached - nominal.measured_points(q_targets), axis=1).max() < 0.05e-3
