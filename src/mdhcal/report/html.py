"""HTML calibration report: one self-contained file, inline CSS and inline SVG charts.

The first screen says what a newcomer needs: where the numbers come from (robot, model and data files with the
data's SHA-256, date, mdhcal version), the comprehensive RMSE before and after in a colour that is green only for
a gain measured on validation poses, a verdict (noise floor, convergence, rank), the flagged outliers and the
paper's Tables 6 and 7, once: on the validation poses when there are any, otherwise on the fit. The charts are
drawn by :mod:`._charts` as SVG from the numbers (no matplotlib: see ``scripts/bench_report.py``); the top of
the page (source table, headline, verdict, outliers) by :mod:`._page_top`.
"""

from __future__ import annotations

import html
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._runs import mark_markup
from ..identification.cross_validation import ModelChoice
from ..identification.metrics import Metrics, compute_metrics, format_table6, format_table7
from ..identification.result import IdentificationResult, pose_errors
from ._charts import MAX_BARS, PERCENTILES, _Evaluation, figures
from ._model_choice import model_choice_section
from ._page_top import ReportSource, _header, _n_poses, _outlier_box
from ._tables import table, table8_html, text_table
from .summary import orientation_lines, thermal_lines

Array = npt.NDArray[np.float64]

_CSS = """
body{font:15px/1.45 system-ui,sans-serif;color:#222;margin:0;background:#f4f5f7}h3{font-size:16px;margin:16px 0 4px}
main{max-width:1120px;margin:0 auto;padding:18px 28px 40px;background:#fff;box-sizing:border-box}
h1{font-size:22px;margin:0 0 6px}h2{font-size:19px;margin:30px 0 8px;border-bottom:1px solid #ddd}
.source{font-size:13px;color:#444;margin:0 0 10px}.source td,.source th{padding:1px 10px 1px 0;border:0;background:none}
.source th{font-weight:600;color:#555}.source code{word-break:break-all}.nw{white-space:nowrap}
.headline{font-size:23px;font-weight:650;margin:8px 0 6px;padding:8px 12px;border-left:6px solid}
.headline .why{display:block;font-size:14px;font-weight:500}
.good{background:#e8f5e9;border-color:#2e7d32}.fit{background:#eceff1;border-color:#78909c}
.worse{background:#fff3e0;border-color:#e65100}.untrusted{background:#fdecea;border-color:#c62828}
.verdict{padding:8px 12px;margin:6px 0 12px;border-left:5px solid}.ok{background:#f1f8f1;border-color:#7cb342}
.warn{background:#fff6e0;border-color:#f0a000}.note,figcaption{font-size:13px;color:#555}
#untrusted{background:#fdecea;border:2px solid #c62828;border-left-width:8px;font-size:16px}
.outliers{background:#fdecea;border:2px solid #d62728;padding:4px 14px;margin:10px 0}
.outliers h2{border:0;margin:4px 0;font-size:17px;color:#a01010}tr.held td{color:#888;font-style:italic}
table{border-collapse:collapse;margin:6px 0 12px;font-size:14px;max-width:100%}
th,td{padding:3px 10px;border-bottom:1px solid #e3e3e3;vertical-align:top;overflow-wrap:anywhere}
p,li,h1,h2,h3,figcaption{overflow-wrap:anywhere}
th{background:#f0f2f5;text-align:left}td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
tr.total td{font-weight:600}.table8 td{font-size:13px}
figure{margin:8px 0 18px}svg.chart{display:block;width:100%;height:auto}
code,pre{font:13px ui-monospace,Menlo,monospace}
pre{background:#f6f8fa;padding:8px;white-space:pre-wrap;overflow-wrap:anywhere}
"""
_EXTERNAL = re.compile(r"""(src|href|url)\s*[=(]\s*["']?\s*(https?:)?//|<script[^>]*\bsrc""", re.I)
_SAFE_LINK = re.compile(r"[A-Za-z0-9_.-]+\.html")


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
    run_id: str | None = None,
    source: ReportSource | None = None,
    scene: str | None = None,
    model_choice: tuple[ModelChoice, str] | None = None,
) -> Path:
    """Write the calibration report as one self-contained HTML file.

    Args:
        path: The HTML file to write (its folder must exist).
        result: From :func:`mdhcal.identification.result.identify`.
        validation_before, validation_after: Accuracy on validation poses (the headline and Tables 6
            and 7 then speak of them); computed from the residuals when only those are given.
        validation_residuals_before, validation_residuals_after: measured - model at the validation
            poses [m], shape (V, 3); the per-pose figures show them instead of the identification poses.
        validation_pose_ids: One id per validation pose (default V001, V002, ...).
        outliers: Flagged poses as (pose id, residual [mm]), shown in a box near the top.
        sensitivity_table: Table 8 as HTML (inserted as given), or plain text.
        title: Page title.
        extra_sections: (heading, body) pairs appended at the end; body is text or HTML.
        run_id: The run of the set the report belongs to, written as ``<!-- mdhcal run: ID -->``.
        source: Robot, model and data files for the header (the date and mdhcal version are added).
        scene: File name of the 3-D scene written beside the report (linked relatively), or None.
        model_choice: How ``--select cv`` chose the parameters and its extrapolation warning ('' for
            none), shown in a section of its own (:mod:`._model_choice`); None when they were given.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.

    Raises:
        ValueError: on inconsistent validation input, a scene that is not a plain ``.html`` file name,
            or caller HTML that loads an external resource.
    """
    view = _evaluation(
        result,
        validation_before,
        validation_after,
        validation_residuals_before,
        validation_residuals_after,
        validation_pose_ids,
    )
    _check_scene(scene)
    user = _caller_sections(sensitivity_table, extra_sections)
    page = _page(title, _sections(result, view, title, outliers, source, scene, model_choice) + user)
    Path(path).write_text(page if run_id is None else mark_markup(page, run_id), encoding="utf-8")
    return Path(path)


