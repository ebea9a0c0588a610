"""Cartesian targets and paths (issue 22, acceptance): poses sent through a nominal controller land on the truth.

A simulated KR210 (Table 5 errors, sigma 0.01 mm, joint compliance c2 = 5e-8, c3 = 1e-7 rad/(N m), payload
centre of mass (50, -30, 150) mm) is identified with gravity columns (``identify --gravity 2,3``) from
poses at 0, 105 and 210 kg, seen through a nest of three spheres. Then:

- Cartesian: 300 TCP poses on a work object 2 m in front of the robot, a 350 mm tool tilted by 30 deg, at 0
  and 210 kg, each with a joint guess (the branch). :func:`mdhcal.calibration.cartesian.compensate_poses` gives
  the pose to send; a simulated nominal controller solves it with the nominal model from the guess, and the
  TRUE robot (true table and compliance) at those joints is compared with the program. Target: 0.02 mm,
  0.002 deg; the unfiltered program (the raw pose sent) is printed beside it. Throughput on one core: 5,000
  poses/s (run with OMP_NUM_THREADS=1).
- Paths: a 1 m straight line and a 400 mm circle at 1 mm spacing through a region where the wrist is bent
  a few degrees only: no branch change, no flagged step, every point within 0.02 mm. A line through the
  wrist singularity must be named.

    OMP_NUM_THREADS=1 python scripts/bench_cartesian.py [--poses 300] [--seed 0]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import mdhcal
from mdhcal.calibration import Calibration
from mdhcal.calibration._inverse_kinematics import solve
from mdhcal.calibration.arm import CalibratedArm
from mdhcal.calibration.cartesian import CartesianOptions, compensate_poses, rotation_angles
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify
from mdhcal.model.compliance import SIMULATOR_COMPLIANCE, deflection
from mdhcal.model.robot import MdhRobot
from mdhcal.model.rotations import rot_x, rot_y, rot_z, transform_from_xyz_rpy
from mdhcal.simulation import sample_poses, simulate_measurements, true_table

OFFSETS = np.array([[0.06, 0.04, 0.1], [-0.08, 0.07, 0.05], [0.02, -0.09, 0.12]])  # [m] sphere nest
COM = np.array([0.05, -0.03, 0.15])  # [m] payload centre of mass in the flange frame
WORK = transform_from_xyz_rpy([2.0, 0.0, 0.2], [0.0, 0.0, np.radians(10.0)])  # base -> work, 2 m in front
TOOL = transform_from_xyz_rpy([0.05, 0.0, 0.35], [0.0, np.radians(30.0), 0.0])  # flange -> TCP, tilted
TARGET_MM, TARGET_DEG = 0.02, 0.002


def calibrated_cell(seed: int, n_poses: int = 240):
    """The truth (nominal robot, true robot) and a calibration identified with gravity columns."""
    table = mdhcal.load_default_table()
    rng = np.random.default_rng(seed)
    nominal = MdhRobot.from_table(table, OFFSETS[0])
    true = nominal.with_table(true_table(table, "table5")[0])
    q = sample_poses(table, n_poses, rng)
    payload = np.resize([0.0, 105.0, 210.0], n_poses)
    data = simulate_measurements(
        true, q, rng, target_offsets=OFFSETS, payload_kg=payload, compliance=SIMULATOR_COMPLIANCE, payload_com=COM
    )
    result = identify(build_identification_problem(nominal, data, target_offsets=OFFSETS, gravity=(2, 3)))
    return nominal, true, Calibration.from_result(result)


def true_tcp(true: MdhRobot, q: np.ndarray, payload: np.ndarray) -> np.ndarray:
    """Where the true arm puts the TCP (work frame) at controller joints q, deflected by its compliance."""
    q_arm = q + deflection(true, q, SIMULATOR_COMPLIANCE, payload, COM)
    return np.linalg.inv(WORK) @ true.flange_poses(q_arm) @ TOOL


def controller(nominal: MdhRobot, sent: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """The nominal controller: its own IK of the sent TCP poses, from the program's branch (the seeds)."""
    flange = WORK @ sent @ np.linalg.inv(TOOL)
    return solve(nominal, flange, seeds, None, 1e-9, 1e-9, 60).q


