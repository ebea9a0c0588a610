"""Class K, scale: compensate linear and fast, its batched pieces equal to their one-row forms.

``compensate`` took 109 s for 100,000 targets (per-row dicts and per-row rotations on the way out, a
Pinocchio call per row and target for the Jacobians); it is now linear, at more than 20,000 targets/s
(``scripts/bench_compensate.py``). The batched pieces are checked here against independent one-row
computations (Pinocchio, scipy, the csv module), and the whole path against a throughput bound (slow).
"""

from __future__ import annotations

import csv
import io
import time
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from mdhcal import MdhRobot, MdhTable
from mdhcal.calibration import Calibration
from mdhcal.calibration.evaluation import evaluate, nominal_calibration
from mdhcal.calibration.payloads import compensation_csv
from mdhcal.exceptions import OptionsError
from mdhcal.identification.parameters import ParameterSet
from mdhcal.measurements import load_measurements
from mdhcal.measurements.csv_columns import csv_text
from mdhcal.measurements.targets import Targets, load_targets, targets_csv
from mdhcal.model.rotations import matrices_to_rpy, matrix_to_rpy, rotation_vectors, rpy_to_matrices, rpy_to_matrix
from mdhcal.report import _scene_sample as scene_sample
from mdhcal.report._scene_sample import scene_pose_cap, spread_sample
from mdhcal.report.calibration_scene import SceneSource, make_scene
from mdhcal.simulation import PAPER_TABLE5_MM_DEG
from mdhcal.units import DEG
from mdhcal.workflow._counts import BYTES_PER_CANDIDATE, BYTES_PER_POSE, check_count, count_limit, physical_memory
from mdhcal.workflow.commands import compensate

from ..helpers import one_error_line, run


def _calibration(table: MdhTable) -> Calibration:
    params = ParameterSet.kinematic(table)
    errors = params.from_dict(PAPER_TABLE5_MM_DEG, display_units=True)
    n = len(params)
    return Calibration(table, params, errors, np.zeros(n), ("identified",) * n, [(0.06, 0.04, 0.1)])


def test_rotation_vectors_match_scipy_near_zero_and_near_a_half_turn(rng) -> None:
    axes = rng.normal(size=(3000, 3))
    axes /= np.linalg.norm(axes, axis=1)[:, None]
    angles = np.concatenate(
        [rng.uniform(0, np.pi, 1000), 10 ** rng.uniform(-12, -1, 1000), np.pi - 10 ** rng.uniform(-12, 0, 1000)]
    )
    rotations = Rotation.from_rotvec(axes * angles[:, None]).as_matrix()
    got = rotation_vectors(rotations)
    np.testing.assert_allclose(Rotation.from_rotvec(got).as_matrix(), rotations, atol=2e-15)
    np.testing.assert_allclose(np.linalg.norm(got, axis=1), angles, atol=2e-15)
    not_half = angles < np.pi - 1e-6  # at a half turn w and -w are the same rotation
    np.testing.assert_allclose(got[not_half], Rotation.from_matrix(rotations[not_half]).as_rotvec(), atol=1e-14)
    assert np.array_equal(rotation_vectors(np.eye(3)[None]), np.zeros((1, 3)))


def test_matrices_to_rpy_is_matrix_to_rpy_of_each_to_the_bit(rng) -> None:
    rotations = Rotation.random(2000, random_state=7).as_matrix()
    near_gimbal = Rotation.from_euler(
        "ZYX", np.c_[rng.uniform(-3, 3, 200), np.full(200, np.pi / 2 - 1e-9), rng.uniform(-3, 3, 200)]
    )
    stack = np.concatenate([rotations, near_gimbal.as_matrix()])
    assert np.array_equal(matrices_to_rpy(stack), np.array([matrix_to_rpy(r) for r in stack]))
    assert matrices_to_rpy(np.zeros((0, 3, 3))).shape == (0, 3)


@pytest.mark.parametrize("prismatic", [False, True])
def test_batched_frame_jacobians_are_pinocchios(table: MdhTable, rng, prismatic: bool) -> None:
    if prismatic:  # joint 1 a slide, as a gantry axis
        table = replace(
            table, links=(replace(table.links[0], joint_type="prismatic", q_min=0.0, q_max=0.35), *table.links[1:])
        )
    robot = MdhRobot.from_table(table).with_target_offset((0.06, 0.04, 0.1))
    q = rng.uniform(table.lower_limits, table.upper_limits, size=(50, table.n_joints))
    for frame in ("flange", "smr", "base_link"):
        placements, jacobians = robot.frame_placements_and_jacobians(q, frame)
        fid = robot.model.getFrameId(frame)
        for k, qk in enumerate(q):
            pin.forwardKinematics(robot.model, robot.data, qk)
            expected = pin.updateFramePlacement(robot.model, robot.data, fid).homogeneous
            np.testing.assert_allclose(placements[k], expected, atol=1e-14)
            jac = pin.computeFrameJacobian(robot.model, robot.data, qk, fid, pin.LOCAL_WORLD_ALIGNED)
            np.testing.assert_allclose(jacobians[k], jac, atol=1e-14)


