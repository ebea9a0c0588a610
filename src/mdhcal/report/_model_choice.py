"""The report's "Model choice" section: how ``identify --select cv`` chose the parameters.

It shows every candidate with its cross-validation RMSE and that estimate's standard error
(:class:`mdhcal.identification.cross_validation.Candidate`), the one-standard-error rule that
picked the chosen one (the fewest parameters within one standard error of the lowest CV RMSE,
Breiman et al.), the hold-out accuracy that predicts, and the extrapolation notes. The numbers
are those of the :class:`~mdhcal.identification.cross_validation.ModelChoice`, in mm.
"""

from __future__ import annotations

import html

import numpy as np

from ..identification.cross_validation import Candidate, ModelChoice
from ..units import MM_PER_M
from ._tables import table

SECTION_ID = "model-choice"


def model_choice_section(choice: ModelChoice, extrapolation: str = "") -> str:
    """The section's HTML.

    Args:
        choice: What cross-validation compared and chose.
        extrapolation: The warning when the CV estimate rests on extrapolation (held-out poses beyond
            their fit's joint ranges, a sweep inside one fold), or '' when there is none.
    """
    best = choice.best
    lowest = min(choice.candidates, key=lambda c: c.cv_rmse)
    bound = lowest.cv_rmse + lowest.cv_rmse_se
    n_poses = int(sum(len(fold) for fold in choice.folds))
    intro = (
        f"{len(choice.folds)}-fold cross-validation on the {n_poses} identification poses (whole poses held "
        f"out, seed {choice.seed}){_sweeps_text(choice)}. Each candidate is fitted without a fold's poses and "
        "scored on them; its CV RMSE is the comprehensive RMSE of every held-out pose, with the standard "
        "error of that estimate."
    )
    rows = [_row(c, k == choice.chosen, bound) for k, c in enumerate(choice.candidates)]
    classes = ["total" if k == choice.chosen else "" for k in range(len(choice.candidates))]
    header = ["candidate", "parameters", "CV RMSE [mm]", "standard error [mm]", "within one se", ""]
    rule = (
        f"Chosen: <b>{html.escape(best.name)}</b> ({len(best.parameters)} parameters), by the one-standard-error "
        f"rule: the lowest CV RMSE is {_mm(lowest.cv_rmse)} &plusmn; {_mm(lowest.cv_rmse_se)} mm "
        f"({html.escape(lowest.name)}), so every candidate at or below {_mm(bound)} mm predicts as well within "
        "the estimate's own noise, and the one with the fewest parameters among them is chosen (the extra "
        "columns of a larger one fit noise)."
    )
    predicted = (
        f"Predicted hold-out accuracy: <b>{_mm(choice.predicted_rmse)} mm</b> comprehensive RMSE "
        "(the chosen model's CV RMSE) on poses like the identification poses."
    )
    notes = (
        f'<p class="verdict warn">Extrapolation: {html.escape(extrapolation)}</p>'
        if extrapolation
        else '<p class="note">Extrapolation: none; every held-out pose lay within the joint ranges its fit saw.</p>'
    )
    body = f"<p>{html.escape(intro)}</p>" + table(header, rows, numeric=(1, 2, 3), classes=classes)
    body += f"<p>{rule}</p><p>{predicted}</p>{notes}"
    return f'<section id="{SECTION_ID}"><h2>Model choice</h2>{body}</section>'


def _row(candidate: Candidate, chosen: bool, bound: float) -> list[str]:
    finite = bool(np.isfinite(candidate.cv_rmse))
    rmse = _mm(candidate.cv_rmse) if finite else f"failed: {candidate.failure}"
    se = _mm(candidate.cv_rmse_se) if finite else ""
    within = ("yes" if candidate.cv_rmse <= bound else "no") if finite else ""
    return [candidate.name, str(len(candidate.parameters)), rmse, se, within, "chosen" if chosen else ""]


def _sweeps_text(choice: ModelChoice) -> str:
    if not choice.sweeps:
        return ""
    joints = ", ".join(str(j) for j in sorted({s.joint for s in choice.sweeps}))
    how = "each dealt over all folds" if choice.stratified else "not stratified"
    return f"; {len(choice.sweeps)} single-joint sweeps (joints {joints}), {how}"


def _mm(value: float) -> str:
    return f"{value * MM_PER_M:.4f}"


__all__ = ["SECTION_ID", "model_choice_section"]