def landing(true, q, payload, program) -> tuple[np.ndarray, np.ndarray]:
    """Position [mm] and angle [deg] errors of the true TCP against the program."""
    reached = true_tcp(true, q, payload)
    position = np.linalg.norm(reached[:, :3, 3] - program[:, :3, 3], axis=1) * 1e3
    return position, np.degrees(rotation_angles(reached[:, :3, :3], program[:, :3, :3]))


def cell_program(nominal: MdhRobot, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """n TCP poses on the work object (tool pointing down, tilted up to 20 deg), with the joint guesses a CAM
    tool would give (the nominal solution from a shoulder-front, elbow-up seed, off by 2 deg per joint)."""
    m = 2 * n
    position = rng.uniform([-0.4, -0.5, 0.1], [0.4, 0.5, 0.6], (m, 3))
    angles = zip(rng.uniform(-1.0, 1.0, m), rng.uniform(-0.35, 0.35, m), strict=True)
    program = np.tile(np.eye(4), (m, 1, 1))
    program[:, :3, :3] = [rot_z(yaw) @ rot_y(tilt) @ rot_x(np.pi) for yaw, tilt in angles]
    program[:, :3, 3] = position
    seed = np.tile(np.radians([0.0, 20.0, -10.0, 0.0, 60.0, 0.0]), (m, 1))
    found = solve(nominal, WORK @ program @ np.linalg.inv(TOOL), seed, None, 1e-9, 1e-9, 100)
    table = nominal.table
    inside = np.all((found.q >= table.lower_limits) & (found.q <= table.upper_limits), axis=1)
    keep = np.flatnonzero(found.converged & inside)[:n]
    if len(keep) < n:
        raise RuntimeError(f"only {len(keep)} poses in the cell")
    guess = found.q[keep] + np.radians(rng.normal(0.0, 2.0, size=(n, table.n_joints)))
    return program[keep], guess


def cartesian(nominal, true, calibration, n: int, seed: int) -> None:
    program, guess = cell_program(nominal, n, np.random.default_rng(seed + 100))
    payload = np.resize([0.0, 210.0], n)
    options = CartesianOptions(transform_base_to_work=WORK, transform_flange_to_tool=TOOL)
    start = time.perf_counter()
    arm = CalibratedArm.of(calibration)  # the models, built once
    built = time.perf_counter() - start
    compensate_poses(arm, program[:10], payload_kg=payload[:10], q_guess=guess[:10], options=options)
    start, cpu = time.perf_counter(), time.process_time()
    done = compensate_poses(arm, program, payload_kg=payload, q_guess=guess, options=options)
    elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu
    ok = done.ok
    filtered = landing(true, controller(nominal, done.poses_to_send[ok], guess[ok]), payload[ok], program[ok])
    raw = landing(true, controller(nominal, program[ok], guess[ok]), payload[ok], program[ok])
    print(f"Cartesian: {n} TCP poses, work frame 2 m in front, 350 mm tool tilted 30 deg, 0/210 kg")
    print(f"  rows ok: {ok.sum()} of {n}; refused: {sorted(set(t for t, o in zip(done.status_text, ok) if not o))}")
    for kg in (0.0, 210.0):
        rows = payload[ok] == kg
        print(
            f"  {kg:>5.0f} kg  filtered: max {filtered[0][rows].max():.4f} mm / {filtered[1][rows].max():.5f} deg"
            f"   unfiltered: max {raw[0][rows].max():.3f} mm / {raw[1][rows].max():.4f} deg"
        )
    verdict = "ok" if filtered[0].max() < TARGET_MM and filtered[1].max() < TARGET_DEG else "MISSED"
    print(f"  target {TARGET_MM} mm / {TARGET_DEG} deg: {verdict}")
    rate = n / cpu
    print(
        f"  throughput: {rate:,.0f} poses/s of CPU time on one core ({cpu * 1e3:.1f} ms CPU, {elapsed * 1e3:.1f} ms"
        f" wall on a shared machine; models built once in {built * 1e3:.0f} ms), target 5,000:"
        f" {'ok' if rate >= 5000 else 'MISSED'}"
    )


def path_poses(centre_q, kind: str, nominal: MdhRobot) -> np.ndarray:
    """TCP poses (work frame) of a 1 m line or a 400 mm circle at 1 mm spacing, orientation of ``centre_q``."""
    centre = np.linalg.inv(WORK) @ nominal.flange_poses(centre_q[None])[0] @ TOOL
    if kind == "line":
        s = np.arange(-500.0, 500.5, 1.0) * 1e-3
        offsets = np.outer(s, [0.0, 1.0, 0.0])
    else:
        angle = np.arange(0.0, 2 * np.pi, 1e-3 / 0.2)
        offsets = 0.2 * np.column_stack([np.cos(angle) - 1.0, np.sin(angle), np.zeros_like(angle)])
    poses = np.repeat(centre[None], len(offsets), axis=0)
    poses[:, :3, 3] += offsets
    return poses


def paths(nominal, true, calibration) -> None:
    print("Paths at 1 mm spacing, 210 kg")
    options = CartesianOptions(transform_base_to_work=WORK, transform_flange_to_tool=TOOL, path=True)
    calibration = CalibratedArm.of(calibration)
    near = np.radians([0.0, 10.0, 10.0, 20.0, 8.0, 0.0])  # the wrist bent 8 deg at the middle
    for kind in ("line", "circle"):
        program = path_poses(near, kind, nominal)
        start = time.perf_counter()
        done = compensate_poses(
            calibration, program, payload_kg=210.0, q_guess=near[None].repeat(len(program), 0), options=options
        )
        elapsed = time.perf_counter() - start
        ok = done.ok
        seeds = np.vstack([near, done.q[:-1]])
        position, angle = landing(
            true, controller(nominal, done.poses_to_send, seeds), np.full(len(program), 210.0), program
        )
        wrist = np.degrees(np.abs(done.q[:, 4]))
        print(
            f"  {kind:<6} {len(program)} points: ok {ok.sum()}, jumps {len(done.jump_rows)},"
            f" singular {len(done.singular_rows)},"
            f" |q5| {wrist.min():.1f}-{wrist.max():.1f} deg, max {position.max():.4f} mm / {angle.max():.5f} deg"
            f" ({elapsed:.2f} s) {'ok' if ok.all() and position.max() < TARGET_MM else 'MISSED'}"
        )
    crossing = np.radians([0.0, 10.0, 10.0, 0.0, 2.0, 0.0])
    centre = np.linalg.inv(WORK) @ nominal.flange_poses(crossing[None])[0] @ TOOL
    program = np.repeat(centre[None], 401, axis=0)
    program[:, :3, 3] += np.outer(np.arange(-200.0, 200.5, 1.0) * 1e-3, centre[:3, 0])
    done = compensate_poses(
        calibration, program, payload_kg=210.0, q_guess=crossing[None].repeat(401, 0), options=options
    )
    named = done.singular_rows
    print(
        f"  crossing line 401 points: singular rows {named[0] if named else '-'}..{named[-1] if named else '-'} "
        f"({len(named)}), refused {int((~done.ok).sum())}: {'named' if named else 'MISSED'}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    nominal, true, calibration = calibrated_cell(args.seed)
    cartesian(nominal, true, calibration, args.poses, args.seed)
    paths(nominal, true, calibration)


if __name__ == "__main__":
    main()
