"""Class A: a gross model error (a sphere offset typo, its sign, a joint zero half a turn off) is refused, not
absorbed into the MD-H errors; honest calibrations (Table 5, random errors, TIAGo) still pass."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from mdhcal import MdhRobot
from mdhcal.calibration.files import load_calibration
from mdhcal.exceptions import InputError
from mdhcal.identification.parameters import ParameterSet
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify
from mdhcal.measurements import MeasurementSet
from mdhcal.model.mdh_yaml import load_mdh_yaml
from mdhcal.resources import default_model_path

from ..helpers import one_error_line, run

GROSS = "gross_model_error"


@pytest.fixture(scope="module")
def table5(tmp_path_factory) -> Path:
    """50 poses of the shipped arm with the paper's Table 5 errors, sphere at (60, 40, 100) mm."""
    path = tmp_path_factory.mktemp("gross") / "sim.csv"
    code, _, err = run("simulate", "--poses", 50, "-o", path, "-q")
    assert code == 0, err
    return path


def _model_with(tmp_path: Path, joint: str, key: str, shift: float, head: str = "") -> Path:
    """The shipped model file with ``key`` of ``joint`` moved by ``shift`` (and ``head`` inserted before links)."""
    text = default_model_path().read_text(encoding="utf-8")
    before, after = text.split(f"- joint: {joint}\n", 1)
    old = re.search(rf"  {key}: (\S+)\n", after)
    after = after.replace(old.group(0), f"  {key}: {float(old.group(1)) + shift}\n", 1)
    path = tmp_path / "model.mdh.yaml"
    path.write_text(before.replace("links:\n", head + "links:\n", 1) + f"- joint: {joint}\n" + after, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("offset", "fragments"),
    [
        ("60,40,110", ("dd6 = -9.7", "a typo in the sphere offset")),  # 110 typed for 100: dd6 absorbs -10 mm
        ("60,40,-100", ("dd6 = +200", "the sign of the sphere offset's z (-100 mm stated)")),
    ],
)
def test_a_wrong_sphere_offset_is_refused_naming_the_parameter(table5, tmp_path, offset, fragments) -> None:
    out = tmp_path / "calib"
    code, _, err = run("identify", "--data", table5, "--out", out, f"--target-offset-mm={offset}", "--no-report", "-q")
    assert code == 1, err
    one_error_line(
        err, "calibration not written", "no manufacturing error", "(limit 9 mm)", "--accept-untrusted", *fragments
    )
    assert not out.exists()


def test_a_joint_zero_half_a_turn_off_is_refused(table5, tmp_path) -> None:
    """The model's joint 6 zero off by 180 deg: the fit absorbs it (dtheta6, or da6 = -120 mm, dalpha6 = 43.6 deg)."""
    model = _model_with(tmp_path, "joint_6", "theta_offset_deg", 180.0)
    out = tmp_path / "calib"
    code, _, err = run("identify", "--data", table5, "--out", out, "--model", model, "--no-report", "-q")
    assert code == 1, err
    line = one_error_line(err, "no manufacturing error", "joint 6's zero", "--accept-untrusted")
    assert re.search(r"(dalpha6 = \+4\d\.\d+ deg|da6 = -1[12]\d(\.\d+)? mm)", line), line
    assert not out.exists()


def test_accept_untrusted_writes_it_marked(table5, tmp_path) -> None:
    out = tmp_path / "calib"
    code, _, err = run(
        "identify", "--data", table5, "--out", out, "--target-offset-mm=60,40,110", "--no-report", "--accept-untrusted"
    )
    assert code == 0, err
    warnings = load_calibration(out / "calibration.yaml").identification.warnings
    assert any("dd6 = -9.7" in w and "gross model error" in w for w in warnings), warnings


def test_the_honest_table5_calibration_passes(table5, tmp_path) -> None:
    code, _, err = run("identify", "--data", table5, "--out", tmp_path / "calib", "--no-report", "-q")
    assert code == 0, err


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_errors_of_realistic_size_pass(tmp_path, seed) -> None:
    """The simulator's random errors (0.5 mm / 0.05 deg std), tripled: still manufacturing errors."""
    data = tmp_path / "sim.csv"
    errors = tmp_path / "errors.yaml"
    rng = np.random.default_rng(seed)
    kinds = [(k, j) for k in ("theta", "d", "a", "alpha") for j in range(1, 7)]
    lines = [f"d{k}{j}: {rng.normal(0, 0.15 if k in ('theta', 'alpha') else 1.5):.4f}" for k, j in kinds]
    errors.write_text("\n".join(lines) + "\n", encoding="utf-8")
    code, _, err = run("simulate", "--poses", 50, "--errors", errors, "--seed", seed, "-o", data, "-q")
    assert code == 0, err
    code, _, err = run("identify", "--data", data, "--out", tmp_path / "calib", "--no-report", "-q")
    assert code == 0, err


