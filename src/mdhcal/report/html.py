"""HTML calibration report: one self-contained file, inline CSS and embedded PNG figures.

The first screen says what a newcomer needs: the comprehensive RMSE before and after, a verdict (noise floor,
convergence, rank) and the flagged outliers. The figures are drawn by :mod:`._charts` (matplotlib on its own Agg
canvas, so the caller's pyplot backend and global state are left alone).
"""

from __future__ import annotations

import html
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from ..identification.metrics import Metrics, compute_metrics, format_table6, format_table7, improvement_percent
from ..identification.result import IdentificationResult, pose_errors
from ._charts import MAX_BARS, PERCENTILES, _Evaluation, _mm, figures

Array = npt.NDArray[np.float64]

_CSS = """
body{font:15px/1.45 system-ui,sans-serif;color:#222;margin:0;background:#f4f5f7}h3{font-size:16px}
main{max-width:1120px;margin:0 auto;padding:18px 28px 40px;background:#fff}h1{font-size:22px;margin:0}
h2{font-size:19px;margin:30px 0 8px;border-bottom:1px solid #ddd}.meta{color:#666;font-size:13px;margin:0 0 10px}
.headline{font-size:23px;font-weight:650;margin:8px 0 6px}.eta{color:#2a7d2a}.worse{color:#b00}.nw{white-space:nowrap}
.verdict{padding:8px 12px;margin:6px 0 12px}.ok{background:#e8f5e9;border-left:5px solid #43a047}
.warn{background:#fff6e0;border-left:5px solid #f0a000}.note,figcaption{font-size:13px;color:#555}
.outliers{background:#fdecea;border:2px solid #d62728;padding:4px 14px;margin:10px 0}
.outliers h2{border:0;margin:4px 0;font-size:17px;color:#a01010}tr.held td{color:#888;font-style:italic}
table{border-collapse:collapse;margin:6px 0 12px;font-size:14px}th,td{padding:3px 10px;border-bottom:1px solid #e3e3e3}
th{background:#f0f2f5;text-align:left}td.num{text-align:right;font-variant-numeric:tabular-nums}
figure{margin:8px 0 18px}figure img{max-width:100%}
code,pre{font:13px ui-monospace,Menlo,monospace}pre{background:#f6f8fa;padding:8px;overflow-x:auto;max-width:100%}
"""
_EXTERNAL = re.compile(r"""(src|href|url)\s*[=(]\s*["']?\s*(https?:)?//|<script[^>]*\bsrc""", re.I)


def write_report(
    path: str | Path,
    result: IdentificationResult,
    *,
    validation_before: Metrics | None = None,
    validation_after: Metrics | None = None,
    validation_residuals_before: npt.ArrayLike | None = None,
    validation_residuals_after: npt.ArrayLike | None = None,
    validation_pose_ids: Sequence[str] | None = None,
    outliers: Sequence[tuple[str, float]] | None = None,
    sensitivity_table: str | None = None,
    title: str = "mdhcal calibration report",
    extra_sections: Sequence[tuple[str, str]] | None = None,
) -> Path:
    """Write the calibration report as one self-contained HTML file.

    Args:
        path: The HTML file to write (its folder must exist).
        result: From :func:`mdhcal.identification.result.identify`.
        validation_before, validation_after: Accuracy on validation poses (the headline then speaks of
            them); computed from the residuals when only those are given.
        validation_residuals_before, validation_residuals_after: measured - model at the validation
            poses [m], shape (V, 3); the per-pose figures show them instead of the identification poses.
        validation_pose_ids: One id per validation pose (default V001, V002, ...).
        outliers: Flagged poses as (pose id, residual [mm]), shown in a box near the top.
        sensitivity_table: Pre-formatted text, or HTML (inserted as given).
        title: Page title.
        extra_sections: (heading, body) pairs appended at the end; body is text or HTML.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.

    Raises:
        ValueError: on inconsistent validation input, or caller HTML that loads an external resource.
    """
    view = _evaluation(result, validation_before, validation_after, validation_residuals_before,
                       validation_residuals_after, validation_pose_ids)  # fmt: skip
    user = [("sensitivity", "Sensitivity", sensitivity_table)] if sensitivity_table is not None else []
    user += [(f"extra{k}", head, body) for k, (head, body) in enumerate(extra_sections or (), start=1)]
    sigma = _noise_sigma(result)
    images = figures(result, view, sigma, {str(pid) for pid, _ in outliers or ()})
    parts = [_header(title, result, view, sigma), _outlier_box(outliers), _summary_table(view)]
    parts += [_figure_sections(result, view, images)]
    parts += [_parameters_section(result), _identifiability_section(result, images["singular"])]
    parts += [_tables_section(result, view), *(_section(key, head, _user_content(body)) for key, head, body in user)]
    page = (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>'
            f"<style>{_CSS}</style></head><body><main>\n" + "\n".join(parts) + "\n</main></body></html>\n")  # fmt: skip
    Path(path).write_text(page, encoding="utf-8")
    return Path(path)