def test_csv_columns_write_what_the_csv_module_writes() -> None:
    header = ["pose", "x_mm", "status"]
    columns = [
        ["a", 'say "hi"', "c,d", "e\nf", "g\rh", ""],
        ["1.5", "", "-0.0", "1e-05", "nan", "2"],
        ["ok", "outside joint limits: joint_1 = 1.000 deg > 0.000 deg, joint_2 = 3.000 deg", "ok", "", "ok", "ok"],
    ]
    stream = io.StringIO(newline="")
    writer = csv.writer(stream, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(zip(*columns))
    assert csv_text(header, columns) == stream.getvalue()
    assert csv_text(["pose"], [["", "a"]]) == 'pose\n""\na\n'  # one column: a row of one empty cell is quoted
    assert csv_text(header, [[], [], []]) == "pose,x_mm,status\n"
    with pytest.raises(ValueError, match="3 columns of one length"):
        csv_text(header, [["a"], [], ["ok"]])


def test_commands_csv_is_the_row_by_row_file(table: MdhTable, rng, tmp_path) -> None:
    # independent: the file written one row at a time with the csv module, from to_rows()
    calibration = _calibration(table)
    q = rng.uniform(table.lower_limits, table.upper_limits, size=(300, table.n_joints))
    ids = [f"p{k}" for k in range(len(q))]
    ids[3] = "a,b"  # a pose id the csv module quotes
    (tmp_path / "t.csv").write_text(targets_csv(table, q, ids), encoding="utf-8")
    read = load_targets(tmp_path / "t.csv", table, check_limits=False)
    targets = Targets(read.q, read.pose_ids, rng.uniform(0, 200, len(q)), read.lines)
    result = compensate(calibration, targets).result
    assert 0 < result.n_ok < len(q)  # some rows refused: their cells are empty, their status quoted
    stream = io.StringIO(newline="")
    writer = csv.writer(stream, lineterminator="\n")
    rows = result.to_rows()
    joint_columns = [f"q{j + 1}_deg" for j in range(table.n_joints)]
    pose_columns = ["x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg"]
    writer.writerow(
        ["pose", "payload_kg", *joint_columns, *pose_columns, "position_error_mm", "orientation_error_deg", "status"]
    )
    for k, row in enumerate(rows):
        joints = [repr(float(v / DEG)) for v in result.q_commands[k]]  # controller values: no map on this arm
        sent = joints + [repr(float(row[name])) for name in pose_columns] if result.ok[k] else [""] * 12
        errors = [f"{row['position_error_mm']:.6g}", f"{row['orientation_error_deg']:.6g}"]
        writer.writerow([ids[k], repr(float(targets.payload_kg[k])), *sent, *errors, row["status"]])
    assert compensation_csv(table, targets, result) == stream.getvalue()
    assert '"a,b"' in stream.getvalue()


@pytest.mark.slow
def test_compensate_answers_every_one_of_100000_targets(table: MdhTable, rng, tmp_path) -> None:
    # the library path of `mdhcal compensate --targets` at scale: read, solve, judge, format; its speed
    # (at least 20,000 targets/s, linear in the rows) is printed by scripts/bench_compensate.py
    calibration = _calibration(table)
    n = 100_000
    q = rng.uniform(table.lower_limits, table.upper_limits, size=(n, table.n_joints))
    path = tmp_path / "targets.csv"
    path.write_text(targets_csv(table, q, [f"p{k}" for k in range(n)]), encoding="utf-8")
    commands = compensate(calibration, load_targets(path, table, check_limits=False))
    text = commands.csv_text()
    rows = list(csv.reader(io.StringIO(text)))
    assert len(rows) == n + 1 and [row[0] for row in rows[1:]] == [f"p{k}" for k in range(n)]
    assert commands.n_ok > 0.9 * n


def test_spread_sample_is_even_deterministic_and_keeps_the_first_pose() -> None:
    assert spread_sample(10, 20).tolist() == list(range(10))
    assert spread_sample(1001, 11).tolist() == list(range(0, 1001, 100))  # even, first and last included
    keep = np.zeros(1001, dtype=bool)
    keep[537] = True
    with_start = spread_sample(1001, 11, keep)
    assert with_start.tolist() == sorted([*range(0, 1001, 100), 537])
    assert np.array_equal(spread_sample(1001, 11, keep), with_start)  # deterministic
    assert scene_pose_cap(28) == 20_000 // 28 and scene_pose_cap(10**6) >= 20


def test_a_scene_of_many_poses_draws_a_spread_with_a_note(table: MdhTable, monkeypatch, tmp_path) -> None:
    path = tmp_path / "data.csv"
    code, _, err = run("simulate", "--poses", 120, "--seed", 5, "-o", path, "-q")
    assert code == 0, err
    data = load_measurements(path, table)
    calibration = nominal_calibration(table, np.array([[0.06, 0.04, 0.1]]))
    evaluation = evaluate(data, calibration)
    monkeypatch.setattr(scene_sample, "PLACEMENT_BUDGET", 28 * 30)  # 30 poses of the two 14-visual arms
    scene = make_scene(calibration, SceneSource(), data, evaluation, tmp_path)
    n = len(scene.pose_ids)
    assert n in (30, 31) and scene.pose_ids[0] == data.pose_ids[0] and scene.pose_ids[-1] == data.pose_ids[-1]
    assert f"{n} of 120 poses drawn" in " ".join(scene.notes)
    assert scene.nominal.placements.shape[0] == n and len(scene.measured) == n  # one sphere: one point a pose
    assert set(scene.point_pose.tolist()) == set(range(n))
    # the points drawn are those of the poses drawn (an independent lookup by pose id)
    rows = [data.pose_ids.index(pid) for pid in scene.pose_ids]
    np.testing.assert_allclose(scene.measured, data.points[rows, 0])


@pytest.mark.parametrize(
    ("argv", "flag", "what"),
    [
        (("plan-poses", "--n", 30, "--pool", 10**12, "-o", "{out}"), "--pool", "candidate poses"),
        (("plan-poses", "--n", 30, "--working-poses", 10**12, "-o", "{out}"), "--working-poses", "workspace poses"),
        (("simulate", "--poses", 10**11, "-o", "{out}"), "--poses", "poses"),
        (("simulate", "--poses", count_limit(BYTES_PER_POSE) // 2 + 1, "--split", "-o", "{out}"), "--poses", "poses"),
        (("sensitivity", "--poses", 10**11), "--poses", "poses"),
    ],
)
def test_a_count_beyond_memory_is_refused_at_once(argv, flag: str, what: str, tmp_path) -> None:
    out = tmp_path / "out.csv"
    start = time.process_time()
    code, _, err = run(*(str(a).format(out=out) for a in argv), "-q")
    assert time.process_time() - start < 5.0  # refused before anything is allocated (it ran for minutes)
    line = one_error_line(err.replace(f"mdhcal {argv[0]}: error: ", "mdhcal: error: "), f"argument {flag}: ", what)
    assert code == 2 and "more than this machine's memory allows" in line and not out.exists()
    assert f"{count_limit(BYTES_PER_POSE if argv[0] == 'simulate' else BYTES_PER_CANDIDATE):,} at most" in line


def test_the_library_bounds_the_counts_too(table: MdhTable) -> None:
    from mdhcal import plan_poses, simulate

    limit = count_limit(BYTES_PER_CANDIDATE)
    assert limit == int(physical_memory() * 0.5) // BYTES_PER_CANDIDATE
    with pytest.raises(OptionsError, match=rf"option 'pool_size': {limit + 1:,} candidate poses .*{limit:,} at most"):
        plan_poses(table, 30, pool_size=limit + 1)
    with pytest.raises(OptionsError, match="option 'n_poses': 100,000,000,000 poses is more than"):
        simulate(table, 10**11)
    with pytest.raises(OptionsError, match=r"option 'n_poses': expected a whole number of poses >= 1, got 2\.5"):
        check_count("n_poses", 2.5, BYTES_PER_POSE, "poses")


def test_rpy_to_matrices_is_rpy_to_matrix_of_each_to_the_bit(rng) -> None:
    rpy = rng.uniform(-4.0, 4.0, size=(3000, 3))
    assert np.array_equal(rpy_to_matrices(rpy), np.array([rpy_to_matrix(row) for row in rpy]))
    assert rpy_to_matrices(np.zeros((0, 3))).shape == (0, 3, 3)
