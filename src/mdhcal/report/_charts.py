"""The report's figures, as inline SVG drawn from the numbers (:mod:`._svg`).

No matplotlib: its import alone took about 0.7 s of the 1.7 s the report used
to add to ``mdhcal identify``, and rendering four PNG figures most of the rest
(``scripts/bench_report.py`` measures the report's cost now). Each bar and point
carries its numbers as a tooltip.

The per-pose figure draws one pair of bars (before, after) per row, a row being
a pose, or a pose and sphere when there are several spheres, up to
:data:`MAX_BARS` rows; beyond that bars are unreadable and the page heavy, so it
draws the rows in file order in bins of consecutive rows (:func:`pose_bins`):
each bin's median, 5-95 % band and maximum.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..identification.identifiability import RANK_RTOL
from ..identification.metrics import Metrics
from ..identification.result import IdentificationResult
from ..units import MM_PER_M
from ._svg import Panel, legend, log_ticks, nice_ticks, svg, text_width

Array = npt.NDArray[np.float64]

MAX_BARS = 300  # rows (pose x sphere) of the per-pose figure drawn as bar pairs; more are binned
N_BINS = 100  # bins of the binned per-pose figure, at most
MIN_BIN_ROWS = 20  # rows per bin, at least
PERCENTILES = (5.0, 50.0, 95.0)  # the band and the line of each bin
_BEFORE, _AFTER, _FLAG = "#c0504d", "#2e75b6", "#d62728"


@dataclass(frozen=True)
class _Evaluation:
    """The headline poses (``where``) with their metrics, and the rows [m], shape (K, 3), of the figures."""

    where: str
    before: Metrics
    after: Metrics
    rows_where: str
    labels: tuple[str, ...]
    rows_before: Array
    rows_after: Array

    @property
    def binned(self) -> bool:
        """True when the per-pose figure bins its rows (more than :data:`MAX_BARS`)."""
        return len(self.labels) > MAX_BARS


@dataclass(frozen=True)
class PoseBins:
    """Rows in file order, in bins of consecutive rows, and each bin's statistics.

    Attributes:
        edges: First row of each bin and the end, shape (B + 1,).
        stats: The :data:`PERCENTILES` and the maximum of each bin, shape (B, 4), unit of the values.
    """

    edges: npt.NDArray[np.intp]
    stats: Array

    @property
    def centres(self) -> Array:
        """Middle row of each bin, shape (B,)."""
        return (self.edges[:-1] + self.edges[1:] - 1) / 2.0


def pose_bins(values: npt.ArrayLike) -> PoseBins:
    """``values`` (shape (K,), K >= 1) in bins of consecutive rows, as equal in size as can be.

    :data:`N_BINS` bins at most, of :data:`MIN_BIN_ROWS` rows at least (one bin when K is smaller).
    """
    values = np.asarray(values, dtype=float)
    n_bins = int(np.clip(len(values) // MIN_BIN_ROWS, 1, N_BINS))
    edges = np.linspace(0, len(values), n_bins + 1).round().astype(np.intp)
    stats = [[*np.percentile(values[a:b], PERCENTILES), values[a:b].max()] for a, b in zip(edges[:-1], edges[1:])]
    return PoseBins(edges, np.array(stats).reshape(-1, 4))


def _mm(value_m: float) -> str:
    """A length in mm with the paper's 3 decimals (scientific when that would read 0.000)."""
    value = value_m * MM_PER_M
    return f"{value:.3f}" if value == 0.0 or abs(value) >= 5e-4 else f"{value:.2e}"


WIDTH = 1060.0  # px of every chart's viewBox (the report's text column)
_SQRT3 = float(np.sqrt(3.0))


def figures(result: IdentificationResult, view: _Evaluation, sigma: float | None, flagged: set[str]) -> dict[str, str]:
    """The four figures as inline SVG: per-pose errors, per-axis histograms, convergence, singular values.

    Args:
        sigma: The tracker's sigma per axis [m], or None when unknown.
        flagged: Pose ids flagged as outliers (marked red).
    """
    return {
        "poses": pose_chart(view, sigma, flagged),
        "axes": _axes_chart(view),
        "convergence": _convergence_chart(result, sigma),
        "singular": _singular_chart(result),
    }


