"""What a calibration records besides its parameter values, in SI units.

The tracker registration, the parameter covariance, where the calibration came
from (:class:`Provenance`), how its identification went
(:class:`IdentificationRecord`) and how it did on held-out poses
(:class:`ValidationRecord`). Lengths are in metres and angles in radians; the
calibration file's mm and deg are made by its reader and writer alone
(:mod:`mdhcal.calibration.file_format`).
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._arrays import read_only
from .._text import file_sha256
from .._version import __version__
from ..identification.metrics import Metrics, improvement_percent
from ..identification.result import IdentificationResult
from ..model.rotations import transform_from_xyz_rpy, xyz_rpy_from_transform

Array = npt.NDArray[np.float64]

# Eq. (14) per statistic [%], keyed as Metrics.to_dict: {"mean_mm": ..., "x": {"mean_mm": ...}, ...}
Improvement = Mapping[str, "float | Mapping[str, float]"]


def _vector(value: npt.ArrayLike, name: str, size: int = 3) -> Array:
    out = read_only(value)
    if out.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got {out.shape}")
    return out


@dataclass(frozen=True, eq=False)
class TrackerRegistration:
    """Where the tracker stood: its identified placement in the robot base, ``p_base = R p_tracker + t``.

    Attributes:
        xyz: t, the tracker origin in the base frame [m], shape (3,).
        rpy: URDF roll-pitch-yaw of R [rad], shape (3,).
        xyz_std: One-sigma of ``xyz`` [m], shape (3,).
        rpy_std: One-sigma of ``rpy`` [rad], shape (3,).
    """

    xyz: Array
    rpy: Array
    xyz_std: Array = field(default_factory=lambda: np.zeros(3))
    rpy_std: Array = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        for name in ("xyz", "rpy", "xyz_std", "rpy_std"):
            object.__setattr__(self, name, _vector(getattr(self, name), name))

    @property
    def transform_tracker_to_base(self) -> Array:
        """``p_base = T p_tracker``, shape (4, 4), a fresh copy."""
        return transform_from_xyz_rpy(self.xyz, self.rpy)

    @classmethod
    def of(cls, transform_tracker_to_base: npt.ArrayLike, std: npt.ArrayLike) -> TrackerRegistration:
        """From a transform, shape (4, 4), and the one-sigma of its xyz [m] and rpy [rad], shape (6,)."""
        xyz, rpy = xyz_rpy_from_transform(transform_tracker_to_base)
        std = np.asarray(std, dtype=float).reshape(6)
        return cls(xyz, rpy, std[:3], std[3:])


@dataclass(frozen=True, eq=False)
class ParameterCovariance:
    """Covariance of the identified parameters.

    Attributes:
        names: The identified parameters, in the matrix's order.
        matrix: Covariance [SI^2, e.g. m^2, m rad], shape (F, F).
    """

    names: tuple[str, ...]
    matrix: Array

    def __post_init__(self) -> None:
        object.__setattr__(self, "names", tuple(self.names))
        matrix = read_only(self.matrix).reshape(len(self.names), len(self.names))
        object.__setattr__(self, "matrix", matrix)


@dataclass(frozen=True)
class DataRecord:
    """The measurement file a calibration was identified from.

    Attributes:
        n_poses: Identification poses used.
        file: The file's path as given, or None when the data did not come from a file.
        sha256: The file's SHA-256 (hex), or None.
    """

    n_poses: int
    file: str | None = None
    sha256: str | None = None

    @classmethod
    def of(cls, data_path: str | Path | None, n_poses: int, sha256: str | None = None) -> DataRecord:
        """The record of ``n_poses`` poses from ``data_path``, with ``sha256`` or the file's own (read now)."""
        if data_path is None:
            return cls(n_poses, sha256=sha256)
        path = Path(data_path)
        return cls(n_poses, str(path), sha256 or file_sha256(path))


@dataclass(frozen=True)
class ParentRecord:
    """The calibration an update started from.

    Attributes:
        created: Its creation time (ISO 8601), or None when it had none.
        file: Its path as given, or None.
        sha256: Its SHA-256 (hex), or None.
    """

    created: str | None
    file: str | None = None
    sha256: str | None = None


@dataclass(frozen=True)
class UpdateRecord:
    """How an online update widened the previous calibration's prior.

    Attributes:
        drift_start: One-sigma drift it started from, SI unit -> value [m, rad, ...].
        learn_drift: Whether the drift was learnt from the new poses.
        drift_learnt: Learnt one-sigma drift of each parameter that moved, name -> value [SI].
        poses: Number of update poses.
    """

    drift_start: Mapping[str, float]
    learn_drift: bool
    drift_learnt: Mapping[str, float]
    poses: int


@dataclass(frozen=True)
class Provenance:
    """Where a calibration came from.

    Attributes:
        created: Creation time, ISO 8601 UTC, or None.
        mdhcal_version: The mdhcal that made it, or None.
        data: The measurement file, or None.
        target_offsets_source: Where the start target offsets came from, or None.
        parent: The previous calibration, for an update; else None.
        update: The update's drift, for an update; else None.
    """

    created: str | None = None
    mdhcal_version: str | None = None
    data: DataRecord | None = None
    target_offsets_source: str | None = None
    parent: ParentRecord | None = None
    update: UpdateRecord | None = None

    @classmethod
    def now(
        cls,
        data: DataRecord,
        target_offsets_source: str | None,
        parent: ParentRecord | None = None,
        update: UpdateRecord | None = None,
    ) -> Provenance:
        """A calibration's provenance, made now (UTC, to the second) by this mdhcal."""
        created = _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()
        return cls(created, __version__, data, target_offsets_source, parent, update)


