"""Measured data in another unit: the points (the cloud too wide or too narrow for the arm) or the joints
(radians in columns named ``_deg``, which every point then blames on the x, y, z columns).

Joint values that are all within +-2 pi as read in degrees (+-6.3 deg) look like radians: a real data
set moves the arm further. They are named only when reading them as radians makes the nominal model's
points spread as the measured ones do, and reading them as degrees does not.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ..units import DEG, DEG_PER_RAD
from .jacobian import predict_points

if TYPE_CHECKING:
    from .problem import IdentificationProblem

Array = npt.NDArray[np.float64]

UNIT_RATIO = 10.0  # measured points this many times wider (or narrower) than the model's: another unit
RADIAN_LOOKING = 2.0 * np.pi * DEG  # [rad] every revolute joint within this as read: radians read as degrees
RADIAN_FIT = 2.0  # the spread ratio with the joints read as radians within this factor of 1: they fit
_ROWS = 1 << 16  # points whose offsets are taken at once (bounded temporaries at a million poses)
UNITS = "units"
JOINT_UNITS = "joint_units"


def unit_finding(measured: Array, predicted: Array, size: float, frame: str) -> tuple[str, str, dict] | None:
    """Points in another unit: the measured cloud ``UNIT_RATIO`` times wider or narrower than the model's.

    Returns:
        (code, message, details) of the finding, or None when the clouds are of one size.
    """
    ratio, what = _ratio(measured, predicted, size, frame)
    if ratio is None or 1.0 / UNIT_RATIO <= ratio <= UNIT_RATIO:
        return None
    likely = (
        "likely in mm, read as metres"
        if 300 < ratio < 3000
        else "likely in metres, read as mm"
        if 1 / 3000 < ratio < 1 / 300
        else "likely in another unit"
    )
    where = "spread" if what == "spread" else "lie from the base"
    message = (
        f"the measured points {where} {ratio:.4g} times as far as the model's at the same joint values (the "
        f"arm reaches {size:.3g} m): the positions are {likely}; check the unit of the x, y, z columns"
    )
    return UNITS, message, {"ratio": float(ratio), "reach_m": size}


def radian_finding(
    problem: IdentificationProblem, rows: npt.NDArray[np.intp], spheres: npt.NDArray[np.intp], size: float
) -> tuple[str, str, dict] | None:
    """Joint values in radians read as degrees: all revolute ones within ``RADIAN_LOOKING``, and the points fit
    the model with them read as radians (their spread within ``RADIAN_FIT``), not as read.

    Args:
        problem: The identification problem (its joint values [rad] as read, its measured points [m]).
        rows, spheres: The pose and sphere of each measured point, shape (K,) each.
        size: The arm's reach [m].

    Returns:
        (code, message, details) of the finding, or None.
    """
    revolute = np.array([not link.is_prismatic for link in problem.nominal.table.links])
    if not revolute.any() or not len(rows):
        return None
    largest = float(np.max(np.abs(problem.q[:, revolute])))
    if not 0.0 < largest <= RADIAN_LOOKING:
        return None
    as_radians = np.array(problem.q, dtype=float)
    as_radians[:, revolute] *= DEG_PER_RAD  # the numbers of the file, taken as radians
    measured = problem.measured[rows, spheres]
    read = predict_points(problem.nominal, problem.q, problem.target_offsets)[rows, spheres]
    radians = predict_points(problem.nominal, as_radians, problem.target_offsets)[rows, spheres]
    ratio_read, _ = _ratio(measured, read, size, problem.frame)
    ratio_radians, _ = _ratio(measured, radians, size, problem.frame)
    if ratio_radians is None or not 1.0 / RADIAN_FIT <= ratio_radians <= RADIAN_FIT:
        return None
    if ratio_read is not None and abs(np.log(ratio_read)) <= abs(np.log(ratio_radians)):
        return None
    message = (
        f"the joint values are all within +-{largest * DEG_PER_RAD:.3g} deg; read as radians they fit the measured "
        f"points (spread ratio {ratio_radians:.3g}, {ratio_read:.3g} as degrees): the joint columns likely hold "
        "radians under _deg names (name them q1_rad, ... or write degrees)"
    )
    details = {"largest_rad_as_read": largest, "ratio_as_degrees": ratio_read, "ratio_as_radians": ratio_radians}
    return JOINT_UNITS, message, details


def _ratio(measured: Array, predicted: Array, size: float, frame: str) -> tuple[float | None, str]:
    """How many times wider the measured cloud is than the predicted one ("spread"), or, for points that
    hardly move in the base frame, how much farther from the base ("lie"); (None, "") when neither tells."""
    spread_measured, spread_predicted = np.median(from_median(measured)), np.median(from_median(predicted))
    if spread_predicted > 0.01 * size:
        return float(spread_measured / spread_predicted), "spread"
    if frame == "base":  # the poses hardly differ: compare the distances from the base instead
        far_measured = np.median(np.linalg.norm(measured, axis=1))
        return float(far_measured / np.median(np.linalg.norm(predicted, axis=1))), "lie"
    return None, ""


def distances(points: Array, others: Array) -> Array:
    """Distance of each point from the other cloud's point of the same row [m], shape (K,), as ``np.linalg.norm``."""
    squared = np.zeros(len(points))
    for axis in range(points.shape[1]):  # a coordinate at a time: (K,) temporaries, no (K, 3) one
        offset = points[:, axis] - others[:, axis]
        squared += np.square(offset, out=offset)
    return np.sqrt(squared, out=squared)


def from_median(points: Array) -> Array:
    """Distance of each point from the coordinate-wise median of the cloud [m], shape (K,)."""
    centre = np.array([np.median(points[:, axis]) for axis in range(points.shape[1])])  # copies a column, not all
    return _norms(points, centre)


def _norms(points: Array, centre: Array) -> Array:
    """``|points - centre|`` of each row, shape (K,): a block of rows at a time (no (K, 3) temporary)."""
    out = np.empty(len(points))
    for start in range(0, len(points), _ROWS):
        rows = slice(start, start + _ROWS)
        offsets = points[rows] - centre
        out[rows] = np.sqrt(np.einsum("ki,ki->k", offsets, offsets))
    return out


__all__ = ["JOINT_UNITS", "UNITS", "UNIT_RATIO", "distances", "from_median", "radian_finding", "unit_finding"]
