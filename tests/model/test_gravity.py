"""The static torque regressor against Pinocchio's gravity and plain numpy; the QR base; mass factors."""

from __future__ import annotations

import numpy as np
import pytest

from mdhcal.model.gravity import (
    body_labels,
    gravity_base,
    gravity_regressor,
    payload_regressor,
    regressor_columns,
    with_mass_factors,
)
from mdhcal.model.robot import MdhRobot
from mdhcal.model.urdf import FLANGE_FRAME
from mdhcal.resources import load_default_table

FACTORS = (1.3, 0.7, 1.3, 0.7, 1.3, 0.7)


@pytest.fixture(scope="module")
def table():
    return with_mass_factors(load_default_table(), FACTORS, com_shift=(0.01, -0.02, 0.03))


@pytest.fixture(scope="module")
def robot(table):
    return MdhRobot.from_table(table)


@pytest.fixture(scope="module")
def q():
    return np.random.default_rng(7).uniform(-np.pi, np.pi, size=(20, 6))


def _barycentric(table) -> np.ndarray:
    """(m, m c_x, m c_y, m c_z) per link from the table's own inertias (not Pinocchio's), shape (4 n,)."""
    return np.concatenate(
        [[link.inertia.mass, *(link.inertia.mass * np.asarray(link.inertia.com))] for link in table.links]
    )


def test_regressor_times_inertias_is_pinocchio_gravity(robot, table, q) -> None:
    tau = robot.gravity_torques(q)  # computeGeneralizedGravity with the URDF inertias
    assert np.abs(tau).max() > 1e3  # a real, heavy arm: the check is not trivial
    np.testing.assert_allclose(gravity_regressor(robot, q) @ _barycentric(table), tau, atol=1e-8 * np.abs(tau).max())


def test_regressor_needs_no_masses(q) -> None:
    massless = load_default_table()
    massless = type(massless)(
        **{
            **massless.__dict__,
            "links": tuple(type(link)(**{**link.__dict__, "inertia": None}) for link in massless.links),
        }
    )
    bare = MdhRobot.from_table(massless)
    heavy = MdhRobot.from_table(load_default_table())
    np.testing.assert_allclose(gravity_regressor(bare, q), gravity_regressor(heavy, q), atol=1e-9)


def test_payload_regressor_is_the_point_mass_torque(robot, q) -> None:
    com, mass = np.array([0.05, -0.03, 0.15]), 210.0
    expected = robot.gravity_torques(q, mass, FLANGE_FRAME, com) - robot.gravity_torques(q)
    columns = payload_regressor(robot, q)  # reference at the flange origin
    np.testing.assert_allclose(mass * (columns[..., 0] + columns[..., 1:] @ com), expected, atol=1e-8)
    shifted = payload_regressor(robot, q, com)  # reference at the com itself
    np.testing.assert_allclose(mass * shifted[..., 0], expected, atol=1e-8)


@pytest.mark.parametrize("joint", [2, 3, 5])
def test_base_reproduces_the_full_regressor(robot, joint) -> None:
    base = gravity_base(robot, joint, payload=True)
    labels = body_labels(6) + ("pm", "pmx", "pmy", "pmz")
    rng = np.random.default_rng(11)
    q = rng.uniform(-np.pi, np.pi, size=(30, 6))  # other configurations than the base's sample
    payload = rng.uniform(0.0, 300.0, size=30)
    full = np.hstack(
        [gravity_regressor(robot, q)[:, joint - 1], payload[:, None] * payload_regressor(robot, q)[:, joint - 1]]
    )
    kappa = rng.normal(size=len(labels))  # any lumped parameters
    beta = np.array([sum(c * kappa[labels.index(lab)] for lab, c in column.combination) for column in base])
    columns = regressor_columns(robot, q, [(joint, column.label) for column in base], payload, (0.0, 0.0, 0.0))
    np.testing.assert_allclose(columns @ beta, full @ kappa, atol=1e-9 * np.abs(full @ kappa).max())
    # bodies before the joint do not load it; the base is smaller than the full set, and full rank
    assert all(int(c.label.lstrip("mxyz")) >= joint for c in base if not c.label.startswith("p"))
    assert len(base) < len(labels) and np.linalg.matrix_rank(columns) == len(base)


def test_base_of_joint_1_with_vertical_axis_is_empty(robot) -> None:
    """Gravity along the first axis: no torque on joint 1, whatever the masses."""
    assert gravity_base(robot, 1) == ()


def test_mass_factors_scale_each_link(table) -> None:
    nominal = load_default_table()
    for link, original, factor in zip(table.links, nominal.links, FACTORS):
        assert link.inertia.mass == pytest.approx(original.inertia.mass * factor)
        np.testing.assert_allclose(link.inertia.com, np.add(original.inertia.com, (0.01, -0.02, 0.03)))
