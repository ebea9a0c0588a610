"""Round 3's new features used with bad values: one stderr line, the right exit code, no output written."""

from __future__ import annotations

from pathlib import Path

from ._cli import run


def _usage_line(err: str, command: str, option: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err and "internal error" not in err, err
    assert lines[0].startswith(f"mdhcal {command}: error: argument {option}"), err
    return lines[0]


def test_view_refuses_a_magnification_that_draws_the_arm_kilometres_away(data: Path, calibrated: Path, tmp_path):
    html = tmp_path / "scene.html"
    for factor in ("1e300", "1e9"):
        code, _, err = run("view", "--calibration", calibrated / "calibration.yaml", "--data", data,
                           "--magnify", factor, "--html", html)  # fmt: skip
        assert code == 2, err
        assert "at most 100 m" in _usage_line(err, "view", "--magnify")
        assert not html.exists()


def test_a_count_far_beyond_the_memory_is_one_error_line_not_an_internal_error(tmp_path):
    out = tmp_path / "poses.csv"
    code, _, err = run("plan-poses", "--n", 10, "--pool", 300, "--criterion", "rmse", "--working-poses", 10**12,
                       "-o", out, "-q")  # fmt: skip
    assert code == 1, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mdhcal: error: not enough memory"), err
    assert not out.exists()
