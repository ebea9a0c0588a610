"""Pose planning: the candidate pool's constraints, the criteria, the exchange, and the pay-off."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from mdhcal import MdhRobot, MdhTable
from mdhcal.analysis.candidates import candidate_pool, collision_constraints, segment_distances, tracker_constraints
from mdhcal.analysis.information import pool_information
from mdhcal.analysis.planning import plan_poses
from mdhcal.identification.jacobian import identification_jacobian
from mdhcal.identification.parameters import ParameterSet
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify, residuals_in_base
from mdhcal.simulation import pose_constraints, sample_poses, simulate_measurements, true_table

DEG = np.pi / 180.0
OFFSET = np.array([0.060, 0.040, 0.100])  # [m] target sphere in the flange frame
TRACKER = np.array([3.0, -2.0, 1.0])  # [m] tracker head in the base frame


@pytest.fixture(scope="module")
def nominal(table: MdhTable) -> MdhRobot:
    return MdhRobot.from_table(table, OFFSET)


@pytest.fixture(scope="module")
def pool(table: MdhTable, nominal: MdhRobot) -> np.ndarray:
    return candidate_pool(table, 300, np.random.default_rng(7), target_offset=OFFSET, robot=nominal)


def _point_segment_distance(points: np.ndarray, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Distance of points (..., 3) to one segment, by clamped projection."""
    axis = end - start
    t = np.clip(np.sum((points - start) * axis, axis=-1) / max(axis @ axis, 1e-300), 0.0, 1.0)
    return np.linalg.norm(points - (start + t[..., None] * axis), axis=-1)


def _link_axes(robot: MdhRobot, q: np.ndarray) -> np.ndarray:
    """Joint-frame origins then the flange origin, from Pinocchio, shape (M, N+1, 3)."""
    origins = robot.joint_placements(q)[:, :, :3, 3]
    return np.concatenate([origins, robot.flange_poses(q)[:, None, :3, 3]], axis=1)


def _beam_clearance(robot: MdhRobot, q: np.ndarray, tracker: np.ndarray) -> np.ndarray:
    """Least (beam distance - radius) over links 1..N-1, sampling each link axis, shape (M,)."""
    axes = _link_axes(robot, q)
    sphere = robot.measured_points(q)
    samples = np.linspace(0.0, 1.0, 801)[:, None]
    out = np.full(len(q), np.inf)
    for k in range(len(q)):
        for i, link in enumerate(robot.table.links[:-1]):
            points = axes[k, i] + samples * (axes[k, i + 1] - axes[k, i])
            gap = _point_segment_distance(points, tracker, sphere[k]).min() - link.radius
            out[k] = min(out[k], gap)
    return out


# --- geometry ----------------------------------------------------------------


def test_segment_distances_match_a_dense_grid(rng: np.random.Generator) -> None:
    starts_a, starts_b = rng.normal(size=(40, 3)), rng.normal(size=(40, 3))
    ends_a, ends_b = starts_a + rng.normal(size=(40, 3)), starts_b + rng.normal(size=(40, 3))
    ends_a[0] = starts_a[0]  # a point
    ends_b[1], ends_a[2] = starts_b[1], starts_a[2]  # a point, and two points
    ends_b[2] = starts_b[2]
    ends_b[3] = starts_b[3] + 0.7 * (ends_a[3] - starts_a[3])  # parallel
    exact = segment_distances(starts_a, ends_a, starts_b, ends_b)
    grid = np.linspace(0.0, 1.0, 401)
    for k in range(40):
        on_a = starts_a[k] + grid[:, None] * (ends_a[k] - starts_a[k])
        on_b = starts_b[k] + grid[:, None] * (ends_b[k] - starts_b[k])
        brute = np.linalg.norm(on_a[:, None] - on_b[None], axis=-1).min()
        spacing = (np.linalg.norm(ends_a[k] - starts_a[k]) + np.linalg.norm(ends_b[k] - starts_b[k])) / 400
        assert brute - spacing <= exact[k] <= brute + 1e-12


