"""The analytic identification Jacobian against central finite differences of the full FK."""

from __future__ import annotations

import numpy as np
import pytest

from mdhcal import MdhRobot, MdhTable
from mdhcal.identification.jacobian import identification_jacobian, predict_points
from mdhcal.identification.parameters import Parameter, ParameterSet, apply_errors

from ..helpers import perturbed_table, random_configurations


def _target_parameters(n_targets: int) -> ParameterSet:
    return ParameterSet(
        tuple(Parameter(f"target{s}_{a}", "target", a, s, "m") for s in range(1, n_targets + 1) for a in "xyz")
    )


def _numpy_points(table: MdhTable, q: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Plain numpy MD-H product (no Pinocchio), shape (M, S, 3)."""
    out = []
    for qk in q:
        flange = table.flange_transform(qk)
        out.append(flange[:3, 3] + offsets @ flange[:3, :3].T)
    return np.array(out)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_analytic_jacobian_matches_central_differences(table: MdhTable, seed: int) -> None:
    rng = np.random.default_rng(seed)
    nominal = perturbed_table(table, rng, beta_links=(2, 3, 5))
    kinematic = ParameterSet.kinematic(nominal, extra_beta_links=(1, 4, 6))
    parameters = kinematic + _target_parameters(2)
    offsets = np.array([[0.06, 0.04, 0.1], [-0.1, 0.08, 0.05]])
    q = random_configurations(nominal, rng, 20)
    robot = MdhRobot.from_table(nominal)
    points, jac = identification_jacobian(robot, q, parameters, offsets)
    np.testing.assert_allclose(points, _numpy_points(nominal, q, offsets), atol=1e-12)

    h = 1e-6
    numeric = np.zeros_like(jac)
    n_kin = len(kinematic)
    for k in range(len(parameters)):
        dx = np.zeros(len(parameters))
        dx[k] = h
        if k < n_kin:
            plus = _numpy_points(apply_errors(nominal, kinematic, dx[:n_kin]), q, offsets)
            minus = _numpy_points(apply_errors(nominal, kinematic, -dx[:n_kin]), q, offsets)
        else:
            delta = dx[n_kin:].reshape(-1, 3)
            plus = _numpy_points(nominal, q, offsets + delta)
            minus = _numpy_points(nominal, q, offsets - delta)
        numeric[..., k] = (plus - minus) / (2 * h)
    scale = np.abs(numeric).max(axis=(0, 1, 2))  # per column
    relative = np.abs(jac - numeric).max(axis=(0, 1, 2)) / np.maximum(scale, 1e-12)
    assert relative.max() < 1e-6, dict(zip(parameters.names, relative))
    # the Jacobian is not trivially zero: every kinematic column but the known
    # zero ones moves the point
    assert np.count_nonzero(scale > 1e-3) >= 25


def test_prediction_follows_the_table(table: MdhTable, rng) -> None:
    perturbed = perturbed_table(table, rng)
    robot = MdhRobot.from_table(table).with_table(perturbed)
    q = random_configurations(table, rng, 5)
    offsets = np.array([[0.0, 0.0, 0.0]])
    np.testing.assert_allclose(predict_points(robot, q, offsets), _numpy_points(perturbed, q, offsets), atol=1e-12)


def test_poses_in_blocks_give_the_same_points_and_jacobian_to_the_bit(
    robot: MdhRobot, table: MdhTable, rng: np.random.Generator, monkeypatch: pytest.MonkeyPatch
) -> None:
    from mdhcal.identification import jacobian

    from ..helpers import assert_same_to_the_bit

    q = random_configurations(table, rng, 40)
    params = ParameterSet.kinematic(table) + _target_parameters(2)
    offsets = rng.normal(0.0, 0.1, size=(2, 3))

    def both() -> tuple:
        return identification_jacobian(robot, q, params, offsets), predict_points(robot, q, offsets)

    whole = both()
    monkeypatch.setattr(jacobian, "_BLOCK_ROWS", 7)  # 40 poses: five blocks of 7 and one of 5
    assert_same_to_the_bit(both(), whole)
    assert whole[0][1].shape == (40, 2, 3, len(params))
