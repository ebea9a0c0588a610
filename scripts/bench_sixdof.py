"""6-DoF probe data against positions alone: the validation RMSE of the same poses, and its Cramér-Rao prediction.

The acceptance of issue 23 (deliverable 3), in simulation: the shipped arm with the paper's Table 5 errors,
25 identification poses, a tracker 3 m away (tracker frame: the registration and the probe offset are
identified), sigma 0.01 mm per axis and 0.002 deg per rotation axis. Each seed fits the same 25 poses twice,
with positions alone and with the probe's orientation too, and scores both on 100 other poses. Beside each
figure: the Cramér-Rao prediction of that RMSE, ``sqrt(trace(J_v C J_v^T) / N)``, with
``C = (J^T W J + P)^-1`` of the fit's free parameters at the nominal model and ``J_v`` the validation
poses' Jacobian. Two readings of "the validation RMSE":

- ``clean``: the model against the noise-free validation points (the calibration's own error);
- ``measured``: what ``validate`` scores, the model against the measured points. The validation noise
  (sqrt(3) sigma = 0.0173 mm per point) is in both, so its bound is
  ``sqrt((3 sigma^2 + crb_6dof^2) / (3 sigma^2 + crb_positions^2))``. Even a perfect 6-DoF calibration
  would score 0.0173 / sqrt(0.0173^2 + 0.0124^2) = 0.81x of positions alone here: 0.8x is out of reach of
  any calibration in this reading.

Run: ``PYTHONPATH=src python scripts/bench_sixdof.py [--seeds 10] [--sigma-deg S] [--poses N]
[--lever-mm L]``; ``--sweep`` prints the bounds of other set-ups (pose count, probe lever, sigma_deg).

Measured (10 seeds, 2026-12-22), clean: positions alone 0.0131 mm (CRB 0.0124), 6-DoF 0.0114 mm (CRB
0.0107): 0.870x (CRB 0.865x); measured: 0.954x (CRB 0.956x). At 0.0007 deg (``--sigma-deg 0.0007``):
clean 0.772x (CRB 0.785x), measured 0.919x (CRB 0.933x): 0.8x is reached there. Bounds of other set-ups (clean, 3 seeds;
``--sweep``): 0.0015 deg 0.840x, 0.001 deg 0.808x, 0.0007 deg 0.779x, 0.0005 deg 0.751x at 25 poses;
15 poses at 0.002 deg 0.746x; a 20 mm probe lever 0.845x, a 400 mm one 0.908x; 100 poses 0.899x. The
rotations see the angular MD-H errors, not the translational ones (a, d) nor the probe offset, which
positions see as well; the more poses, the less the rotations add. (Before 2026-12-22 ``--sigma-deg``
was not passed on to the simulated rotations, so the bound seemed to stay near 0.86x at any sigma_deg.)
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, replace

import numpy as np

import mdhcal
from mdhcal.identification.jacobian import predict_points
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify
from mdhcal.model.rotations import rpy_to_matrix
from mdhcal.simulation import in_tracker_frame, simulate_experiment, with_orientations

N_POSES, N_VALIDATION = 25, 100
SWEEP = (  # (poses, probe lever [m], sigma_deg): the stated set-up, then one change at a time
    (25, 0.123, 0.002),
    (25, 0.123, 0.0015),
    (25, 0.123, 0.001),
    (25, 0.123, 0.0007),
    (25, 0.123, 0.0005),
    (15, 0.123, 0.002),
    (100, 0.123, 0.002),
    (25, 0.02, 0.002),
    (25, 0.4, 0.002),
)
SIGMA_MM, SIGMA_DEG = 0.01, 0.002
TARGET_OFFSET = (0.06, 0.04, 0.10)  # [m] the demo's sphere; the probe's point
PROBE_RPY = np.radians([1.0, -2.0, 30.0])  # the probe's true rotation in the flange
TRACKER_RPY, TRACKER_XYZ = (0.01, -0.02, 2.3), (3.0, 1.0, 0.2)  # [rad], [m]: p_base = T p_tracker


@dataclass(frozen=True)
class Scores:
    """Validation RMSE [m] of one fit against the true (``rmse``) and the measured (``rmse_measured``)
    tracker-frame points, and the Cramér-Rao prediction of the first [m]."""

    rmse: float
    predicted: float
    rmse_measured: float = float("nan")


def tracker_transform() -> np.ndarray:
    transform = np.eye(4)
    transform[:3, :3] = rpy_to_matrix(TRACKER_RPY)
    transform[:3, 3] = TRACKER_XYZ
    return transform


def run_seed(
    seed: int,
    n_poses: int = N_POSES,
    n_validation: int = N_VALIDATION,
    sigma_deg: float = SIGMA_DEG,
    lever: float | None = None,
    fit: bool = True,
) -> tuple[Scores, Scores]:
    """(positions alone, 6-DoF) scores of one seed; ``lever`` [m]: the probe's distance from the flange
    (along the default offset); ``fit=False``: the Cramér-Rao predictions alone (the rmse fields NaN)."""
    offset = (
        np.asarray(TARGET_OFFSET)
        if lever is None
        else lever * np.asarray(TARGET_OFFSET) / np.linalg.norm(TARGET_OFFSET)
    )
    table = mdhcal.load_robot().table
    experiment = simulate_experiment(
        table,
        n_identification=n_poses,
        n_validation=n_validation,
        noise_mm=SIGMA_MM,
        target_offset=tuple(offset),
        seed=seed,
    )
    truth = tracker_transform()
    rng = np.random.default_rng([seed, 6])
    six = with_orientations(
        experiment.identification, experiment.true_robot(), rpy_to_matrix(PROBE_RPY), sigma_deg, rng
    )
    positions = replace(experiment.identification)
    true_points = _in_tracker(predict_points(experiment.true_robot(), experiment.validation.q, [offset]), truth)
    measured = in_tracker_frame(experiment.validation, truth).points
    out = []
    for data in (positions, six):
        out.append(_score(experiment, in_tracker_frame(data, truth), true_points, measured, fit))
    return out[0], out[1]


def _in_tracker(points: np.ndarray, transform_tracker_to_base: np.ndarray) -> np.ndarray:
    inverse = np.linalg.inv(transform_tracker_to_base)
    return points @ inverse[:3, :3].T + inverse[:3, 3]


def _score(experiment, data, true_points: np.ndarray, measured_points: np.ndarray, fit: bool) -> Scores:
    nominal = experiment.nominal_robot()
    problem = build_identification_problem(nominal, data)
    result = identify(problem)  # its free set (the rank analysis) is the bound's too
    predicted = _cramer_rao(problem, experiment, data, np.array(result.free))
    if not fit:
        return Scores(float("nan"), predicted)
    model = predict_points(result.corrected_robot(nominal), experiment.validation.q, result.target_offsets)
    model = _in_tracker(model, result.transform_tracker_to_base)

    def rmse(points: np.ndarray) -> float:
        return float(np.sqrt(np.mean(np.sum((model - points).reshape(-1, 3) ** 2, axis=1))))

    return Scores(rmse(true_points), predicted, rmse(measured_points))


def measured_bound(clean_bound: float) -> float:
    """The Cramér-Rao prediction of the measured reading [m]: the validation noise added to the clean bound."""
    return float(np.hypot(clean_bound, np.sqrt(3) * SIGMA_MM * 1e-3))


def _cramer_rao(problem, experiment, data, free: np.ndarray) -> float:
    """``sqrt(trace(J_v C J_v^T) / N)`` [m] at the nominal model (x = 0), C over the fit's free parameters."""
    zero = np.zeros(len(problem.parameters))
    _, jac = problem.stacked(zero, consistent=True)
    information = jac[:, free].T @ jac[:, free] + problem.prior_precision[np.ix_(free, free)]
    covariance = np.linalg.inv(information)
    validation = in_tracker_frame(
        replace(experiment.validation, orientations=None, orientation_sigma=None), tracker_transform()
    )
    check = build_identification_problem(experiment.nominal_robot(), validation, problem.parameters)
    check = replace(check, transform_tracker_to_base_start=problem.transform_tracker_to_base_start)
    _, jac_v = check.stacked(zero, consistent=True)
    jac_v = jac_v[:, free] * check.row_sigma[:, None]  # un-whitened: [m per SI unit]
    return float(np.sqrt(np.einsum("ij,jk,ik->", jac_v, covariance, jac_v) / len(validation)))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--sigma-deg", type=float, default=SIGMA_DEG, help="the probe's orientation noise [deg]")
    parser.add_argument("--poses", type=int, default=N_POSES, help="identification poses")
    parser.add_argument("--lever-mm", type=float, default=None, help="the probe's distance from the flange [mm]")
    parser.add_argument("--sweep", action="store_true", help="the bounds of other set-ups (no fits)")
    args = parser.parse_args(argv)
    if args.sweep:
        return _sweep(args.seeds)
    lever = None if args.lever_mm is None else args.lever_mm / 1e3
    print(
        f"{args.poses} poses, sigma {SIGMA_MM:g} mm and {args.sigma_deg:g} deg; validation RMSE on "
        f"{N_VALIDATION} poses [mm], (CRB)"
    )
    print("seed  clean: positions       6-DoF          ratio        measured: positions  6-DoF    ratio (CRB)")
    rows = []
    for seed in range(args.seeds):
        alone, six = run_seed(seed, n_poses=args.poses, sigma_deg=args.sigma_deg, lever=lever)
        row = (alone.rmse, six.rmse, alone.predicted, six.predicted, alone.rmse_measured, six.rmse_measured)
        rows.append(row)
        print(f"{seed:4d}  " + _row(*row))
    print("mean  " + _row(*np.mean(rows, axis=0)))
    return 0