def pose_chart(view: _Evaluation, sigma: float | None, flagged: set[str]) -> str:
    """The per-pose figure: a bar pair per row up to :data:`MAX_BARS` rows, else bins (:func:`pose_bins`)."""
    before, after = (np.linalg.norm(r, axis=1) * MM_PER_M for r in (view.rows_before, view.rows_after))
    marked = np.zeros(len(view.labels), dtype=bool)
    if flagged:  # no per-row work without flags (a million rows)
        marked = np.array([label.split("/")[0] in flagged for label in view.labels], dtype=bool)
    floor = None if sigma is None else _SQRT3 * sigma * MM_PER_M
    y_range, log = _error_range(before, after, floor)
    entries = [
        (
            "bar" if not view.binned else "band",
            color,
            f"{stage} calibration (RMSE {_mm(m.total.rmse)} mm)" + (": median, 5-95 %, max" if view.binned else ""),
        )
        for stage, color, m in (("before", _BEFORE, view.before), ("after", _AFTER, view.after))
    ]
    entries += [("dash", "#444", "noise floor √3σ")] if floor is not None else []
    entries += [("v", _FLAG, "flagged outlier")] if marked.any() else []
    draw = _binned if view.binned else _bars
    body, height = draw(_PoseErrors(view, before, after, marked, y_range, log, floor))
    label = f"Comprehensive error at {len(before)} {view.rows_where} pose rows, before and after calibration"
    return svg(WIDTH, height, legend(entries, WIDTH) + body, label, "poses")


def _error_range(before: Array, after: Array, floor: float | None) -> tuple[tuple[float, float], str]:
    """The y range [mm] and ``", log scale"`` when the after errors would vanish on a linear axis."""
    top = max(float(before.max()), float(after.max()), floor or 0.0)
    positive = after[after > 0]
    if positive.size and before.max() > 30.0 * np.median(positive):
        return (0.5 * float(positive.min()), 2.0 * top), ", log scale"
    return (0.0, 1.08 * top if top > 0 else 1.0), ""


@dataclass(frozen=True)
class _PoseErrors:
    """What the per-pose figure draws, bars or bins alike.

    Attributes:
        view: The evaluation (its pose labels and where the rows come from).
        before, after: Each row's comprehensive error before and after calibration [mm], shape (K,).
        marked: The rows flagged as outliers, shape (K,).
        y_range: The error axis [mm].
        log: ``", log scale"`` on a log axis, else ``""``.
        floor: The noise floor [mm], or None.
    """

    view: _Evaluation
    before: Array
    after: Array
    marked: npt.NDArray[np.bool_]
    y_range: tuple[float, float]
    log: str
    floor: float | None

    def panel(self, x_range: tuple[float, float]) -> Panel:
        """The plot area, rows along ``x_range``."""
        return Panel((70.0, 58.0, WIDTH - 90.0, 300.0), x_range, self.y_range, log_y=bool(self.log))

    def mark(self, panel: Panel) -> None:
        """Draw the noise floor and a red mark above each flagged row (row k at x = k)."""
        if self.floor is not None:
            panel.hline(self.floor)
        if self.marked.any():
            rows = np.flatnonzero(self.marked)
            tips = [f"{self.view.labels[k]}: flagged outlier" for k in rows]
            panel.points(rows, np.maximum(self.before, self.after)[self.marked] * 1.3, _FLAG, "v", tips, cls="flag")

    def frame(self, panel: Panel, ticks: list, x_label: str, **options: float) -> str:
        """The panel's axes, ticks and labels around what was drawn."""
        y_label = f"comprehensive error e [mm{self.log}]"
        return panel.frame(ticks, _y_ticks(self.y_range, self.log), x_label=x_label, y_label=y_label, **options)


