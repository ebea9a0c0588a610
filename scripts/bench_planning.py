"""Does ``mdhcal plan-poses`` pay? Planned poses against random ones from the planner's own pool, judged at exact poses.

    python scripts/bench_planning.py [--truths 6] [--poses 25] [--pool 5000] [--repeats 10]
                                     [--noise-mm 0.01,0.03] [--errors random|table5] [--tracker]
                                     [--cases default,rmse,working] [--cell-poses 40] [--validation 300]
                                     [--sizes 15,20,25,30,50] [--pools 2000,5000,20000]

What a user does, step by step, for each of ``--truths`` hidden truths (truth k: seed k):
- ``plan-poses --n 25 --seed k`` plans: :func:`mdhcal.workflow.planning.plan_poses`, the command's own
  library call with its defaults (pool of 5000 candidates, tracker noise 0.01 mm, no tracker check, base
  frame; with ``--tracker`` the tracker of ``mdhcal simulate`` at (-3759, 1368, 500) mm, the sphere facing it
  within 30 deg and in its line of sight, tracker-frame data, the registration and the sphere offset
  identified). The random comparison set is the one ``plan-poses`` itself prints beside the plan: as many
  poses drawn at random from the same pool (:attr:`PlannedPoses.random_q`).
- The truth: a random MD-H error vector (0.5 mm on lengths, 0.05 deg on angles, the simulator's
  ``--errors random``), not the paper's Table 5 (``--errors table5`` for that); the tracker noise per axis
  is drawn uniformly in ``--noise-mm`` (0.01 to 0.03 mm).
- Both sets are measured on the true robot ``--repeats`` times (fresh noise each time) and identified with
  identify's defaults; the calibrated model is judged by its comprehensive error (RMS of the 3-D error) at
  ``--validation`` exact poses: other draws of the whole workspace (the sampler of ``mdhcal simulate``), or
  for the case ``working`` other poses of the work cell (flange within x 1.2-2.2 m, |y| < 0.6 m,
  z 0.3-1.5 m) whose ``--cell-poses`` poses were given to ``plan-poses --working``.

The cases: ``default`` is ``plan-poses`` without a criterion (``d``, D-optimal, when no --working file is
given), ``rmse`` is ``--criterion rmse`` over a workspace sample, ``working`` is ``--working cell.csv``
(criterion rmse). Printed per case: each truth's measured RMSE of the two sets (averaged over the noise
draws) beside the Cramer-Rao prediction (sqrt(3) sigma sqrt(trace(G M^-1)) at the validation poses,
:mod:`mdhcal.analysis.working`); the mean ratio planned / random and the truths where the plan is better,
measured and predicted; the predicted ratio against the mean of 200 random sets of the pool (the expected
ratio); and, by a Monte Carlo of the linear model (each identification's error is a Gaussian quadratic form),
the chance that a reviewer who draws one noise sample per set (or ``--repeats``) sees at most 0.85x and
better in at least 5 of 6. Then (``--sizes``, ``--pools``) the predicted expected ratio for other pose
counts and pool sizes (the default criterion, whole workspace, every truth; Cramer-Rao only): what size
reaches the goal with margin.

Reference (0.6.0, 2 shared cores, defaults; issue 24 asks for at most 0.85x and better in 5 of 6): see
docs/benchmarks.md, "Pose planning". Run time: about 2 minutes.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, replace

import numpy as np

from mdhcal import MdhRobot, load_default_table
from mdhcal.analysis.candidates import candidate_pool
from mdhcal.analysis.information import pool_information
from mdhcal.analysis.planning import plan_poses as choose
from mdhcal.analysis.working import inverse_spd, working_criterion
from mdhcal.identification.parameters import ParameterSet, base_parameters, target_parameters
from mdhcal.identification.problem import DEFAULT_PRIOR, build_identification_problem
from mdhcal.identification.result import identify, residuals_in_base
from mdhcal.simulation import in_tracker_frame, sample_poses, simulate_measurements, tracker_transform, true_table
from mdhcal.units import MM
from mdhcal.workflow.planning import plan_poses

OFFSET = np.array([0.060, 0.040, 0.100])  # [m] the sphere in the flange frame (plan-poses' default)
CELL = ((1.2, 2.2), (-0.6, 0.6), (0.3, 1.5))  # [m] the work cell of case ``working``, flange origin
GOAL_RATIO, GOAL_WINS = 0.85, 5  # issue 24: at most 0.85x random on average, better in 5 of 6
TRACKER = tracker_transform()  # mdhcal simulate's tracker: head at (-3759, 1368, 500) mm
RANDOM_SETS = 200  # random sets of the pool behind the expected ratio
CASES = {"default": "plan-poses (criterion d)", "rmse": "--criterion rmse", "working": "--working cell.csv"}


@dataclass(frozen=True)
class Truth:
    """One hidden truth and the two pose sets ``plan-poses`` gave for it."""

    robot: MdhRobot  # the true robot
    noise_mm: float  # tracker noise per axis of its measurements
    validation: np.ndarray  # exact validation poses [rad], shape (V, 6)
    pool: np.ndarray  # the planner's pool [rad], shape (K, 6)
    plan: np.ndarray  # rows of the pool plan-poses chose, shape (n,)
    random: np.ndarray  # rows of its random comparison set, shape (n,)


def cell_poses(table, robot: MdhRobot, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` workspace poses [rad] whose flange lies in :data:`CELL`, shape (n, 6)."""
    found = np.zeros((0, table.n_joints))
    while len(found) < n:
        q = sample_poses(table, 20 * n, rng, robot=robot)
        flange = robot.flange_poses(q)[:, :3, 3]
        inside = np.all([(flange[:, k] >= lo) & (flange[:, k] <= hi) for k, (lo, hi) in enumerate(CELL)], axis=0)
        found = np.concatenate([found, q[inside]])
    return found[:n]