def test_the_model_file_states_its_own_limits(table5, tmp_path) -> None:
    """Stated limits replace the defaults: 1 mm refuses Table 5's da1 = 2.23 mm, 20 mm accepts the 10 mm typo."""
    tight = _model_with(tmp_path, "joint_1", "d_mm", 0.0, "error_limits:\n  length_mm: 1.0\n")
    assert load_mdh_yaml(tight).error_limits.length == pytest.approx(1e-3)
    code, _, err = run("identify", "--data", table5, "--out", tmp_path / "a", "--model", tight, "--no-report", "-q")
    one_error_line(err, "da1 = +2.231 mm (limit 1 mm)", "and 1 more", "--accept-untrusted")
    loose = _model_with(tmp_path, "joint_1", "d_mm", 0.0, "error_limits:\n  length_mm: 20\n  angle_deg: 2\n")
    code, _, err = run(
        "identify", "--data", table5, "--out", tmp_path / "b", "--model", loose, "--target-offset-mm=60,40,110", "-q"
    )
    assert code == 0, err


@pytest.mark.parametrize(
    ("head", "field"),
    [
        ("error_limits:\n  length_mm: -1\n", "length_mm"),
        ("error_limits:\n  length_mm: .nan\n", "length_mm"),
        ("error_limits:\n  lenght_mm: 3\n", "lenght_mm"),
        ("error_limits: 3\n", "error_limits"),
    ],
)
def test_bad_error_limits_are_refused_with_the_line(tmp_path, head, field) -> None:
    model = _model_with(tmp_path, "joint_1", "d_mm", 0.0, head)
    with pytest.raises(InputError, match=field) as caught:
        load_mdh_yaml(model)
    assert caught.value.line is not None


def test_a_written_table_keeps_its_limits(tmp_path) -> None:
    from mdhcal.model.mdh_yaml import save_mdh_yaml

    table = load_mdh_yaml(_model_with(tmp_path, "joint_1", "d_mm", 0.0, "error_limits:\n  angle_deg: 0.25\n"))
    save_mdh_yaml(table, tmp_path / "again.mdh.yaml")
    again = load_mdh_yaml(tmp_path / "again.mdh.yaml")
    assert again.error_limits.angle == pytest.approx(np.deg2rad(0.25)) and again.error_limits.length is None


def test_tiago_honest_models_pass(tmp_path) -> None:
    """The TIAGo data (a service robot: joint zeros of 4 deg, twists of 1 deg) are no gross model error."""
    from .. import tiago as tiago_data

    if not tiago_data.available():
        pytest.skip(f"TIAGo data not found in {tiago_data.DATA}")
    _, robot, train, check = tiago_data.load(tmp_path)
    for name, parameters in tiago_data.models(robot.table).items():
        result = tiago_data.evaluate(robot, train, check, parameters)["result"]
        assert GROSS not in {p.code for p in result.problems()}, (name, result.problems())


def test_the_library_result_carries_the_finding() -> None:
    """The same check in the library: a 10 mm sphere offset error gives one gross_model_error finding on dd6."""
    robot = MdhRobot.from_table(load_mdh_yaml(default_model_path()), target_offset=(0.06, 0.04, 0.10))
    rng = np.random.default_rng(0)
    table = robot.table
    q = rng.uniform(np.maximum(table.lower_limits, -np.pi), np.minimum(table.upper_limits, np.pi), (30, 6))
    flange = robot.flange_poses(q)  # (M, 4, 4): the sphere by hand, not by the model's own point function
    points = np.einsum("mij,j->mi", flange[:, :3, :3], [0.06, 0.04, 0.10]) + flange[:, :3, 3]
    data = MeasurementSet(q=q, points=points[:, None, :])
    problem = build_identification_problem(
        robot, data, ParameterSet.kinematic(table), target_offsets=[[0.06, 0.04, 0.11]]
    )
    findings = [p for p in identify(problem).problems() if p.code == GROSS]
    assert len(findings) == 1
    errors = findings[0].details["errors"]
    assert errors[0]["parameter"] == "dd6" and errors[0]["value"] == pytest.approx(-10.0, abs=0.01), errors
