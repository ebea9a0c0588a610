"""The virtual robot and tracker: true tables, pose sampling, noise, the simulated experiment."""

from __future__ import annotations

import numpy as np
import pytest

from mdhcal import InputError, MdhRobot, MdhTable
from mdhcal.identification.metrics import compute_metrics
from mdhcal.identification.parameters import Parameter, ParameterSet
from mdhcal.simulation import pose_constraints, sample_poses, simulate_experiment, simulate_measurements, true_table

DEG, MM = np.pi / 180.0, 1e-3

# The paper's Table 5, retyped row by row: link -> (dtheta deg, dd mm, da mm, dalpha deg).
TABLE5_ROWS = {
    1: (0.000, 0.626, 2.235, 0.000),
    2: (0.000, 0.208, -1.838, 0.012),
    3: (-0.102, 0.162, -1.396, 0.021),
    4: (-0.021, 0.246, 0.208, -0.086),
    5: (-0.018, 0.028, 0.032, -0.075),
    6: (0.023, 0.203, -0.027, 0.032),
}


def _numpy_points(table: MdhTable, q: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Sphere centres from the plain numpy MD-H product, shape (M, S, 3)."""
    homogeneous = np.hstack([offsets, np.ones((len(offsets), 1))])  # (S, 4)
    return np.array([(table.flange_transform(qk) @ homogeneous.T).T[:, :3] for qk in q])


def _wrist_centre(table: MdhTable, qk: np.ndarray) -> np.ndarray:
    """Origin of frame 4 from the numpy product of the first four links [m]."""
    transform = np.eye(4)
    for link, qi in zip(table.links[:4], qk[:4], strict=True):
        transform = transform @ link.transform(qi)
    return transform[:3, 3]


@pytest.fixture(scope="module")
def table5_truth(table: MdhTable) -> tuple[MdhTable, ParameterSet, np.ndarray]:
    return true_table(table, "table5")


# --- true tables -------------------------------------------------------------


def test_table5_is_applied_link_by_link(table: MdhTable, table5_truth) -> None:
    true, parameters, values = table5_truth
    assert len(parameters) == 25 and parameters.names[-1] == "dbeta2"
    assert true.links[0].a == pytest.approx(0.350 + 2.235e-3, abs=1e-15)
    assert true.links[0].d == pytest.approx(0.675 + 0.626e-3, abs=1e-15)
    assert true.links[2].theta_offset == pytest.approx(-0.102 * DEG, abs=1e-15)
    for link, (dtheta, dd, da, dalpha) in TABLE5_ROWS.items():
        one, two = true.links[link - 1], table.links[link - 1]
        assert one.theta_offset - two.theta_offset == pytest.approx(dtheta * DEG, abs=1e-15)
        assert one.d - two.d == pytest.approx(dd * MM, abs=1e-15)
        assert one.a - two.a == pytest.approx(da * MM, abs=1e-15)
        assert one.alpha - two.alpha == pytest.approx(dalpha * DEG, abs=1e-15)
    assert true.beta_links == (2,) and true.links[1].beta == 0.0
    assert values[parameters.index("da2")] == pytest.approx(-1.838e-3, rel=1e-15)
    with pytest.raises(ValueError, match="read-only"):
        values[0] = 1.0


def test_mapping_errors_in_mm_and_deg(table: MdhTable) -> None:
    true, parameters, values = true_table(table, {"da2": 1.0, "dtheta3": 0.5, "dbeta2": -0.01})
    assert true.links[1].a == pytest.approx(1.151, abs=1e-15)
    assert true.links[2].theta_offset == pytest.approx(0.5 * DEG, abs=1e-15)
    assert true.links[1].beta == pytest.approx(-0.01 * DEG, abs=1e-15)
    assert np.count_nonzero(values) == 3
    assert true.links[3] == table.links[3]
    with pytest.raises(InputError, match="unknown parameter 'dx9'"):
        true_table(table, {"dx9": 1.0})


def test_random_errors_are_seeded_and_have_the_given_sizes(table: MdhTable) -> None:
    parameters = ParameterSet.kinematic(table)
    lengths = np.array([p.unit == "m" for p in parameters])
    draws = np.array(
        [true_table(table, "random", rng=np.random.default_rng(k), scale_mm=0.3, scale_deg=0.02)[2] for k in range(200)]
    )
    assert np.std(draws[:, lengths]) == pytest.approx(0.3 * MM, rel=0.05)  # 2400 samples: 1.4 % std error
    assert np.std(draws[:, ~lengths]) == pytest.approx(0.02 * DEG, rel=0.05)
    again = true_table(table, "random", rng=np.random.default_rng(3), scale_mm=0.3, scale_deg=0.02)[2]
    np.testing.assert_array_equal(again, draws[3])
    assert not np.allclose(draws[3], draws[4])


def test_true_table_rejects_bad_requests(table: MdhTable) -> None:
    with pytest.raises(ValueError, match="errors='random' needs rng"):
        true_table(table, "random")
    with pytest.raises(ValueError, match="must be 'table5', 'random' or a mapping"):
        true_table(table, "table6")
    base = ParameterSet((Parameter("base_tx", "base", "tx", 0, "m"),))
    with pytest.raises(ValueError, match=r"kinematic errors only; got \['base_tx'\]"):
        true_table(table, "random", rng=np.random.default_rng(0), parameters=ParameterSet.kinematic(table) + base)


# --- pose sampling -------------------------------------------------------------


def test_sampled_poses_respect_limits_and_constraints(table: MdhTable, robot: MdhRobot) -> None:
    q = sample_poses(table, 150, np.random.default_rng(5), robot=robot)
    assert q.shape == (150, 6)
    assert np.all(q >= table.lower_limits) and np.all(q <= table.upper_limits)
    assert np.all(np.abs(q[:, [3, 5]]) <= np.pi)
    assert np.all(np.abs(q[:, 4]) >= 5.0 * DEG)
    heights = np.array([table.flange_transform(qk)[2, 3] for qk in q])
    assert heights.min() >= 0.3
    radii = np.array([np.hypot(*_wrist_centre(table, qk)[:2]) for qk in q])  # joint 1 turns about the base z axis
    assert radii.min() >= 0.4
    # well spread: every joint's range is covered from end to end, in ten equal bins
    lower, upper = table.lower_limits, table.upper_limits
    lower[[3, 5]], upper[[3, 5]] = -np.pi, np.pi
    bins = np.floor((q - lower) / (upper - lower) * 10).astype(int)
    for j in (0, 1, 3, 5):  # joints the constraints barely cut
        assert set(bins[:, j]) == set(range(10)), j


def test_sampling_is_reproducible_and_exact_in_count(table: MdhTable, robot: MdhRobot) -> None:
    one = sample_poses(table, 40, np.random.default_rng(11), robot=robot)
    two = sample_poses(table, 40, np.random.default_rng(11), robot=robot)
    other = sample_poses(table, 40, np.random.default_rng(12), robot=robot)
    np.testing.assert_array_equal(one, two)
    assert not np.allclose(one, other)
    for n in (0, 1, 7, 123):
        assert sample_poses(table, n, np.random.default_rng(n), robot=robot).shape == (n, 6)
    full = sample_poses(table, 200, np.random.default_rng(2), robot=robot, wrist_range_deg=None)
    assert np.abs(full[:, [3, 5]]).max() > np.pi  # the full +-350 deg range is used when asked
    with pytest.raises(ValueError, match=r"only 0 of 5 poses pass the constraints after 1500 candidates"):
        sample_poses(table, 5, np.random.default_rng(0), robot=robot, min_flange_height_m=10.0)


def test_wrist_constraint_is_the_q5_angle_on_the_shipped_arm(robot: MdhRobot, rng: np.random.Generator) -> None:
    q = np.tile(rng.uniform(-1.0, 1.0, size=6), (4, 1))
    q[:, 4] = np.array([4.9, 5.1, -5.1, -4.9]) * DEG
    np.testing.assert_array_equal(pose_constraints(robot, q)["wrist"], [False, True, True, False])
    q[:, 4] = np.array([29.9, 30.1, -30.1, -29.9]) * DEG
    np.testing.assert_array_equal(pose_constraints(robot, q, min_q5_deg=30.0)["wrist"], [False, True, True, False])


def test_shoulder_and_height_constraints_at_known_poses(table: MdhTable, robot: MdhRobot) -> None:
    # q = 0: wrist centre at x = 350 + 1200 (+41 up), flange at z = 1866 mm (see the table's comment)
    folded = np.zeros((1, 6))
    folded[0, 4] = 0.5
    checks = pose_constraints(robot, folded)
    assert checks["shoulder"][0] and checks["flange_height"][0]
    radius = np.hypot(*_wrist_centre(table, folded[0])[:2])
    assert pose_constraints(robot, folded, min_wrist_radius_m=radius + 1e-6)["shoulder"][0] == np.False_
    assert pose_constraints(robot, folded, min_wrist_radius_m=radius - 1e-6)["shoulder"][0] == np.True_
    height = table.flange_transform(folded[0])[2, 3]
    assert pose_constraints(robot, folded, min_flange_height_m=height + 1e-6)["flange_height"][0] == np.False_


# --- measurements ----------------------------------------------------------------


def test_noise_free_points_equal_the_numpy_mdh_product(table: MdhTable, table5_truth, rng) -> None:
    true = table5_truth[0]
    true_robot = MdhRobot.from_table(true, (0.01, -0.02, 0.15))
    q = rng.uniform(table.lower_limits, table.upper_limits, size=(25, 6))
    own = simulate_measurements(true_robot, q, rng, noise_mm=0.0)
    np.testing.assert_allclose(
        own.single_point(), _numpy_points(true, q, np.array([[0.01, -0.02, 0.15]]))[:, 0], atol=1e-12
    )
    offsets = np.array([[0.0, 0.0, 0.0], [0.1, 0.05, 0.2], [-0.08, 0.12, 0.03]])
    several = simulate_measurements(true_robot, q, rng, noise_mm=0.0, target_offsets=offsets)
    assert several.n_targets == 3 and several.sigma is None
    np.testing.assert_allclose(several.points, _numpy_points(true, q, offsets), atol=1e-12)
    np.testing.assert_array_equal(several.q, q)


def test_noise_statistics(table: MdhTable, robot: MdhRobot) -> None:
    rng = np.random.default_rng(7)
    q = rng.uniform(table.lower_limits, table.upper_limits, size=(1500, 6))
    offsets = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.1]])
    exact = simulate_measurements(robot, q, rng, noise_mm=0.0, target_offsets=offsets).points
    noisy = simulate_measurements(robot, q, rng, noise_mm=0.01, target_offsets=offsets)
    residual = (noisy.points - exact).reshape(-1, 3)  # 3000 samples per axis: std error of the std 1.3 %
    np.testing.assert_allclose(residual.std(axis=0), 1e-5, rtol=0.04)
    np.testing.assert_allclose(residual.mean(axis=0), 0.0, atol=4 * 1e-5 / np.sqrt(3000))
    rms = np.sqrt(np.mean(np.sum(residual**2, axis=1)))
    assert rms == pytest.approx(np.sqrt(3) * 1e-5, rel=0.03)  # the 0.017 mm floor of the notes, item 6
    np.testing.assert_array_equal(noisy.sigma, np.full(1500, 1e-5))


def test_ids_sets_and_payload(robot: MdhRobot, rng: np.random.Generator) -> None:
    q = np.zeros((3, 6))
    ms = simulate_measurements(
        robot, q, rng, pose_prefix="T", sets=["identification", "validation", ""], payload_kg=210
    )
    assert ms.pose_ids == ("T001", "T002", "T003")
    assert ms.sets == ("identification", "validation", "")
    np.testing.assert_array_equal(ms.payload_kg, [210.0, 210.0, 210.0])
    assert ms.frame == "base" and ms.source is None and ms.lines == ()
    many = simulate_measurements(robot, np.zeros((1200, 6)), rng, noise_mm=0.0, sets="validation")
    assert many.pose_ids[0] == "P0001" and many.pose_ids[-1] == "P1200" and set(many.sets) == {"validation"}
    with pytest.raises(ValueError, match=r"expected target_offsets of shape \(S, 3\)"):
        simulate_measurements(robot, q, rng, target_offsets=[0.0, 0.0, 0.1])
    with pytest.raises(ValueError, match="noise_mm must be >= 0"):
        simulate_measurements(robot, q, rng, noise_mm=-1.0)


# --- the experiment ----------------------------------------------------------------


def test_experiment_reproduces_and_keeps_poses_across_errors_and_noise(table: MdhTable) -> None:
    one = simulate_experiment(table, n_identification=20, n_validation=10, seed=4)
    two = simulate_experiment(table, n_identification=20, n_validation=10, seed=4)
    np.testing.assert_array_equal(one.identification.points, two.identification.points)
    np.testing.assert_array_equal(one.validation.q, two.validation.q)
    quiet = simulate_experiment(table, errors="random", n_identification=20, n_validation=10, noise_mm=0.0, seed=4)
    np.testing.assert_array_equal(quiet.identification.q, one.identification.q)
    other = simulate_experiment(table, n_identification=20, n_validation=10, seed=5)
    assert not np.allclose(other.identification.q, one.identification.q)
    assert len(one.identification) == 20 and len(one.validation) == 10
    assert one.identification.pose_ids[0] == "I001" and one.validation.pose_ids[-1] == "V010"
    assert set(one.identification.sets) == {"identification"} and set(one.validation.sets) == {"validation"}
    assert not np.any(np.isin(one.validation.q[:, 0], one.identification.q[:, 0]))  # separate pose samples


def test_experiment_data_come_from_the_true_robot(table: MdhTable) -> None:
    offset = (0.05, 0.0, 0.12)
    experiment = simulate_experiment(table, n_identification=30, n_validation=5, noise_mm=0.0, target_offset=offset)
    np.testing.assert_allclose(experiment.true_values[experiment.parameters.index("da1")], 2.235e-3, rtol=1e-15)
    points = _numpy_points(experiment.true, experiment.identification.q, np.array([offset]))[:, 0]
    np.testing.assert_allclose(experiment.identification.single_point(), points, atol=1e-12)
    np.testing.assert_allclose(experiment.true_robot().target_offset, offset)
    assert experiment.nominal_robot().table == table


def test_table5_before_errors_are_a_few_mm_not_the_papers(table: MdhTable) -> None:
    """Notes, item 3: Table 5 alone gives about 2-3 mm mean, not Table 6's 5.78 mm."""
    experiment = simulate_experiment(table, n_identification=100, n_validation=100, seed=1)
    data = experiment.validation
    nominal = _numpy_points(table, data.q, np.zeros((1, 3)))[:, 0]
    before = compute_metrics(data.single_point() - nominal)
    assert 1.0e-3 < before.total.mean < 5.0e-3
    assert before.total.max < 19.257e-3 / 2
    assert before.total.mean < 5.778e-3 * 0.75