def hidden_truth(k: int, case: str, args: argparse.Namespace, poses: int | None = None) -> Truth:
    """Truth ``k`` of ``case``: ``plan-poses --seed k``; the errors, noise and validation from seed 1000 + k."""
    table = load_default_table()
    nominal = MdhRobot.from_table(table, OFFSET)
    rng = np.random.default_rng(1000 + k)
    true = nominal.with_table(true_table(table, args.errors, rng=rng)[0])
    noise_mm = float(rng.uniform(*args.noise_mm))
    working = cell_poses(table, nominal, args.cell_poses, rng) if case == "working" else None
    validation = (
        cell_poses(table, nominal, args.validation, rng)
        if case == "working"
        else sample_poses(table, args.validation, rng, robot=nominal)
    )
    tracker = TRACKER[:3, 3] if args.tracker else None
    planned = plan_poses(
        table,
        poses or args.poses,
        pool_size=args.pool,
        seed=k,
        criterion="rmse" if case == "rmse" else None,
        working=working,
        tracker_position=tracker,
    )
    pool = candidate_pool(  # plan_poses' pool again, from its own stream (checked below)
        table, args.pool, np.random.default_rng(k).spawn(4)[0], tracker_position=tracker, target_offset=tuple(OFFSET)
    )
    return Truth(true, noise_mm, validation, pool, rows_of(pool, planned.plan.q), rows_of(pool, planned.random_q))