def _evaluation(result, before, after, res_before, res_after, pose_ids) -> _Evaluation:
    """Pick the headline poses (validation if given) and the rows of the per-pose figures."""
    if (before is None) != (after is None) or (res_before is None) != (res_after is None):
        raise ValueError("give validation metrics (and residuals) both before and after calibration, or neither")
    if res_before is None:
        labels, rows_before, rows_after = _identification_rows(result)
        where = "identification" if before is None else "validation"
        before, after = (result.before, result.after) if before is None else (before, after)
        return _Evaluation(where, before, after, "identification", labels, rows_before, rows_after)
    rows_before, rows_after = (np.asarray(r, dtype=float) for r in (res_before, res_after))
    checked = compute_metrics(rows_before), compute_metrics(rows_after)  # raise on bad shape or NaN
    ids = tuple(f"V{i + 1:03d}" for i in range(len(rows_before))) if pose_ids is None else tuple(pose_ids)
    if not len(ids) == len(rows_before) == len(rows_after):
        raise ValueError(f"validation: {len(ids)} pose ids, {len(rows_before)} and {len(rows_after)} residual rows")
    before, after = checked if before is None else (before, after)
    return _Evaluation("validation", before, after, "validation", tuple(map(str, ids)), rows_before, rows_after)


def _identification_rows(result: IdentificationResult) -> tuple[tuple[str, ...], Array, Array]:
    """Visible sphere rows of the identification residuals [m], each labelled pose id (/ sphere)."""
    before, after = result.residuals_before, result.residuals_after
    n_spheres = before.shape[1]
    labels = np.array([f"{pid}/{s + 1}" if n_spheres > 1 else pid for pid in result.pose_ids for s in range(n_spheres)])
    seen = (np.all(np.isfinite(before), axis=2) & np.all(np.isfinite(after), axis=2)).reshape(-1)
    return tuple(labels[seen]), before.reshape(-1, 3)[seen], after.reshape(-1, 3)[seen]


def _noise_sigma(result: IdentificationResult) -> float | None:
    """Tracker sigma per axis the fit assumed [m]: vf = sum (r/sigma)^2 / (K-F) gives sigma^2 = sum r^2 / ((K-F) vf)."""
    rows = pose_errors(result.residuals_after)
    dof = rows.size - len(result.identified)
    if dof <= 0 or not result.variance_factor > 0.0:
        return None
    return float(np.sqrt(np.sum(rows**2) / (dof * result.variance_factor)))


def _header(title: str, result: IdentificationResult, view: _Evaluation, sigma: float | None) -> str:
    before, after = view.before.total.rmse, view.after.total.rmse
    eta = (before - after) / before * 100.0 if before > 0 else float("nan")
    word, cls = ("better", "eta") if eta >= 0 else ("worse", "worse")
    gain = f' <span class="{cls} nw">({abs(eta):.1f}&nbsp;% {word})</span>' if np.isfinite(eta) else ""
    note = "" if view.where == "validation" else (
        '<p class="note">No validation poses were given: these are the poses the parameters were fitted to, '
        "so this is the fit, not an independent check of the accuracy.</p>")  # fmt: skip
    n_val = f", {len(view.labels)} validation" if view.rows_where == "validation" else ""
    meta = f"{len(result.pose_ids)} identification poses{n_val} &middot; method {html.escape(result.method)}"
    headline = (f"Comprehensive RMSE on {view.where} poses: <span class=\"nw\">{_mm(before)} mm &rarr; "
                f"{_mm(after)} mm</span>{gain}")  # fmt: skip
    verdict, good = _verdict(result, after, sigma)
    return (f'<h1>{html.escape(title)}</h1><p class="meta">{meta}</p>'
            f'<p class="headline" id="headline">{headline}</p>{note}'
            f'<p class="verdict {"ok" if good else "warn"}" id="verdict">{verdict}</p>')  # fmt: skip