@dataclass(frozen=True)
class CrossValidationRecord:
    """How cross-validation chose the model (``identify --select cv``).

    Attributes:
        n_folds: Folds of whole identification poses.
        seed: Seed of the folds.
        chosen: Name of the chosen candidate.
        predicted_rmse: Its CV RMSE: the predicted comprehensive RMSE on poses like these [m].
        candidates: (name, number of parameters, CV RMSE [m]) of every candidate, in the order tried.
        extrapolation: The warning when the CV estimate rests on extrapolation, else ''.
    """

    n_folds: int
    seed: int
    chosen: str
    predicted_rmse: float
    candidates: tuple[tuple[str, int, float], ...]
    extrapolation: str = ""


@dataclass(frozen=True)
class IdentificationRecord:
    """How the identification behind a calibration went.

    Attributes:
        method: ``damped``, ``ls`` or ``gd``.
        loss: ``linear``, ``huber`` or ``cauchy``.
        rank: Rank of the scaled Jacobian.
        n_parameters: Number of candidate parameters.
        condition_number: Of the scaled Jacobian.
        iterations: Solver iterations.
        converged: Whether the solver met its tolerance.
        unidentifiable: The directions the data cannot see, as combinations.
        before, after: Accuracy on the identification poses [m].
        outliers: Flagged poses as (pose id, largest sphere residual [m]).
        warnings: Why the calibration is not trustworthy, when it was written anyway (empty when it is).
        cross_validation: How cross-validation chose the parameters, or None when they were given.
    """

    method: str
    loss: str
    rank: int
    n_parameters: int
    condition_number: float
    iterations: int
    converged: bool
    unidentifiable: tuple[str, ...]
    before: Metrics
    after: Metrics
    outliers: tuple[tuple[str, float], ...] = ()
    warnings: tuple[str, ...] = ()
    cross_validation: CrossValidationRecord | None = None

    @classmethod
    def of(
        cls,
        result: IdentificationResult,
        warnings: tuple[str, ...] = (),
        cross_validation: CrossValidationRecord | None = None,
    ) -> IdentificationRecord:
        """The record of ``result``; its problems and ``warnings`` (e.g. an update's) are the warnings."""
        return cls(
            method=result.method,
            loss=result.loss,
            rank=int(result.rank),
            n_parameters=len(result.parameters),
            condition_number=float(result.condition_number),
            iterations=result.iterations,
            converged=bool(result.converged),
            unidentifiable=tuple(str(direction) for direction in result.unidentifiable),
            before=result.before,
            after=result.after,
            outliers=tuple((str(pose), float(residual)) for pose, residual in result.outliers),
            warnings=tuple(f"not trustworthy: {p.message}" for p in result.problems()) + tuple(warnings),
            cross_validation=cross_validation,
        )


@dataclass(frozen=True)
class Comparison:
    """The previous and the updated calibration on the same poses.

    Attributes:
        n_points: Sphere observations compared.
        previous, updated: Accuracy of each [m].
    """

    n_points: int
    previous: Metrics
    updated: Metrics

    def to_dict(self) -> dict:
        """The JSON form (mm)."""
        return {"n_points": self.n_points, "previous": self.previous.to_dict(), "updated": self.updated.to_dict()}


@dataclass(frozen=True)
class ValidationRecord:
    """Nominal against calibrated model on the held-out (validation) poses.

    Attributes:
        n_poses: Validation poses.
        n_points: Sphere observations compared.
        before, after: Accuracy of the nominal and the calibrated model [m].
        improvement_percent: Eq. (14) per statistic [%], keyed as :meth:`Metrics.to_dict`;
            None when a statistic before calibration is 0.
        predicted_rmse: The comprehensive RMSE the parameter covariance predicts [m], or None.
        previous: For an update, the previous against the updated calibration on these poses.
    """

    n_poses: int
    n_points: int
    before: Metrics
    after: Metrics
    improvement_percent: Improvement | None = None
    predicted_rmse: float | None = None
    previous: Comparison | None = None

    @classmethod
    def of(
        cls,
        n_poses: int,
        n_points: int,
        before: Metrics,
        after: Metrics,
        *,
        predicted_rmse: float | None = None,
        previous: Comparison | None = None,
    ) -> ValidationRecord:
        """The record of an evaluation, with its Eq. (14) improvement."""
        try:
            eta = improvement_percent(before, after)
        except ValueError:  # a statistic is 0 before calibration
            eta = None
        return cls(n_poses, n_points, before, after, eta, predicted_rmse, previous)


__all__ = [
    "Comparison",
    "CrossValidationRecord",
    "DataRecord",
    "IdentificationRecord",
    "ParameterCovariance",
    "ParentRecord",
    "Provenance",
    "TrackerRegistration",
    "UpdateRecord",
    "ValidationRecord",
]