def test_self_collision_agrees_with_sampled_capsules(table: MdhTable, nominal: MdhRobot) -> None:
    q = sample_poses(table, 150, np.random.default_rng(3), robot=nominal)
    free = collision_constraints(nominal, q)["self_collision"]
    assert 0 < free.sum() < len(q)  # both outcomes occur
    axes = _link_axes(nominal, q)
    samples = np.linspace(0.0, 1.0, 301)[:, None]
    radii = [link.radius for link in table.links]
    pairs = [(0, 2), (0, 3), (0, 4), (0, 5), (1, 4), (1, 5), (2, 4), (2, 5)]  # 0-based, as the table implies
    for k in np.flatnonzero(~free)[:10].tolist() + np.flatnonzero(free)[:10].tolist():
        gap = min(
            _point_segment_distance(
                axes[k, i] + samples * (axes[k, i + 1] - axes[k, i]), axes[k, j], axes[k, j + 1]
            ).min()
            - radii[i]
            - radii[j]
            for i, j in pairs
        )  # sampled: at most 2.1 mm (half the 1.2 m / 300 spacing) above the exact gap
        assert gap > 0.0 if free[k] else gap < 2.1e-3


# --- candidate pool ----------------------------------------------------------


def test_pool_respects_limits_and_constraints(table: MdhTable, nominal: MdhRobot, pool: np.ndarray) -> None:
    assert pool.shape == (300, 6)
    assert np.all(pool >= table.lower_limits) and np.all(pool <= table.upper_limits)
    for name, ok in (pose_constraints(nominal, pool) | collision_constraints(nominal, pool)).items():
        assert ok.all(), name
    flange = nominal.flange_poses(pool)
    assert flange[:, 2, 3].min() >= 0.3
    assert np.all(_link_axes(nominal, pool)[:, 2:, 2] >= 0.0)  # no joint frame below the floor


def test_pool_with_tracker_faces_it_and_sees_it(table: MdhTable, nominal: MdhRobot) -> None:
    q = candidate_pool(table, 120, np.random.default_rng(11), tracker_position=TRACKER, target_offset=OFFSET)
    flange = nominal.flange_poses(q)
    sphere = flange[:, :3, 3] + flange[:, :3, :3] @ OFFSET
    to_tracker = TRACKER - sphere
    cos = np.sum(flange[:, :3, 2] * to_tracker, axis=1) / np.linalg.norm(to_tracker, axis=1)
    angles = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    assert angles.max() <= 30.0 + 1e-9
    assert angles.min() < 20.0  # the cone is used, not only its rim
    assert _beam_clearance(nominal, q, TRACKER).min() > 0.0
    tighter = candidate_pool(
        table, 40, np.random.default_rng(11), tracker_position=TRACKER, acceptance_deg=10.0, target_offset=OFFSET
    )
    assert tracker_constraints(nominal, tighter, TRACKER, acceptance_deg=10.0)["facing"].all()


def test_line_of_sight_is_blocked_by_the_upper_arm(nominal: MdhRobot, pool: np.ndarray) -> None:
    q = pool[:1]
    sphere = nominal.measured_points(q)[0]
    axes = _link_axes(nominal, q)[0]
    upper_arm = 0.5 * (axes[1] + axes[2])  # middle of link 2
    blocked = sphere + 3.0 * (upper_arm - sphere)  # behind the upper arm, seen from the sphere
    clear = sphere + 2.0 * nominal.flange_poses(q)[0, :3, 2]  # straight along the tool axis
    assert _beam_clearance(nominal, q, blocked)[0] < -0.1
    assert not tracker_constraints(nominal, q, blocked)["line_of_sight"][0]
    assert tracker_constraints(nominal, q, clear)["facing"][0]
    assert tracker_constraints(nominal, q, clear)["line_of_sight"][0] == (_beam_clearance(nominal, q, clear)[0] > 0)


