"""Online update with the old calibration as prior, and measurement fusion by weighted least squares."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from mdhcal import MdhRobot, MdhTable
from mdhcal.calibration.calibration import Calibration
from mdhcal.calibration.files import load_calibration, save_calibration
from mdhcal.calibration.update import update_calibration
from mdhcal.identification.parameters import apply_errors
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify
from mdhcal.simulation import sample_poses, simulate_measurements, true_table

from ..helpers import assert_same_to_the_bit

OFFSET = np.array([[0.06, 0.04, 0.1]])


def _rmse(residuals: np.ndarray) -> float:
    flat = residuals.reshape(-1, 3)
    return float(np.sqrt(np.mean(np.sum(flat**2, axis=1))))


def _calibrate(nominal: MdhRobot, data) -> Calibration:
    return Calibration.from_result(identify(build_identification_problem(nominal, data, target_offsets=OFFSET)))


@pytest.mark.parametrize("seed", [0, 3])
def test_ten_poses_update_a_drifted_robot(table: MdhTable, seed: int, tmp_path) -> None:
    rng = np.random.default_rng(seed)
    nominal = MdhRobot.from_table(table, OFFSET[0])
    true_tab, params, values = true_table(table, "table5")
    true = MdhRobot.from_table(true_tab, OFFSET[0])
    old_path = save_calibration(
        _calibrate(nominal, simulate_measurements(true, sample_poses(table, 50, rng), rng, target_offsets=OFFSET)),
        tmp_path / "old.yaml",
    )
    old = load_calibration(old_path)
    drifted_values = values.copy()
    drifted_values[params.index("dtheta2")] += np.radians(0.01)
    drifted_values[params.index("da2")] += 0.05e-3
    drifted = MdhRobot.from_table(apply_errors(table, params, drifted_values), OFFSET[0])

    def measure(n: int):
        return simulate_measurements(drifted, sample_poses(table, n, rng), rng, target_offsets=OFFSET)

    few, many, check = measure(10), measure(50), measure(50)
    _, updated = update_calibration(old, few, parent_path=old_path)
    full = _rmse(_calibrate(nominal, many).residuals(check))
    alone = _rmse(_calibrate(nominal, few).residuals(check))
    after = _rmse(updated.residuals(check))
    assert _rmse(old.residuals(check)) > 0.2e-3  # the drift is visible
    assert after < 1.2 * full
    assert after < 0.8 * alone
    # the change lands on the parameters that drifted
    change = (updated.values - old.values) * params.display_factors()
    assert change[params.index("dtheta2")] == pytest.approx(0.01, abs=0.002)
    assert change[params.index("da2")] == pytest.approx(0.05, abs=0.01)
    parent = updated.provenance.parent
    assert parent.created == old.provenance.created and len(parent.sha256) == 64 and parent.file == str(old_path)
    reread = load_calibration(save_calibration(updated, tmp_path / "new.yaml"))
    assert reread.provenance == updated.provenance
    assert_same_to_the_bit(reread, updated)  # the update's calibration holds its file's numbers


def test_weighted_fusion_of_two_instruments(table: MdhTable) -> None:
    nominal = MdhRobot.from_table(table, OFFSET[0])
    true = MdhRobot.from_table(true_table(table, "table5")[0], OFFSET[0])
    scores = []
    for seed in range(6):
        rng = np.random.default_rng(100 + seed)
        tracker = simulate_measurements(true, sample_poses(table, 30, rng), rng, noise_mm=0.01, target_offsets=OFFSET)
        arm = simulate_measurements(true, sample_poses(table, 30, rng), rng, noise_mm=0.05, target_offsets=OFFSET)
        check = simulate_measurements(true, sample_poses(table, 50, rng), rng, noise_mm=0.0, target_offsets=OFFSET)
        both = replace(
            tracker,
            q=np.vstack([tracker.q, arm.q]),
            points=np.vstack([tracker.points, arm.points]),
            pose_ids=tracker.pose_ids + tuple(f"A{i}" for i in range(30)),
            sets=tracker.sets + arm.sets,
            payload_kg=np.zeros(60),
            sigma=np.r_[tracker.sigma, arm.sigma],
        )
        unweighted = replace(both, sigma=None)
        weighted_result = identify(build_identification_problem(nominal, both, target_offsets=OFFSET))
        errors = [
            _rmse(Calibration.from_result(weighted_result).residuals(check)),
            _rmse(_calibrate(nominal, unweighted).residuals(check)),
            _rmse(_calibrate(nominal, tracker).residuals(check)),
        ]
        scores.append(errors)
        # the covariance is reported in mm and deg, and honest: variance factor near 1
        assert 0.5 < weighted_result.variance_factor < 2.0
    weighted, plain, precise_only = np.mean(scores, axis=0)
    assert weighted < plain and weighted < precise_only


def test_update_a_base_frame_calibration_with_data_from_a_new_tracker_placement(table: MdhTable) -> None:
    from mdhcal.simulation import in_tracker_frame, tracker_transform

    rng = np.random.default_rng(9)
    nominal = MdhRobot.from_table(table, OFFSET[0])
    true = MdhRobot.from_table(true_table(table, "table5")[0], OFFSET[0])
    old = _calibrate(nominal, simulate_measurements(true, sample_poses(table, 50, rng), rng, target_offsets=OFFSET))
    placement = tracker_transform(distance_m=3.5, yaw_deg=-40.0, tilt_deg=1.0)
    new = in_tracker_frame(
        simulate_measurements(true, sample_poses(table, 15, rng), rng, target_offsets=OFFSET), placement
    )
    check = in_tracker_frame(
        simulate_measurements(true, sample_poses(table, 50, rng), rng, target_offsets=OFFSET), placement
    )
    result, updated = update_calibration(old, new)
    assert result.transform_tracker_to_base is not None and "base_rx" in result.identified
    assert _rmse(updated.residuals(check)) < 0.03e-3


def test_sigma_per_sphere_weights_each_sphere(table: MdhTable) -> None:
    """Two spheres seen by instruments of different noise: one sigma column per sphere."""
    spheres = np.array([[0.06, 0.04, 0.1], [-0.08, 0.07, 0.05]])
    nominal = MdhRobot.from_table(table, spheres[0])
    true = MdhRobot.from_table(true_table(table, "table5")[0], spheres[0])
    scores = []
    for seed in range(4):
        rng = np.random.default_rng(200 + seed)
        q = sample_poses(table, 30, rng)
        exact = simulate_measurements(true, q, rng, noise_mm=0.0, target_offsets=spheres)
        noise = np.stack([rng.normal(0, 1e-5, (30, 3)), rng.normal(0, 1e-4, (30, 3))], axis=1)
        sigma = np.tile([1e-5, 1e-4], (30, 1))
        data = replace(exact, points=exact.points + noise, sigma=sigma)
        check = simulate_measurements(true, sample_poses(table, 50, rng), rng, noise_mm=0.0, target_offsets=spheres)
        weighted = identify(build_identification_problem(nominal, data, target_offsets=spheres))
        plain = identify(build_identification_problem(nominal, replace(data, sigma=None), target_offsets=spheres))
        assert 0.5 < weighted.variance_factor < 2.0
        scores.append([_rmse(Calibration.from_result(r).residuals(check)) for r in (weighted, plain)])
    weighted_rmse, plain_rmse = np.mean(scores, axis=0)
    assert weighted_rmse < 0.8 * plain_rmse


def test_a_chain_of_updates_keeps_the_prior_of_what_its_poses_cannot_see(table: MdhTable, tmp_path) -> None:
    """Three poses see 9 numbers: the parameters they cannot see keep their value, std and covariance block."""
    rng = np.random.default_rng(5)
    nominal = MdhRobot.from_table(table, OFFSET[0])
    true = MdhRobot.from_table(true_table(table, "table5")[0], OFFSET[0])
    first = _calibrate(nominal, simulate_measurements(true, sample_poses(table, 50, rng), rng, target_offsets=OFFSET))
    old = load_calibration(save_calibration(first, tmp_path / "old.yaml"))
    few = simulate_measurements(true, sample_poses(table, 3, rng), rng, target_offsets=OFFSET)
    result, once = update_calibration(old, few)
    twice = update_calibration(load_calibration(save_calibration(once, tmp_path / "once.yaml")), few)[1]
    unseen = [n for n in result.held if n in old.covariance.names]
    assert len(unseen) >= 10  # the update held them: its poses cannot see them
    before = {n: k for k, n in enumerate(old.covariance.names)}
    for updated in (once, twice):
        names = updated.covariance.names
        assert set(old.covariance.names) <= set(names)  # nothing leaves the covariance
        k_old, k_new = [before[n] for n in unseen], [names.index(n) for n in unseen]
        np.testing.assert_allclose(
            updated.covariance.matrix[np.ix_(k_new, k_new)], old.covariance.matrix[np.ix_(k_old, k_old)], rtol=1e-12
        )
        seen = [k for k, n in enumerate(names) if n not in unseen]
        assert not updated.covariance.matrix[np.ix_(k_new, seen)].any()  # no correlation with the update's own
        rows = [old.parameters.index(n) for n in unseen]
        np.testing.assert_allclose(updated.std[rows], np.sqrt(np.diag(old.covariance.matrix)[k_old]), rtol=1e-12)
        np.testing.assert_allclose(updated.values[rows], old.values[rows], rtol=0, atol=1e-15)
        assert all(updated.status[k] == "identified" for k in rows)
        assert_same_to_the_bit(load_calibration(save_calibration(updated, tmp_path / "again.yaml")), updated)