def _sections(result, view, title: str, outliers, source, scene: str | None, model_choice) -> list[str]:
    """The report's own sections, top to bottom: header, outliers, tables, figures, model choice, parameters."""
    sigma = _noise_sigma(result)
    charts = figures(result, view, sigma, {str(pid) for pid, _ in outliers or ()})
    parts = [_header(title, result, view, sigma, source, scene), _outlier_box(outliers, result), _tables_section(view)]
    parts += [_figure_sections(result, view, charts)]
    parts += [model_choice_section(*model_choice)] if model_choice is not None else []
    return parts + [_parameters_section(result), _identifiability_section(result, charts["singular"])]


def _check_scene(scene: str | None) -> None:
    """A scene is linked relatively: a plain ``.html`` file name beside the report, or None."""
    if scene is not None and not _SAFE_LINK.fullmatch(scene):
        raise ValueError(f"scene must be a file name beside the report, like scene.html, got {scene!r}")


def _caller_sections(sensitivity_table: str | None, extra_sections: Sequence[tuple[str, str]] | None) -> list[str]:
    """The sections the caller gives, as HTML: Table 8, then the extra (heading, body) pairs."""
    user = [("sensitivity", "Sensitivity (Table 8)", sensitivity_table)] if sensitivity_table is not None else []
    user += [(f"extra{k}", head, body) for k, (head, body) in enumerate(extra_sections or (), start=1)]
    return [_section(key, head, _user_content(body)) for key, head, body in user]


def _page(title: str, parts: Sequence[str]) -> str:
    """The self-contained HTML document of the report's sections (inline CSS, no external resource)."""
    return (
        f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<style>{_CSS}</style></head><body><main>\n" + "\n".join(parts) + "\n</main></body></html>\n"
    )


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
    labels = result.pose_ids
    if n_spheres > 1:
        labels = tuple(f"{pid}/{s + 1}" for pid in result.pose_ids for s in range(n_spheres))
    seen = (np.all(np.isfinite(before), axis=2) & np.all(np.isfinite(after), axis=2)).reshape(-1)
    if not seen.all():  # one label per seen row (a million rows: no per-row work when every sphere was seen)
        labels = tuple(labels[i] for i in np.flatnonzero(seen))
    return tuple(labels), before.reshape(-1, 3)[seen], after.reshape(-1, 3)[seen]


def _noise_sigma(result: IdentificationResult) -> float | None:
    """Tracker sigma per axis the fit assumed [m]: vf = sum (r/sigma)^2 / (K-F) gives sigma^2 = sum r^2 / ((K-F) vf)."""
    rows = pose_errors(result.residuals_after)
    dof = rows.size - len(result.identified)
    if dof <= 0 or not result.variance_factor > 0.0:
        return None
    return float(np.sqrt(np.sum(rows**2) / (dof * result.variance_factor)))


def _tables_section(view: _Evaluation) -> str:
    """Tables 6 and 7, once: on the validation poses when there are any, else on the fit, saying which."""
    count = f"{_n_poses(view)} " if view.rows_where == view.where else ""
    if view.where == "validation":
        label = (
            f"On the {count}<b>validation poses</b>, held out from the identification: an independent "
            "check of the accuracy."
        )
    else:
        label = (
            f"On the {count}<b>identification poses</b> (the fit): no validation poses were given, so these "
            "are the poses the parameters were fitted to."
        )
    before = (
        "“Before” is the nominal model at its best on these poses (its own registration and sphere "
        "offsets fitted to them), “after” the calibration as identified."
    )
    body = (
        f'<p id="tables-label" data-poses="{view.where}">{label} {before}</p>'
        "<h3>Table 6: positioning error before and after calibration</h3>"
        f"{text_table(format_table6, view.before, view.after, (2, 3, 4, 5), 'table6')}"
        "<h3>Table 7: relative improvement, Eq. (14)</h3>"
        f"{text_table(format_table7, view.before, view.after, (1, 2, 3), 'table7')}"
    )
    return _section("tables", f"Tables 6 and 7 ({view.where} poses)", body)


