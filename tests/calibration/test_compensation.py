"""Corrected joint commands: the true arm at the command reaches the nominal promise."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from mdhcal import CompensationError, MdhRobot, MdhTable
from mdhcal.calibration._inverse_kinematics import error_and_jacobian, pose_error
from mdhcal.calibration.compensation import (
    DEFAULT_ORIENTATION_TOLERANCE,
    DEFAULT_POSITION_TOLERANCE,
    CompensationResult,
    cartesian_target_columns,
    solve_joint_commands,
)
from mdhcal.calibration.status import RowStatus, StatusCode
from mdhcal.identification.parameters import ParameterSet, apply_errors
from mdhcal.simulation import PAPER_TABLE5_MM_DEG

OFFSET = np.array([0.06, 0.04, 0.1])  # measured point in the flange [m]
DEG = np.pi / 180.0
STRETCHED_ELBOW = -np.pi / 2 + np.arctan2(0.041, 1.2)  # q3 [rad] with forearm and upper arm in line


def _errors(table: MdhTable, mm_deg: dict[str, float]) -> MdhTable:
    params = ParameterSet.kinematic(table)
    return apply_errors(table, params, params.from_dict(mm_deg, display_units=True))


@pytest.fixture(scope="module")
def nominal(table: MdhTable) -> MdhRobot:
    return MdhRobot.from_table(table).with_target_offset(OFFSET)


@pytest.fixture(scope="module")
def true_robot(nominal: MdhRobot, table: MdhTable) -> MdhRobot:
    return nominal.with_table(_errors(table, PAPER_TABLE5_MM_DEG))


def _well_posed_poses(table: MdhTable, n: int, seed: int = 7) -> np.ndarray:
    """Uniform poses 1 deg inside the limits, |q5| >= 5 deg, elbow >= 5 deg from stretched [rad]."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(table.lower_limits + DEG, table.upper_limits - DEG, size=(20 * n, table.n_joints))
    keep = (np.abs(q[:, 4]) >= 5 * DEG) & (np.abs(q[:, 2] - STRETCHED_ELBOW) >= 5 * DEG)
    return q[keep][:n]


def _fk(table: MdhTable, qs: np.ndarray) -> np.ndarray:
    """Flange poses by the plain numpy MD-H product, shape (N, 4, 4)."""
    return np.array([table.flange_transform(q) for q in qs])


def _point(poses: np.ndarray) -> np.ndarray:
    return poses[:, :3, 3] + poses[:, :3, :3] @ OFFSET