def _verdict(result: IdentificationResult, rmse_after: float, sigma: float | None) -> tuple[str, bool]:
    """One line: after RMSE vs the noise floor, convergence, rank and held parameters."""
    at_floor, floor = True, "noise floor unknown"
    if sigma is not None:
        floor_m = np.sqrt(3.0) * sigma  # RMSE of Eq. (10) for pure tracker noise
        at_floor = rmse_after / floor_m < 1.5
        state = "at the measurement-noise floor" if at_floor else f"{rmse_after / floor_m:.1f} &times; the noise floor"
        floor = (f"After RMSE {_mm(rmse_after)} mm is <b>{state}</b> ({_mm(floor_m)} mm = &radic;3 &times; "
                 f"tracker &sigma; {_mm(sigma)} mm per axis)")  # fmt: skip
        floor += "" if at_floor or not result.converged else ": errors the geometric model does not capture remain"
    conv = "converged" if result.converged else "<b>not converged</b>"
    held = f" ({html.escape(', '.join(result.held))})" if result.held else ""
    rank = f"rank {result.rank} of {len(result.parameters)} parameters, {len(result.held)} held at nominal{held}"
    text = f"{floor} &middot; {conv} after {result.iterations} iterations &middot; {rank}."
    warnings = getattr(result, "warnings", ())
    text += "".join(f"<br><b>Warning:</b> {html.escape(w)}" for w in warnings)
    return text, at_floor and result.converged and not warnings


def _outlier_box(outliers: Sequence[tuple[str, float]] | None) -> str:
    if outliers is None:
        return ""
    if not outliers:
        return '<p class="note" id="outliers">Outlier check: no pose was flagged.</p>'
    rows = [[str(pid), f"{float(mm):.3f}"] for pid, mm in outliers]
    text = ("Check these measurements (tracker line of sight, target seated, pose id mix-up) before trusting the "
            "calibration. They are marked red in the per-pose figure.")  # fmt: skip
    table = _table(["Pose id", "Residual (mm)"], rows, numeric=(1,))
    return (f'<div class="outliers" id="outliers"><h2>Flagged outlier poses ({len(rows)})</h2>'
            f"<p>{html.escape(text)}</p>{table}</div>")  # fmt: skip


def _summary_table(view: _Evaluation) -> str:
    try:
        eta = improvement_percent(view.before, view.after)
    except ValueError:  # a statistic is 0 before calibration: Eq. (14) is undefined
        eta = None
    rows = []
    for name, word in (("mean", "Mean"), ("max", "Maximum"), ("rmse", "RMSE")):
        b, a = getattr(view.before.total, name), getattr(view.after.total, name)
        gain = "n/a" if eta is None else f"{eta[f'{name}_mm']:.2f}"
        rows.append([f"{word} comprehensive error", _mm(b), _mm(a), gain])
    header = [f"{view.where.capitalize()} poses", "Before (mm)", "After (mm)", "Improvement (%)"]
    note = "Comprehensive error: the distance between the measured and the modelled target point, Eq. (10)."
    return _table(header, rows, numeric=(1, 2, 3)) + f'<p class="note">{note}</p>'


def _figure_sections(result: IdentificationResult, view: _Evaluation, images: dict[str, str]) -> str:
    note = "" if view.rows_where == view.where else " (no validation residuals were given)"
    poses = (f"Comprehensive error e of Eq. (10) at each {view.rows_where} pose{note}, before and after calibration; "
             "the dashed line is the noise floor &radic;3&sigma; of the tracker.")  # fmt: skip
    if view.binned:
        low, middle, high = (f"{p:g}" for p in PERCENTILES)
        poses = (f"Comprehensive error e of Eq. (10) at the {len(view.labels)} {view.rows_where} pose rows{note}, "
                 f"before and after calibration, <b>binned</b>: more than {MAX_BARS} rows are too many for one bar "
                 "each, so the rows are taken in file order in bins of consecutive rows; the line is each bin's "
                 f"median (percentile {middle}), the band its percentiles {low} to {high}, the ticks its maximum. "
                 "The dashed line is the noise floor &radic;3&sigma; of the tracker.")  # fmt: skip
    axes = f"Signed error measured - model per axis at the {view.rows_where} poses. Top: before, bottom: after."
    steps = {"damped": "the damping &lambda; of Eq. (9)", "gd": "the step size of gradient descent"}
    conv = (f"Residual RMS per coordinate (identification poses) at each iteration of the {result.method} solver, "
            f"and {steps.get(result.method, 'no damping (direct least squares, Eq. 7)')}.")  # fmt: skip
    return (_section("poses", "Per-pose error", _figure(images["poses"], poses))
            + _section("axes", "Per-axis error histograms", _figure(images["axes"], axes))
            + _section("convergence", "Convergence", _figure(images["convergence"], conv)))  # fmt: skip


