"""Every subcommand through the installed console script, end to end, as a user types it."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from ..helpers import child_env


def _script() -> str:
    script = shutil.which("mdhcal", path=str(Path(sys.executable).parent)) or shutil.which("mdhcal")
    if script is None:
        pytest.fail("the console script 'mdhcal' is not installed (pip install -e .)")
    return script


def _run(*args: object, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [_script(), *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=120, env=child_env()
    )


@pytest.mark.slow  # over 10 s (13 s CPU: every subcommand in a process): .ci/run runs it after the README's command
def test_every_subcommand_through_the_console_script(tmp_path: Path) -> None:
    steps = [
        ("simulate", "--poses", 20, "--split", "--seed", 3, "-o", "data.csv"),
        ("identify", "--data", "data.csv", "--out", "calib", "-q", "--no-report"),
        ("validate", "--calibration", "calib/calibration.yaml", "--data", "data.csv", "--json"),
        ("plan-poses", "--n", 8, "--pool", 200, "--seed", 1, "-o", "poses.csv", "-q"),
        ("compensate", "--calibration", "calib/calibration.yaml", "--targets", "poses.csv", "-o", "corrected.csv"),
        ("simulate", "--poses", 10, "--seed", 4, "-o", "new.csv"),
        ("update", "--calibration", "calib/calibration.yaml", "--data", "new.csv", "--out", "new", "-q", "--no-report"),
        ("sensitivity", "--poses", 50, "--seed", 2, "--json"),
        ("view", "--calibration", "calib/calibration.yaml", "--data", "data.csv", "--html", "scene.html"),
    ]
    outputs = {}
    for step in steps:
        done = _run(*step, cwd=tmp_path)
        assert done.returncode == 0, (step, done.stderr)
        assert "Traceback" not in done.stderr
        outputs[step[0]] = done.stdout
    validation = json.loads(outputs["validate"])
    assert validation["after"]["rmse_mm"] < 0.03 < 1.0 < validation["before"]["rmse_mm"]
    assert json.loads(outputs["sensitivity"])["parameters"]
    for name in ("calib/corrected.urdf", "corrected.csv", "new/calibration.yaml", "scene.html"):
        assert (tmp_path / name).stat().st_size > 0, name
    assert "ok" in (tmp_path / "corrected.csv").read_text()
    # demo is the main job: under a minute, prints Tables 6 and 7
    done = _run("demo", "--out", "demo", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "Table 6." in done.stdout and "Table 7." in done.stdout and "report.html" in done.stdout
    # usage error -> 2, bad data -> 1 with one line
    assert _run("identify", "--no-such-option", cwd=tmp_path).returncode == 2
    (tmp_path / "bad.csv").write_text("pose,q1_deg\nA,1\n")
    done = _run("identify", "--data", "bad.csv", "--out", "o", cwd=tmp_path)
    assert done.returncode == 1 and done.stderr.count("\n") == 1 and "bad.csv, line 1" in done.stderr


@pytest.mark.parametrize("how", ["console script", "python -m mdhcal"])
def test_version_and_help_through_both_entry_points(how: str, tmp_path: Path) -> None:
    from mdhcal import __version__

    command = [_script()] if how == "console script" else [sys.executable, "-m", "mdhcal"]
    done = subprocess.run(
        [*command, "--version"], capture_output=True, text=True, cwd=tmp_path, timeout=60, env=child_env()
    )
    assert done.returncode == 0 and done.stdout.strip() == f"mdhcal {__version__}", done.stderr
    done = subprocess.run(
        [*command, "--help"], capture_output=True, text=True, cwd=tmp_path, timeout=60, env=child_env()
    )
    assert done.returncode == 0 and done.stdout.startswith("usage: mdhcal ") and "identify" in done.stdout