def rows_of(pool: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The rows of ``pool`` that are the poses ``q``, shape (n,)."""
    where = {row.tobytes(): k for k, row in enumerate(pool)}
    try:
        return np.array([where[row.tobytes()] for row in np.asarray(q, dtype=float)])
    except KeyError:
        raise RuntimeError("the pool drawn again is not plan-poses' pool") from None


def measured_rmse(truth: Truth, q: np.ndarray, args: argparse.Namespace, rng: np.random.Generator) -> float:
    """Mean over noise draws of the comprehensive RMSE [m] of the model calibrated on ``q``, at exact poses."""
    nominal = MdhRobot.from_table(load_default_table(), OFFSET)
    exact = simulate_measurements(truth.robot, truth.validation, rng, noise_mm=0.0, target_offsets=[OFFSET])
    frame = (lambda data: in_tracker_frame(data, TRACKER)) if args.tracker else (lambda data: data)
    out = []
    for _ in range(args.repeats):
        data = frame(simulate_measurements(truth.robot, q, rng, noise_mm=truth.noise_mm, target_offsets=[OFFSET]))
        result = identify(build_identification_problem(nominal, data))
        robot, transform = result.corrected_robot(nominal), result.transform_tracker_to_base
        errors = residuals_in_base(robot, frame(exact), result.target_offsets, transform)  # as validate scores
        out.append(np.sqrt(np.mean(np.sum(errors**2, axis=-1))))
    return float(np.mean(out))


class Prediction:
    """The Cramer-Rao prediction at a truth's validation poses, in the columns identify estimates."""

    def __init__(self, truth: Truth, tracker: bool):
        self.nominal = MdhRobot.from_table(load_default_table(), OFFSET)
        parameters = ParameterSet.kinematic(self.nominal.table)
        if tracker:
            parameters = parameters + base_parameters() + target_parameters(1)
        self.info = pool_information(self.nominal, truth.pool, parameters=parameters)
        sigma = truth.noise_mm * MM
        self.judge = working_criterion(self.nominal, self.info, truth.validation, sigma=sigma, prior=DEFAULT_PRIOR)
        if tracker:  # validate scores through the identified registration: its error counts too
            self.judge = replace(self.judge, gram=self._gram_with_registration(truth.validation))

    def _gram_with_registration(self, validation: np.ndarray) -> np.ndarray:
        """G = J_W^T J_W / (3 M_W) with every column, the registration's too, in the pool's scale, (F, F)."""
        at_validation = pool_information(self.nominal, validation, parameters=self.info.parameters)
        if at_validation.parameters.names != self.info.parameters.names:
            raise RuntimeError("the validation poses do not separate the pool's parameters")
        rows = (at_validation.blocks * at_validation.scale / self.info.scale).reshape(-1, len(self.info.scale))
        return rows.T @ rows / len(rows)

    def information(self, rows: np.ndarray) -> np.ndarray:
        """J^T J of the pool's ``rows`` in its scaled columns, shape (F, F)."""
        return np.einsum("nrf,nrg->fg", self.info.blocks[rows], self.info.blocks[rows])

    def rmse(self, rows: np.ndarray) -> float:
        """Predicted comprehensive RMSE [m] of the model calibrated on the pool's ``rows``."""
        return float(np.sqrt(3.0) * self.judge.rmse(self.information(rows)))

    def eigenvalues(self, rows: np.ndarray) -> np.ndarray:
        """Of 3 Sigma^1/2 G Sigma^1/2 [m^2]: one identification's mean squared error is sum lambda_i z_i^2."""
        covariance = self.judge.sigma**2 * inverse_spd(self.information(rows) + np.diag(self.judge.ridge))
        lower = np.linalg.cholesky(covariance)
        return 3.0 * np.linalg.eigvalsh(lower.T @ self.judge.gram @ lower)


def chance_of_goal(predictions: list[Prediction], truths: list[Truth], draws: int, rng: np.random.Generator) -> float:
    """Monte Carlo of the linear model: the chance that ``draws`` noise draws per set over these truths give at
    most :data:`GOAL_RATIO` and :data:`GOAL_WINS` wins, each truth's random set drawn afresh from its pool."""
    n = len(truths[0].plan)
    plans = [p.eigenvalues(t.plan) for p, t in zip(predictions, truths)]
    randoms = [
        [p.eigenvalues(rng.choice(len(t.pool), n, replace=False)) for _ in range(40)]
        for p, t in zip(predictions, truths)
    ]

    def one(eigenvalues: np.ndarray) -> float:
        return float(np.mean(np.sqrt((rng.normal(size=(draws, len(eigenvalues))) ** 2) @ eigenvalues)))

    hits = 0
    trials = 2000
    for _ in range(trials):
        planned = np.array([one(lam) for lam in plans])
        random = np.array([one(sets[rng.integers(len(sets))]) for sets in randoms])
        hits += planned.mean() / random.mean() <= GOAL_RATIO and np.sum(planned < random) >= GOAL_WINS * len(truths) / 6
    return hits / trials


def run_case(case: str, args: argparse.Namespace) -> None:
    """Every truth of ``case``: measured and predicted, then the summary lines."""
    print(f"\n{CASES[case]}: {args.poses} poses of {args.pool}; comprehensive RMSE at exact validation poses [mm],")
    print("measured (mean of the noise draws) and (Cramer-Rao predicted)")
    print(f"{'truth':>5} {'noise':>6} {'planned':>19} {'random':>19} {'ratio':>6} {'predicted':>9} {'expected':>8}")
    rng = np.random.default_rng(7)
    rows, truths, predictions = [], [], []
    for k in range(args.truths):
        truth = hidden_truth(k, case, args)
        prediction = Prediction(truth, args.tracker)
        measured = [measured_rmse(truth, truth.pool[r], args, rng) for r in (truth.plan, truth.random)]
        predicted = [prediction.rmse(r) for r in (truth.plan, truth.random)]
        sets = [rng.choice(len(truth.pool), args.poses, replace=False) for _ in range(RANDOM_SETS)]
        expected = predicted[0] / np.mean([prediction.rmse(r) for r in sets])
        rows.append(measured + predicted + [expected])
        truths.append(truth)
        predictions.append(prediction)
        cells = "".join(f" {m / MM:>9.5f} ({p / MM:.5f})" for m, p in zip(measured, predicted))
        ratios = f"{measured[0] / measured[1]:>6.3f} {predicted[0] / predicted[1]:>9.3f} {expected:>8.3f}"
        print(f"{k:>5} {truth.noise_mm:>6.4f}{cells} {ratios}", flush=True)
    table = np.array(rows)
    ratio, predicted, expected = (
        table[:, 0].mean() / table[:, 1].mean(),
        table[:, 2].mean() / table[:, 3].mean(),
        table[:, 4].mean(),
    )
    wins, predicted_wins = int(np.sum(table[:, 0] < table[:, 1])), int(np.sum(table[:, 2] < table[:, 3]))
    verdict = "meets" if ratio <= GOAL_RATIO and wins >= GOAL_WINS * args.truths / 6 else "misses"
    print(
        f"planned / random: measured {ratio:.3f}, better in {wins}/{args.truths} ({verdict} the goal); predicted "
        f"{predicted:.3f}, better in {predicted_wins}/{args.truths}; expected against {RANDOM_SETS} random sets "
        f"{expected:.3f}"
    )
    single, several = (chance_of_goal(predictions, truths, d, rng) for d in (1, args.repeats))
    print(
        f"chance of at most {GOAL_RATIO}x and better in {GOAL_WINS} of 6 (linear model): {single:.2f} with one "
        f"noise draw per set, {several:.2f} with {args.repeats}"
    )


def sizes(args: argparse.Namespace) -> None:
    """Cramer-Rao only, the default criterion over the whole workspace: for other pose counts and pool sizes,
    the expected ratio (mean over the truths, against random sets of the pool) and the chance of the goal."""
    print(
        f"\nplan-poses (criterion d), whole workspace, Cramer-Rao only over {args.truths} truths: expected ratio "
        f"against {RANDOM_SETS} random sets of the pool; chance of the goal with one noise draw per set, with "
        f"{args.repeats}"
    )
    rng = np.random.default_rng(8)
    for poses, pool in [(n, args.pool) for n in args.sizes] + [(args.poses, k) for k in args.pools if k != args.pool]:
        options = argparse.Namespace(**{**vars(args), "pool": pool})
        truths = [hidden_truth(k, "default", options, poses) for k in range(args.truths)]
        predictions = [Prediction(truth, args.tracker) for truth in truths]
        ratios = []
        for truth, prediction in zip(truths, predictions):
            sets = [rng.choice(len(truth.pool), poses, replace=False) for _ in range(RANDOM_SETS)]
            ratios.append(prediction.rmse(truth.plan) / np.mean([prediction.rmse(r) for r in sets]))
        chances = [chance_of_goal(predictions, truths, draws, rng) for draws in (1, args.repeats)]
        print(
            f"  {poses:>3} poses of {pool:>5}: {np.mean(ratios):.3f}; chance {chances[0]:.2f}, {chances[1]:.2f}",
            flush=True,
        )
    truths = [hidden_truth(k, "default", args) for k in range(args.truths)]
    ratios = []
    for truth in truths:  # the bound of the pool: planned by rmse for the validation poses themselves
        prediction = Prediction(truth, args.tracker)
        oracle = choose(prediction.nominal, truth.pool, args.poses, criterion="rmse", working=truth.validation)
        sets = [rng.choice(len(truth.pool), args.poses, replace=False) for _ in range(RANDOM_SETS)]
        ratios.append(prediction.rmse(oracle.indices) / np.mean([prediction.rmse(r) for r in sets]))
    print(f"  {args.poses} poses planned for the validation poses themselves (--criterion rmse): {np.mean(ratios):.3f}")


def numbers(kind):
    return lambda text: [kind(v) for v in text.split(",") if v]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--truths", type=int, default=6, help="hidden truths (seeds 0, 1, ...)")
    parser.add_argument("--poses", type=int, default=25, help="poses planned, and drawn at random")
    parser.add_argument("--pool", type=int, default=5000, help="candidate pool size (plan-poses' default)")
    parser.add_argument("--repeats", type=int, default=10, help="noise draws per pose set")
    parser.add_argument("--noise-mm", type=numbers(float), default=[0.01, 0.03], help="range of the tracker noise")
    parser.add_argument("--errors", choices=("random", "table5"), default="random", help="the true errors")
    parser.add_argument("--tracker", action="store_true", help="plan and measure with simulate's tracker")
    parser.add_argument("--cases", type=numbers(str), default=list(CASES), help="of default, rmse, working")
    parser.add_argument("--cell-poses", type=int, default=40, help="working poses given to --working")
    parser.add_argument("--validation", type=int, default=300, help="exact validation poses")
    parser.add_argument("--sizes", type=numbers(int), default=[15, 20, 25, 30, 50], help="pose counts")
    parser.add_argument("--pools", type=numbers(int), default=[2000, 5000, 20000], help="pool sizes")
    args = parser.parse_args(argv)
    args.noise_mm = (min(args.noise_mm), max(args.noise_mm))
    frame = "tracker frame, simulate's tracker" if args.tracker else "base frame, no tracker check"
    print(f"{args.truths} truths ({args.errors} errors), noise {args.noise_mm[0]:g}-{args.noise_mm[1]:g} mm, {frame}")
    for case in args.cases:
        run_case(case, args)
    if args.sizes or args.pools:
        sizes(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
