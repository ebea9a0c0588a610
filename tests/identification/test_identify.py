"""Identification on simulated data: the paper's experiment, identifiability, solvers, errors."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from mdhcal import IdentificationError, MdhRobot, MdhTable
from mdhcal.identification.identifiability import UnidentifiableDirection
from mdhcal.identification.parameters import ParameterSet, apply_errors
from mdhcal.identification.result import identify, pose_errors
from mdhcal.identification.solvers import build_identification_problem, solve
from mdhcal.simulation import PAPER_TABLE5_MM_DEG, simulate_experiment
from mdhcal.units import DEG, MM


def _validation_rmse(result, nominal: MdhRobot, validation) -> float:
    robot = result.corrected_robot(nominal)
    errors = validation.points[:, 0] - robot.measured_points(validation.q)
    return float(np.sqrt(np.mean(np.sum(errors**2, axis=1))))


def _experiment(table: MdhTable, offset_mm, seed: int = 0):
    experiment = simulate_experiment(table, target_offset=np.asarray(offset_mm) * 1e-3, seed=seed)
    nominal = MdhRobot.from_table(table).with_target_offset(np.asarray(offset_mm) * 1e-3)
    return experiment, nominal


@pytest.fixture(scope="module")
def paper_run(table: MdhTable):
    experiment, nominal = _experiment(table, (60.0, 40.0, 100.0))
    result = identify(build_identification_problem(nominal, experiment.identification))
    return experiment, nominal, result


def test_paper_experiment_validates_near_the_noise_floor(paper_run) -> None:
    experiment, nominal, result = paper_run
    before = nominal.measured_points(experiment.validation.q) - experiment.validation.points[:, 0]
    rmse_before = np.sqrt(np.mean(np.sum(before**2, axis=1)))
    assert rmse_before > 1e-3  # several mm before
    assert _validation_rmse(result, nominal, experiment.validation) < 0.022e-3
    assert result.after.total.rmse < 0.022e-3 < result.before.total.rmse
    assert result.converged and result.method == "damped"


def test_identifiable_parameters_are_recovered_within_four_sigma(paper_run) -> None:
    experiment, _, result = paper_run
    truth = result.parameters.from_dict(PAPER_TABLE5_MM_DEG, display_units=True)
    checked = 0
    for name in result.individually_identifiable:
        i = result.parameters.index(name)
        assert result.std[i] > 0
        assert abs(result.values[i] - truth[i]) < 4 * result.std[i], name
        checked += 1
    assert checked >= 15
    # a data set with the sphere off the flange axis still cannot separate d2 and d3
    (d2_d3,) = [d for d in result.unidentifiable if set(d.names) == {"dd2", "dd3"}]
    np.testing.assert_allclose(d2_d3.coefficients, [1.0, -1.0], atol=1e-9)  # parallel axes 2 and 3: only d2 + d3


def test_reported_null_directions_really_leave_the_points_unchanged(paper_run, table: MdhTable) -> None:
    """Independent check with the plain numpy MD-H product: move along each null direction."""
    experiment, nominal, result = paper_run
    problem = build_identification_problem(nominal, experiment.identification)
    solution = solve(problem)
    analysis = solution.identifiability
    _, jac = problem.stacked(np.zeros(len(problem.parameters)))
    scale = np.linalg.norm(jac, axis=0)
    params = problem.parameters
    offset = nominal.target_offset
    q = experiment.identification.q[:10]

    def points(x: np.ndarray) -> np.ndarray:
        corrected = apply_errors(table, params, x)
        return np.array([corrected.flange_transform(qk) @ np.append(offset, 1.0) for qk in q])[:, :3]

    for direction in analysis.null_space.T:
        physical = direction / np.where(scale > 0, scale, 1.0)
        physical *= 1e-4 / np.abs(physical).max()  # 0.1 mm or 0.1 mrad
        assert np.abs(points(physical) - points(np.zeros(len(params)))).max() < 1e-9
    # and a base direction does move them
    assert np.abs(points(params.from_dict({"da2": 1e-4})) - points(np.zeros(len(params)))).max() > 5e-5


def test_sphere_on_the_flange_axis_names_the_blind_directions(table: MdhTable) -> None:
    experiment, nominal = _experiment(table, (0.0, 0.0, 0.0), seed=1)
    result = identify(build_identification_problem(nominal, experiment.identification))
    assert result.rank < len(result.parameters)
    (blind,) = [d for d in result.unidentifiable if d.held == "dtheta6"]
    assert blind.names == ("dtheta6",) and str(blind) == "dtheta6 (no effect on the measured points)"
    assert "dtheta6" in result.held and "da6" in result.identified  # the tool-point error stays in
    assert _validation_rmse(result, nominal, experiment.validation) < 0.022e-3
    assert result.unidentifiable


def _null_space_residual(problem, direction) -> float:
    """|J_s v_s| / |v_s| with the problem's Jacobian, columns scaled to unit norm (0 for a null direction)."""
    _, jac = problem.stacked(np.zeros(len(problem.parameters)))
    scale = np.linalg.norm(jac, axis=0)
    scale = np.where(scale > 1e-12 * scale.max(), scale, 1.0)
    scaled = direction.vector(problem.parameters.names) * scale
    return float(np.linalg.norm((jac / scale) @ scaled) / np.linalg.norm(scaled))


