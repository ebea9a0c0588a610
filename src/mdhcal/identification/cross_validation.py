"""An honest choice of model: K-fold cross-validation over model families and parameter subsets.

``identify --select cv`` asks which model predicts poses it was not fitted to.
The candidates are the model *families* (:func:`model_families`: geometric;
geometric + gravity; geometric + scale; geometric + both) in full and, in each
family, the subset that forward selection keeps (:func:`.selection.forward_selection`:
joint offsets and registration always; the other MD-H errors and the family's
own columns - each gravity base column, each joint scale - one at a time, so a
family's subset holds only the non-geometric columns that lower the CV RMSE;
:func:`family_of` names the family it then belongs to). Every candidate's CV
RMSE comes from real refits (:func:`.folds.fold_errors`, scored by
:class:`.folds.CvScore`) on the identification poses only; the forward steps rank their many subsets on the
same folds linearised at each step's model (one small least-squares problem
per fold and subset). :func:`gravity_joints` gives the joints a gravity family
models by default: those whose axis is not along gravity in most poses.

The folds are whole poses, seeded, each single-joint sweep dealt over all
folds (:func:`.folds.pose_folds`, the same split the forward selection uses);
a held-out pose that still lies outside its training poses' joint ranges
(:func:`.folds.find_extrapolations`) means the CV estimate rests on
extrapolation, and the result says so.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ..exceptions import IdentificationError
from ..model.robot import MdhRobot
from ._gravity_joints import gravity_joints
from .folds import (
    CvScore,
    Extrapolation,
    Sweep,
    find_extrapolations,
    find_sweeps,
    fold_errors,
    pose_folds,
    sweeps_in_one_fold,
)
from .parameters import BASE, KINEMATIC, TARGET, ParameterSet, kinematic_parameter
from .problem import build_identification_problem

if TYPE_CHECKING:  # imported where used: identify without --select loads this module for ModelChoice alone
    from ._linearised_folds import LinearisedFolds

Array = npt.NDArray[np.float64]

TIE_RTOL = 1e-9  # CV RMSEs this close are equal: the refits' round-off (and the solver's tolerance) is below it


@dataclass(frozen=True)
class Family:
    """A model family: the geometric columns plus ``extra`` ones.

    Attributes:
        name: e.g. ``geometric + gravity``.
        extra: The non-geometric columns it adds (empty for ``geometric``).
    """

    name: str
    extra: ParameterSet


def model_families(
    gravity: ParameterSet | None = None,
    scale: ParameterSet | None = None,
    thermal: ParameterSet | None = None,
    harmonic: ParameterSet | None = None,
    gravity_harmonic: ParameterSet | None = None,
) -> tuple[Family, ...]:
    """The families ``--select cv`` compares, simplest first: the one place they are defined.

    Args:
        gravity: The gravity-deflection columns, or None when not available for this robot and data.
        scale: The joint-scale columns, or None.
        thermal: The thermal columns (:mod:`.thermal`), or None (data without varying temperatures):
            ``geometric + thermal``, and the largest other family with them.
        harmonic: The harmonic columns beside the joint offsets alone (:mod:`.harmonic`), or None.
        gravity_harmonic: The harmonic columns beside the offsets and ``gravity`` (a counterbalance
            on top of the links' gravity), or None.
    """
    none = ParameterSet(())
    families = [Family("geometric", none)]
    if gravity is not None and len(gravity):
        families.append(Family("geometric + gravity", gravity))
    if scale is not None and len(scale):
        families.append(Family("geometric + scale", scale))
    if gravity is not None and len(gravity) and scale is not None and len(scale):
        families.append(Family("geometric + gravity + scale", gravity + scale))
    largest = families[-1]  # the richest family of gravity and scale, before the harmonic ones
    if harmonic is not None and len(harmonic):
        families.append(Family("geometric + harmonic", harmonic))
    if gravity is not None and len(gravity) and gravity_harmonic is not None and len(gravity_harmonic):
        families.append(Family("geometric + gravity + harmonic", gravity + gravity_harmonic))
    if thermal is not None and len(thermal):
        families.append(Family("geometric + thermal", thermal))
        if len(largest.extra):
            families.append(Family(f"{largest.name} + thermal", largest.extra + thermal))
    return tuple(families)


@dataclass(frozen=True)
class Candidate:
    """One model compared by cross-validation.

    Attributes:
        name: e.g. ``geometric``, ``geometric + gravity, forward subset``.
        family: The family's name.
        parameters: Its columns.
        cv_rmse: Comprehensive RMSE of the held-out poses over all folds [m]; inf when a fold failed.
        fold_rmse: The same per fold [m], shape (K,).
        cv_rmse_se: Standard error of ``cv_rmse`` [m], from the spread of the held-out squared errors
            (delta method: se(MSE) / (2 RMSE)).
        failure: Why a fold could not be fitted, else ''.
    """

    name: str
    family: str
    parameters: ParameterSet
    cv_rmse: float
    fold_rmse: tuple[float, ...]
    cv_rmse_se: float = float("inf")
    failure: str = ""


@dataclass(frozen=True)
class ModelChoice:
    """What cross-validation chose, and on what grounds.

    Attributes:
        candidates: Every model compared, in the order tried.
        chosen: Index of the chosen one: the one with the fewest parameters whose CV RMSE is within
            one standard error of the lowest (the "one standard error" rule of Breiman et al.).
        folds: Pose indices per fold.
        seed: Seed of the folds.
        sweeps: Single-joint sweeps found in the identification poses.
        stratified: Whether the folds dealt each sweep over all folds.
        extrapolations: Held-out poses beyond their fit's joint ranges, worst first.
        lonely_sweeps: Sweeps wholly inside one fold.
    """

    candidates: tuple[Candidate, ...]
    chosen: int
    folds: tuple[Array, ...]
    seed: int
    sweeps: tuple[Sweep, ...] = ()
    stratified: bool = False
    extrapolations: tuple[Extrapolation, ...] = ()
    lonely_sweeps: tuple[Sweep, ...] = ()

    @property
    def best(self) -> Candidate:
        return self.candidates[self.chosen]

    @property
    def predicted_rmse(self) -> float:
        """The chosen model's CV RMSE [m]: the predicted hold-out accuracy."""
        return self.best.cv_rmse

    @property
    def rests_on_extrapolation(self) -> bool:
        return bool(self.extrapolations or self.lonely_sweeps)


def choose_model(
    nominal: MdhRobot,
    measurements,
    geometric: ParameterSet,
    families: Sequence[Family] = (Family("geometric", ParameterSet(())),),
    *,
    n_folds: int = 5,
    seed: int = 0,
    subsets: bool = True,
    stratify: bool = True,
    progress: Callable[[Candidate], None] | None = None,
    **options,
) -> ModelChoice:
    """Cross-validate every family and its forward subset on ``measurements``; choose.

    Args:
        nominal: Nominal model.
        measurements: The identification poses only.
        geometric: The geometric columns (kinematic, base, target) every family holds.
        families: From :func:`model_families`.
        n_folds: Folds of whole poses.
        seed: Seed of the folds.
        subsets: Also try each family's forward-selected subset.
        stratify: Deal each single-joint sweep over all folds.
        progress: Called with each candidate once cross-validated.
        **options: Passed to :func:`build_identification_problem` (``frame``, ``target_offsets``, ...).

    Raises:
        IdentificationError: when no candidate can be cross-validated.
    """
    q = np.asarray(measurements.q, dtype=float)
    sweeps = find_sweeps(q)
    folds = pose_folds(q, n_folds, seed, stratify)
    candidates = _candidates(nominal, measurements, geometric, families, folds, subsets, progress, options)
    if all(not np.isfinite(c.cv_rmse) for c in candidates):
        raise IdentificationError(f"no model could be cross-validated: {candidates[0].failure}", folds=n_folds)
    return ModelChoice(
        candidates=candidates,
        chosen=_choose(candidates),
        folds=folds,
        seed=seed,
        sweeps=sweeps,
        stratified=bool(stratify and sweeps),
        extrapolations=find_extrapolations(q, folds),
        lonely_sweeps=sweeps_in_one_fold(sweeps, folds),
    )


def _candidates(
    nominal: MdhRobot,
    measurements,
    geometric: ParameterSet,
    families: Sequence[Family],
    folds: Sequence[Array],
    subsets: bool,
    progress: Callable[[Candidate], None] | None,
    options: dict,
) -> tuple[Candidate, ...]:
    """Every family in full and, with ``subsets``, its forward subset (when new), cross-validated in that order."""
    candidates: list[Candidate] = []

    def add(candidate: Candidate) -> None:
        candidates.append(candidate)
        if progress is not None:
            progress(candidate)

    screen = _shared_screen(nominal, measurements, geometric, families, folds, options) if subsets else None
    for family in families:
        full = geometric + family.extra
        add(_cross_validate(family.name, family.name, nominal, measurements, full, folds, options))
        if not subsets:
            continue
        subset = _forward_subset(nominal, measurements, geometric, family, full, screen)
        if subset is not None and all(set(subset.names) != set(c.parameters.names) for c in candidates):
            name = f"{family.name}, forward subset"
            add(_cross_validate(name, family_of(subset, families), nominal, measurements, subset, folds, options))
    return tuple(candidates)


def _choose(candidates: Sequence[Candidate]) -> int:
    """The fewest parameters within one standard error of the lowest CV RMSE (ties: the lower CV RMSE).

    Models that predict equally well within the CV estimate's own noise are
    told apart by their size: the extra columns of the larger one fit noise.
    CV RMSEs equal to round-off (``TIE_RTOL``) are a tie, which goes to the
    earlier candidate: equivalent models (a joint-2 gravity column and the first
    harmonic of q2 span the same columns) are then not chosen by round-off.
    """
    lowest = min(candidates, key=lambda c: c.cv_rmse)
    close = [k for k, c in enumerate(candidates) if c.cv_rmse <= lowest.cv_rmse + lowest.cv_rmse_se]
    fewest = min(len(candidates[k].parameters) for k in close)
    smallest = [k for k in close if len(candidates[k].parameters) == fewest]
    best = min(candidates[k].cv_rmse for k in smallest)
    return next(k for k in smallest if candidates[k].cv_rmse <= best * (1.0 + TIE_RTOL))


def _cross_validate(name, family, nominal, measurements, parameters, folds, options) -> Candidate:
    try:
        errors = fold_errors(nominal, measurements, parameters, folds, **options)
    except IdentificationError as err:
        return Candidate(name, family, parameters, float("inf"), (), failure=str(err))
    score = CvScore.of(errors)
    return Candidate(name, family, parameters, score.rmse, score.fold_rmse, score.se)


def joint_offsets(nominal: MdhRobot) -> ParameterSet:
    """dtheta of each revolute joint, dd of each prismatic one: the joint offsets."""
    kinds = ["d" if link.is_prismatic else "theta" for link in nominal.table.links]
    return ParameterSet(tuple(kinematic_parameter(kind, i) for i, kind in enumerate(kinds, 1)))


def _shared_screen(nominal, measurements, geometric, families, folds, options) -> LinearisedFolds | None:
    """One linearised screen over the columns of every family, shared by their forward selections.

    A subset's linearised CV RMSE uses its own columns only, so the screen of the union gives each
    family the numbers of its own; the fits it linearises at (a set of columns on all poses) are
    the same in every family, and their common first steps are fitted once. None when the union
    cannot make a problem (each family's forward subset is then left out).
    """
    from ._linearised_folds import LinearisedFolds

    union = geometric
    for family in families:
        union = union + ParameterSet(tuple(p for p in family.extra if p.name not in set(union.names)))
    try:
        return LinearisedFolds(build_identification_problem(nominal, measurements, union, **options), folds)
    except IdentificationError:
        return None


def _forward_subset(
    nominal, measurements, geometric, family, full, screen: LinearisedFolds | None
) -> ParameterSet | None:
    """Forward selection in ``family``: offsets and registration always; MD-H errors and the family's columns.

    The candidates are the union of the other MD-H errors and the family's own
    columns, one at a time (each gravity base column, each joint scale): the
    subset keeps only what lowers the CV RMSE. Each step ranks the remaining
    columns by their CV RMSE linearised at the step's model (:class:`LinearisedFolds`)
    and stops at a gain below 1 % or below two standard errors of the paired gain
    (:meth:`LinearisedFolds.significant`: the CV's own noise); the subset is in ``full``'s order.
    """
    kinematic = geometric.group(KINEMATIC)
    offsets = [n for n in joint_offsets(nominal).names if n in kinematic.names]
    registration = ParameterSet(tuple(p for p in geometric if p.group in (BASE, TARGET)))
    always = kinematic.select(offsets) + registration
    if screen is None:
        return None
    from .selection import forward_selection

    try:

        def significant(chosen: ParameterSet, larger: ParameterSet) -> bool:
            return _beyond_noise(screen, chosen, larger)

        selection = forward_selection(
            nominal,
            measurements,
            always,
            kinematic.without(offsets) + family.extra,
            folds=screen.folds,
            screen=screen.screen,
            score=screen.rmse,
            significant=significant,
        )
    except IdentificationError:
        return None
    chosen = set(selection.parameters.names)
    return ParameterSet(tuple(p for p in full if p.name in chosen))


def _beyond_noise(screen: LinearisedFolds, chosen: ParameterSet, larger: ParameterSet) -> bool:
    """An MD-H error joins at a 1 % gain; a gravity or scale column also needs a gain beyond the CV's noise."""
    added = next(p for p in larger if p.name not in set(chosen.names))
    return added.group in (KINEMATIC, BASE, TARGET) or screen.significant(chosen, larger)


def family_of(parameters: ParameterSet, families: Sequence[Family]) -> str:
    """The name of the family whose non-geometric groups are those ``parameters`` hold (a subset may drop some)."""
    held = {p.group for p in parameters if p.group not in (KINEMATIC, BASE, TARGET)}
    for family in families:
        if {p.group for p in family.extra} == held:
            return family.name
    return families[-1].name if families else "geometric"


__all__ = [
    "Candidate",
    "Family",
    "ModelChoice",
    "choose_model",
    "family_of",
    "gravity_joints",
    "joint_offsets",
    "model_families",
]
