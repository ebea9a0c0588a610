"""Throughput of ``mdhcal compensate`` end to end: read the targets file, solve, judge, write the CSV.

    python scripts/bench_compensate.py [--targets 10000 100000] [--cartesian] [--seed 1]

Nominal program: uniform random joint targets inside the limits (singular and
out-of-reach poses included, so some rows are rightly not ok), written as a
targets CSV. The calibration is the nominal arm with the paper's Table 5
errors, measured point at (60, 40, 100) mm in the flange. For each size the
library path of the command is timed stage by stage (``load_targets``,
``compensate``, ``Commands.csv_text``, the file write), in CPU seconds of this
process (the figure that does not depend on what else the machine runs) and in
wall seconds; the target of issue 21 is at least 20,000 targets/s at 100,000
targets. ``--cartesian`` times the Cartesian path too (``mdhcal.workflow.compensate_poses``
on TCP poses with a joint guess per row, the nominal flange poses of the same
targets); ``--no-guess`` leaves the joint guesses out, so that each row starts from the row
before it, and adds a smooth program (a sinusoidal sweep of every joint) beside the random
targets, whose rows do not follow each other. Then the accuracy of the ok rows, rigid and with a synthetic
gravity-compliance deflection hook (dq = c tau_gravity(q)).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path

import numpy as np

from mdhcal import MdhRobot, load_default_table
from mdhcal.calibration import Calibration
from mdhcal.calibration.compensation import CompensationResult, Deflection, solve_joint_commands
from mdhcal.identification.parameters import ParameterSet
from mdhcal.measurements.targets import targets_csv
from mdhcal.model.rotations import matrices_to_rpy
from mdhcal.simulation import PAPER_TABLE5_MM_DEG
from mdhcal.workflow import compensate_poses, load_poses
from mdhcal.workflow.commands import compensate, load_targets

TARGET_OFFSET = (0.06, 0.04, 0.1)  # [m]
COMPLIANCE = 2e-7  # [rad/(N m)] per joint, for the deflection run
GOAL = 20_000  # targets/s at 100,000 targets (issue 21)


def _timed(stages: dict[str, tuple[float, float]], name: str, job: Callable[[], object]) -> object:
    """Run ``job``; add its (CPU, wall) seconds to ``stages[name]``."""
    cpu, wall = time.process_time(), time.perf_counter()
    out = job()
    stages[name] = (time.process_time() - cpu, time.perf_counter() - wall)
    return out


def _print_stages(label: str, n: int, stages: dict[str, tuple[float, float]]) -> float:
    """One line per stage and the total; the CPU throughput [targets/s]."""
    cpu, wall = (sum(s[i] for s in stages.values()) for i in (0, 1))
    parts = ", ".join(f"{name} {c:.2f}" for name, (c, _) in stages.items())
    rate = n / cpu
    print(f"{label}, {n:,} targets: {rate:,.0f} targets/s CPU ({cpu:.2f} s: {parts}); wall {wall:.2f} s")
    return rate


def joint_path(calibration: Calibration, folder: Path, q: np.ndarray) -> float:
    """Time the joint-target path of ``mdhcal compensate --targets``; its CPU throughput."""
    table = calibration.nominal_table
    source = folder / f"targets_{len(q)}.csv"
    source.write_text(targets_csv(table, q, [f"p{k}" for k in range(len(q))]), encoding="utf-8")
    stages: dict[str, tuple[float, float]] = {}
    targets = _timed(stages, "read", lambda: load_targets(source, table))
    commands = _timed(stages, "solve", lambda: compensate(calibration, targets))
    text = _timed(stages, "format", commands.csv_text)
    _timed(stages, "write", lambda: (folder / "commands.csv").write_text(text, encoding="utf-8"))
    rate = _print_stages("joint targets", len(q), stages)
    print(f"  ok: {commands.n_ok:,} of {len(q):,}")
    return rate


def cartesian_path(calibration: Calibration, folder: Path, q: np.ndarray, guesses: bool = True, label="") -> None:
    """Time ``mdhcal compensate --poses`` on the nominal flange poses of ``q``, each with ``q`` as its guess
    (or with none)."""
    poses = calibration.nominal_robot().flange_poses(q)
    position = poses[:, :3, 3] * 1e3
    rpy = np.rad2deg(matrices_to_rpy(poses[:, :3, :3]))
    header = "pose,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg"
    header += "".join(f",q{j + 1}_deg" for j in range(len(q[0]))) if guesses else ""
    rows = np.column_stack([position, rpy, np.rad2deg(q)] if guesses else [position, rpy])
    lines = [f"p{k}," + ",".join(repr(v) for v in row) for k, row in enumerate(rows.tolist())]
    source = folder / f"poses_{len(q)}.csv"
    source.write_text(header + "\n" + "\n".join(lines) + "\n", encoding="utf-8")
    stages: dict[str, tuple[float, float]] = {}

    def solve():
        commands = compensate_poses(calibration, load_poses(source, calibration.nominal_table))
        return commands.result, commands.csv_text()

    result, text = _timed(stages, "read+solve+format", solve)
    _timed(stages, "write", lambda: (folder / "poses_out.csv").write_text(text, encoding="utf-8"))
    _print_stages(f"TCP poses{label}", len(q), stages)
    print(f"  ok: {int(np.count_nonzero(result.ok)):,} of {len(q):,}")


def _accuracy(
    label: str, result: CompensationResult, nominal: MdhRobot, calibrated: MdhRobot, deflection: Deflection | None
) -> None:
    """Print status counts and the accuracy of the ok rows (measured point, orientation)."""
    n = len(result.status)
    print(f"{label}: ok {result.n_ok} / {n}; mean iterations {result.iterations.mean():.2f}")
    for code, count in Counter(code for s in result.status if not s.ok for code in s.codes).most_common():
        print(f"  not ok, {code.value}: {count}")
    ok = result.ok
    q_arm = result.q_commands if deflection is None else result.q_commands + deflection(result.q_commands)
    miss = np.linalg.norm(calibrated.measured_points(q_arm) - nominal.measured_points(result.q_nominal), axis=1)
    print(f"  ok rows, measured point error: max {miss[ok].max() * 1e3:.2e} mm, mean {miss[ok].mean() * 1e3:.2e} mm")
    print(f"  ok rows, flange orientation error: max {np.rad2deg(result.orientation_error[ok].max()):.2e} deg")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, nargs="+", default=[10_000, 100_000])
    parser.add_argument("--cartesian", action="store_true", help="time the TCP-pose path too")
    parser.add_argument("--no-guess", action="store_true", help="with --cartesian: TCP poses without joint guesses")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)

    table = load_default_table()
    params = ParameterSet.kinematic(table)
    errors = params.from_dict(PAPER_TABLE5_MM_DEG, display_units=True)
    n_params = len(params)
    calibration = Calibration(table, params, errors, np.zeros(n_params), ("identified",) * n_params, [TARGET_OFFSET])
    nominal, calibrated = calibration.nominal_robot(), calibration.corrected_robot()
    rng = np.random.default_rng(args.seed)
    print(f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}, load average {os.getloadavg()[0]:.1f}")
    rates = {}
    with tempfile.TemporaryDirectory() as folder:
        for n in args.targets:
            q = rng.uniform(table.lower_limits, table.upper_limits, size=(n, table.n_joints))
            rates[n] = joint_path(calibration, Path(folder), q)
            if args.cartesian:
                cartesian_path(calibration, Path(folder), q, not args.no_guess, " (random)" if args.no_guess else "")
            if args.cartesian and args.no_guess:
                phase = np.linspace(0.0, 2.0 * np.pi, n)[:, None] * np.arange(1, 7) / 3.0
                program = np.radians([10.0, -30.0, 40.0, 5.0, 40.0, 0.0]) + np.radians(60.0) * np.sin(phase)
                cartesian_path(calibration, Path(folder), program, False, " (smooth program)")
    largest = max(rates)
    verdict = "ok" if rates[largest] >= GOAL else "BELOW"
    print(f"at {largest:,} targets: {rates[largest]:,.0f} targets/s CPU (goal >= {GOAL:,} at 100,000: {verdict})")

    q = rng.uniform(table.lower_limits, table.upper_limits, size=(min(args.targets), table.n_joints))
    _accuracy("rigid", solve_joint_commands(nominal, calibrated, q), nominal, calibrated, None)

    def deflection(q: np.ndarray) -> np.ndarray:
        return COMPLIANCE * calibrated.gravity_torques(q)

    flexible = solve_joint_commands(nominal, calibrated, q, deflection=deflection)
    _accuracy("with gravity deflection hook", flexible, nominal, calibrated, deflection)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