@pytest.mark.parametrize("offset_mm", [(0.0, 0.0, 100.0), (60.0, 40.0, 100.0)])
def test_unidentifiable_directions_are_null_directions_of_the_jacobian(table: MdhTable, offset_mm) -> None:
    experiment, nominal = _experiment(table, offset_mm, seed=1)
    problem = build_identification_problem(nominal, experiment.identification)
    result = identify(problem)
    assert len(result.unidentifiable) == len(result.held) == len(result.parameters) - result.rank
    assert [d.held for d in result.unidentifiable] == list(result.held)
    for direction in result.unidentifiable:
        assert direction.coefficients[0] == 1.0 and not direction.coefficients.flags.writeable
        assert _null_space_residual(problem, direction) < 1e-7, str(direction)
    (theta6,) = [d for d in result.unidentifiable if d.held == "dtheta6"]
    x, y, z = offset_mm
    if x == y == 0.0:  # a sphere on the flange axis does not move when joint 6 turns
        assert theta6.names == ("dtheta6",)
        assert str(theta6) == "dtheta6 (no effect on the measured points)"
    else:  # off the axis, a turn of the flange is a shift of link 6 plus a tilt
        assert theta6.names == ("dtheta6", "da6", "dalpha6", "dd6")
        expected_mm_deg = [1.0, y * DEG, x / z, -x * y / z * DEG]  # mm or deg per deg of dtheta6
        np.testing.assert_allclose(theta6.display_coefficients(), expected_mm_deg, rtol=1e-6)
        np.testing.assert_allclose(theta6.coefficients, [1.0, y * MM, x / z, -x * y / z * MM], rtol=1e-6)
        assert str(theta6) == "dtheta6 + 0.698 da6 + 0.6 dalpha6 - 0.419 dd6"
    # a direction that moves the points fails the check
    moving = replace(theta6, names=("da2",), coefficients=np.ones(1), to_display=np.ones(1))
    assert _null_space_residual(problem, moving) > 0.1


def test_direction_text_keeps_the_terms_above_the_threshold() -> None:
    direction = UnidentifiableDirection(
        names=("dtheta5", "da5", "dd5"),
        coefficients=[1.0, 5.5 * MM / DEG, -0.01 * MM / DEG],
        to_display=[1 / DEG, 1 / MM, 1 / MM],
    )
    assert direction.held == "dtheta5"
    assert direction.terms() == (("dtheta5", 1.0), ("da5", pytest.approx(5.5)))
    assert str(direction) == "dtheta5 + 5.5 da5"
    assert direction.format(threshold=0.001) == "dtheta5 + 5.5 da5 - 0.01 dd5"
    np.testing.assert_allclose(
        direction.vector(["dd5", "x", "dtheta5", "da5"]), [-0.01 * MM / DEG, 0, 1, 5.5 * MM / DEG]
    )
    with pytest.raises(ValueError, match="one coefficient and one display factor per name"):
        UnidentifiableDirection(names=("da5",), coefficients=[1.0, 2.0], to_display=[1.0])


def test_every_method_runs_and_records_its_history(paper_run) -> None:
    experiment, nominal, damped = paper_run
    problem = build_identification_problem(nominal, experiment.identification)
    ls = identify(problem, method="ls")
    gd = identify(problem, method="gd", max_iterations=200)
    assert _validation_rmse(ls, nominal, experiment.validation) < 0.022e-3
    assert gd.after.total.rmse < 0.2 * gd.before.total.rmse  # slow but going down
    residuals = [h.residual_rms for h in gd.history]
    assert all(b <= a * (1 + 1e-12) for a, b in zip(residuals, residuals[1:]))  # monotone
    assert [h.damping for h in damped.history][0] > damped.history[-1].damping  # lambda shrinks on success
    assert damped.iterations < 20 and gd.iterations == 200 and not gd.converged


def test_damped_beats_direct_least_squares_on_clustered_poses(table: MdhTable) -> None:
    offset = np.array([0.06, 0.04, 0.1])
    nominal = MdhRobot.from_table(table).with_target_offset(offset)
    params = ParameterSet.kinematic(table)
    true = nominal.with_table(apply_errors(table, params, params.from_dict(PAPER_TABLE5_MM_DEG, display_units=True)))
    wins = []
    for seed in range(3):
        rng = np.random.default_rng(seed)
        q_cluster = np.radians([20, 10, -20, 30, 40, 10]) + rng.uniform(-1, 1, (12, 6)) * np.radians(8)
        data = SimpleNamespace(
            q=q_cluster,
            points=true.measured_points(q_cluster) + rng.normal(0, 1e-5, (12, 3)),
            pose_ids=[str(i) for i in range(12)],
        )
        experiment = simulate_experiment(table, target_offset=offset, seed=100 + seed)
        problem = build_identification_problem(nominal, data)
        errors = [
            _validation_rmse(identify(problem, method=m), nominal, experiment.validation) for m in ("damped", "ls")
        ]
        wins.append(errors[0] < errors[1])
    assert all(wins)


def test_degenerate_problems_raise(table: MdhTable, paper_run) -> None:
    experiment, nominal, _ = paper_run
    few = experiment.identification.subset(np.arange(5))  # 15 equations, 25 parameters
    with pytest.raises(IdentificationError, match="fewer equations than parameters"):
        solve(build_identification_problem(nominal, few))
    bad = SimpleNamespace(
        q=np.full((50, 6), np.nan), points=experiment.identification.points, pose_ids=experiment.identification.pose_ids
    )
    with pytest.raises(IdentificationError, match="not finite"):
        solve(build_identification_problem(nominal, bad))
    with pytest.raises(IdentificationError, match="unknown method"):
        solve(build_identification_problem(nominal, experiment.identification), method="newton")


def test_pose_errors_skip_missing_spheres() -> None:
    residuals = np.array([[[1.0, 2.0, 2.0], [np.nan] * 3]])
    np.testing.assert_array_equal(pose_errors(residuals), [[1.0, 2.0, 2.0]])
