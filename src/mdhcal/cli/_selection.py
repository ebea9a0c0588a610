"""``identify --select cv``: the model choice in words (mm); the choice itself is :mod:`mdhcal.workflow.selection`."""

from __future__ import annotations

from typing import TextIO

import numpy as np

from ..identification.cross_validation import Candidate, ModelChoice
from ..units import MM_PER_M
from ..workflow.selection import DEFAULT_FOLDS as DEFAULT_FOLDS
from ..workflow.selection import DEFAULT_SEED as DEFAULT_SEED

SELECT_CHOICES = ("cv",)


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
