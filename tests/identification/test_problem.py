"""Every column family of the identification Jacobian against central differences of the residual.

:meth:`IdentificationProblem.evaluate` returns the residual ``r(x) = T(x) p_measured - p_model(x)`` [m]
and ``J = d p_model / dx``, so ``J = -dr/dx`` for every column, the registration ones included. Each
family is checked on its own problem and all at once on a mixed one, at a parameter point away from
x = 0, on tracker-frame data 4 m away, three spheres, hidden cells and 0 / 210 kg payloads.

Step and tolerance. A parameter moves by ``h = 1e-5`` in its SI unit (m, rad); a compliance c_i by
``1e-5 rad / max|tau_i|``, so that joint i turns by at most 1e-5 rad. The central difference then errs
by h^2/6 times the third derivative (about 2e-11 of a rotation column, whose lever cancels) plus
rounding, eps |T p| / h with |T p| < 5 m (about 1e-10 m per unit). Observed: below 3e-10 of each
column's largest entry. The tolerance, 1e-7 of that entry, leaves a factor 300 and stays far below
the error of a wrong column: a wrong sign, axis or lever errs by the column's full size; a lever off
by the 2 mm registration translation, or a 2 mrad rotation taken as infinitesimal, by about 1e-3.
"""

from __future__ import annotations

import numpy as np
import pytest

from mdhcal import MdhRobot, MdhTable
from mdhcal.identification.parameters import (
    BASE,
    COMPLIANCE,
    KINEMATIC,
    TARGET,
    ParameterSet,
    base_parameters,
    compliance_parameters,
    target_parameters,
)
from mdhcal.identification.problem import IdentificationProblem, build_identification_problem
from mdhcal.model.compliance import SIMULATOR_COMPLIANCE
from mdhcal.simulation import (
    hide_cells,
    in_tracker_frame,
    sample_poses,
    simulate_measurements,
    tracker_transform,
    true_table,
)

SPHERES = np.array([[0.1, 0.0, 0.05], [-0.05, 0.09, 0.06], [-0.05, -0.09, 0.04]])  # [m] in the flange
STEP = 1e-5  # [m], [rad]: see the module docstring
TOLERANCE = 1e-7  # of each column's largest entry
ROTATIONS = ("base_rx", "base_ry", "base_rz")


@pytest.fixture(scope="module")
def problems(table: MdhTable) -> dict[str, IdentificationProblem]:
    """One problem per column family, and one with all of them."""
    rng = np.random.default_rng(12)
    nominal = MdhRobot.from_table(table, SPHERES[0])
    true = MdhRobot.from_table(true_table(table, "table5")[0], SPHERES[0])
    q = sample_poses(table, 12, rng)
    payload = np.r_[np.zeros(6), np.full(6, 210.0)]
    in_base = simulate_measurements(
        true, q, rng, target_offsets=SPHERES, payload_kg=payload, compliance=SIMULATOR_COMPLIANCE
    )
    in_base = hide_cells(in_base, 0.25, rng)
    in_tracker = in_tracker_frame(in_base, tracker_transform(distance_m=4.0, yaw_deg=130.0, tilt_deg=2.0))
    kinematic = ParameterSet.kinematic(table, extra_beta_links=(1, 4, 6))

    def build(data, parameters=None, **options) -> IdentificationProblem:
        return build_identification_problem(nominal, data, parameters, target_offsets=SPHERES, **options)

    return {
        "kinematic": build(in_base, kinematic),
        "registration": build(in_tracker, base_parameters()),
        "targets": build(in_base, target_parameters(3)),
        "compliance": build(in_base, compliance_parameters((2, 3))),
        "mixed": build(in_tracker, identify_targets=True, compliance=(2, 3)),
    }


def _parameter_point(parameters: ParameterSet, rng: np.random.Generator, *, registration: bool) -> np.ndarray:
    """Non-zero values [SI]: 2 mm / 2 mrad errors, 5 mm offsets, compliances of 20-200 nrad/(N m).

    Without ``registration`` the base group stays at its start (0).
    """
    x = np.zeros(len(parameters))
    for k, p in enumerate(parameters):
        if p.group == KINEMATIC or (p.group == BASE and registration):
            x[k] = rng.normal(0.0, 2e-3)
        elif p.group == TARGET:
            x[k] = rng.normal(0.0, 5e-3)
        elif p.group == COMPLIANCE:
            x[k] = rng.uniform(2e-8, 2e-7)
    return x