def test_pool_reports_an_unreachable_tracker(table: MdhTable) -> None:
    with pytest.raises(ValueError, match=r"only 0 of 10 poses pass"):
        candidate_pool(
            table, 10, np.random.default_rng(0), tracker_position=TRACKER, acceptance_deg=0.0, max_candidates=300
        )


# --- criteria and search -----------------------------------------------------


def test_d_criterion_equals_an_independent_slogdet(nominal: MdhRobot, pool: np.ndarray) -> None:
    plan = plan_poses(nominal, pool, 20)
    every = ParameterSet.kinematic(nominal.table)
    assert len(plan.parameters) + len(plan.held) == len(every) and len(plan.held) >= 1
    _, full = identification_jacobian(nominal, pool, every, [OFFSET])
    full = full.reshape(len(pool), 3, len(every))
    columns = [every.index(name) for name in plan.parameters.names]
    scale = np.sqrt(np.mean(np.sum(full[:, :, columns] ** 2, axis=1), axis=0))
    np.testing.assert_allclose(plan.scale, scale, rtol=1e-12)
    pool_rank = np.linalg.matrix_rank(
        full.reshape(-1, len(every)) / np.linalg.norm(full.reshape(-1, len(every)), axis=0)
    )
    assert pool_rank == len(plan.parameters)  # the held ones are exactly the dependent ones

    _, jac = identification_jacobian(nominal, plan.q, plan.parameters, [OFFSET])
    scaled = jac.reshape(-1, len(plan.parameters)) / scale
    sign, log_det = np.linalg.slogdet(scaled.T @ scaled)
    singular = np.linalg.svd(scaled, compute_uv=False)
    assert sign > 0
    assert plan.log_det == pytest.approx(log_det, rel=1e-10)
    assert plan.value == plan.log_det and plan.history[-1] == pytest.approx(log_det, rel=1e-10)
    assert plan.o1 == pytest.approx(np.prod(singular ** (1.0 / len(singular))) / np.sqrt(20), rel=1e-10)
    assert plan.condition_number == pytest.approx(singular[0] / singular[-1], rel=1e-10)
    np.testing.assert_array_equal(plan.q, pool[plan.indices])
    assert len(set(plan.indices.tolist())) == 20


def test_two_spheres_score_their_6_row_blocks(nominal: MdhRobot, pool: np.ndarray) -> None:
    offsets = np.array([OFFSET, [-0.050, 0.070, 0.120]])
    plan = plan_poses(nominal, pool, 12, target_offsets=offsets)
    _, jac = identification_jacobian(nominal, plan.q, plan.parameters, offsets)  # (12, 2, 3, F)
    scaled = jac.reshape(-1, len(plan.parameters)) / plan.scale
    assert plan.log_det == pytest.approx(np.linalg.slogdet(scaled.T @ scaled)[1], rel=1e-10)
    assert np.all(np.diff(plan.history) > 0.0)
    assert len(plan.held) == 1 and plan.held[0] in ("dd2", "dd3")  # a 2nd sphere separates dalpha6, not dd2/dd3


def test_exchange_never_decreases_and_ends_at_a_local_optimum(nominal: MdhRobot, pool: np.ndarray) -> None:
    small = pool[:70]
    plan = plan_poses(nominal, small, 10, rng=np.random.default_rng(1))
    history = np.array(plan.history)
    assert len(history) > 1  # the exchange improved on the greedy start here
    assert np.all(np.diff(history) > 0.0)
    info = pool_information(nominal, small)
    chosen = list(plan.indices)
    for slot, j in itertools.product(range(10), sorted(set(range(70)) - set(chosen))):
        swapped = chosen.copy()
        swapped[slot] = j
        assert info.scores(swapped)["log_det"] <= plan.log_det + 1e-8
    random_best = max(
        info.scores(np.random.default_rng(s).choice(70, 10, replace=False))["log_det"] for s in range(200)
    )
    assert plan.log_det > random_best + 1.0