def _angle(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Rotation angle between rotation matrices [rad], from |R1 - R2|_F = 2 sqrt(2) sin(t/2)."""
    return 2.0 * np.arcsin(np.linalg.norm(first - second, axis=(1, 2)) / (2.0 * np.sqrt(2.0)))


def test_true_robot_at_corrected_commands_reaches_nominal_promise(nominal, true_robot, table) -> None:
    q_nom = _well_posed_poses(table, 100)
    result = solve_joint_commands(nominal, true_robot, q_nom)
    assert result.status_text == ("ok",) * 100 and result.ok.all()
    assert all(s.ok and s.code is StatusCode.OK and s.reasons == () for s in result.status)
    promise = _fk(table, q_nom)
    reached = _fk(true_robot.table, result.q_commands)
    point_error = np.linalg.norm(_point(reached) - _point(promise), axis=1)
    angle_error = _angle(reached[:, :3, :3], promise[:, :3, :3])
    assert point_error.max() < 0.05e-3 and angle_error.max() < 0.005 * DEG
    # the solver's own tolerance: flange error plus the lever of the rotation error
    bound = DEFAULT_POSITION_TOLERANCE + np.linalg.norm(OFFSET) * DEFAULT_ORIENTATION_TOLERANCE
    assert point_error.max() < bound and angle_error.max() <= DEFAULT_ORIENTATION_TOLERANCE
    np.testing.assert_allclose(
        result.position_error, np.linalg.norm(reached[:, :3, 3] - promise[:, :3, 3], axis=1), atol=1e-12
    )
    np.testing.assert_allclose(result.orientation_error, angle_error, atol=1e-12)
    assert result.iterations.min() >= 1 and result.iterations.max() <= 4  # quadratic convergence
    # without the correction the true arm misses by millimetres
    uncorrected = np.linalg.norm(_point(_fk(true_robot.table, q_nom)) - _point(promise), axis=1)
    assert uncorrected.mean() > 1e-3


def test_cartesian_targets_are_nominal_fk_of_commands(nominal, true_robot, table) -> None:
    q_nom = _well_posed_poses(table, 30, seed=11)
    result = solve_joint_commands(nominal, true_robot, q_nom)
    np.testing.assert_allclose(result.cartesian_targets, _fk(table, result.q_commands), atol=1e-12)
    shift = np.linalg.norm(result.cartesian_targets[:, :3, 3] - _fk(table, q_nom)[:, :3, 3], axis=1)
    assert shift.mean() > 1e-3  # the corrected targets really differ from the program's


def test_identical_models_need_no_correction(nominal, table) -> None:
    q_nom = _well_posed_poses(table, 20, seed=3)
    result = solve_joint_commands(nominal, nominal, q_nom)
    np.testing.assert_array_equal(result.q_commands, q_nom)
    assert result.ok.all() and not result.iterations.any()
    assert result.position_error.max() < 1e-12


def test_joint_offsets_are_undone_exactly_and_limits_reported(nominal, table) -> None:
    # dtheta only shifts the joint zero: the exact command is q_nom - dtheta.
    calibrated = nominal.with_table(_errors(table, {"dtheta2": 0.1, "dtheta5": -0.1}))
    q_nom = np.deg2rad(
        [
            [10.0, 20.0, -60.0, 30.0, 122.45, 5.0],
            [10.0, -49.95, -60.0, 30.0, 40.0, 5.0],
            [10.0, 20.0, -60.0, 30.0, 40.0, 5.0],
        ]
    )
    result = solve_joint_commands(nominal, calibrated, q_nom)
    np.testing.assert_allclose(result.q_commands, q_nom + np.deg2rad([0.0, -0.1, 0.0, 0.0, 0.1, 0.0]), atol=1e-9)
    assert result.status_text == (
        "outside joint limits: joint_5 = 122.550 deg > 122.500 deg",
        "outside joint limits: joint_2 = -50.050 deg < -50.000 deg",
        "ok",
    )
    assert result.ok.tolist() == [False, False, True]
    assert [s.codes for s in result.status] == [(StatusCode.JOINT_LIMIT,)] * 2 + [(StatusCode.OK,)]
    ((above,), (below,)) = (result.status[0].reasons, result.status[1].reasons)
    assert (above.joint, above.name, below.joint, below.name) == (4, "joint_5", 1, "joint_2")
    assert above.value == result.q_commands[0, 4] and above.limit == table.upper_limits[4]  # SI, from the model
    assert below.value == result.q_commands[1, 1] and below.limit == table.lower_limits[1]
    assert result.position_error.max() < DEFAULT_POSITION_TOLERANCE  # converged; only the limits fail


def test_a_target_outside_the_joint_limits_is_not_ok(nominal, true_robot, table) -> None:
    q_nom = np.deg2rad([[10.0, 20.0, -60.0, 30.0, 40.0, 5.0], [10.0, 95.0, -60.0, 30.0, 40.0, 5.0]])
    assert q_nom[1, 1] > table.upper_limits[1]  # 95 deg, past joint 2's upper limit of 85 deg
    result = solve_joint_commands(nominal, true_robot, q_nom)
    assert result.ok.tolist() == [True, False] and result.position_error[1] < DEFAULT_POSITION_TOLERANCE  # computed
    target = result.status[1].reasons[0]
    assert target.code is StatusCode.TARGET_OUTSIDE_LIMITS and (target.joint, target.name) == (1, "joint_2")
    assert target.value == q_nom[1, 1] and target.limit == table.upper_limits[1]
    text = result.status_text[1]
    upper = np.rad2deg(table.upper_limits[1])
    assert text.split("; ")[0] == f"target outside joint limits: joint_2 = 95.000 deg > {upper:.3f} deg"
    at_limit = q_nom[:1].copy()
    at_limit[0, 1] = table.upper_limits[1] + 1e-10  # written at the limit: inside
    assert not any(
        r.code is StatusCode.TARGET_OUTSIDE_LIMITS
        for r in solve_joint_commands(nominal, true_robot, at_limit).status[0].reasons
    )


def test_unreachable_target_at_stretched_elbow_is_not_ok(nominal, true_robot, table) -> None:
    # Table 5 makes the true arm shorter: fully stretched, it cannot reach the nominal stretched pose.
    def reach(tab: MdhTable, q3: float) -> float:
        """Distance from frame 1 (on the shoulder axis) to frame 5 (the wrist centre) [m]."""
        chain = [link.transform(qi) for link, qi in zip(tab.links, [0.0, 0.0, q3, 0.0, 0.0, 0.0], strict=True)]
        frames = np.array([np.linalg.multi_dot([np.eye(4), *chain[: i + 1]]) for i in range(6)])
        return float(np.linalg.norm(frames[4, :3, 3] - frames[0, :3, 3]))

    true_max = max(reach(true_robot.table, q3) for q3 in STRETCHED_ELBOW + np.linspace(-0.01, 0.01, 201))
    assert reach(table, STRETCHED_ELBOW) > true_max + 1e-3
    q_nom = np.array([[0.3, 0.2, STRETCHED_ELBOW, 0.5, 0.7, 0.1]])
    result = solve_joint_commands(nominal, true_robot, q_nom)
    assert not result.ok[0]
    text = result.status_text[0]
    assert text.startswith("no convergence: ") and text.endswith(" after 20 iterations")
    (reason,) = result.status[0].reasons
    assert reason.code is StatusCode.NOT_CONVERGED and reason.iterations == 20 and not reason.stalled
    reached, promise = _fk(true_robot.table, result.q_commands), _fk(table, q_nom)
    miss = np.linalg.norm(reached[0, :3, 3] - promise[0, :3, 3])
    assert miss > 0.1e-3 and result.position_error[0] == pytest.approx(miss, abs=1e-12)
    assert f"{miss * 1e3:.3g} mm" in text and reason.position_error == result.position_error[0]


def test_iteration_limit_reports_the_remaining_error(nominal, true_robot, table) -> None:
    q_nom = _well_posed_poses(table, 10, seed=5)
    untouched = solve_joint_commands(nominal, true_robot, q_nom, max_iterations=0)
    np.testing.assert_array_equal(untouched.q_commands, q_nom)
    miss = np.linalg.norm(_fk(true_robot.table, q_nom)[:, :3, 3] - _fk(table, q_nom)[:, :3, 3], axis=1)
    np.testing.assert_allclose(untouched.position_error, miss, atol=1e-12)
    assert not untouched.ok.any()
    assert all(
        s == f"no convergence: {m * 1e3:.3g} mm / {np.rad2deg(a):.3g} deg after 0 iterations"
        for s, m, a in zip(untouched.status_text, miss, untouched.orientation_error, strict=True)
    )
    one_step = solve_joint_commands(nominal, true_robot, q_nom, max_iterations=1)
    assert not one_step.ok.any() and (one_step.position_error < 0.01 * miss).all()


@pytest.mark.parametrize("max_iterations", [500, 10**9])
def test_a_stalled_row_stops_with_a_status_and_finite_values(nominal, true_robot, table, max_iterations) -> None:
    # 2 deg from the stretched elbow the true arm is too short: LM stalls at a 2 mm miss, every step is
    # rejected and the damping grew 10x per step until it overflowed (then NaN, then an SVD crash).
    stuck = np.deg2rad([50.7, -36.97, -90.12, 131.86, -60.24, 6.19])
    well_posed = _well_posed_poses(table, 2, seed=3)
    q_nom = np.vstack([well_posed[0], stuck, well_posed[1]])
    result = solve_joint_commands(nominal, true_robot, q_nom, max_iterations=max_iterations)
    for name in ("q_commands", "cartesian_targets", "position_error", "orientation_error"):
        assert np.all(np.isfinite(getattr(result, name))), name
    assert result.ok.tolist() == [True, False, True]
    assert 20 < result.iterations[1] < 500  # stopped by the damping bound, not by max_iterations
    assert result.status[1].reasons[0].stalled and result.status[1].code is StatusCode.NOT_CONVERGED
    assert result.status_text[1] == (
        f"no convergence: {result.position_error[1] * 1e3:.3g} mm / {np.rad2deg(result.orientation_error[1]):.3g} deg"
        f" after {result.iterations[1]} iterations (stalled: no step lowers the error)"
    )
    reached, promise = _fk(true_robot.table, result.q_commands[1:2]), _fk(table, q_nom[1:2])
    miss = np.linalg.norm(reached[0, :3, 3] - promise[0, :3, 3])
    assert 1e-3 < miss < 3e-3 and result.position_error[1] == pytest.approx(miss, abs=1e-12)  # the last iterate
    alone = solve_joint_commands(nominal, true_robot, well_posed, max_iterations=max_iterations)
    np.testing.assert_array_equal(result.q_commands[[0, 2]], alone.q_commands)
    np.testing.assert_array_equal(result.iterations[[0, 2]], alone.iterations)


def test_near_wrist_singularity_a_large_correction_is_flagged(nominal, true_robot) -> None:
    q_nom = np.array([[0.3, 0.2, -0.5, 0.5, 0.5 * DEG, 0.1]])
    result = solve_joint_commands(nominal, true_robot, q_nom)
    assert result.position_error[0] < DEFAULT_POSITION_TOLERANCE  # solved, but joints 4 and 6 swing
    moves = np.rad2deg(np.abs(result.q_commands[0] - q_nom[0]))
    assert moves[3] > 5.0 and moves[5] > 5.0
    assert result.status_text[0].startswith("correction too large (max 5.000 deg): joint_4 moves")
    assert result.status[0].codes == (StatusCode.CORRECTION_TOO_LARGE,)
    large = result.status[0].reasons
    assert [(r.joint, r.name) for r in large] == [(j, f"joint_{j + 1}") for j in np.flatnonzero(moves > 5.0)]
    assert all(r.amount == pytest.approx(moves[r.joint] * DEG, rel=1e-12) and r.limit == 5.0 * DEG for r in large)
    assert result.status_text[0] == "correction too large (max 5.000 deg): " + ", ".join(
        f"joint_{j + 1} moves {moves[j]:.3f} deg" for j in np.flatnonzero(moves > 5.0)
    )
    assert solve_joint_commands(nominal, true_robot, q_nom, max_correction=np.inf).ok.all()


def test_a_prismatic_joint_is_reported_in_mm(table: MdhTable) -> None:
    # joint 1 made a slide (0 to 350 mm) with a 2 mm d1 error; the revolute joints are reported in deg
    slide = replace(table.links[0], joint_type="prismatic", q_min=0.0, q_max=0.35)
    nominal_table = replace(table, links=(slide, *table.links[1:]))
    calibrated_table = replace(nominal_table, links=(replace(slide, d=slide.d + 0.002), *table.links[1:]))
    nominal, calibrated = MdhRobot.from_table(nominal_table), MdhRobot.from_table(calibrated_table)
    q_nom = np.array([[0.0, 0.3, -0.5, 0.5, 0.7, 0.1], [0.1, 0.3, -0.5, 0.5, 0.7, 0.1]])
    result = solve_joint_commands(nominal, calibrated, q_nom)
    assert result.joint_types == ("prismatic",) + ("revolute",) * 5
    assert result.position_error.max() < DEFAULT_POSITION_TOLERANCE and result.ok.tolist() == [False, True]
    (below,) = result.status[0].reasons
    assert below.value == result.q_commands[0, 0] < 0.0 and below.limit == 0.0  # SI: metres
    assert result.status_text[0] == f"outside joint limits: joint_1 = {result.q_commands[0, 0] * 1e3:.3f} mm < 0.000 mm"
    # 0.3 mm on the slide, 0.3 mrad on the revolute joints: each bound in its own unit
    tight = solve_joint_commands(nominal, calibrated, q_nom[1:], max_correction=3e-4, max_prismatic_correction=3e-4)
    change = np.abs(tight.q_commands[0] - q_nom[1])
    units = [("mm", 1e3)] + [("deg", 180.0 / np.pi)] * 5
    far = np.flatnonzero(change > 3e-4)
    moves = [f"joint_{j + 1} moves {change[j] * units[j][1]:.3f} {units[j][0]}" for j in far]
    assert far[0] == 0 and len(far) > 1
    assert tight.status_text == ("correction too large (max 0.300 mm, 0.017 deg): " + ", ".join(moves),)
    assert tight.to_rows()[0]["status"] == tight.status_text[0]


def _deflection(q: np.ndarray) -> np.ndarray:
    """A smooth synthetic joint deflection [rad], about 0.1 deg at most."""
    compliance = np.array([1.0e-3, 2.0e-3, 1.5e-3, 5e-4, 5e-4, 3e-4])
    return compliance * np.sin(q + np.array([0.3, 1.1, -0.4, 0.0, 0.7, 0.2]))


def test_deflection_hook(nominal, true_robot, table) -> None:
    q_nom = _well_posed_poses(table, 40, seed=13)
    shapes: list[tuple[int, ...]] = []

    def recorded(q: np.ndarray) -> np.ndarray:
        shapes.append(q.shape)
        return _deflection(q)

    result = solve_joint_commands(nominal, true_robot, q_nom, deflection=recorded)
    assert result.ok.all() and shapes[0] == (40, 6) and all(s[1] == 6 for s in shapes)
    q_arm = result.q_commands + _deflection(result.q_commands)
    reached, promise = _fk(true_robot.table, q_arm), _fk(table, q_nom)
    assert np.linalg.norm(_point(reached) - _point(promise), axis=1).max() < 2e-7
    assert _angle(reached[:, :3, :3], promise[:, :3, :3]).max() <= DEFAULT_ORIENTATION_TOLERANCE
    # solved tightly, the deflected arm sits where the rigid solution puts it (same IK in q + dq)
    tight = {"position_tolerance": 1e-11, "orientation_tolerance": 1e-11}
    rigid = solve_joint_commands(nominal, true_robot, q_nom, **tight)
    flexible = solve_joint_commands(nominal, true_robot, q_nom, deflection=_deflection, **tight)
    assert rigid.ok.all() and flexible.ok.all()
    np.testing.assert_allclose(flexible.q_commands + _deflection(flexible.q_commands), rigid.q_commands, atol=1e-8)
    assert np.abs(flexible.q_commands - rigid.q_commands).max() > 1e-3
    with pytest.raises(CompensationError, match="deflection returned shape"):
        solve_joint_commands(nominal, true_robot, q_nom, deflection=lambda q: q[:, :3])


def test_error_jacobian_matches_finite_differences(true_robot, table, rng) -> None:
    qs = rng.uniform(table.lower_limits, table.upper_limits, size=(5, 6))
    targets = true_robot.flange_poses(qs + rng.normal(0.0, 0.2, size=qs.shape))  # rotation errors ~0.3 rad
    _, jac = error_and_jacobian(true_robot, qs, targets, None)
    h = 1e-6
    for j in range(6):
        step = np.zeros(6)
        step[j] = h
        plus = pose_error(true_robot.flange_poses(qs + step), targets)
        minus = pose_error(true_robot.flange_poses(qs - step), targets)
        np.testing.assert_allclose(jac[:, :, j], (plus - minus) / (2 * h), atol=1e-7)


def test_rpy_columns_match_scipy_extrinsic_xyz(rng) -> None:
    rotations = Rotation.random(200, random_state=rng)
    poses = np.tile(np.eye(4), (200, 1, 1))
    poses[:, :3, :3] = rotations.as_matrix()
    poses[:, :3, 3] = rng.uniform(-2.0, 2.0, size=(200, 3))
    columns = cartesian_target_columns(poses)
    assert list(columns) == ["x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg"]
    np.testing.assert_allclose(
        np.column_stack([columns["x_mm"], columns["y_mm"], columns["z_mm"]]), poses[:, :3, 3] * 1e3, atol=1e-9
    )
    angles = np.column_stack([columns["roll_deg"], columns["pitch_deg"], columns["yaw_deg"]])
    difference = (angles - rotations.as_euler("xyz", degrees=True) + 180.0) % 360.0 - 180.0
    assert np.abs(difference).max() < 1e-8
    single = cartesian_target_columns(poses[0])
    assert single["yaw_deg"].shape == (1,) and single["yaw_deg"][0] == pytest.approx(angles[0, 2])
    with pytest.raises(ValueError, match="shape"):
        cartesian_target_columns(np.eye(3))


def test_rows_and_read_only_result(nominal, true_robot, table) -> None:
    q_nom = np.deg2rad([[10.0, 20.0, -60.0, 30.0, 40.0, 5.0], [10.0, 20.0, -60.0, 30.0, 122.49, 5.0]])
    result = solve_joint_commands(nominal, true_robot, q_nom)
    rows = result.to_rows()
    assert len(rows) == 2 and list(rows[0])[:6] == [f"q{j}_deg" for j in range(1, 7)]
    assert list(rows[0])[6:] == [
        "x_mm",
        "y_mm",
        "z_mm",
        "roll_deg",
        "pitch_deg",
        "yaw_deg",
        "position_error_mm",
        "orientation_error_deg",
        "iterations",
        "status",
    ]
    assert rows[1]["q5_deg"] == pytest.approx(np.rad2deg(result.q_commands[1, 4]), abs=1e-12)
    assert rows[0]["z_mm"] == pytest.approx(_fk(table, result.q_commands[:1])[0, 2, 3] * 1e3, abs=1e-9)
    assert rows[0]["status"] == "ok" and rows[1]["status"] == result.status_text[1]
    assert result.status_text[1].startswith("outside joint limits: joint_5 = 122.5")  # Table 5 pushes q5 past 122.5 deg
    assert isinstance(rows[0]["iterations"], int)
    with pytest.raises(ValueError, match="read-only"):
        result.q_commands[0, 0] = 0.0
    with pytest.raises(ValueError, match="expected"):
        CompensationResult(
            q_nom,
            q_nom,
            result.cartesian_targets,
            result.position_error,
            result.orientation_error,
            result.iterations,
            (RowStatus(),),
            result.joint_names,
            result.joint_types,
        )
    with pytest.raises(ValueError, match="RowStatus"):
        replace(result, status=("ok", "ok"))


def test_bad_input_is_refused(nominal, table) -> None:
    q = np.zeros((2, 6))
    with pytest.raises(CompensationError, match=r"shape \(N, 6\), got \(2, 5\)"):
        solve_joint_commands(nominal, nominal, q[:, :5])
    with pytest.raises(CompensationError, match="not finite in row 1"):
        solve_joint_commands(nominal, nominal, np.array([[0.0] * 6, [np.nan] + [0.0] * 5]))
    with pytest.raises(CompensationError, match="tolerances must be positive"):
        solve_joint_commands(nominal, nominal, q, position_tolerance=0.0)
    renamed = replace(table, links=tuple(replace(link, joint_name=f"axis_{i}") for i, link in enumerate(table.links)))
    with pytest.raises(CompensationError, match="differ from calibrated"):
        solve_joint_commands(nominal, MdhRobot.from_table(renamed), q)
    empty = solve_joint_commands(nominal, nominal, np.empty((0, 6)))
    assert empty.q_commands.shape == (0, 6) and empty.status == () and empty.to_rows() == []
