"""A calibration scored on a 6-DoF probe's rotations: the residuals and their RMSE before and after [rad].

The model rotation of a pose is ``R_flange(q + dq) R_probe`` (the full model's flange, the calibration's
probe rotation in the flange); the measured one is mapped to the base by the calibration's tracker
registration. The residual is ``Log(R_model^T R_measured_in_base)`` (:mod:`mdhcal.identification.orientation`).
"Before" is the nominal chain with the same probe rotation and registration.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..identification.orientation import orientation_residuals
from ..units import DEG_PER_RAD

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class OrientationScore:
    """The rotation RMSE of a calibration on the oriented poses of a set.

    Attributes:
        n_poses: Poses with a measured rotation.
        rmse_before, rmse_after: ``sqrt(mean |r|^2)`` of the rotation residuals [rad], nominal and calibrated.
    """

    n_poses: int
    rmse_before: float
    rmse_after: float

    def to_dict(self) -> dict[str, float | int]:
        """The ``orientation`` keys of ``validate --json`` [deg]."""
        return {
            "n_poses": self.n_poses,
            "rmse_before_deg": float(self.rmse_before * DEG_PER_RAD),
            "rmse_after_deg": float(self.rmse_after * DEG_PER_RAD),
        }


def calibration_orientation_residuals(
    calibration, measurements, *, calibrated: bool = True, transform_tracker_to_base: Array | None = None
) -> Array | None:
    """``Log(R_model^T R_bm)`` per pose [rad], shape (M, 3), NaN where position-only.

    Returns:
        None when the set has no rotations or the calibration no probe rotation.
    """
    rotations = getattr(measurements, "orientations", None)
    if rotations is None or calibration.probe_rotation is None:
        return None
    q = np.asarray(measurements.q, dtype=float)
    if calibrated:
        flange = np.asarray(calibration.flange_pose(q, measurements.payload_kg)).reshape(-1, 4, 4)
    else:
        flange = calibration.nominal_robot().flange_poses(q)
    model = flange[:, :3, :3] @ calibration.probe_rotation
    transform = (
        calibration.transform_tracker_to_base if transform_tracker_to_base is None else transform_tracker_to_base
    )
    turn = np.eye(3) if measurements.frame == "base" or transform is None else np.asarray(transform)[:3, :3]
    seen = np.isfinite(np.asarray(rotations)[:, 0, 0])
    out = np.full((len(q), 3), np.nan)
    if seen.any():
        out[seen] = orientation_residuals(model[seen], turn @ np.asarray(rotations)[seen])
    return out


def orientation_score(calibration, measurements) -> OrientationScore | None:
    """The rotation RMSE before and after on the oriented poses of ``measurements``; None without any."""
    after = calibration_orientation_residuals(calibration, measurements)
    if after is None or not np.isfinite(after[:, 0]).any():
        return None
    before = calibration_orientation_residuals(calibration, measurements, calibrated=False)
    seen = np.isfinite(after[:, 0])

    def rmse(residuals: Array) -> float:
        return float(np.sqrt(np.mean(np.sum(residuals[seen] ** 2, axis=1))))

    return OrientationScore(int(seen.sum()), rmse(before), rmse(after))
