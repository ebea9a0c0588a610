"""Option values the run cannot honour: a usage error (exit 2) naming the option, or one error line; nothing written.

A magnification that draws the arm kilometres away, a count beyond the
memory, a value that must be positive, a seed or fold count without the
selection that uses it, a gravity group on a prismatic joint.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from ..helpers import run


def _usage_line(err: str, command: str, option: str) -> str:
    """The error line of a usage error (argparse prints its usage lines above it)."""
    lines = err.strip().splitlines()
    assert "Traceback" not in err and "internal error" not in err, err
    assert lines[-1].startswith(f"mdhcal {command}: error: argument {option}"), err
    assert all(line.startswith(("usage:", " ")) for line in lines[:-1]), err
    return lines[-1]


def test_view_refuses_a_magnification_that_draws_the_arm_kilometres_away(data: Path, calibrated: Path, tmp_path):
    html = tmp_path / "scene.html"
    for factor in ("1e300", "1e9"):
        code, _, err = run(
            "view",
            "--calibration",
            calibrated / "calibration.yaml",
            "--data",
            data,
            "--magnify",
            factor,
            "--html",
            html,
        )
        assert code == 2, err
        assert "at most 100 m" in _usage_line(err, "view", "--magnify")
        assert not html.exists()


def test_a_count_far_beyond_the_memory_is_one_error_line_not_an_internal_error(tmp_path):
    out = tmp_path / "poses.csv"
    code, _, err = run(
        "plan-poses", "--n", 10, "--pool", 300, "--criterion", "rmse", "--working-poses", 10**12, "-o", out, "-q"
    )
    assert code == 2, err  # refused before it allocates, naming the option and the limit (tests/faults/test_scale.py)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mdhcal plan-poses: error: argument --working-poses: "), err
    assert "is more than this machine's memory allows" in lines[0]
    assert not out.exists()


def test_a_positive_option_says_positive_for_every_bad_value(data: Path, tmp_path):
    for bad in ("0", "-1", "nan", "inf", "abc"):
        code, _, err = run("view", "--data", data, "--magnify", bad, "--html", tmp_path / "s.html")
        assert code == 2, err
        assert f"expected a number > 0, got '{bad}'" in err.strip().splitlines()[-1], err


def test_identify_select_cv_refuses_a_negative_seed_as_usage(data: Path, tmp_path):
    out = tmp_path / "calib"
    code, _, err = run("identify", "--data", data, "--out", out, "--select", "cv", "--seed", -1, "--no-report")
    assert code == 2, err
    assert "expected an integer >= 0, got '-1'" in _usage_line(err, "identify", "--seed")
    assert not out.exists()


def test_identify_folds_or_seed_without_select_cv_is_a_usage_error_not_ignored(data: Path, tmp_path):
    out = tmp_path / "calib"
    for option in ("--folds", "--seed"):
        code, _, err = run("identify", "--data", data, "--out", out, option, 3, "--no-report")
        assert code == 2, err
        assert "only with --select cv" in _usage_line(err, "identify", option)
        assert not out.exists()


def test_gravity_on_a_prismatic_joint_is_refused_with_one_line(tmp_path: Path) -> None:
    """TIAGo's torso lift is prismatic: its deflection would be a length per force, not the group's angle per torque."""
    from .. import tiago as tiago_data

    if not tiago_data.available():
        pytest.skip(f"TIAGo data not found in {tiago_data.DATA}")
    names = ("torso_lift_joint", *(f"arm_{k}_joint" for k in range(1, 8)))
    data = tiago_data.convert(tiago_data.DATA / tiago_data.TRAIN, tmp_path / "tiago.csv", names)
    out = tmp_path / "calib"
    code, _, err = run(
        "identify",
        "--urdf",
        tiago_data.DATA / tiago_data.URDF,
        "--base-frame",
        tiago_data.BASE_FRAME,
        "--tip-frame",
        tiago_data.TIP_FRAME,
        "--data",
        data,
        "--out",
        out,
        "--limit-margin-mm",
        1,
        "--gravity",
        "1,3",
        "--no-report",
    )
    assert code == 2, err
    assert "--gravity" in err and "joint 1 (torso_lift_joint) is prismatic" in err, err
    assert "Traceback" not in err and not out.exists()
