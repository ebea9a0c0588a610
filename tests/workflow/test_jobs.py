"""The jobs of issue 19's script with ``import mdhcal`` alone: compensate, save the commands, write the scene.

The calibration comes from the command line (run in this process), the reference
outputs too (run as a separate process); the library must write the same bytes, and its commands
must reach the nominal program's flange poses through a plain numpy MD-H
product of the corrected table.
"""

from __future__ import annotations

import base64
import csv
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import mdhcal
from tests.helpers import run

ROOT = Path(__file__).resolve().parents[2]
RUN_MARK = re.compile(r"<!-- mdhcal run: [^>]* -->")
PAYLOAD = re.compile(r"base64,([A-Za-z0-9+/=]+)")
UUID = re.compile(rb"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}")


def _scene_content(path: Path) -> list[bytes]:
    """The scene file without its run mark, as its decoded meshcat commands, each object uuid
    (fresh for every write) replaced by its order of first appearance."""
    text = RUN_MARK.sub("", path.read_text(encoding="utf-8"))
    numbers: dict[bytes, bytes] = {}

    def number(match: re.Match[bytes]) -> bytes:
        return numbers.setdefault(match[0], b"uuid-%d" % len(numbers))

    payloads = [UUID.sub(number, base64.b64decode(p)) for p in PAYLOAD.findall(text)]
    return [PAYLOAD.sub("base64,", text).encode("utf-8"), *payloads]


def _cli(*args: object) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "OMP_NUM_THREADS": "1"}
    done = subprocess.run(
        [sys.executable, "-m", "mdhcal", *map(str, args), "-q"], capture_output=True, text=True, env=env, check=False
    )
    assert done.returncode == 0, done.stderr