def _row(alone: float, six: float, alone_crb: float, six_crb: float, alone_m: float, six_m: float) -> str:
    bound = measured_bound(six_crb) / measured_bound(alone_crb)
    return (
        f"{alone * 1e3:.4f} ({alone_crb * 1e3:.4f})  {six * 1e3:.4f} ({six_crb * 1e3:.4f})  "
        f"{six / alone:.3f} ({six_crb / alone_crb:.3f})   {alone_m * 1e3:.4f}  {six_m * 1e3:.4f}   "
        f"{six_m / alone_m:.3f} ({bound:.3f})"
    )


def _sweep(seeds: int) -> int:
    """The Cramér-Rao ratios (clean and measured readings) of the set-ups in :data:`SWEEP`, mean of ``seeds``."""
    print(f"Cramér-Rao ratio 6-DoF / positions alone, mean of {seeds} seeds; sigma {SIGMA_MM:g} mm")
    print("poses  lever_mm  sigma_deg   clean  measured")
    for n_poses, lever, sigma_deg in SWEEP:
        bounds = [run_seed(seed, n_poses, sigma_deg=sigma_deg, lever=lever, fit=False) for seed in range(seeds)]
        alone, six = (np.mean([b[k].predicted for b in bounds]) for k in (0, 1))
        print(
            f"{n_poses:5d}  {lever * 1e3:8.0f}  {sigma_deg:9.4f}   {six / alone:5.3f}  "
            f"{measured_bound(six) / measured_bound(alone):8.3f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