def test_o1_picks_the_d_optimal_poses(nominal: MdhRobot, pool: np.ndarray) -> None:
    d_plan = plan_poses(nominal, pool, 15)
    o1_plan = plan_poses(nominal, pool, 15, criterion="o1")
    np.testing.assert_array_equal(o1_plan.indices, d_plan.indices)
    f = len(o1_plan.parameters)
    assert o1_plan.value == o1_plan.o1 == pytest.approx(np.exp(d_plan.log_det / (2 * f)) / np.sqrt(15), rel=1e-12)
    np.testing.assert_allclose(o1_plan.history, np.exp(np.array(d_plan.history) / (2 * f)) / np.sqrt(15), rtol=1e-12)


def test_progress_is_reported_to_the_end(nominal: MdhRobot, pool: np.ndarray) -> None:
    calls: list[tuple[int, int]] = []
    plan_poses(nominal, pool, 12, progress=lambda done, total: calls.append((done, total)), max_passes=5)
    done = [c[0] for c in calls]
    assert {c[1] for c in calls} == {12 * 6}
    assert len(calls) > 12 and np.all(np.diff(done) >= 0) and calls[-1] == (72, 72)


def test_plan_rejects_bad_requests(nominal: MdhRobot, pool: np.ndarray) -> None:
    with pytest.raises(ValueError, match="unknown criterion 'e'"):
        plan_poses(nominal, pool, 10, criterion="e")
    with pytest.raises(ValueError, match="from a pool of 300"):
        plan_poses(nominal, pool, 301)
    with pytest.raises(ValueError, match="fewer than the 23 identifiable"):
        plan_poses(nominal, pool, 7)


# --- pay-off -------------------------------------------------------------------


def _validation_rmse(nominal, true_robot, q, validation, rng, repeats: int) -> float:
    """Mean over noise draws of the RMSE [m] of the calibrated model on exact validation points."""
    out = []
    for _ in range(repeats):
        data = simulate_measurements(true_robot, q, rng, noise_mm=0.01, target_offsets=[OFFSET])
        result = identify(build_identification_problem(nominal, data))
        errors = residuals_in_base(result.corrected_robot(nominal), validation, result.target_offsets)
        out.append(np.sqrt(np.mean(np.sum(errors**2, axis=-1))))
    return float(np.mean(out))


def test_planned_poses_calibrate_better_than_random_ones(table: MdhTable, nominal: MdhRobot) -> None:
    """One small seed of the comparison of ``scripts/bench_planning.py`` (there: 0.82x random expected, 6 of 6).

    Pool of 400, 25 planned vs 25 random pool poses, Table 5 errors, 0.01 mm
    noise averaged over 5 draws; validation on 50 other poses measured exactly.
    Seed 7 gives 0.0092 mm planned against 0.0143 mm random; with 12 other
    noise streams the ratio stayed within 0.75-0.94, so the win does not hang
    on one noise sample.
    """
    true_robot = nominal.with_table(true_table(table, "table5")[0])
    rng = np.random.default_rng(7)
    pool = candidate_pool(table, 400, rng, target_offset=OFFSET, robot=nominal)
    plan = plan_poses(nominal, pool, 25)
    random_idx = rng.choice(len(pool), 25, replace=False)
    validation_q = sample_poses(table, 50, rng, robot=nominal)
    validation = simulate_measurements(true_robot, validation_q, rng, noise_mm=0.0, target_offsets=[OFFSET])
    planned = _validation_rmse(nominal, true_robot, plan.q, validation, rng, 5)
    random = _validation_rmse(nominal, true_robot, pool[random_idx], validation, rng, 5)
    assert planned < random
    # and the criterion the plan maximises is better than the random set's, as is its conditioning
    scores = pool_information(nominal, pool).scores(random_idx)
    assert plan.log_det > scores["log_det"] and plan.condition_number < scores["condition_number"]
