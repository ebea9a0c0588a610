"""The folds of a cross-validation and the CV RMSE: the one place both are defined.

Folds are whole poses, seeded (:func:`make_folds`; :func:`pose_folds` is the
split the model choice and the forward selection both use). Cells often
measure in single-joint sweeps (:func:`find_sweeps`); a sweep left wholly out
of a fit makes that fit extrapolate along its joint, so the poses of each sweep
are dealt over all folds, and :func:`find_extrapolations` names every held-out
pose that still lies outside the training poses' joint ranges.

:func:`fold_errors` refits the model on each training part (the real solver)
and predicts the held-out poses; :class:`CvScore` turns those errors into the
CV RMSE, its standard error and the RMSE per fold (:func:`pooled_rmse` is the
comprehensive RMSE every score uses, the linearised screen's too).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from ..exceptions import IdentificationError
from ..model.robot import MdhRobot
from .parameters import ParameterSet
from .problem import build_identification_problem
from .solvers import refine_start, solve

Array = npt.NDArray[np.float64]

SWEEP_TOLERANCE = 1e-4  # [rad or m] a joint that moves less than this between two poses stands still
SWEEP_MIN_POSES = 3  # poses in a row, one joint moving: a sweep
EXTRAPOLATION_FRACTION = 0.2  # a held-out pose beyond the training range by this share of the joint's range


@dataclass(frozen=True)
class Sweep:
    """Consecutive poses (file order) in which one joint alone moves.

    Attributes:
        joint: 1-based joint that moves.
        poses: Pose indices in the order of that joint's value, at least :data:`SWEEP_MIN_POSES`.
    """

    joint: int
    poses: tuple[int, ...]


def find_sweeps(q: npt.ArrayLike, tolerance: float = SWEEP_TOLERANCE) -> tuple[Sweep, ...]:
    """The single-joint sweeps of a pose list.

    Args:
        q: Joint values in measurement order [rad or m], shape (M, n).
        tolerance: A joint that changes by less than this between two poses stands still.
    """
    q = np.asarray(q, dtype=float)
    moved = np.abs(np.diff(q, axis=0)) > tolerance  # (M - 1, n)
    single = np.where(moved.sum(axis=1) == 1, np.argmax(moved, axis=1), -1)
    sweeps, start = [], 0
    while start < len(single):
        end = start
        while single[start] >= 0 and end + 1 < len(single) and single[end + 1] == single[start]:
            end += 1
        if single[start] >= 0 and end - start + 2 >= SWEEP_MIN_POSES:
            joint = int(single[start])
            poses = sorted(range(start, end + 2), key=lambda i: q[i, joint])
            sweeps.append(Sweep(joint + 1, tuple(poses)))
            start = end + 2  # the last pose of a sweep does not start the next
        else:
            start += 1
    return tuple(sweeps)


def make_folds(
    n_poses: int, n_folds: int, seed: int, sweeps: Sequence[Sweep] = (), stratify: bool = True
) -> tuple[Array, ...]:
    """Seeded folds of whole poses; with ``stratify``, each sweep's poses are dealt over all folds.

    Without sweeps: a seeded permutation of the poses cut into ``n_folds`` near-equal
    parts (:func:`numpy.array_split`). With them, the
    poses of each sweep, in the order of the moving joint, are dealt to the
    folds in turn (from a seeded fold), then the other poses, shuffled: a sweep
    of at least ``n_folds`` poses has poses in every fold, no two neighbours of
    a sweep share a fold, and a held-out end of a sweep lies one step beyond
    the poses its fit saw.

    Raises:
        IdentificationError: for fewer than 2 folds or more folds than poses.
    """
    if not 2 <= n_folds <= n_poses:
        raise IdentificationError(f"cross-validation needs 2 to {n_poses} folds, got {n_folds}", poses=n_poses)
    if not (stratify and sweeps):
        return _shuffled_folds(n_poses, n_folds, seed)
    rng = np.random.default_rng(seed)
    in_sweep = [i for sweep in sweeps for i in sweep.poses]
    rest = rng.permutation(np.setdiff1d(np.arange(n_poses), in_sweep))
    order = np.concatenate([np.array(in_sweep, dtype=int), rest]).astype(int)
    fold_of = (np.arange(n_poses) + int(rng.integers(n_folds))) % n_folds
    return tuple(np.sort(order[fold_of == k]) for k in range(n_folds))


def _shuffled_folds(n_poses: int, n_folds: int, seed: int) -> tuple[Array, ...]:
    """``n_folds`` folds of whole poses from a seeded permutation (pose indices, each fold sorted)."""
    rng = np.random.default_rng(seed)
    return tuple(np.sort(fold) for fold in np.array_split(rng.permutation(n_poses), n_folds))


def pose_folds(q: npt.ArrayLike, n_folds: int, seed: int, stratify: bool = True) -> tuple[Array, ...]:
    """The folds of the poses ``q`` (M, n) [rad or m]: :func:`make_folds` over their :func:`find_sweeps`.

    The one split of ``identify --select cv``: the model choice, its forward
    selections and their linearised screens all hold out these poses.
    """
    q = np.asarray(q, dtype=float)
    return make_folds(len(q), n_folds, seed, find_sweeps(q), stratify)


@dataclass(frozen=True)
class Extrapolation:
    """A held-out pose outside its training poses' range of one joint.

    Attributes:
        pose: Pose index.
        fold: 0-based fold that held it out.
        joint: 1-based joint.
        beyond: How far outside the training range [rad or m].
        fraction: ``beyond`` over the joint's range in all identification poses.
    """

    pose: int
    fold: int
    joint: int
    beyond: float
    fraction: float


def find_extrapolations(
    q: npt.ArrayLike, folds: Sequence[Array], fraction: float = EXTRAPOLATION_FRACTION
) -> tuple[Extrapolation, ...]:
    """Held-out poses beyond their fit's joint ranges by more than ``fraction`` of each joint's range, worst first.

    Args:
        q: Joint values [rad or m], shape (M, n).
        folds: Pose indices per fold.
        fraction: Share of a joint's range over all poses that counts as extrapolation.
    """
    q = np.asarray(q, dtype=float)
    spread = np.ptp(q, axis=0) if len(q) else np.zeros(q.shape[1])
    found = []
    for k, fold in enumerate(folds):
        train = np.setdiff1d(np.arange(len(q)), fold)
        low, high = q[train].min(axis=0), q[train].max(axis=0)
        for i in fold:
            beyond = np.maximum(np.maximum(low - q[i], q[i] - high), 0.0)
            for j in np.flatnonzero((spread > SWEEP_TOLERANCE) & (beyond > fraction * np.maximum(spread, 1e-300))):
                found.append(Extrapolation(int(i), k, int(j) + 1, float(beyond[j]), float(beyond[j] / spread[j])))
    return tuple(sorted(found, key=lambda e: -e.fraction))


def sweeps_in_one_fold(sweeps: Sequence[Sweep], folds: Sequence[Array]) -> tuple[Sweep, ...]:
    """The sweeps whose poses all lie in one fold (no fit of that fold sees them)."""
    fold_of = {int(i): k for k, fold in enumerate(folds) for i in fold}
    return tuple(s for s in sweeps if len({fold_of[i] for i in s.poses}) == 1)


def _subset(measurements, index: Array):
    """Rows ``index`` of a measurement set (MeasurementSet or a simple namespace)."""
    if hasattr(measurements, "subset"):
        return measurements.subset(index)
    fields = {k: v for k, v in vars(measurements).items()}
    for key in ("q", "points", "sigma", "payload_kg"):
        if fields.get(key) is not None:
            fields[key] = np.asarray(fields[key])[index]
    fields["pose_ids"] = [measurements.pose_ids[i] for i in index]
    return type(measurements)(**fields)


def fold_errors(
    nominal: MdhRobot,
    measurements,
    parameters: ParameterSet,
    folds: Sequence[Array],
    *,
    build: Callable[..., object] = build_identification_problem,
    **options,
) -> tuple[Array, ...]:
    """Per fold: the held-out sphere errors (measured - predicted) [m], shape (K_f, 3), of a fit on the other folds.

    Each fit is the real solver (:func:`.solvers.solve`, from the start
    :func:`.result.identify` uses) of ``parameters`` on the training poses. The
    held-out poses are predicted by the same measurement model at the fitted
    values: kinematics, sphere offsets, tracker registration and every
    non-geometric group (compliance, ...). Spheres not seen are left out.

    Raises:
        IdentificationError: when a training part cannot be identified.
    """
    out = []
    everything = np.arange(len(measurements.q))
    for fold in folds:
        train = refine_start(
            build(nominal, _subset(measurements, np.setdiff1d(everything, fold)), parameters, **options)
        )
        x = solve(train).values
        check = replace(
            build(nominal, _subset(measurements, np.sort(fold)), parameters, **options),
            target_offsets=train.target_offsets,
            transform_tracker_to_base_start=train.transform_tracker_to_base_start,
        )
        residual = check.residuals(x)  # without the Jacobian, which the held-out poses do not need
        out.append(residual[check.visible])
    return tuple(out)


def pooled_rmse(errors: Array) -> float:
    """Comprehensive RMSE [m] of sphere errors [m], shape (K, 3): ``sqrt(mean_k |e_k|^2)``."""
    return float(np.sqrt(np.mean(np.sum(errors**2, axis=1))))


@dataclass(frozen=True)
class CvScore:
    """The CV RMSE of one model, from its held-out errors.

    Attributes:
        rmse: Comprehensive RMSE of the held-out poses over all folds [m].
        se: Standard error of ``rmse`` [m], from the spread of the held-out squared errors
            (delta method: se(MSE) / (2 RMSE)); 0 for a single error or a zero RMSE.
        fold_rmse: The comprehensive RMSE per fold [m] (NaN for a fold with no seen sphere).
    """

    rmse: float
    se: float
    fold_rmse: tuple[float, ...]

    @classmethod
    def of(cls, errors: Sequence[Array]) -> CvScore:
        """The score of the held-out errors per fold [m], each shape (K_f, 3) (:func:`fold_errors`)."""
        stacked = np.vstack(errors)
        squared = np.sum(stacked**2, axis=1)
        rmse = pooled_rmse(stacked)
        se = 0.0
        if len(squared) > 1 and rmse > 0:
            se = float(np.std(squared, ddof=1) / np.sqrt(len(squared)) / (2.0 * rmse))
        return cls(rmse, se, tuple(pooled_rmse(e) if len(e) else float("nan") for e in errors))


def cross_validated_rmse(
    nominal: MdhRobot,
    measurements,
    parameters: ParameterSet,
    folds: Sequence[Array],
    *,
    build: Callable[..., object] = build_identification_problem,
    **options,
) -> float:
    """Comprehensive RMSE [m] of each fold predicted by a fit on the other folds (:attr:`CvScore.rmse`)."""
    return CvScore.of(fold_errors(nominal, measurements, parameters, folds, build=build, **options)).rmse


__all__ = [
    "CvScore",
    "Extrapolation",
    "Sweep",
    "cross_validated_rmse",
    "find_extrapolations",
    "find_sweeps",
    "fold_errors",
    "make_folds",
    "pooled_rmse",
    "pose_folds",
    "sweeps_in_one_fold",
]