def _bars(errors: _PoseErrors) -> tuple[str, float]:
    """A bar pair per row; the SVG body and its height [px]."""
    n, labels = len(errors.before), errors.view.labels
    label_px = min(max(text_width(s, 8.5) for s in labels), 110.0) + 12.0
    panel = errors.panel((-0.7, n - 0.3))
    x = np.arange(n)
    for values, stage, color in ((errors.before, "before", _BEFORE), (errors.after, "after", _AFTER)):
        tips = [f"{pid}: {stage} {v:.4f} mm" for pid, v in zip(labels, values, strict=True)]
        panel.bars(x + (-0.2 if stage == "before" else 0.2), 0.4, values, color, tips, cls=f"bar {stage}")
    errors.mark(panel)
    step = max(1, int(np.ceil(n / 60)))
    ticks = [(k, "|" + labels[k], _FLAG if errors.marked[k] else "#222") for k in range(0, n, step)]
    body = errors.frame(panel, ticks, f"{errors.view.rows_where} pose id", gap=label_px + 14.0)
    return body, 58.0 + 300.0 + label_px + 24.0


def _binned(errors: _PoseErrors) -> tuple[str, float]:
    """Bins of consecutive rows: median line, 5-95 % band, maximum ticks; the SVG body and its height [px]."""
    n, labels = len(errors.before), errors.view.labels
    panel = errors.panel((-0.5, n - 0.5))
    for values, stage, color in ((errors.before, "before", _BEFORE), (errors.after, "after", _AFTER)):
        bins = pose_bins(values)
        low, middle, high, top = bins.stats.T
        panel.band(bins.centres, low, high, color)
        panel.line(bins.centres, middle, color, step=True)
        tips = [
            f"rows {a + 1}-{b} ({labels[a]} to {labels[b - 1]}), {stage}: median {m:.4f} mm, "
            f"5-95 % {lo:.4f}-{hi:.4f} mm, max {t:.4f} mm"
            for a, b, lo, m, hi, t in zip(bins.edges[:-1], bins.edges[1:], low, middle, high, top, strict=True)
        ]
        panel.points(bins.centres, top, color, "-", tips, cls=f"bin {stage}")
    errors.mark(panel)
    n_bins = len(bins.centres)
    ticks = [(v, f"{int(v) + 1}", "#222") for v in nice_ticks(0, n - 1, 8) if v == int(v)]
    xlabel = f"{errors.view.rows_where} pose row, file order ({n} in {n_bins} bins of about {n // n_bins})"
    return errors.frame(panel, ticks, xlabel), 58.0 + 300.0 + 46.0


def _y_ticks(y_range: tuple[float, float], log: str) -> list[float]:
    return log_ticks(*y_range) if log else nice_ticks(*y_range)


def _axes_chart(view: _Evaluation) -> str:
    """Histograms of the signed error per axis [mm]: before on top, after below."""
    cell, parts = WIDTH / 3.0, []
    stages = ((view.rows_before, "before", _BEFORE), (view.rows_after, "after", _AFTER))
    for row, (rows, stage, color) in enumerate(stages):
        n_bins = int(np.clip(1.5 * np.sqrt(len(rows)), 8, 40))
        for k, axis in enumerate("xyz"):
            values = rows[:, k] * MM_PER_M
            counts, edges = np.histogram(values, bins=n_bins)
            centres, width = (edges[:-1] + edges[1:]) / 2.0, float(edges[1] - edges[0])
            panel = Panel(
                (cell * k + 62.0, 30.0 + 240.0 * row, cell - 82.0, 160.0),
                (edges[0], edges[-1]),
                (0.0, max(1.0, 1.08 * counts.max())),
            )
            tips = [
                f"e_{axis} {stage} in [{a:.4f}, {b:.4f}] mm: {c} point{'' if c == 1 else 's'}"
                for a, b, c in zip(edges[:-1], edges[1:], counts, strict=True)
            ]
            panel.bars(centres, 0.92 * width, counts.astype(float), color, tips, cls=f"hist {stage}")
            mean = round(float(values.mean()), 3) + 0.0  # no "-0.000"
            x_ticks = [(v, f"{v:g}", "#222") for v in nice_ticks(edges[0], edges[-1], 5)]
            y_ticks = [v for v in nice_ticks(0.0, max(1.0, 1.08 * counts.max()), 5) if v == int(v)]
            parts.append(
                panel.frame(
                    x_ticks,
                    y_ticks,
                    x_label=f"e_{axis} [mm]",
                    y_label="number of points" if k == 0 else "",
                    title=f"{axis} {stage}: mean {mean:+.3f}, std {values.std():.3f} mm",
                )
            )
    return svg(WIDTH, 510.0, "".join(parts), f"Histograms of the per-axis error at the {view.rows_where} poses", "axes")


