"""Cartesian targets and paths (issue 22): poses sent to a nominal controller land on the simulated truth.

The truth is checked through an independent forward kinematics, a plain numpy
MD-H product, at the joints a simulated nominal controller solves from the
pose sent (its own IK, from the program's branch), deflected by the
simulation's true compliance. The full acceptance (300 poses, 1 m line,
400 mm circle, throughput) is ``scripts/bench_cartesian.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

from mdhcal import MdhRobot, MdhTable
from mdhcal.calibration import Calibration
from mdhcal.calibration._inverse_kinematics import solve
from mdhcal.calibration.arm import CalibratedArm
from mdhcal.calibration.cartesian import CartesianOptions, compensate_poses
from mdhcal.calibration.paths import correction_jumps, wrist_joint
from mdhcal.calibration.status import StatusCode
from mdhcal.exceptions import CompensationError
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify
from mdhcal.model.compliance import SIMULATOR_COMPLIANCE, deflection
from mdhcal.model.rotations import rot_x, rot_y, rot_z
from mdhcal.simulation import sample_poses, simulate_measurements, true_table

OFFSETS = np.array([[0.06, 0.04, 0.1], [-0.08, 0.07, 0.05], [0.02, -0.09, 0.12]])
COM = np.array([0.05, -0.03, 0.15])


def transform(xyz, rotation=None) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = np.eye(3) if rotation is None else rotation, xyz
    return out


WORK = transform([2.0, 0.0, 0.2], rot_z(np.radians(10.0)))
TOOL = transform([0.05, 0.0, 0.35], rot_y(np.radians(30.0)))
NEAR_WRIST = np.radians([0.0, 10.0, 10.0, 20.0, 8.0, 0.0])


def numpy_flange(table: MdhTable, q: np.ndarray) -> np.ndarray:
    """Independent FK: base . prod Rz(theta0 + q) Tz(d) Tx(a) Rx(alpha) Ry(beta) . tool, shape (M, 4, 4)."""

    def rx(t):
        c, s = np.cos(t), np.sin(t)
        return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])

    def ry(t):
        c, s = np.cos(t), np.sin(t)
        return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1.0]])

    def rz(t):
        c, s = np.cos(t), np.sin(t)
        return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])

    def shift(x, y, z):
        out = np.eye(4)
        out[:3, 3] = x, y, z
        return out

    out = []
    for row in np.atleast_2d(q):
        pose = np.array(table.base, dtype=float)
        for link, value in zip(table.links, row, strict=True):
            pose = pose @ rz(link.theta_offset + value) @ shift(0, 0, link.d) @ shift(link.a, 0, 0) @ rx(link.alpha)
            pose = pose @ ry(link.beta or 0.0)
        out.append(pose @ np.array(table.tool, dtype=float))
    return np.array(out)


@pytest.fixture(scope="module")
def cell(table: MdhTable):
    """Truth (true table, compliance) and a calibration identified with gravity columns at 0/105/210 kg."""
    rng = np.random.default_rng(3)
    nominal = MdhRobot.from_table(table, OFFSETS[0])
    true_tab = true_table(table, "table5")[0]
    true = nominal.with_table(true_tab)
    q = sample_poses(table, 150, rng)
    payload = np.resize([0.0, 105.0, 210.0], len(q))
    data = simulate_measurements(
        true, q, rng, target_offsets=OFFSETS, payload_kg=payload, compliance=SIMULATOR_COMPLIANCE, payload_com=COM
    )
    result = identify(build_identification_problem(nominal, data, target_offsets=OFFSETS, gravity=(2, 3)))
    calibration = Calibration.from_result(result)
    return nominal, true, true_tab, CalibratedArm.of(calibration)


def true_tcp(true: MdhRobot, true_tab: MdhTable, q: np.ndarray, payload: np.ndarray) -> np.ndarray:
    """Where the TRUE arm puts the TCP (work frame) at controller joints q: numpy FK of q + its true sag."""
    q_arm = q + deflection(true, q, SIMULATOR_COMPLIANCE, payload, COM)
    return np.linalg.inv(WORK) @ numpy_flange(true_tab, q_arm) @ TOOL


def controller(nominal: MdhRobot, sent: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """A nominal controller: its IK of the sent TCP poses from the program's branch."""
    found = solve(nominal, WORK @ sent @ np.linalg.inv(TOOL), seeds, None, 1e-10, 1e-10, 60)
    assert found.converged.all()
    return found.q