def _parameters_section(result: IdentificationResult) -> str:
    rows, classes = [], []
    for i, p in enumerate(result.parameters):
        std = result.std[i] * p.to_display
        if p.name not in result.identified:
            rows.append([p.name, "0 (nominal)", "—", p.display_unit, "held at nominal"])
            classes.append("held")
            continue
        places = int(np.clip(1 - np.floor(np.log10(std)), 3, 7)) if std > 0 else 4
        status = "identified" if p.name in result.individually_identifiable else "identified (combination)"
        value = result.values[i] * p.to_display
        rows.append([p.name, f"{value:+.{places}f}", f"±{std:.{places}f}", p.display_unit, status])
        classes.append("")
    note = ("Identified errors (calibrated = nominal + value) with one-sigma standard deviations. "
            "“Combination”: the value also carries the held parameters it cannot be told apart from "
            "(see Identifiability). Held parameters stay at their nominal value.")  # fmt: skip
    table = _table(["Parameter", "Value", "± std", "Unit", "Status"], rows, numeric=(1, 2), classes=classes)
    return _section("parameters", "Identified parameters", f'<p class="note">{html.escape(note)}</p>{table}')


def _identifiability_section(result: IdentificationResult, singular_png: str) -> str:
    text = (f"<p>Rank {result.rank} of {len(result.parameters)} parameters; condition number "
            f"{result.condition_number:.3g} of the column-scaled identification Jacobian.</p>")  # fmt: skip
    items = "".join(f"<li><code>{html.escape(str(c))}</code></li>" for c in result.unidentifiable)
    text += ("<p>The data cannot see these combinations (coefficients in mm and deg): moving the parameters "
             "along them changes no measured point, so one parameter of each was held at nominal and the others "
             f"absorb it.</p><ul>{items}</ul>") if items else "<p>Every parameter is identifiable.</p>"  # fmt: skip
    caption = ("Singular values of the column-scaled Jacobian relative to the largest; those below the rank "
               "threshold (red) are the unidentifiable directions.")  # fmt: skip
    return _section("identifiability", "Identifiability", text + _figure(singular_png, caption))


def _tables_section(result: IdentificationResult, view: _Evaluation) -> str:
    sets = [(view.where, view.before, view.after)]
    sets += [("identification", result.before, result.after)] if view.where == "validation" else []
    body = ""
    for where, before, after in sets:
        body += (f"<h3>Table 6 ({where} poses): positioning error before and after calibration</h3>"
                 f"{_text_table(format_table6, before, after, (2, 3, 4, 5))}<h3>Table 7 ({where} poses): relative "
                 f"improvement, Eq. (14)</h3>{_text_table(format_table7, before, after, (1, 2, 3))}")  # fmt: skip
    return _section("tables", "Tables 6 and 7 (paper layout)", body)


def _text_table(formatter, before: Metrics, after: Metrics, numeric: tuple[int, ...]) -> str:
    """A table of :mod:`mdhcal.identification.metrics` (columns two spaces apart) as HTML."""
    try:
        text = formatter(before, after)
    except ValueError as err:  # Eq. (14) undefined
        return f'<p class="note">{html.escape(str(err))}</p>'
    lines = [re.split(r"\s{2,}", line.strip()) for line in text.strip().splitlines()]
    if len({len(cells) for cells in lines}) != 1:
        return f"<pre>{html.escape(text)}</pre>"
    return _table(lines[0], lines[1:], numeric=numeric)


def _table(header: list[str], rows: list[list[str]], numeric: tuple[int, ...], classes: list[str] | None = None) -> str:
    """Escaped table; the ``numeric`` columns are right-aligned."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = ""
    for r, row in enumerate(rows):
        cls = f' class="{classes[r]}"' if classes and classes[r] else ""
        cells = "".join(f"<td{' class=num' if k in numeric else ''}>{html.escape(c)}</td>" for k, c in enumerate(row))
        body += f"<tr{cls}>{cells}</tr>"
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _section(key: str, heading: str, body: str) -> str:
    return f'<section id="{key}"><h2>{html.escape(heading)}</h2>{body}</section>'


def _figure(png_base64: str, caption: str) -> str:
    alt = html.escape(html.unescape(re.sub(r"<[^>]+>", "", caption)))
    return (f'<figure><img alt="{alt}" src="data:image/png;base64,{png_base64}">'
            f"<figcaption>{caption}</figcaption></figure>")  # fmt: skip


def _user_content(content: str) -> str:
    """Caller HTML as given (checked to load nothing); plain text escaped in a <pre>."""
    if not re.match(r"\s*<(table|div|p|pre|ul|ol|dl|h[1-6]|section|figure|span|b|i|em|strong)\b", content, re.I):
        return f"<pre>{html.escape(content)}</pre>"
    if _EXTERNAL.search(content):
        raise ValueError("section HTML references an external resource; the report must be self-contained")
    return content
