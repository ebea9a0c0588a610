"""Choosing the parameters by cross-validation: fewer parameters that predict better.

Real data are not the paper's simulation: the model is never exact, and every
extra parameter also fits noise and unmodelled effects. Forward selection adds,
one at a time, the candidate parameter that lowers the K-fold cross-validated
RMSE most (folds are whole poses), and stops when no candidate lowers it by
more than ``min_gain``. Only the identification data are used; a held-out
validation set stays untouched.

The folds and the CV RMSE are those of :mod:`.folds` (:func:`.folds.pose_folds`,
:func:`.folds.cross_validated_rmse`): the same partition, for the same seed, as
the model choice of ``identify --select cv`` (:mod:`.cross_validation`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..model.robot import MdhRobot
from .folds import cross_validated_rmse, pose_folds
from .parameters import Parameter, ParameterSet

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Selection:
    """The outcome of a forward selection.

    Attributes:
        parameters: The chosen columns (always-on first, then in the order added).
        steps: (name added, cross-validated RMSE [m]) per step; the first is the start.
        folds: The folds (pose indices) of the cross-validation.
    """

    parameters: ParameterSet
    steps: tuple[tuple[str, float], ...]
    folds: tuple[Array, ...] = ()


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
        folds: The folds (pose indices); default :func:`.folds.pose_folds` of ``n_folds`` and ``seed``
            (the folds :func:`.cross_validation.choose_model` uses for the same seed).
        score: The CV RMSE [m] of a parameter set; default :func:`cross_validated_rmse` on the
            folds (a refit per fold and set).
        screen: (chosen, remaining) -> an estimate of the CV RMSE of chosen + each remaining one,
            to rank them cheaply; the best one is then scored with ``score``. Default: ``score`` each.
        significant: (chosen, chosen + best) -> whether the gain is more than the CV's noise (e.g.
            :meth:`.LinearisedFolds.significant`); a refused column sets its group aside for the step,
            and the best of the other groups is tried. Default: ``min_gain`` alone.
        **options: Passed to :func:`build_identification_problem` (e.g. ``frame``).
    """
    folds = pose_folds(measurements.q, n_folds, seed) if folds is None else tuple(folds)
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
    return Selection(parameters=chosen, steps=tuple(steps), folds=folds)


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


__all__ = ["Selection", "forward_selection"]
