"""The accuracy an identification result predicts on other poses, from its parameter covariance.

Beside :mod:`.evaluation` (the accuracy measured on held-out poses): a
validation records both, and a measured RMSE far above the predicted one says
the model misses something the data hold.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .._blas import one_blas_thread
from ..identification.problem import build_identification_problem
from ..identification.result import IdentificationResult
from ..model.robot import MdhRobot

_BLOCK_POSES = 1 << 13  # poses whose Jacobian is evaluated at once


def predicted_rmse(
    result: IdentificationResult,
    nominal: MdhRobot,
    measurements,
    sigma: float | None = None,
    payload_com: npt.ArrayLike = (0.0, 0.0, 0.0),
) -> float:
    """Comprehensive RMSE the parameter covariance predicts for ``measurements`` [m].

    E|r|^2 = trace(J_f C J_f^T) + 3 sigma^2 per observation, with J_f the columns
    of the identified parameters at the calibrated model.

    Args:
        result: The identification result (its covariance, free columns and model).
        nominal: The nominal model the result's errors apply to.
        measurements: The poses to predict (a MeasurementSet; its frame and sigma are used).
        sigma: Measurement std per axis [m] instead of the data's.
        payload_com: Payload centre of mass in the flange frame [m], shape (3,).

    Raises:
        IdentificationError: when the problem of ``measurements`` cannot be built.
    """
    problem = build_identification_problem(
        result.corrected_robot(nominal),
        measurements,
        result.parameters,
        target_offsets=result.target_offsets,
        frame=getattr(measurements, "frame", "base"),
        payload_com=payload_com,
        reference_temperature_c=result.reference_temperature_c,
    )
    if result.transform_tracker_to_base is not None:
        object.__setattr__(problem, "transform_tracker_to_base_start", np.asarray(result.transform_tracker_to_base))
    free, x = list(result.free), np.zeros(len(result.parameters))
    model_var = []
    with one_blas_thread():  # thin products: threads only wait for each other
        for start in range(0, len(problem.q), _BLOCK_POSES):  # a block at a time: the whole Jacobian is O(N P)
            poses = slice(start, start + _BLOCK_POSES)
            columns = np.moveaxis(problem.evaluate_poses(x, poses)[1], -1, 0)[free]  # (F, B, S, 3)
            rows = columns[:, problem.visible[poses]].reshape(len(free), -1).T  # (3 K_block, F)
            variance = np.einsum("rf,rf->r", rows @ result.covariance, rows)  # J_f C J_f^T, row by row
            model_var.append(variance.reshape(-1, 3).sum(axis=1))
    model_var = np.concatenate(model_var) if model_var else np.zeros(0)
    noise = problem.sigma * result.noise_scale if sigma is None else np.full(problem.sigma.shape, sigma)
    noise_var = 3 * noise[problem.visible] ** 2
    return float(np.sqrt(np.mean(model_var + noise_var)))


__all__ = ["predicted_rmse"]