def _convergence_chart(result: IdentificationResult, sigma: float | None) -> str:
    """Residual RMS per coordinate at each iteration (log), and below it the damping or step size."""
    steps = np.array([h.iteration for h in result.history], dtype=float)
    rms = np.array([h.residual_rms for h in result.history]) * MM_PER_M
    rejected = np.array([not h.accepted for h in result.history], dtype=bool)
    damping = np.array([h.damping for h in result.history])
    x_range = (steps.min() - 0.5, steps.max() + 0.5)
    x_ticks = [(v, f"{int(v)}", "#222") for v in nice_ticks(steps.min(), steps.max(), 10) if v == int(v)]
    known = [v for v in (*rms, None if sigma is None else sigma * MM_PER_M) if v is not None and v > 0]
    y_range = (0.6 * min(known), 1.6 * max(known)) if known else (0.01, 1.0)
    top = Panel((80.0, 46.0, WIDTH - 110.0, 200.0), x_range, y_range, log_y=True)
    top.line(steps, rms, _AFTER)
    top.points(steps, rms, _AFTER, "o", [f"iteration {int(s)}: {v:.4g} mm" for s, v in zip(steps, rms, strict=True)])
    entries = [("line", _AFTER, "residual RMS")]
    if rejected.any():
        top.points(steps[rejected], rms[rejected], _FLAG, "x", ["rejected step"] * int(rejected.sum()), cls="rejected")
        entries.append(("x", _FLAG, "rejected step"))
    if sigma is not None:
        top.hline(sigma * MM_PER_M)
        entries.append(("dash", "#444", "tracker σ per axis"))
    body = top.frame(
        x_ticks,
        log_ticks(*y_range),
        y_label="residual RMS per coordinate [mm]",
        x_label="" if np.all(damping > 0) else "iteration",
    )
    height = 46.0 + 200.0 + 46.0
    if np.all(damping > 0):
        word = "step size" if result.method == "gd" else "damping λ"
        low = Panel((80.0, 290.0, WIDTH - 110.0, 90.0), x_range, (0.5 * damping.min(), 2.0 * damping.max()), log_y=True)
        low.line(steps, damping, "#777", dash="5 3")
        low.points(
            steps,
            damping,
            "#777",
            "o",
            [f"iteration {int(s)}: {word} {d:.3g}" for s, d in zip(steps, damping, strict=True)],
        )
        body += low.frame(x_ticks, log_ticks(low.y0, low.y1), x_label="iteration", y_label=word)
        entries.append(("dash", "#777", word))
        height = 290.0 + 90.0 + 46.0
    return svg(WIDTH, height, legend(entries, WIDTH) + body, "Convergence of the solver", "convergence")


def _singular_chart(result: IdentificationResult) -> str:
    """Singular values of the column-scaled Jacobian relative to the largest (log), red below the rank."""
    s = np.asarray(result.singular_values, dtype=float)
    relative = np.maximum(s / s[0] if s[0] > 0 else s, 1e-17)
    index = np.arange(1, len(s) + 1, dtype=float)
    y_range = (0.3 * min(relative.min(), RANK_RTOL), 3.0)
    panel = Panel((80.0, 34.0, WIDTH - 110.0, 230.0), (0.4, len(s) + 0.6), y_range, log_y=True)
    kept = np.arange(len(s)) < result.rank
    for mask, color, cls in ((kept, _AFTER, "bar kept"), (~kept, _FLAG, "bar lost")):
        tips = [f"s{int(i)} / s_max = {v:.3g}" for i, v in zip(index[mask], relative[mask], strict=True)]
        panel.bars(index[mask], 0.7, relative[mask], color, tips, cls=cls)
    panel.hline(RANK_RTOL, f"rank threshold {RANK_RTOL:g}")
    title = f"rank {result.rank} of {len(s)}, condition number {result.condition_number:.3g}"
    ticks = [(i, f"{int(i)}", "#222") for i in index]
    body = panel.frame(ticks, log_ticks(*y_range), x_label="singular value index", y_label="s_i / s_max", title=title)
    return svg(WIDTH, 34.0 + 230.0 + 44.0, body, "Singular values of the identification Jacobian", "singular")
