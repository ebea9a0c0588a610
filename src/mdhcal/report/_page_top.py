"""The top of the calibration report: the title, the source table, the headline, the verdict, the outliers."""

from __future__ import annotations

import html
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime, timezone

import numpy as np

from .._version import __version__
from ..identification.result import IdentificationResult
from ..identification.robust import outlier_level_text
from ._charts import _Evaluation, _mm
from ._tables import table


@dataclass(frozen=True)
class ReportSource:
    """Where the report's numbers come from, for its header.

    Attributes:
        robot: The robot's name (the MD-H table's).
        model_file: The model file (MD-H YAML or URDF), or a phrase such as ``shipped default``.
        data_file: The measurement file; ``-`` for standard input.
        data_sha256: SHA-256 (hex) of the data's bytes, or None when unknown.
        model_kind: How the header names ``model_file`` (an update's is the previous calibration).
    """

    robot: str
    model_file: str
    data_file: str
    data_sha256: str | None = None
    model_kind: str = "Model file"


def _header(
    title: str,
    result: IdentificationResult,
    view: _Evaluation,
    sigma: float | None,
    source: ReportSource | None,
    scene: str | None,
) -> str:
    before, after = view.before.total.rmse, view.after.total.rmse
    eta = (before - after) / before * 100.0 if before > 0 else float("nan")
    word = "better" if eta >= 0 else "worse"
    gain = f' <span class="nw">({abs(eta):.1f}&nbsp;% {word})</span>' if np.isfinite(eta) else ""
    problems = getattr(result, "problems", lambda: ())()
    state, why = _standing(view, eta, bool(problems))
    headline = (
        f'Comprehensive RMSE on {view.where} poses: <span class="nw">{_mm(before)} mm &rarr; '
        f'{_mm(after)} mm</span>{gain}<span class="why">{why}</span>'
    )
    verdict, good = _verdict(result, after, sigma)
    untrusted = (
        f'<p class="verdict" id="untrusted"><b>Not trustworthy</b> (written on request): '
        f"{'<br>'.join(html.escape(p.message) for p in problems)}</p>"
        if problems
        else ""
    )
    return (
        f"<h1>{html.escape(title)}</h1>{_source_block(result, view, source, scene)}{untrusted}"
        f'<p class="headline {state}" id="headline" data-state="{state}">{headline}</p>'
        f'<p class="verdict {"ok" if good else "warn"}" id="verdict">{verdict}</p>'
    )


def _standing(view: _Evaluation, eta: float, untrusted: bool) -> tuple[str, str]:
    """The headline's colour class and the words that say why: green (``good``) only for a validated gain."""
    if untrusted:
        return "untrusted", "Not trustworthy: see the warning above before using this calibration."
    if not eta > 0.0:
        return "worse", ("No gain: the calibrated model is not more accurate than the nominal one on these poses.")
    if view.where != "validation":
        return "fit", (
            "Fit only, not validated: no validation poses were given, so this is how well the "
            "parameters fit the poses they were fitted to, not an independent check of the accuracy."
        )
    return "good", "Validated: measured on poses the identification did not use."


def _source_block(
    result: IdentificationResult, view: _Evaluation, source: ReportSource | None, scene: str | None
) -> str:
    """The header table: robot, files, data hash, date, version, pose counts, and the scene link."""
    rows: list[tuple[str, str]] = []
    if source is not None:
        data = "standard input (-)" if source.data_file in ("-", "<stdin>") else source.data_file
        digest = f'<code id="sha256">{html.escape(source.data_sha256 or "unknown")}</code>'
        rows += [
            ("Robot", html.escape(source.robot)),
            (html.escape(source.model_kind), html.escape(source.model_file)),
            ("Data file", html.escape(data)),
            ("Data SHA-256", digest),
        ]
    n_val = f", {_n_poses(view)} validation" if view.rows_where == "validation" else ", no validation"
    rows += [
        ("Poses", f"{len(result.pose_ids)} identification{n_val}; method {html.escape(result.method)}"),
        ("Date", datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")),
        ("mdhcal", __version__),
    ]
    if scene is not None:
        rows.append(
            (
                "3-D scene",
                f'<a id="scene-link" href="{scene}">{scene}</a> (the poses, nominal and '
                "corrected arm, with their errors, in a browser)",
            )
        )
    body = "".join(f"<tr><th>{k}</th><td>{v}</td></tr>" for k, v in rows)
    return f'<table class="source" id="source">{body}</table>'


def _verdict(result: IdentificationResult, rmse_after: float, sigma: float | None) -> tuple[str, bool]:
    """One line: after RMSE vs the noise floor, convergence, rank and held parameters."""
    at_floor, floor = True, "noise floor unknown"
    if sigma is not None:
        floor_m = np.sqrt(3.0) * sigma  # RMSE of Eq. (10) for pure tracker noise
        at_floor = rmse_after / floor_m < 1.5
        state = "at the measurement-noise floor" if at_floor else f"{rmse_after / floor_m:.1f} &times; the noise floor"
        floor = (
            f"After RMSE {_mm(rmse_after)} mm is <b>{state}</b> ({_mm(floor_m)} mm = &radic;3 &times; "
            f"tracker &sigma; {_mm(sigma)} mm per axis)"
        )
        floor += "" if at_floor or not result.converged else ": errors the geometric model does not capture remain"
    conv = "converged" if result.converged else "<b>not converged</b>"
    held = f" ({html.escape(', '.join(result.held))})" if result.held else ""
    rank = f"rank {result.rank} of {len(result.parameters)} parameters, {len(result.held)} held at nominal{held}"
    text = f"{floor} &middot; {conv} after {result.iterations} iterations &middot; {rank}."
    warnings = getattr(result, "warnings", ())
    text += "".join(f"<br><b>Warning:</b> {html.escape(w)}" for w in warnings)
    return text, at_floor and result.converged and not warnings


def _outlier_box(outliers: Sequence[tuple[str, float]] | None, result: IdentificationResult) -> str:
    if outliers is None:
        return ""
    level = html.escape(outlier_level_text(result.outlier_level, len(result.pose_ids)))
    if not outliers:
        return f'<p class="note" id="outliers">Outlier check ({level}): no pose was flagged.</p>'
    rows = [[str(pid), f"{float(mm):.3f}"] for pid, mm in outliers]
    text = (
        "Check these measurements (tracker line of sight, target seated, pose id mix-up) before trusting the "
        "calibration. They are marked red in the per-pose figure."
    )
    listed = table(["Pose id", "Residual (mm)"], rows, numeric=(1,))
    return (
        f'<div class="outliers" id="outliers"><h2>Flagged outlier poses ({len(rows)})</h2>'
        f"<p>{html.escape(text)} The test: {level}.</p>{listed}</div>"
    )


def _n_poses(view: _Evaluation) -> int:
    """Poses behind the figure rows: their labels are ``id/sphere`` when there are several spheres."""
    labels = view.labels
    several = len(labels) > 0 and all("/" in label for label in labels)
    return len(dict.fromkeys(label.rsplit("/", 1)[0] for label in labels)) if several else len(labels)