def _figure_sections(result: IdentificationResult, view: _Evaluation, charts: dict[str, str]) -> str:
    note = "" if view.rows_where == view.where else " (no validation residuals were given)"
    poses = (
        f"Comprehensive error e of Eq. (10) at each {view.rows_where} pose row{note}, before and after "
        "calibration (one row per pose and sphere); the dashed line is the noise floor &radic;3&sigma; of the "
        "tracker. Point at a bar for its value."
    )
    if view.binned:
        low, middle, high = (f"{p:g}" for p in PERCENTILES)
        poses = (
            f"Comprehensive error e of Eq. (10) at the {len(view.labels)} {view.rows_where} pose rows{note} "
            f"(one row per pose and sphere), before and after calibration, <b>binned</b>: more than {MAX_BARS} "
            "rows are too many for one bar each, so the rows are taken in file order in bins of consecutive "
            f"rows; the line is each bin's median (percentile {middle}), the band its percentiles {low} to "
            f"{high}, the ticks its maximum (point at one for the bin's numbers). The dashed line is the noise "
            "floor &radic;3&sigma; of the tracker."
        )
    axes = f"Signed error measured - model per axis at the {view.rows_where} poses. Top: before, bottom: after."
    steps = {"damped": "the damping &lambda; of Eq. (9)", "gd": "the step size of gradient descent"}
    conv = (
        f"Residual RMS per coordinate (identification poses) at each iteration of the {result.method} solver, "
        f"and {steps.get(result.method, 'no damping (direct least squares, Eq. 7)')}."
    )
    if result.start_stride > 1:
        conv += (
            f" Iteration 0 is the fit of 1 pose in {result.start_stride} (a large data set's start): the "
            "iterations over every pose start there."
        )
    return (
        _section("poses", "Per-pose error", _figure(charts["poses"], poses))
        + _section("axes", "Per-axis error histograms", _figure(charts["axes"], axes))
        + _section("convergence", "Convergence", _figure(charts["convergence"], conv))
    )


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
    note = (
        "Identified errors (calibrated = nominal + value) with one-sigma standard deviations. "
        "“Combination”: the value also carries the held parameters it cannot be told apart from "
        "(see Identifiability). Held parameters stay at their nominal value."
    )
    listed = table(["Parameter", "Value", "± std", "Unit", "Status"], rows, numeric=(1, 2), classes=classes)
    return _section("parameters", "Identified parameters", f'<p class="note">{html.escape(note)}</p>{listed}')


def _identifiability_section(result: IdentificationResult, singular_svg: str) -> str:
    text = (
        f"<p>Rank {result.rank} of {len(result.parameters)} parameters; condition number "
        f"{result.condition_number:.3g} of the column-scaled identification Jacobian.</p>"
    )
    items = "".join(f"<li><code>{html.escape(str(c))}</code></li>" for c in result.unidentifiable)
    text += (
        (
            "<p>The data cannot see these combinations (coefficients in mm and deg): moving the parameters "
            "along them changes no measured point, so one parameter of each was held at nominal and the others "
            f"absorb it.</p><ul>{items}</ul>"
        )
        if items
        else "<p>Every parameter is identifiable.</p>"
    )
    text += "".join(f'<p id="orientation">{html.escape(line)}</p>' for line in orientation_lines(result))
    text += "".join(f'<p id="thermal">{html.escape(line)}</p>' for line in thermal_lines(result))
    caption = (
        "Singular values of the column-scaled Jacobian relative to the largest; those below the rank "
        "threshold (red) are the unidentifiable directions."
    )
    return _section("identifiability", "Identifiability", text + _figure(singular_svg, caption))


def _section(key: str, heading: str, body: str) -> str:
    return f'<section id="{key}"><h2>{html.escape(heading)}</h2>{body}</section>'


def _figure(chart_svg: str, caption: str) -> str:
    return f"<figure>{chart_svg}<figcaption>{caption}</figcaption></figure>"


def _user_content(content: str) -> str:
    """Caller HTML as given (checked to load nothing); plain text escaped in a <pre>."""
    if not re.match(r"\s*<(table|div|p|pre|ul|ol|dl|h[1-6]|section|figure|span|b|i|em|strong)\b", content, re.I):
        return f"<pre>{html.escape(content)}</pre>"
    if _EXTERNAL.search(content):
        raise ValueError("section HTML references an external resource; the report must be self-contained")
    return content


__all__ = ["ReportSource", "table8_html", "write_report"]
