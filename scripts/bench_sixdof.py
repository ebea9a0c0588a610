"""6-DoF probe data against positions alone: the validation RMSE of the same poses, and its Cramér-Rao prediction.

The acceptance of issue 23 (deliverable 3), in simulation: the shipped arm with the paper's Table 5 errors,
25 identification poses, a tracker 3 m away (tracker frame: the registration and the probe offset are
identified), sigma 0.01 mm per axis and 0.002 deg per rotation axis. Each seed fits the same 25 poses twice,
with positions alone and with the probe's orientation too, and scores both on 100 other poses against the
true (noise-free) tracker-frame points. Beside each figure: the Cramér-Rao prediction of that RMSE,
``sqrt(trace(J_v C J_v^T) / N)``, with ``C = (J^T W J + P)^-1`` of the fit's free parameters at the nominal
model and ``J_v`` the validation poses' Jacobian.

Run: ``PYTHONPATH=src python scripts/bench_sixdof.py [--seeds 10] [--sigma-deg S]``.

Measured (10 seeds, 2026-12-22): positions alone 0.0131 mm (CRB 0.0124), 6-DoF 0.0114 mm (CRB 0.0107):
0.870x (CRB 0.865x). The fit reaches the bound; the bound itself stays near 0.86x even at 0.0005 deg
(0.880x measured, CRB 0.863x, 2 seeds): the rotations see the angular MD-H errors, not the translational
ones (a, d) nor the probe offset that dominate the rest of the validation error.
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
SIGMA_MM, SIGMA_DEG = 0.01, 0.002
TARGET_OFFSET = (0.06, 0.04, 0.10)  # [m] the demo's sphere; the probe's point
PROBE_RPY = np.radians([1.0, -2.0, 30.0])  # the probe's true rotation in the flange
TRACKER_RPY, TRACKER_XYZ = (0.01, -0.02, 2.3), (3.0, 1.0, 0.2)  # [rad], [m]: p_base = T p_tracker


@dataclass(frozen=True)
class Scores:
    """Validation RMSE [m] of one fit against the true tracker-frame points, and its Cramér-Rao prediction [m]."""

    rmse: float
    predicted: float


def tracker_transform() -> np.ndarray:
    transform = np.eye(4)
    transform[:3, :3] = rpy_to_matrix(TRACKER_RPY)
    transform[:3, 3] = TRACKER_XYZ
    return transform


def run_seed(
    seed: int, n_poses: int = N_POSES, n_validation: int = N_VALIDATION, sigma_deg: float = SIGMA_DEG
) -> tuple[Scores, Scores]:
    """(positions alone, 6-DoF) scores of one seed."""
    table = mdhcal.load_robot().table
    experiment = simulate_experiment(
        table,
        n_identification=n_poses,
        n_validation=n_validation,
        noise_mm=SIGMA_MM,
        target_offset=TARGET_OFFSET,
        seed=seed,
    )
    truth = tracker_transform()
    rng = np.random.default_rng([seed, 6])
    six = with_orientations(
        experiment.identification, experiment.true_robot(), rpy_to_matrix(PROBE_RPY), SIGMA_DEG, rng
    )
    positions = replace(experiment.identification)
    true_points = _in_tracker(predict_points(experiment.true_robot(), experiment.validation.q, [TARGET_OFFSET]), truth)
    out = []
    for data in (positions, six):
        out.append(_score(experiment, in_tracker_frame(data, truth), true_points))
    return out[0], out[1]


def _in_tracker(points: np.ndarray, transform_tracker_to_base: np.ndarray) -> np.ndarray:
    inverse = np.linalg.inv(transform_tracker_to_base)
    return points @ inverse[:3, :3].T + inverse[:3, 3]


def _score(experiment, data, true_points: np.ndarray) -> Scores:
    nominal = experiment.nominal_robot()
    problem = build_identification_problem(nominal, data)
    result = identify(problem)
    model = predict_points(result.corrected_robot(nominal), experiment.validation.q, result.target_offsets)
    error = _in_tracker(model, result.transform_tracker_to_base) - true_points
    rmse = float(np.sqrt(np.mean(np.sum(error.reshape(-1, 3) ** 2, axis=1))))
    return Scores(rmse, _cramer_rao(problem, experiment, data, np.array(result.free)))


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
    args = parser.parse_args(argv)
    rows = []
    print(
        f"{N_POSES} poses, sigma {SIGMA_MM:g} mm and {args.sigma_deg:g} deg; "
        f"validation RMSE on {N_VALIDATION} poses [mm]"
    )
    print("seed  positions (CRB)      6-DoF (CRB)          ratio (CRB)")
    for seed in range(args.seeds):
        alone, six = run_seed(seed, sigma_deg=args.sigma_deg)
        rows.append((alone.rmse, six.rmse, alone.predicted, six.predicted))
        print(
            f"{seed:4d}  {alone.rmse * 1e3:.4f} ({alone.predicted * 1e3:.4f})   {six.rmse * 1e3:.4f} "
            f"({six.predicted * 1e3:.4f})   {six.rmse / alone.rmse:.3f} ({six.predicted / alone.predicted:.3f})"
        )
    mean = np.mean(rows, axis=0)
    print(
        f"mean  {mean[0] * 1e3:.4f} ({mean[2] * 1e3:.4f})   {mean[1] * 1e3:.4f} ({mean[3] * 1e3:.4f})   "
        f"{mean[1] / mean[0]:.3f} ({mean[3] / mean[2]:.3f})"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
