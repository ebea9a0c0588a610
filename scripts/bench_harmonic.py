"""Acceptance of the harmonic joint errors in simulation: recovery, and ``--select cv`` choosing them or not.

    python scripts/bench_harmonic.py              # 10 seeds (a few minutes)
    python scripts/bench_harmonic.py --seeds 3

Each seed draws a harmonic truth, each term of 20 to 60 urad and either sign (the issue's range),
on top of the paper's Table 5 errors; sigma 0.01 mm: reducer cyclic errors on joints 1 and 3 (two
of the four terms h<j>_s1, _c1, _s2, _c2 each), and on joint 2 a counterbalance beyond the links'
gravity (h2_s2 and h2_c2: the first harmonic of q2 is what joint 2's gravity columns already are,
:func:`mdhcal.identification.harmonic.harmonic_base`, and over joint 2's 135 deg range it correlates
0.99 with dtheta2 and the second harmonic: a std of 6 to 18 urad from 200 poses).

- Recovery: 800 poses, ``kinematic`` plus the harmonic terms of joints 1 and 3 and joint 2's
  second harmonic identified; every true term must come back within 10 % of its value.
- Choice: 50 identification poses; ``--select cv``'s code
  (:func:`mdhcal.workflow.choose_parameters`, the harmonic families offered beside the others)
  must choose a model with harmonic terms when the truth has them, and none when it has not
  (the truths of scripts/bench_select.py: geometric, + gravity deflection, + scale errors).

The issue asks: recovered within 10 %, chosen when present and not chosen when absent in at least
9 of 10 seeds each.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core, as scripts/bench_select.py
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402  (the thread count must be set before numpy loads)
import time  # noqa: E402

import numpy as np  # noqa: E402

OFFSET = np.array([0.06, 0.04, 0.1])  # [m]
TERMS = ("s1", "c1", "s2", "c2")


def harmonic_truth(seed: int) -> dict[str, float]:
    """Two terms of joints 1 and 3, the second harmonic of joint 2; 20 to 60 urad, random sign: name -> [rad]."""
    rng = np.random.default_rng(1000 + seed)
    names = [f"h{joint}_{term}" for joint in (1, 3) for term in rng.choice(TERMS, size=2, replace=False)]
    names += ["h2_s2", "h2_c2"]
    return {name: float(rng.choice([-1.0, 1.0]) * rng.uniform(20e-6, 60e-6)) for name in sorted(names)}


def recovered_columns():
    """The columns of the recovery: Eq. (4)'s, the harmonic terms of joints 1 and 3, joint 2's second harmonic."""
    from mdhcal.identification.harmonic import harmonic_parameters
    from mdhcal.identification.parameters import ParameterSet
    from mdhcal.resources import load_default_table

    harmonic = harmonic_parameters((1, 3)) + harmonic_parameters((2,), ("s2", "c2"))
    return ParameterSet.kinematic(load_default_table()) + harmonic


def harmonic_cell(seed: int, n: int):
    """Nominal robot and ``n`` poses of the Table 5 robot with the seed's harmonic errors."""
    from mdhcal.model.robot import MdhRobot
    from mdhcal.resources import load_default_table
    from mdhcal.simulation import sample_poses, simulate_measurements, true_table

    table = load_default_table()
    true, _, _ = true_table(table, "table5")
    nominal = MdhRobot.from_table(table, OFFSET)
    rng = np.random.default_rng(seed)
    q = sample_poses(table, n, rng, robot=nominal)
    return nominal, simulate_measurements(nominal.with_table(true), q, rng, harmonic=harmonic_truth(seed))


def recovery(seed: int, n: int = 800) -> dict[str, tuple[float, float]]:
    """Name -> (true, identified) [rad] of the true harmonic terms, from ``n`` poses."""
    from mdhcal.identification import identify
    from mdhcal.identification.problem import build_identification_problem

    nominal, data = harmonic_cell(seed, n)
    result = identify(build_identification_problem(nominal, data, recovered_columns()))
    values = dict(zip(result.parameters.names, result.values))
    return {name: (value, values[name]) for name, value in harmonic_truth(seed).items()}


def chosen_harmonics(truth: str, seed: int) -> tuple[str, tuple[str, ...], int, float]:
    """The chosen model's name, its harmonic columns, its number of gravity columns, the choice's CPU time [s]."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    import bench_select
    from mdhcal.identification import IdentificationOptions
    from mdhcal.workflow import choose_parameters

    if truth == "harmonic":
        nominal, data = harmonic_cell(seed, 50)
    else:
        nominal, data, _ = bench_select.cell(truth, seed)
    cpu = time.process_time()
    choice = choose_parameters(nominal, data, IdentificationOptions())
    cpu = time.process_time() - cpu
    chosen = choice.best.parameters
    return choice.best.name, tuple(chosen.group("harmonic").names), len(chosen.group("gravity")), cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    args = parser.parse_args()
    within = 0
    for seed in range(args.seeds):
        pairs = recovery(seed)
        worst = max(abs(found / true - 1.0) for true, found in pairs.values())
        within += worst <= 0.1
        terms = ", ".join(f"{n} {t * 1e6:+.1f}/{f * 1e6:+.1f}" for n, (t, f) in pairs.items())
        print(f"recovery seed {seed}: worst {100 * worst:.1f} %  (true/identified urad: {terms})", flush=True)
    print(f"recovery: every true term within 10 % in {within} of {args.seeds} seeds (800 poses, sigma 0.01 mm)\n")
    for truth in ("harmonic", "geometric", "gravity", "scale"):
        right, cpus = 0, []
        for seed in range(args.seeds):
            name, harmonics, n_gravity, cpu = chosen_harmonics(truth, seed)
            right += bool(harmonics) == (truth == "harmonic")
            cpus.append(cpu)
            print(
                f"{truth:9s} seed {seed}: {name:48s} {cpu:4.1f} s  {n_gravity:2d} gravity columns, "
                f"harmonic: {', '.join(harmonics) or '-'}",
                flush=True,
            )
        verb = "holds harmonic columns" if truth == "harmonic" else "holds none"
        print(f"{truth}: the chosen model {verb} in {right} of {args.seeds} seeds (CPU {max(cpus):.1f} s at most)\n")


if __name__ == "__main__":
    main()