def errors(reached: np.ndarray, program: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position [mm] and angle [deg] of reached against programmed poses."""
    position = np.linalg.norm(reached[:, :3, 3] - program[:, :3, 3], axis=1) * 1e3
    relative = np.einsum("nji,njk->nik", program[:, :3, :3], reached[:, :3, :3])
    cosine = np.clip((np.trace(relative, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    return position, np.degrees(np.arccos(cosine))


def cell_program(nominal: MdhRobot, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """n TCP poses over the work object (tool down, tilted), with guesses 2 deg off their nominal solution."""
    rng = np.random.default_rng(seed)
    program = np.array(
        [
            transform(p, rot_z(a) @ rot_y(b) @ rot_x(np.pi))
            for p, a, b in zip(
                rng.uniform([-0.4, -0.5, 0.1], [0.4, 0.5, 0.6], (3 * n, 3)),
                rng.uniform(-1.0, 1.0, 3 * n),
                rng.uniform(-0.35, 0.35, 3 * n),
                strict=True,
            )
        ]
    )
    seeds = np.tile(np.radians([0.0, 20.0, -10.0, 0.0, 60.0, 0.0]), (3 * n, 1))
    found = solve(nominal, WORK @ program @ np.linalg.inv(TOOL), seeds, None, 1e-10, 1e-10, 100)
    table = nominal.table
    inside = np.all((found.q >= table.lower_limits) & (found.q <= table.upper_limits), axis=1)
    keep = np.flatnonzero(found.converged & inside)[:n]
    return program[keep], found.q[keep] + np.radians(rng.normal(0.0, 2.0, (len(keep), table.n_joints)))


def test_numpy_fk_is_the_model(table: MdhTable) -> None:
    q = sample_poses(table, 5, np.random.default_rng(0))
    assert np.allclose(numpy_flange(table, q), MdhRobot.from_table(table).flange_poses(q), atol=1e-12)


def test_sent_poses_land_on_the_true_robot(cell) -> None:
    nominal, true, true_tab, arm = cell
    program, guess = cell_program(nominal, 40, 5)
    payload = np.resize([0.0, 210.0], len(program))
    options = CartesianOptions(transform_base_to_work=WORK, transform_flange_to_tool=TOOL)
    done = compensate_poses(arm, program, payload_kg=payload, q_guess=guess, options=options)
    assert done.ok.all(), done.status_text
    q_controller = controller(nominal, done.poses_to_send, guess)
    assert np.abs(q_controller - done.q).max() < 1e-6  # same branch, same joints
    position, angle = errors(true_tcp(true, true_tab, q_controller, payload), program)
    assert position.max() < 0.02 and angle.max() < 0.002
    raw_position, _ = errors(true_tcp(true, true_tab, controller(nominal, program, guess), payload), program)
    assert raw_position.mean() > 0.5  # unfiltered, the program misses by millimetres
    assert done.position_error.max() < 1e-6 and done.orientation_error.max() < 1e-6  # predicted [m, rad]


def line(nominal: MdhRobot, centre_q: np.ndarray, direction, n: int) -> np.ndarray:
    """n TCP poses (work frame) 1 mm apart through the TCP pose at centre_q, orientation kept."""
    centre = np.linalg.inv(WORK) @ nominal.flange_poses(centre_q[None])[0] @ TOOL
    poses = np.repeat(centre[None], n, axis=0)
    poses[:, :3, 3] += np.outer((np.arange(n) - n // 2) * 1e-3, direction)
    return poses


def test_a_smooth_path_near_the_wrist_singularity_is_followed(cell) -> None:
    nominal, true, true_tab, arm = cell
    program = line(nominal, NEAR_WRIST, [0.0, 1.0, 0.0], 301)
    options = CartesianOptions(transform_base_to_work=WORK, transform_flange_to_tool=TOOL, path=True)
    guess = np.tile(NEAR_WRIST, (len(program), 1))
    done = compensate_poses(arm, program, payload_kg=210.0, q_guess=guess, options=options)
    assert done.ok.all(), done.status_text
    assert done.jump_rows == () and done.singular_rows == ()
    assert np.all(done.q[:, 4] > np.radians(3.0))  # one wrist branch, bent at least 3 deg
    assert np.abs(np.diff(done.q, axis=0)).max() < np.radians(0.5)  # continuous
    seeds = np.vstack([NEAR_WRIST, done.q[:-1]])
    position, _ = errors(
        true_tcp(true, true_tab, controller(nominal, done.poses_to_send, seeds), np.full(301, 210.0)), program
    )
    assert position.max() < 0.02


def test_a_path_through_the_wrist_singularity_is_named_not_flipped(cell) -> None:
    nominal, _, _, arm = cell
    crossing = np.radians([0.0, 10.0, 10.0, 0.0, 2.0, 0.0])
    centre = nominal.flange_poses(crossing[None])[0]
    program = line(nominal, crossing, (np.linalg.inv(WORK) @ centre)[:3, 0], 401)
    options = CartesianOptions(transform_base_to_work=WORK, transform_flange_to_tool=TOOL, path=True)
    done = compensate_poses(arm, program, q_guess=np.tile(crossing, (401, 1)), options=options)
    assert len(done.singular_rows) > 0
    assert not done.ok[list(done.singular_rows)].any()
    codes = {code for s in done.status for code in s.codes}
    assert StatusCode.WRIST_SINGULARITY in codes
    sent = done.ok
    assert np.all(np.sin(done.q[sent, 4]) * np.sin(done.q[0, 4]) > 0.0)  # no ok row on the other wrist branch


def test_unreachable_and_bad_frames(cell) -> None:
    nominal, _, _, arm = cell
    far = transform([5.0, 0.0, 1.0], rot_x(np.pi))
    done = compensate_poses(arm, far)
    assert not done.ok[0] and StatusCode.UNREACHABLE in done.status[0].codes
    assert "unreachable by the nominal model" in done.status_text[0]
    sheared = np.eye(4)
    sheared[0, 1] = 0.1
    with pytest.raises(CompensationError, match="work frame must be a 4x4 rigid"):
        compensate_poses(arm, far, options=CartesianOptions(transform_base_to_work=sheared))
    with pytest.raises(CompensationError, match="every joint, or NaN"):
        compensate_poses(arm, far, q_guess=[[0.0, np.nan, 0.0, 0.0, 0.5, 0.0]])


def test_a_correction_jump_is_flagged_and_a_smooth_one_not() -> None:
    s = np.linspace(0.0, 1.0, 200)
    smooth = np.column_stack([1e-3 * np.sin(3 * s), 2e-3 * s**2, np.zeros_like(s)])
    departure, bound = correction_jumps(smooth)
    assert departure.max() < bound
    jumped = smooth.copy()
    jumped[120:, 1] += 1e-3
    departure, bound = correction_jumps(jumped)
    assert np.argmax(departure) == 120 and departure[120] > bound


def test_the_shipped_arm_has_a_spherical_wrist(table: MdhTable) -> None:
    assert wrist_joint(table) == 4


def test_rows_without_a_guess_follow_the_previous_solution(cell) -> None:
    nominal, true, true_tab, arm = cell
    program, guess = cell_program(nominal, 6, 8)
    options = CartesianOptions(transform_base_to_work=WORK, transform_flange_to_tool=TOOL)
    partial = guess.copy()
    partial[1:] = np.nan  # the first row from its guess, the others each from the row before
    done = compensate_poses(arm, program, q_guess=partial, options=options)
    assert done.ok.all(), done.status_text
    assert np.all(np.sin(done.q[:, 4]) > 0.0)  # the first row's wrist branch throughout
    position, angle = errors(
        true_tcp(true, true_tab, controller(nominal, done.poses_to_send, done.q), np.zeros(6)), program
    )
    assert position.max() < 0.02 and angle.max() < 0.002
    home = compensate_poses(arm, program[:1], options=options)  # no guess at all: from the home (wrist at +30 deg)
    assert home.ok[0] and np.sin(home.q[0, 4]) > 0.0


def _one_row_at_a_time(robot: MdhRobot, targets: np.ndarray, guess: np.ndarray, home: np.ndarray):
    """The definition of the chained seeds, row by row: the guess, else the last converged solution, else home."""
    q, converged, previous = np.zeros_like(guess), np.zeros(len(guess), dtype=bool), home
    for k in range(len(targets)):
        seed = guess[k] if np.all(np.isfinite(guess[k])) else previous
        one = solve(robot, targets[k : k + 1], seed[None], None, 1e-7, 1e-7, 60)
        q[k], converged[k] = one.q[0], one.converged[0]
        previous = q[k] if converged[k] else previous
    return q, converged


@pytest.mark.parametrize("kind", ["program", "random"])
def test_rows_without_a_guess_are_solved_in_batches_as_one_row_at_a_time(table: MdhTable, kind: str) -> None:
    """A program that changes wrist branch, with guessed and unreachable rows among it; and random poses."""
    from mdhcal.calibration._inverse_kinematics import solve_chained

    robot = MdhRobot.from_table(table, OFFSETS[0])
    n, rng = 200, np.random.default_rng(4)
    if kind == "program":
        phase = np.linspace(0.0, 2.0 * np.pi, n)[:, None] * np.arange(1, 7) / 3.0
        q = np.radians([10.0, -30.0, 40.0, 5.0, 40.0, 0.0]) + np.radians(60.0) * np.sin(phase)
    else:
        q = rng.uniform(table.lower_limits, table.upper_limits, size=(n // 8, table.n_joints))
    targets = robot.flange_poses(q)
    targets[7, :3, 3] += [5.0, 0.0, 0.0]  # out of reach: its solve fails, the next row starts from row 6
    guess = np.full(q.shape, np.nan)
    guess[[50 % len(q), 120 % len(q)]] = q[[50 % len(q), 120 % len(q)]] + 0.01
    home = np.radians([0.0, 0.0, 0.0, 0.0, 30.0, 0.0])
    expected_q, expected_converged = _one_row_at_a_time(robot, targets, guess, home)
    found, _ = solve_chained(robot, targets, guess, home, 1e-7, 1e-7, 60)
    np.testing.assert_array_equal(found.converged, expected_converged)
    assert not found.converged[7] and found.converged.sum() > len(q) // 2
    reached, wanted = robot.flange_poses(found.q), robot.flange_poses(expected_q)
    ok = expected_converged
    np.testing.assert_allclose(reached[ok][:, :3, 3], wanted[ok][:, :3, 3], rtol=0, atol=1e-9)
    np.testing.assert_allclose(found.q[ok], expected_q[ok], rtol=0, atol=1e-9)  # the same branch, row by row
    if kind == "program":
        assert len(np.unique(np.sign(np.sin(found.q[ok, 4])))) == 2  # the wrist changes branch on the way


def test_an_unreachable_path_point_does_not_flag_its_neighbours(cell) -> None:
    nominal, _, _, arm = cell
    program = line(nominal, NEAR_WRIST, [0.0, 1.0, 0.0], 21)
    program[0, 0, 3] += 5.0  # 5 m away
    options = CartesianOptions(transform_base_to_work=WORK, transform_flange_to_tool=TOOL, path=True)
    done = compensate_poses(arm, program, q_guess=np.tile(NEAR_WRIST, (21, 1)), options=options)
    assert done.status[0].codes == (StatusCode.UNREACHABLE,)
    assert done.ok[1:].all(), done.status_text
    assert done.jump_rows == ()
