"""Real-cell effects on simulated measurements: the tracker frame, a 6-DoF probe, missing cells, outliers."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np
import numpy.typing as npt

from ..measurements import MeasurementSet
from ..model.robot import MdhRobot
from ..model.rotations import exp_so3
from ..units import DEG, MM

Array = npt.NDArray[np.float64]


def tracker_transform(
    distance_m: float = 4.0, yaw_deg: float = 130.0, tilt_deg: float = 2.0, height_m: float = 0.5
) -> Array:
    """A tracker-to-base transform: tracker ``distance_m`` away, turned and tilted, shape (4, 4).

    p_base = T p_tracker; the tracker head is at :func:`tracker_position`.
    """
    from scipy.spatial.transform import Rotation

    transform = np.eye(4)
    transform[:3, :3] = Rotation.from_euler("zx", [yaw_deg * DEG, tilt_deg * DEG]).as_matrix()
    transform[:3, 3] = tracker_position(distance_m, yaw_deg, height_m)
    return transform


def tracker_position(distance_m: float = 4.0, yaw_deg: float = 130.0, height_m: float = 0.5) -> Array:
    """The head of :func:`tracker_transform` in the base frame [m], shape (3,).

    ``distance_m`` from the base z axis at azimuth ``yaw_deg + 30`` deg, ``height_m`` high.
    """
    azimuth = (yaw_deg + 30.0) * DEG
    return np.array([distance_m * np.cos(azimuth), distance_m * np.sin(azimuth), height_m])


def in_tracker_frame(measurements: MeasurementSet, transform_tracker_to_base: npt.ArrayLike) -> MeasurementSet:
    """The same measurements expressed in the tracker frame (``frame='tracker'``)."""
    transform = np.asarray(transform_tracker_to_base, dtype=float)
    inverse = np.linalg.inv(transform)
    points = measurements.points @ inverse[:3, :3].T + inverse[:3, 3]
    turned = None if measurements.orientations is None else inverse[:3, :3] @ measurements.orientations
    return replace(measurements, points=points, frame="tracker", orientations=turned)  # rotations turn too


def with_orientations(
    measurements: MeasurementSet, true_robot: MdhRobot, probe_rotation: npt.ArrayLike, sigma_deg: float, rng
) -> MeasurementSet:
    """A base-frame set with a rigid arm's 6-DoF probe rotations ``R_flange(q) R_probe Exp(n)``, n ~ N(0, sigma^2)."""
    rotations = true_robot.flange_poses(measurements.q)[:, :3, :3] @ np.asarray(probe_rotation, dtype=float)
    noise = rng.normal(0.0, sigma_deg * DEG, size=(len(measurements), 3))
    rotations = np.array([r @ exp_so3(n) for r, n in zip(rotations, noise)]).reshape(-1, 3, 3)
    return replace(measurements, orientations=rotations, orientation_sigma=np.full(len(measurements), sigma_deg * DEG))


def hide_cells(measurements: MeasurementSet, fraction: float, rng: np.random.Generator) -> MeasurementSet:
    """Blank a ``fraction`` of the sphere observations (NaN), keeping one sphere per pose."""
    points = np.array(measurements.points)
    m, s = points.shape[:2]
    hidden = rng.random((m, s)) < fraction
    hidden[np.arange(m), rng.integers(0, s, m)] = False  # every pose keeps a sphere
    points[hidden] = np.nan
    return replace(measurements, points=points)


def corrupt(
    measurements: MeasurementSet,
    indices: Sequence[int],
    rng: np.random.Generator,
    low_mm: float = 1.0,
    high_mm: float = 3.0,
) -> MeasurementSet:
    """Add gross errors (random direction, size in [low, high] mm) to the poses ``indices``."""
    points = np.array(measurements.points)
    for i in indices:
        direction = rng.normal(size=3)
        points[i] += direction / np.linalg.norm(direction) * rng.uniform(low_mm, high_mm) * MM
    return replace(measurements, points=points)


__all__ = ["corrupt", "hide_cells", "in_tracker_frame", "tracker_position", "tracker_transform", "with_orientations"]
