"""Class B: the stated sigma checked against the residuals, both ways; a far too large sigma does not bias the
fit, and the 100-sigma line holds exactly as the printed figure says."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from mdhcal import load_measurements
from mdhcal.identification.parameters import ParameterSet
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify
from mdhcal.identification.trust import RESIDUALS_ABOVE_SIGMA, SIGMA_RATIO_LIMIT
from mdhcal.model.robot import MdhRobot
from mdhcal.resources import load_default_table

from ..helpers import one_error_line, run

OFFSET = (0.06, 0.04, 0.10)


def _with_sigma(source: Path, target: Path, sigma_mm: float) -> Path:
    """``source`` with every sigma_mm cell set to ``sigma_mm``."""
    lines = source.read_text(encoding="utf-8").splitlines()
    out, column = [], None
    for line in lines:
        if line.startswith("#") or not line:
            out.append(line)
        elif column is None:
            column = line.split(",").index("sigma_mm")
            out.append(line)
        else:
            cells = line.split(",")
            cells[column] = f"{sigma_mm:.6g}"
            out.append(",".join(cells))
    target.write_text("\n".join(out) + "\n", encoding="utf-8")
    return target


@pytest.fixture(scope="module")
def split(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("sigma") / "split.csv"
    code, _, err = run("simulate", "--poses", 50, "--split", "-o", path, "-q")
    assert code == 0, err
    return path


def _validation_rmse(stdout: str) -> float:
    return json.loads(stdout)["validation"]["after"]["rmse_mm"]


def test_a_far_too_large_sigma_does_not_bias_the_fit(split, tmp_path) -> None:
    """sigma_mm 5 on 0.01 mm data: the damped fit held 0.255 mm instead of 0.019 mm (the prior outweighed the data)."""
    code, right, err = run("identify", "--data", split, "--out", tmp_path / "a", "--no-report", "--json", "-q")
    assert code == 0, err
    wrong = _with_sigma(split, tmp_path / "five.csv", 5.0)
    code, stated, err = run("identify", "--data", wrong, "--out", tmp_path / "b", "--no-report", "--json")
    assert code == 0, err
    assert _validation_rmse(stated) == pytest.approx(_validation_rmse(right), rel=0.02)
    assert "the sigma is too large" in err and "chi-square" in err, err
    result = json.loads(stated)
    assert result["noise_scale"] == pytest.approx(0.002, rel=0.1)  # 0.01 mm of noise over 5 mm stated
    assert result["sigma_ratio"] == pytest.approx(0.002, rel=0.1)


def test_the_right_sigma_is_kept(split, tmp_path) -> None:
    code, stdout, err = run("identify", "--data", split, "--out", tmp_path / "a", "--no-report", "--json", "-q")
    assert code == 0, err
    result = json.loads(stdout)
    assert result["noise_scale"] == 1.0 and 0.7 < result["sigma_ratio"] < 1.3
    assert not any("sigma" in w for w in result["warnings"]), result["warnings"]


def _problem(noise: float, stated: float, seed: int = 0):
    """30 poses of the shipped arm (no errors), points with ``noise`` [m], the rows stating ``stated`` [m]."""
    from mdhcal.measurements import MeasurementSet

    table = load_default_table()
    robot = MdhRobot.from_table(table, target_offset=OFFSET)
    rng = np.random.default_rng(seed)
    q = rng.uniform(np.maximum(table.lower_limits, -np.pi), np.minimum(table.upper_limits, np.pi), (30, 6))
    flange = robot.flange_poses(q)
    points = np.einsum("mij,j->mi", flange[:, :3, :3], OFFSET) + flange[:, :3, 3]
    points = points + rng.normal(0.0, noise, points.shape)
    data = MeasurementSet(q=q, points=points[:, None, :], sigma=np.full(len(q), stated))
    return build_identification_problem(robot, data, ParameterSet.kinematic(table), target_offsets=[OFFSET])


def test_the_ratio_is_the_dof_corrected_figure_and_the_line_holds_exactly() -> None:
    """sqrt(|r_w|^2 / (K - F)), computed here from the residuals; refused exactly when above 100."""
    problem = _problem(noise=1e-3, stated=1e-5)
    first = identify(problem)
    r = np.asarray(first.residuals_after)[:, 0] / 1e-5
    dof = r.size - len(first.free)
    assert first.sigma_ratio == pytest.approx(np.sqrt(np.sum(r**2) / dof), rel=1e-9)
    # the same data stated so that the ratio is 104: the mean-based figure would be 104 sqrt(dof / K) = 96
    stated = 1e-5 * first.sigma_ratio / 104.0
    second = identify(_problem(noise=1e-3, stated=stated))
    assert second.sigma_ratio == pytest.approx(104.0, rel=0.01)
    assert RESIDUALS_ABOVE_SIGMA in {p.code for p in second.problems()}
    # and at 96 it is not refused
    third = identify(_problem(noise=1e-3, stated=1e-5 * first.sigma_ratio / 96.0))
    assert third.sigma_ratio < SIGMA_RATIO_LIMIT
    assert RESIDUALS_ABOVE_SIGMA not in {p.code for p in third.problems()}
    assert any(f"{third.sigma_ratio:.1f} times" in w for w in third.warnings), third.warnings


def test_residuals_103_sigmas_are_refused_on_the_command_line(tmp_path) -> None:
    data = tmp_path / "noisy.csv"
    code, _, err = run("simulate", "--poses", 50, "--noise-mm", 1.0, "-o", data, "-q")
    assert code == 0, err
    stated = _with_sigma(data, tmp_path / "stated.csv", 0.01)
    code, stdout, err = run("identify", "--data", stated, "--out", tmp_path / "a", "--json", "--accept-untrusted", "-q")
    assert code == 0, err
    ratio = json.loads(stdout)["sigma_ratio"]
    sigma = 0.01 * ratio / 103.0
    again = _with_sigma(data, tmp_path / "again.csv", sigma)
    out = tmp_path / "b"
    code, _, err = run("identify", "--data", again, "--out", out, "--no-report", "-q")
    assert code == 1, err
    one_error_line(err, "not trustworthy", "are 103 times the measurement sigma (above 100)")
    assert not out.exists()


def test_the_measurement_reader_keeps_sigma(split) -> None:
    """The sigma the check uses is the file's (0.01 mm per row)."""
    data = load_measurements(split, load_default_table())
    assert np.allclose(data.sigma, 1e-5)