def _steps(problem: IdentificationProblem) -> np.ndarray:
    """Finite-difference step per parameter [SI], shape (P,)."""
    torque = np.abs(problem.torques).max(axis=0) if problem.torques is not None else None
    return np.array([STEP / torque[p.index - 1] if p.group == COMPLIANCE else STEP for p in problem.parameters])


def _column_errors(problem: IdentificationProblem, x: np.ndarray) -> tuple[dict[str, float], dict[str, float]]:
    """Per parameter: max |J - (-dr/dx)| / max |dr/dx| over the visible spheres, and max |dr/dx|."""
    _, jac = problem.evaluate(x)
    visible = problem.visible
    errors, scales = {}, {}
    for k, (p, h) in enumerate(zip(problem.parameters, _steps(problem))):
        dx = np.zeros(len(x))
        dx[k] = h
        numeric = -(problem.evaluate(x + dx)[0] - problem.evaluate(x - dx)[0])[visible] / (2 * h)
        scales[p.name] = float(np.abs(numeric).max())
        errors[p.name] = float(np.abs(jac[visible][..., k] - numeric).max()) / scales[p.name]
    return errors, scales


@pytest.mark.parametrize(
    ("family", "groups"),
    [
        ("kinematic", {KINEMATIC}),
        ("targets", {TARGET}),
        ("compliance", {COMPLIANCE}),
        ("mixed", {KINEMATIC, BASE, TARGET, COMPLIANCE}),
    ],
)
def test_every_column_matches_central_differences(problems, family: str, groups: set[str]) -> None:
    problem = problems[family]
    assert {p.group for p in problem.parameters} == groups
    x = _parameter_point(problem.parameters, np.random.default_rng(len(family)), registration=False)
    errors, scales = _column_errors(problem, x)
    assert max(errors.values()) < TOLERANCE, {n: e for n, e in errors.items() if e >= TOLERANCE}
    # no column passes by being empty: each moves some sphere by more than 5 cm per unit
    assert min(scales.values()) > 0.05, scales


def test_registration_columns_match_at_the_start_and_translations_everywhere(problems) -> None:
    """At x = 0 (T = T0, the Kabsch start) all six columns; away from it the translations."""
    problem = problems["registration"]
    assert problem.frame == "tracker" and np.linalg.norm(problem.transform_tracker_to_base_start[:3, 3]) > 3.0
    errors, scales = _column_errors(problem, np.zeros(6))
    assert max(errors.values()) < TOLERANCE, errors
    assert min(scales.values()) > 0.5, scales  # rotations: the points' distance from the base origin
    x = _parameter_point(problem.parameters, np.random.default_rng(4), registration=True)
    errors, _ = _column_errors(problem, x)
    assert max(e for name, e in errors.items() if name not in ROTATIONS) < TOLERANCE, errors


@pytest.mark.parametrize("family", ["registration", "mixed"])
def test_registration_rotation_columns_away_from_the_start(problems, family: str) -> None:
    problem = problems[family]
    x = _parameter_point(problem.parameters, np.random.default_rng(5), registration=True)
    errors, _ = _column_errors(problem, x)
    assert max(errors[name] for name in ROTATIONS) < TOLERANCE, errors


def test_stacked_jacobian_is_the_whitened_derivative_of_the_stacked_residual(problems) -> None:
    """What the solvers see: rows of the visible spheres, each divided by its sigma."""
    problem = problems["mixed"]
    x = _parameter_point(problem.parameters, np.random.default_rng(6), registration=False)
    residual, jac = problem.stacked(x)
    assert jac.shape == (problem.n_equations, len(problem.parameters)) == (len(residual), len(x))
    np.testing.assert_allclose(residual, problem.evaluate(x)[0][problem.visible].reshape(-1) / problem.row_sigma)
    for k, h in enumerate(_steps(problem)):
        dx = np.zeros(len(x))
        dx[k] = h
        numeric = -(problem.stacked(x + dx)[0] - problem.stacked(x - dx)[0]) / (2 * h)
        assert np.abs(jac[:, k] - numeric).max() < TOLERANCE * np.abs(numeric).max(), problem.parameters.names[k]
