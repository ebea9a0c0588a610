"""``identify --select cv``: the candidate models of a run, the choice, and its words (mm and deg).

The families come from :func:`mdhcal.identification.cross_validation.model_families`;
this module only decides their columns for the run's robot and data: the
geometric columns of the default problem (MD-H errors, registration, sphere
offsets), gravity on the ``--gravity`` joints (default: every joint whose axis
is more than 1 deg from gravity in most identification poses,
:func:`~mdhcal.identification.cross_validation.gravity_joints`), and the scale
of every joint. Forward selection then keeps only the gravity and scale
columns that lower the CV RMSE.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TextIO

import numpy as np

from ..calibration.records import CrossValidationRecord
from ..exceptions import IdentificationError
from ..identification.cross_validation import Candidate, ModelChoice, choose_model, gravity_joints, model_families
from ..identification.parameters import DEFLECTION_GROUPS, GRAVITY, SCALE, ParameterSet
from ..identification.problem import build_identification_problem
from ..measurements import MeasurementSet
from ..model.mdh import MdhTable
from ..model.robot import MdhRobot
from ..units import MM_PER_M, PER_SI

SELECT_CHOICES = ("cv",)
DEFAULT_FOLDS = 5
DEFAULT_SEED = 0
_SHOWN_EXTRAPOLATIONS = 3


def choose_parameters(
    nominal: MdhRobot,
    ident: MeasurementSet,
    options: dict,
    *,
    gravity: tuple[int, ...] = (),
    n_folds: int = DEFAULT_FOLDS,
    seed: int = DEFAULT_SEED,
    progress: Callable[[Candidate], None] | None = None,
) -> ModelChoice:
    """Cross-validate the families of this robot and data on the identification rows (``options``: the problem's).

    Args:
        gravity: The gravity family's joints (``--gravity``); default :func:`gravity_joints` of the poses.

    Raises:
        IdentificationError: when no candidate can be cross-validated.
    """
    plain = {**options, "compliance": (), "gravity": (), "scale": ()}
    geometric = ParameterSet(
        tuple(
            p
            for p in build_identification_problem(nominal, ident, None, **plain).parameters
            if p.group not in DEFLECTION_GROUPS
        )
    )
    joints = tuple(j for j in (gravity or gravity_joints(nominal, ident.q)) if j <= nominal.nq)
    families = model_families(
        gravity=_group(nominal, ident, {**plain, "gravity": joints}, GRAVITY) if joints else None,
        scale=_group(nominal, ident, {**plain, "scale": tuple(range(1, nominal.nq + 1))}, SCALE),
    )
    return choose_model(nominal, ident, geometric, families, n_folds=n_folds, seed=seed, progress=progress, **plain)


def _group(nominal: MdhRobot, ident: MeasurementSet, options: dict, group: str) -> ParameterSet:
    """The columns of ``group`` the default problem with ``options`` holds."""
    try:
        return build_identification_problem(nominal, ident, None, **options).parameters.group(group)
    except IdentificationError:
        return ParameterSet(())


def _joint_amount(table: MdhTable, joint: int, value: float) -> str:
    unit = table.links[joint - 1].unit
    return f"{value * PER_SI[unit]:.1f} {unit}"


def extrapolation_text(choice: ModelChoice, table: MdhTable, pose_ids: tuple[str, ...]) -> str:
    """The plain warning when the CV estimate rests on extrapolation, else ''."""
    if not choice.rests_on_extrapolation:
        return ""
    names = table.joint_names
    parts = []
    if choice.extrapolations:
        poses = sorted({e.pose for e in choice.extrapolations})
        worst = [
            f"pose {pose_ids[e.pose]} (fold {e.fold + 1}) {_joint_amount(table, e.joint, e.beyond)} beyond the "
            f"range of {names[e.joint - 1]} ({100 * e.fraction:.0f} % of its range)"
            for e in choice.extrapolations[:_SHOWN_EXTRAPOLATIONS]
        ]
        parts.append(
            f"{len(poses)} of {len(pose_ids)} held-out poses lie outside the joint ranges of the poses "
            f"their fit saw; worst: {'; '.join(worst)}"
        )
    for sweep in choice.lonely_sweeps:
        parts.append(
            f"the sweep of {names[sweep.joint - 1]} (poses {pose_ids[sweep.poses[0]]} to "
            f"{pose_ids[sweep.poses[-1]]}) lies wholly in one fold"
        )
    return (
        "the CV estimate rests on extrapolation: " + "; ".join(parts) + ". Poses beyond the identification poses' "
        "joint ranges may be predicted worse than the estimate says."
    )


def choice_record(choice: ModelChoice, warning: str) -> CrossValidationRecord:
    """What the calibration file keeps of the choice."""
    return CrossValidationRecord(
        n_folds=len(choice.folds),
        seed=choice.seed,
        chosen=choice.best.name,
        predicted_rmse=choice.predicted_rmse,
        candidates=tuple((c.name, len(c.parameters), c.cv_rmse) for c in choice.candidates),
        extrapolation=warning,
    )


def choice_dict(choice: ModelChoice, warning: str) -> dict:
    """The ``model_selection`` entry of ``--json`` (mm)."""
    return {
        "method": "cross-validation",
        "n_folds": len(choice.folds),
        "seed": choice.seed,
        "chosen": choice.best.name,
        "parameters": choice.best.parameters.names,
        "predicted_rmse_mm": _mm(choice.predicted_rmse),
        "candidates": [
            {
                "name": c.name,
                "family": c.family,
                "n_parameters": len(c.parameters),
                "cv_rmse_mm": _mm(c.cv_rmse),
                "cv_rmse_se_mm": _mm(c.cv_rmse_se),
                "fold_rmse_mm": [_mm(v) for v in c.fold_rmse],
                **({"failure": c.failure} if c.failure else {}),
            }
            for c in choice.candidates
        ],
        "sweeps": [{"joint": s.joint, "n_poses": len(s.poses)} for s in choice.sweeps],
        "stratified": choice.stratified,
        "extrapolation": warning or None,
    }


def _mm(value: float) -> float | None:
    return float(value * MM_PER_M) if np.isfinite(value) else None


def candidate_line(candidate: Candidate) -> str:
    """One row of the candidates' table."""
    finite = np.isfinite(candidate.cv_rmse)
    rmse = f"{'failed':>21s}"
    if finite:
        rmse = f"{candidate.cv_rmse * MM_PER_M:12.4f} ± {candidate.cv_rmse_se * MM_PER_M:.4f}"
    tail = f"  ({candidate.failure})" if candidate.failure else ""
    return f"  {candidate.name:44s} {len(candidate.parameters):10d} {rmse}{tail}"


def print_model_choice(choice: ModelChoice, warning: str, n_poses: int, out: TextIO) -> None:
    """The candidates with their CV RMSE, the chosen one, the predicted accuracy and any extrapolation warning."""
    print(
        f"Model choice: {len(choice.folds)}-fold cross-validation on the {n_poses} identification poses "
        f"(whole poses, seed {choice.seed})",
        file=out,
    )
    if choice.sweeps:
        joints = ", ".join(str(j) for j in sorted({s.joint for s in choice.sweeps}))
        how = "each dealt over all folds" if choice.stratified else "not stratified"
        print(f"  {len(choice.sweeps)} single-joint sweeps found (joints {joints}), {how}", file=out)
    print(f"  {'candidate':44s} {'parameters':>10s} {'CV RMSE ± se (mm)':>21s}", file=out)
    for k, candidate in enumerate(choice.candidates):
        print(candidate_line(candidate) + ("  <- chosen" if k == choice.chosen else ""), file=out)
    families = [c.name for c in choice.candidates if ", forward subset" not in c.name]
    missing = [f for f in families if f"{f}, forward subset" not in {c.name for c in choice.candidates}]
    if missing:
        print(
            f"  (not listed: the forward subset of {', '.join(missing)}: the columns of a model above, or no fit)",
            file=out,
        )
    print(
        f"  chosen: {choice.best.name} ({len(choice.best.parameters)} parameters, the fewest within one standard "
        f"error of the lowest CV RMSE); predicted hold-out RMSE "
        f"{choice.predicted_rmse * MM_PER_M:.4f} mm (its CV RMSE)",
        file=out,
    )
    if warning:
        print(f"  warning: {warning}", file=out)
    print("", file=out)


def cross_validation_line(measured_m: float, choice: ModelChoice) -> str:
    """Measured validation RMSE against the cross-validation estimate."""
    predicted = choice.predicted_rmse
    return (
        f"validation RMSE against the cross-validation estimate: measured {measured_m * MM_PER_M:.4f} mm, "
        f"predicted {predicted * MM_PER_M:.4f} mm ({100 * (predicted / measured_m - 1):+.0f} %)"
    )
