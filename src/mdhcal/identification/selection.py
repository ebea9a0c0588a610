"""Choosing the parameters by cross-validation: fewer parameters that predict better.

Real data are not the paper's simulation: the model is never exact, and every
extra parameter also fits noise and unmodelled effects. Forward selection adds,
one at a time, the candidate parameter that lowers the K-fold cross-validated
RMSE most (folds are whole poses), and stops when no candidate lowers it by
more than ``min_gain``. Only the identification data are used; a held-out
validation set stays untouched.

:func:`fold_errors` refits the model on each training part (the real solver)
and predicts the held-out poses; the model choice of ``identify --select cv``
(:mod:`mdhcal.identification.cross_validation`) builds on it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from ..model.robot import MdhRobot
from .parameters import Parameter, ParameterSet
from .problem import build_identification_problem
from .solvers import refine_start, solve

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Selection:
    """The outcome of a forward selection.

    Attributes:
        parameters: The chosen columns (always-on first, then in the order added).
        steps: (name added, cross-validated RMSE [m]) per step; the first is the start.
    """

    parameters: ParameterSet
    steps: tuple[tuple[str, float], ...]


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


def shuffled_folds(n_poses: int, n_folds: int, seed: int) -> tuple[Array, ...]:
    """``n_folds`` folds of whole poses from a seeded permutation (pose indices, each fold sorted)."""
    rng = np.random.default_rng(seed)
    return tuple(np.sort(fold) for fold in np.array_split(rng.permutation(n_poses), n_folds))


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
        residual = check.evaluate(x)[0]
        out.append(residual[check.visible])
    return tuple(out)


def cross_validated_rmse(
    nominal: MdhRobot,
    measurements,
    parameters: ParameterSet,
    folds: Sequence[Array],
    *,
    build: Callable[..., object] = build_identification_problem,
    **options,
) -> float:
    """Comprehensive RMSE [m] of each fold predicted by a fit on the other folds."""
    stacked = np.vstack(fold_errors(nominal, measurements, parameters, folds, build=build, **options))
    return float(np.sqrt(np.mean(np.sum(stacked**2, axis=1))))


def forward_selection(
    nominal: MdhRobot,
    measurements,
    always: ParameterSet,
    candidates: ParameterSet,
    *,
    n_folds: int = 5,
    min_gain: float = 0.01,
    seed: int = 0,
    progress: Callable[[str, float], None] | None = None,
    folds: Sequence[Array] | None = None,
    score: Callable[[ParameterSet], float] | None = None,
    screen: Callable[[ParameterSet, Sequence[Parameter]], Sequence[float]] | None = None,
    significant: Callable[[ParameterSet, ParameterSet], bool] | None = None,
    **options,
) -> Selection:
    """Greedy forward selection of ``candidates`` on top of ``always``, by K-fold CV.

    Args:
        nominal: Nominal model.
        measurements: Identification data only.
        always: Columns kept in every model (e.g. joint offsets and registration).
        candidates: Columns that may be added.
        n_folds: Folds of whole poses.
        min_gain: Stop when the best candidate lowers the CV RMSE by less than this fraction.
        seed: Seed of the fold split.
        progress: Called with (name added, CV RMSE [m]) after each step.
        folds: The folds (pose indices); default :func:`shuffled_folds` of ``n_folds`` and ``seed``.
        score: The CV RMSE [m] of a parameter set; default :func:`cross_validated_rmse` on the
            folds (a refit per fold and set).
        screen: (chosen, remaining) -> an estimate of the CV RMSE of chosen + each remaining one,
            to rank them cheaply; the best one is then scored with ``score``. Default: ``score`` each.
        significant: (chosen, chosen + best) -> whether the gain is more than the CV's noise (e.g.
            :meth:`.LinearisedFolds.significant`); a refused column sets its group aside for the step,
            and the best of the other groups is tried. Default: ``min_gain`` alone.
        **options: Passed to :func:`build_identification_problem` (e.g. ``frame``).
    """
    if folds is None:
        folds = shuffled_folds(len(measurements.q), n_folds, seed)
    if score is None:

        def score(parameters: ParameterSet) -> float:
            return cross_validated_rmse(nominal, measurements, parameters, folds, **options)

    chosen = always
    best = score(chosen)
    steps = [("(start)", best)]
    remaining = list(candidates)
    while remaining:
        step = _step(chosen, remaining, score, screen, significant)
        if step is None:
            break
        k, value = step
        if value > best * (1.0 - min_gain):
            break
        chosen, best = chosen + ParameterSet((remaining[k],)), value
        steps.append((remaining.pop(k).name, best))
        if progress is not None:
            progress(*steps[-1])
    return Selection(parameters=chosen, steps=tuple(steps))


def _step(chosen, remaining, score, screen, significant) -> tuple[int, float] | None:
    """The column a forward step adds (index in ``remaining``) and its score, or None.

    The best by ``screen`` (else by ``score``); when ``significant`` refuses it, its
    group (e.g. gravity) is set aside for this step - one test per group and step,
    so a group of many noise columns does not get many tries - and the best of
    the other groups is tried.
    """
    if screen is None:
        values = [score(chosen + ParameterSet((p,))) for p in remaining]
    else:
        values = list(screen(chosen, remaining))
    aside: set[str] = set()
    for k in (int(i) for i in np.argsort(values, kind="stable")):
        if remaining[k].group in aside:
            continue
        if significant is not None and not significant(chosen, chosen + ParameterSet((remaining[k],))):
            aside.add(remaining[k].group)
            continue
        return k, (values[k] if screen is None else score(chosen + ParameterSet((remaining[k],))))
    return None


__all__ = ["Selection", "cross_validated_rmse", "fold_errors", "forward_selection", "shuffled_folds"]
