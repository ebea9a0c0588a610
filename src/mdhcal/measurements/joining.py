"""Joining measurement sets: the rows of one after the other."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .dataset import MeasurementSet

Array = npt.NDArray[np.float64]


def concatenate(first: MeasurementSet, second: MeasurementSet) -> MeasurementSet:
    """The rows of both sets, in order (same joints, spheres and frame).

    Raises:
        ValueError: when the frames differ.
    """
    if first.frame != second.frame:
        raise ValueError(f"cannot join {first.frame}-frame and {second.frame}-frame rows")

    def joined(a: Array | None, b: Array | None) -> Array | None:
        return None if a is None or b is None else np.concatenate([a, b])

    return MeasurementSet(
        q=np.vstack([first.q, second.q]),
        points=np.concatenate([first.points, second.points]),
        pose_ids=first.pose_ids + second.pose_ids,
        sets=first.sets + second.sets,
        payload_kg=np.concatenate([first.payload_kg, second.payload_kg]),
        temperature_c=joined(first.temperature_c, second.temperature_c),
        sigma=joined(first.sigma, second.sigma),
        frame=first.frame,
        **_joined_orientations(first, second),
    )


def _joined_orientations(first: MeasurementSet, second: MeasurementSet) -> dict[str, Array | None]:
    """The orientation fields of the joined set: a set without them adds position-only rows."""
    if first.orientations is None and second.orientations is None:
        return {}

    def rows(ms: MeasurementSet) -> tuple[Array, Array]:
        if ms.orientations is None:
            return np.full((len(ms), 3, 3), np.nan), np.full(len(ms), np.nan)
        return ms.orientations, ms.orientation_sigma

    (r1, s1), (r2, s2) = rows(first), rows(second)
    return {"orientations": np.concatenate([r1, r2]), "orientation_sigma": np.concatenate([s1, s2])}
