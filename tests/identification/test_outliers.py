"""Outlier flags at a stated family-wise false-alarm rate: the deletion statistic, its level, end to end."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from mdhcal import MdhRobot, load_default_table
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify
from mdhcal.identification.robust import FLAG_ALPHA, flag_outliers, outlier_level_text
from mdhcal.simulation import corrupt, sample_poses, simulate_measurements, true_table

OFFSET = np.array([0.060, 0.040, 0.100])  # [m] sphere in the flange


def _linear_draw(rng: np.random.Generator, poses: int = 60, parameters: int = 20) -> tuple[np.ndarray, np.ndarray]:
    """A linear model with unit Gaussian noise: residuals after least squares (M, 1, 3), Jacobian (M, 1, 3, F)."""
    jac = rng.normal(size=(3 * poses, parameters)) * rng.uniform(0.2, 3.0, size=(3 * poses, 1))  # uneven leverage
    noise = rng.normal(size=3 * poses)
    residual = noise - jac @ np.linalg.lstsq(jac, noise, rcond=None)[0]
    return residual.reshape(poses, 1, 3), jac.reshape(poses, 1, 3, parameters)


def test_clean_data_show_a_flag_at_the_stated_rate(rng) -> None:
    visible = np.ones((60, 1), dtype=bool)
    draws = 1000
    # 40 parameters on 180 rows: leverage 0.22 on average, uneven; the residuals are smaller than the noise
    alarms = sum(len(flag_outliers(*_linear_draw(rng, parameters=40), visible).flagged) > 0 for _ in range(draws))
    # binomial(1000, 0.01): mean 10, sd 3.1 (the old median-scale chi-square test alarmed in about 3 % of draws)
    assert 2 <= alarms <= 20, alarms


def test_statistic_is_the_leave_one_out_prediction_error(rng) -> None:
    residual, jac = _linear_draw(rng, poses=25, parameters=8)
    residual[7] += 40.0  # one gross outlier: flagged, then judged by the fit of the others
    visible = np.ones((25, 1), dtype=bool)
    test = flag_outliers(residual, jac, visible)
    assert test.flagged.tolist() == [7] and test.level == FLAG_ALPHA
    assert test.per_pose_level == pytest.approx(1 - (1 - FLAG_ALPHA) ** (1 / 25))
    e, a = residual.reshape(25, 3), jac.reshape(25, 3, 8)
    for i in (0, 7, 13):  # brute force: refit without pose i (and without the outlier), predict pose i
        keep = [k for k in range(25) if k not in (i, 7)]
        rows, target = a[keep].reshape(-1, 8), e[keep].reshape(-1)
        fit = np.linalg.lstsq(rows, target, rcond=None)[0]
        dof = len(target) - 8
        s2 = np.sum((target - rows @ fit) ** 2) / dof
        miss = e[i] - a[i] @ fit
        covariance = np.eye(3) + a[i] @ np.linalg.inv(rows.T @ rows) @ a[i].T
        assert test.statistic[i] == pytest.approx(miss @ np.linalg.solve(covariance, miss) / (3 * s2), rel=1e-9)
    assert stats.f.sf(test.statistic[0], 3, 21) > test.per_pose_level > stats.f.sf(test.statistic[7], 3, 21)


def test_unseen_spheres_and_empty_poses(rng) -> None:
    residual, jac = _linear_draw(rng, poses=40, parameters=6)
    residual = np.concatenate([residual, np.full_like(residual, np.nan)], axis=1)  # a second sphere ...
    jac = np.concatenate([jac, jac], axis=1)
    visible = np.zeros((40, 2), dtype=bool)
    visible[:, 0] = True  # ... never seen
    visible[3, 0] = False  # a pose with nothing seen is not tested
    test = flag_outliers(residual, jac, visible)
    assert np.isnan(test.statistic[3]) and 3 not in test.flagged
    assert test.per_pose_level == pytest.approx(1 - (1 - FLAG_ALPHA) ** (1 / 39))
    assert np.all(np.isfinite(np.delete(test.statistic, 3)))


def _corrupted_cell(seed: int):
    table = load_default_table()
    nominal = MdhRobot.from_table(table, OFFSET)
    true = nominal.with_table(true_table(table, "table5")[0])
    rng = np.random.default_rng(seed)
    q = sample_poses(table, 64, rng, robot=nominal)
    data = simulate_measurements(true, q, rng, noise_mm=0.01, target_offsets=[OFFSET])
    bad = np.sort(rng.choice(64, 4, replace=False))
    return nominal, corrupt(data, bad, rng, 1.5, 3.0), {data.pose_ids[i] for i in bad}


@pytest.fixture(scope="module")
def corrupted_cells() -> list:
    """The cells of seeds 0 to 19, simulated once for both losses."""
    return [_corrupted_cell(seed) for seed in range(20)]


@pytest.mark.parametrize("loss", ["linear", "huber"])
def test_exactly_the_corrupted_poses_are_flagged(loss: str, corrupted_cells: list) -> None:
    """Issue 15's acceptance: 60 clean + 4 poses off by 1.5-3 mm, 20 seeds, exact flags in at least 19."""
    exact = 0
    for nominal, data, truth in corrupted_cells:
        result = identify(build_identification_problem(nominal, data), loss=loss)
        assert truth <= {pose for pose, _ in result.outliers}  # 150 sigma and more: never missed
        exact += {pose for pose, _ in result.outliers} == truth
    assert exact >= 19


def test_the_level_is_printed_and_in_the_json(corrupted_cells: list) -> None:
    nominal, data, truth = corrupted_cells[0]
    result = identify(build_identification_problem(nominal, data))
    assert result.outlier_level == FLAG_ALPHA
    assert len(result.outliers) == 4
    assert "false-alarm rate 1 % over all 64 poses" in outlier_level_text(result.outlier_level, len(result.pose_ids))


def test_blocks_of_poses_give_the_same_test(rng, monkeypatch) -> None:
    from mdhcal.identification import robust

    residual, jac = _linear_draw(rng, poses=30, parameters=6)
    residual[4] += 30.0
    visible = np.ones((30, 1), dtype=bool)
    whole = flag_outliers(residual, jac, visible)
    monkeypatch.setattr(robust, "_BLOCK_POSES", 7)  # 5 blocks, the last one short
    blocked = flag_outliers(residual, jac, visible)
    np.testing.assert_allclose(blocked.statistic, whole.statistic, rtol=1e-10)
    assert blocked.flagged.tolist() == whole.flagged.tolist() and 4 in whole.flagged
