"""An honest choice of model: K-fold cross-validation over model families and parameter subsets.

``identify --select cv`` asks which model predicts poses it was not fitted to.
The candidates are the model *families* (:func:`model_families`: geometric;
geometric + gravity; geometric + scale; geometric + both) in full and, in each
family, the subset that forward selection keeps (:func:`.selection.forward_selection`:
joint offsets and registration always; the other MD-H errors and the family's
own columns - each gravity base column, each joint scale - one at a time, so a
family's subset holds only the non-geometric columns that lower the CV RMSE;
:func:`family_of` names the family it then belongs to). Every candidate's CV
RMSE comes from real refits (:func:`.selection.fold_errors`) on the
identification poses only; the forward steps rank their many subsets on the
same folds linearised at each step's model (one small least-squares problem
per fold and subset). :func:`gravity_joints` gives the joints a gravity family
models by default: those whose axis is not along gravity in most poses.

The folds are whole poses, seeded (:func:`make_folds`). Cells often measure in
single-joint sweeps (:func:`find_sweeps`); a sweep left wholly out of a fit
makes that fit extrapolate along its joint, so the poses of each sweep are
dealt over all folds, and :func:`find_extrapolations` names every held-out
pose that still lies outside the training poses' joint ranges: the CV estimate
then rests on extrapolation, and the result says so.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..exceptions import IdentificationError
from ..model.robot import MdhRobot
from ._gravity_joints import gravity_joints
from ._linearised_folds import LinearisedFolds
from .parameters import BASE, KINEMATIC, TARGET, ParameterSet, kinematic_parameter
from .problem import build_identification_problem
from .selection import fold_errors, forward_selection, shuffled_folds

Array = npt.NDArray[np.float64]

SWEEP_TOLERANCE = 1e-4  # [rad or m] a joint that moves less than this between two poses stands still
SWEEP_MIN_POSES = 3  # poses in a row, one joint moving: a sweep
EXTRAPOLATION_FRACTION = 0.2  # a held-out pose beyond the training range by this share of the joint's range


@dataclass(frozen=True)
class Family:
    """A model family: the geometric columns plus ``extra`` ones.

    Attributes:
        name: e.g. ``geometric + gravity``.
        extra: The non-geometric columns it adds (empty for ``geometric``).
    """

    name: str
    extra: ParameterSet


def model_families(gravity: ParameterSet | None = None, scale: ParameterSet | None = None) -> tuple[Family, ...]:
    """The families ``--select cv`` compares, simplest first: the one place they are defined.

    Args:
        gravity: The gravity-deflection columns, or None when not available for this robot and data.
        scale: The joint-scale columns, or None.
    """
    none = ParameterSet(())
    families = [Family("geometric", none)]
    if gravity is not None and len(gravity):
        families.append(Family("geometric + gravity", gravity))
    if scale is not None and len(scale):
        families.append(Family("geometric + scale", scale))
    if gravity is not None and len(gravity) and scale is not None and len(scale):
        families.append(Family("geometric + gravity + scale", gravity + scale))
    return tuple(families)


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

    Without sweeps this is :func:`.selection.shuffled_folds`. With them, the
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
        return shuffled_folds(n_poses, n_folds, seed)
    rng = np.random.default_rng(seed)
    in_sweep = [i for sweep in sweeps for i in sweep.poses]
    rest = rng.permutation(np.setdiff1d(np.arange(n_poses), in_sweep))
    order = np.concatenate([np.array(in_sweep, dtype=int), rest]).astype(int)
    fold_of = (np.arange(n_poses) + int(rng.integers(n_folds))) % n_folds
    return tuple(np.sort(order[fold_of == k]) for k in range(n_folds))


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
    folds = make_folds(len(q), n_folds, seed, sweeps, stratify)
    candidates: list[Candidate] = []

    def add(candidate: Candidate) -> None:
        candidates.append(candidate)
        if progress is not None:
            progress(candidate)

    for family in families:
        full = geometric + family.extra
        add(_cross_validate(family.name, family.name, nominal, measurements, full, folds, options))
        if subsets:
            subset = _forward_subset(nominal, measurements, geometric, family, full, folds, options)
            if subset is not None and all(set(subset.names) != set(c.parameters.names) for c in candidates):
                add(
                    _cross_validate(
                        f"{family.name}, forward subset",
                        family_of(subset, families),
                        nominal,
                        measurements,
                        subset,
                        folds,
                        options,
                    )
                )
    if all(not np.isfinite(c.cv_rmse) for c in candidates):
        raise IdentificationError(f"no model could be cross-validated: {candidates[0].failure}", folds=n_folds)
    return ModelChoice(
        candidates=tuple(candidates),
        chosen=_choose(candidates),
        folds=folds,
        seed=seed,
        sweeps=sweeps,
        stratified=bool(stratify and sweeps),
        extrapolations=find_extrapolations(q, folds),
        lonely_sweeps=sweeps_in_one_fold(sweeps, folds),
    )


def _choose(candidates: Sequence[Candidate]) -> int:
    """The fewest parameters within one standard error of the lowest CV RMSE (ties: the lower CV RMSE).

    Models that predict equally well within the CV estimate's own noise are
    told apart by their size: the extra columns of the larger one fit noise.
    """
    lowest = min(candidates, key=lambda c: c.cv_rmse)
    close = [k for k, c in enumerate(candidates) if c.cv_rmse <= lowest.cv_rmse + lowest.cv_rmse_se]
    return min(close, key=lambda k: (len(candidates[k].parameters), candidates[k].cv_rmse))


def _cross_validate(name, family, nominal, measurements, parameters, folds, options) -> Candidate:
    try:
        errors = fold_errors(nominal, measurements, parameters, folds, **options)
    except IdentificationError as err:
        return Candidate(name, family, parameters, float("inf"), (), failure=str(err))
    squared = np.sum(np.vstack(errors) ** 2, axis=1)
    rmse = float(np.sqrt(np.mean(squared)))
    se = float(np.std(squared, ddof=1) / np.sqrt(len(squared)) / (2.0 * rmse)) if len(squared) > 1 and rmse > 0 else 0.0
    per_fold = tuple(float(np.sqrt(np.mean(np.sum(e**2, axis=1)))) if len(e) else float("nan") for e in errors)
    return Candidate(name, family, parameters, rmse, per_fold, se)


def joint_offsets(nominal: MdhRobot) -> ParameterSet:
    """dtheta of each revolute joint, dd of each prismatic one: the joint offsets."""
    kinds = ["d" if link.is_prismatic else "theta" for link in nominal.table.links]
    return ParameterSet(tuple(kinematic_parameter(kind, i) for i, kind in enumerate(kinds, 1)))


def _forward_subset(nominal, measurements, geometric, family, full, folds, options) -> ParameterSet | None:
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
    try:
        screen = LinearisedFolds(build_identification_problem(nominal, measurements, full, **options), folds)

        def significant(chosen: ParameterSet, larger: ParameterSet) -> bool:
            return _beyond_noise(screen, chosen, larger)

        selection = forward_selection(
            nominal,
            measurements,
            always,
            kinematic.without(offsets) + family.extra,
            folds=folds,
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
    "Extrapolation",
    "Family",
    "ModelChoice",
    "Sweep",
    "choose_model",
    "find_extrapolations",
    "family_of",
    "find_sweeps",
    "gravity_joints",
    "joint_offsets",
    "make_folds",
    "model_families",
    "sweeps_in_one_fold",
]