def _md_h_flange(table: mdhcal.MdhTable, q: np.ndarray) -> np.ndarray:
    """base . prod(Rz(theta) Tz(d) Tx(a) Rx(alpha) Ry(beta)) . tool, shape (4, 4) [m]."""
    out = np.asarray(table.base, dtype=float)
    for link, qi in zip(table.links, q, strict=True):
        th, al, be = link.theta_offset + qi, link.alpha, link.beta or 0.0
        rz = np.array([[np.cos(th), -np.sin(th), 0, 0], [np.sin(th), np.cos(th), 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
        tz, tx = np.eye(4), np.eye(4)
        tz[2, 3], tx[0, 3] = link.d, link.a
        rx = np.array([[1, 0, 0, 0], [0, np.cos(al), -np.sin(al), 0], [0, np.sin(al), np.cos(al), 0], [0, 0, 0, 1]])
        ry = np.array([[np.cos(be), 0, np.sin(be), 0], [0, 1, 0, 0], [-np.sin(be), 0, np.cos(be), 0], [0, 0, 0, 1]])
        out = out @ rz @ tz @ tx @ rx @ ry
    return out @ np.asarray(table.tool, dtype=float)


@pytest.fixture(scope="module")
def cell(tmp_path_factory) -> Path:
    """A folder with data.csv (fit + validation), held.csv, program.csv and calib/ (mdhcal identify)."""
    folder = tmp_path_factory.mktemp("cell")
    # in this process: the tests that compare bytes with the command line's run it as a separate one (_cli)
    for args in (
        ("simulate", "--poses", 12, "--split", "--seed", 3, "-o", folder / "data.csv"),
        ("simulate", "--poses", 6, "--seed", 4, "-o", folder / "held.csv"),
        ("identify", "--data", folder / "data.csv", "--out", folder / "calib", "--no-report"),
    ):
        code, _, err = run(*args, "-q")
        assert code == 0, err
    rng = np.random.default_rng(11)
    table = mdhcal.load_default_table()
    lower, upper = np.degrees(table.lower_limits), np.degrees(table.upper_limits)
    q_deg = rng.uniform(0.6 * lower, 0.6 * upper, size=(8, table.n_joints))
    q_deg[:, 4] = np.where(np.abs(q_deg[:, 4]) < 15.0, 30.0, q_deg[:, 4])  # away from the wrist singularity
    rows = [",".join([f"P{k + 1}", *(f"{v:.4f}" for v in q)]) for k, q in enumerate(q_deg)]
    header = "pose," + ",".join(f"q{j}_deg" for j in range(1, table.n_joints + 1))
    (folder / "program.csv").write_text("\n".join([header, *rows]) + "\n", encoding="utf-8")
    return folder


@pytest.mark.slow  # two calibrations, two scenes (about 12 s): .ci/run runs it after the README's command
def test_compensate_and_view_write_what_the_command_line_writes(cell: Path, tmp_path: Path, monkeypatch) -> None:
    calibration = mdhcal.load_calibration(cell / "calib" / "calibration.yaml")
    robot = mdhcal.model.load_robot()
    held_out = mdhcal.load_measurements(cell / "held.csv", robot.table)
    monkeypatch.chdir(tmp_path)
    commands = mdhcal.compensate(calibration, mdhcal.load_targets(cell / "program.csv", robot))
    commands.save("commands.csv")
    mdhcal.view(calibration, held_out, html="calib/scene.html")

    cli = tmp_path / "cli"
    targets, calib = cell / "program.csv", cell / "calib" / "calibration.yaml"
    _cli("compensate", "--calibration", calib, "--targets", targets, "-o", cli / "commands.csv")
    _cli("view", "--calibration", calib, "--data", cell / "held.csv", "--html", cli / "scene.html")
    assert (tmp_path / "commands.csv").read_bytes() == (cli / "commands.csv").read_bytes()
    ours, theirs = _scene_content(tmp_path / "calib" / "scene.html"), _scene_content(cli / "scene.html")
    assert len(ours) > 10 and ours == theirs  # the same commands, up to the run id and meshcat's fresh uuids


def test_corrected_commands_reach_the_program_through_the_corrected_table(cell: Path, tmp_path: Path) -> None:
    calibration = mdhcal.load_calibration(cell / "calib" / "calibration.yaml")
    commands = mdhcal.compensate(calibration, mdhcal.load_targets(cell / "program.csv", mdhcal.model.load_robot()))
    path = commands.save(tmp_path / "commands.csv")
    rows = list(csv.DictReader(path.open(encoding="utf-8")))
    assert len(rows) == 8 and all(r["status"] == "ok" for r in rows)
    n = calibration.nominal_table.n_joints
    q_command = np.radians([[float(r[f"q{j}_deg"]) for j in range(1, n + 1)] for r in rows])
    lines = (cell / "program.csv").read_text(encoding="utf-8").splitlines()[1:]
    q_program = np.radians([[float(v) for v in line.split(",")[1:]] for line in lines])
    for qc, qp in zip(q_command, q_program, strict=True):
        reached = _md_h_flange(calibration.corrected_table, qc)
        promised = _md_h_flange(calibration.nominal_table, qp)
        assert np.abs(reached[:3, 3] - promised[:3, 3]).max() < 1e-6  # [m]; the file holds 6+ digits
        assert np.abs(reached[:3, :3] - promised[:3, :3]).max() < 1e-6
    assert np.abs(q_command - q_program).max() > 1e-5  # the calibration really changes the commands


def test_save_refuses_a_file_mdhcal_did_not_write(cell: Path, tmp_path: Path) -> None:
    calibration = mdhcal.load_calibration(cell / "calib" / "calibration.yaml")
    commands = mdhcal.compensate(calibration, mdhcal.load_targets(cell / "program.csv", calibration.nominal_table))
    mine = tmp_path / "notes.csv"
    mine.write_text("my,own\n1,2\n", encoding="utf-8")
    with pytest.raises(mdhcal.MdhcalError, match="was not written by mdhcal compensate"):
        commands.save(mine)
    assert mine.read_text(encoding="utf-8") == "my,own\n1,2\n"
    commands.save(mine, force=True)
    assert mine.read_text(encoding="utf-8") == commands.csv_text()
    with pytest.raises(mdhcal.MdhcalError, match="no option max_correction_deg"):
        mdhcal.compensate(calibration, commands.targets, max_correction_deg=5.0)


def test_a_run_from_the_users_urdf_draws_that_urdf_and_its_correction() -> None:
    """A run (anything with ``calibration`` and ``robot``) whose table came from a URDF draws the user's robot."""
    from types import SimpleNamespace

    from mdhcal.calibration.evaluation import nominal_calibration

    urdf = ROOT / "tests" / "data" / "tiago" / "tiago_48_schunk.urdf"
    if not urdf.is_file():
        pytest.skip("the TIAGo URDF is not in tests/data")
    robot = mdhcal.model.load_robot(urdf, base_frame="base_footprint", tip_frame="wrist_ft_tool_link")
    calibration = nominal_calibration(robot.table, np.zeros((1, 3)))
    own = mdhcal.view(SimpleNamespace(calibration=calibration, robot=robot))
    generated = mdhcal.view(calibration)
    # the user's URDF has every link of the robot, the generated one the chain's alone
    assert len(own.nominal.visuals) == len(own.corrected.visuals) > len(generated.nominal.visuals)
    # a calibration that changes nothing: the corrected URDF places every visual where the nominal one does
    np.testing.assert_allclose(own.corrected.placements, own.nominal.placements, atol=1e-9)


@pytest.mark.slow  # several seconds: the README's command leaves it to .ci/run's slow run
def test_simulate_and_plan_poses_save_what_the_command_line_writes(tmp_path: Path) -> None:
    robot = mdhcal.model.load_robot()
    mdhcal.simulate(robot, 6, split=True, seed=5).save(tmp_path / "data.csv")
    _cli("simulate", "--poses", 6, "--split", "--seed", 5, "-o", tmp_path / "cli-data.csv")
    assert (tmp_path / "data.csv").read_bytes() == (tmp_path / "cli-data.csv").read_bytes()
    plan = mdhcal.plan_poses(robot, 30, pool_size=300, seed=3, tracker_position=(-3.759, 1.368, 0.5))
    assert plan.options.frame == "tracker" and plan.options.criterion == "d"
    plan.save(tmp_path / "plan.csv")
    tracker = ["--tracker-mm=-3759,1368,500"]
    _cli("plan-poses", "--n", 30, "--pool", 300, "--seed", 3, *tracker, "-o", tmp_path / "cli-plan.csv")
    assert (tmp_path / "plan.csv").read_bytes() == (tmp_path / "cli-plan.csv").read_bytes()
    # the plan is a joint-target file: it reads back to the planned joint values
    targets = mdhcal.load_targets(tmp_path / "plan.csv", robot)
    np.testing.assert_allclose(targets.q, plan.plan.q, atol=1e-12)
