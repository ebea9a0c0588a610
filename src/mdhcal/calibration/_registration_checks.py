"""A registration's refusals: points or rotations that cannot be this arm's with this calibration.

What a right registration leaves is the stated sigma and the calibration's own fit; a registering
pose far off both (and off the others) is a gross error, residuals far above them everywhere are
another arm, unit or joint order, and rotations far above their ``sigma_deg`` are not a probe
fixed in the flange.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..exceptions import ImpossibleData
from ..identification import Finding
from ..measurements import MeasurementSet
from ..units import DEG_PER_RAD, MM_PER_M
from ._registration_fit import Fit, Rotations
from .calibration import Calibration

Array = npt.NDArray[np.float64]

REGISTER_LIMIT = 10.0  # residual RMS per axis beyond this many expected (sigma and the calibration's fit): refused
OUTLIER_LIMIT = 10.0  # a registering pose this many expected 3-D errors off, and 5 medians: a gross error
FEATURE_ARM = 0.3  # [m] the lever at which a pose's axes count as its origin (spread poses; rotation allowance)


def _expected_error(calibration: Calibration, sigma: Array) -> float:
    """Residual per axis [m] a right registration leaves: the stated sigma and the calibration's own fit."""
    own = 0.0 if calibration.identification is None else calibration.identification.after.total.rmse / np.sqrt(3)
    return float(np.hypot(np.median(sigma), own))


def refuse_impossible(calibration: Calibration, data: MeasurementSet, fit: Fit, sigma: Array) -> None:
    """Raise when the registered points cannot be this arm's: a gross pose, or residuals far above expected."""
    expected = _expected_error(calibration, sigma[data.visible])
    norms = np.where(data.visible, np.linalg.norm(np.nan_to_num(fit.residuals), axis=2), 0.0).max(axis=1)
    worst = int(np.argmax(norms))
    where = f"{data.source}: " if data.source else ""
    if norms[worst] > OUTLIER_LIMIT * np.sqrt(3) * expected and norms[worst] > 5.0 * np.median(norms):
        line = f" (line {data.lines[worst]})" if data.lines else ""
        message = (
            f"registering pose {data.pose_ids[worst]}{line} is {norms[worst] * MM_PER_M:.3f} mm off the "
            f"registered model, {norms[worst] / expected / np.sqrt(3):.0f} times the expected error: a gross "
            "error; leave it out of the registering poses"
        )
        finding = Finding("gross_registering_pose", message, {"pose": data.pose_ids[worst], "index": worst})
        raise ImpossibleData(where + message, findings=(finding,), path=data.source)
    rms = float(np.sqrt(np.mean(fit.residuals[data.visible] ** 2)))
    if rms > REGISTER_LIMIT * expected:
        message = (
            f"after registration the residuals are {rms * MM_PER_M:.3f} mm RMS per axis, {rms / expected:.0f} "
            f"times the expected {expected * MM_PER_M:.4f} mm (the stated sigma and the calibration's own fit): "
            "these points cannot be this arm's with this calibration (another arm, unit or joint order?)"
        )
        finding = Finding("registration_residuals", message, {"ratio": rms / expected})
        raise ImpossibleData(where + message, findings=(finding,), path=data.source)


def refuse_rotations(calibration: Calibration, data: MeasurementSet, fit: Fit, rotations: Rotations) -> None:
    """Raise when the registered rotations cannot be this probe's: far above their sigma and the model's own."""
    seen = rotations.seen
    own = 0.0 if calibration.identification is None else calibration.identification.after.total.rmse / np.sqrt(3)
    expected = float(np.hypot(np.median(rotations.sigma[seen]), own / FEATURE_ARM))  # [rad] per axis
    rms = float(np.sqrt(np.mean(fit.rotation_residuals[seen] ** 2)))
    if rms > REGISTER_LIMIT * expected:
        message = (
            f"after registration the probe's rotations are {rms * DEG_PER_RAD:.4f} deg RMS per axis off the model, "
            f"{rms / expected:.0f} times the expected {expected * DEG_PER_RAD:.4f} deg (the stated sigma_deg and the "
            "calibration's own fit): they cannot be a probe fixed in this arm's flange (quaternion order qw first, "
            "the rpy convention, the points' frame?)"
        )
        finding = Finding("registration_rotations", message, {"ratio": rms / expected})
        where = f"{data.source}: " if data.source else ""
        raise ImpossibleData(where + message, findings=(finding,), path=data.source)
