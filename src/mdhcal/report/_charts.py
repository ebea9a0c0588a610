"""The report's figures: matplotlib on its own Agg canvas, returned as base64 PNG.

matplotlib is imported only inside :func:`figures`, and the figures are drawn on
:class:`matplotlib.figure.Figure` objects, so the caller's pyplot backend and
global state are left alone.

The per-pose figure draws one bar per pose (and sphere) up to :data:`MAX_BARS`
rows; beyond that bars are unreadable and slow to draw (a million poses took
minutes), so it draws the rows in file order in bins of consecutive rows
(:func:`pose_bins`): each bin's median, 5-95 % band and maximum.
"""

from __future__ import annotations

import base64
import io
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..identification.identifiability import RANK_RTOL
from ..identification.metrics import Metrics
from ..identification.result import IdentificationResult
from ..units import MM

Array = npt.NDArray[np.float64]

MAX_BARS = 300  # rows of the per-pose figure drawn as bars; more are binned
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
    value = value_m * 1e3
    return f"{value:.3f}" if value == 0.0 or abs(value) >= 5e-4 else f"{value:.2e}"


def figures(result: IdentificationResult, view: _Evaluation, sigma: float | None, flagged: set[str]) -> dict[str, str]:
    """The four figures as base64 PNG: per-pose errors, per-axis histograms, convergence, singular values."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    def png(plot, width: float, height: float, *args) -> str:
        fig = Figure(figsize=(width, height), dpi=100, layout="constrained")
        FigureCanvasAgg(fig)
        plot(fig, *args)
        fig.savefig(buffer := io.BytesIO(), format="png", metadata={"Software": None})
        return base64.b64encode(buffer.getvalue()).decode("ascii")

    return {"poses": png(plot_poses, 11.0, 4.4, view, sigma, flagged), "axes": png(_plot_axes, 11.0, 5.2, view),
            "convergence": png(_plot_convergence, 9.0, 3.8, result, sigma),
            "singular": png(_plot_singular, 9.0, 3.4, result)}  # fmt: skip


def plot_poses(fig, view: _Evaluation, sigma: float | None, flagged: set[str]) -> None:
    """The per-pose figure: bars up to :data:`MAX_BARS` rows, else bins (:func:`pose_bins`)."""
    (_plot_bins if view.binned else _plot_bars)(fig, view, sigma, flagged)


def _plot_bars(fig, view: _Evaluation, sigma: float | None, flagged: set[str]) -> None:
    ax = fig.add_subplot()
    before, after = (np.linalg.norm(r, axis=1) * 1e3 for r in (view.rows_before, view.rows_after))
    x = np.arange(len(before))
    ax.bar(x - 0.2, before, 0.4, color=_BEFORE, label=f"before calibration (RMSE {_mm(view.before.total.rmse)} mm)")
    ax.bar(x + 0.2, after, 0.4, color=_AFTER, label=f"after calibration (RMSE {_mm(view.after.total.rmse)} mm)")
    if sigma is not None:
        ax.axhline(np.sqrt(3.0) * sigma * 1e3, ls="--", lw=1.2, color="0.25", label="noise floor √3σ")
    marked = np.array([label.split("/")[0] in flagged for label in view.labels], dtype=bool)
    if marked.any():
        ax.plot(x[marked], np.maximum(before, after)[marked] * 1.3, "v", color=_FLAG, ms=8, label="flagged outlier")
    positive, log = after[after > 0], ""
    if positive.size and before.max() > 30.0 * np.median(positive):
        ax.set(yscale="log", ylim=(0.5 * positive.min(), 2.0 * max(before.max(), after.max())))
        log = ", log scale"
    step = max(1, int(np.ceil(len(x) / 60)))
    ax.set_xticks(x[::step], view.labels[::step], rotation=90, fontsize=7)
    for tick, hit in zip(ax.get_xticklabels(), marked[::step], strict=True):
        tick.set_color(_FLAG if hit else "black")
    ax.set(xlim=(-0.7, len(x) - 0.3), ylabel=f"comprehensive error e [mm{log}]", xlabel=f"{view.rows_where} pose id")
    ax.grid(axis="y", alpha=0.3)
    fig.legend(handles=[*ax.containers, *ax.lines], loc="outside upper center", ncols=4, frameon=False)  # bars first


def _plot_bins(fig, view: _Evaluation, sigma: float | None, flagged: set[str]) -> None:
    ax = fig.add_subplot()
    before, after = (np.linalg.norm(r, axis=1) / MM for r in (view.rows_before, view.rows_after))
    stages = ((before, view.before, "before", _BEFORE), (after, view.after, "after", _AFTER))
    for values, metrics, stage, color in stages:
        bins = pose_bins(values)
        low, middle, high, top = bins.stats.T
        ax.fill_between(bins.centres, low, high, step="mid", color=color, alpha=0.25, lw=0)
        label = f"{stage} calibration (RMSE {_mm(metrics.total.rmse)} mm): median, 5-95 %, max"
        ax.step(bins.centres, middle, where="mid", color=color, lw=1.6, label=label)
        ax.plot(bins.centres, top, "_", color=color, ms=5)
    if sigma is not None:
        ax.axhline(np.sqrt(3.0) * sigma / MM, ls="--", lw=1.2, color="0.25", label="noise floor √3σ")
    if flagged:
        marked = np.flatnonzero([label.split("/")[0] in flagged for label in view.labels])
        top = np.maximum(before, after)[marked] * 1.3
        ax.plot(marked, top, "v", color=_FLAG, ms=6, label="flagged outlier" if len(marked) else None)
    positive, log = after[after > 0], ""
    if positive.size and before.max() > 30.0 * np.median(positive):
        ax.set(yscale="log", ylim=(0.5 * positive.min(), 2.0 * max(before.max(), after.max())))
        log = ", log scale"
    n_bins = len(bins.centres)
    xlabel = f"{view.rows_where} pose, file order ({len(before)} in {n_bins} bins of about {len(before) // n_bins})"
    ax.set(xlim=(-0.5, len(before) - 0.5), ylabel=f"comprehensive error e [mm{log}]", xlabel=xlabel)
    ax.grid(axis="y", alpha=0.3)
    fig.legend(loc="outside upper center", ncols=2, fontsize=9, frameon=False)


def _plot_axes(fig, view: _Evaluation) -> None:
    axes = fig.subplots(2, 3)
    stages = ((view.rows_before, "before", _BEFORE), (view.rows_after, "after", _AFTER))
    for row, (rows, stage, color) in enumerate(stages):
        bins = int(np.clip(1.5 * np.sqrt(len(rows)), 8, 40))
        for k, axis in enumerate("xyz"):
            values = rows[:, k] * 1e3
            axes[row, k].hist(values, bins=bins, color=color, edgecolor="white")
            mean = round(float(values.mean()), 3) + 0.0  # no "-0.000"
            axes[row, k].set_title(f"{axis} {stage}: mean {mean:+.3f}, std {values.std():.3f} mm", fontsize=10)
            axes[row, k].set_xlabel(f"$e_{axis}$ [mm]")
            axes[row, k].locator_params(axis="x", nbins=5)
            axes[row, k].locator_params(axis="y", integer=True)
        axes[row, 0].set_ylabel("number of points")


def _plot_convergence(fig, result: IdentificationResult, sigma: float | None) -> None:
    ax = fig.add_subplot()
    steps = np.array([h.iteration for h in result.history])
    rms = np.array([h.residual_rms for h in result.history]) * 1e3
    rejected = np.array([not h.accepted for h in result.history], dtype=bool)
    ax.semilogy(steps, rms, "o-", color=_AFTER, label="residual RMS")
    label = "rejected step" if rejected.any() else None
    ax.plot(steps[rejected], rms[rejected], "x", color=_FLAG, ms=10, mew=2, label=label)
    if sigma is not None:
        ax.axhline(sigma * 1e3, ls="--", lw=1.2, color="0.25", label="tracker σ per axis")
    ax.set(xlabel="iteration", ylabel="residual RMS per coordinate [mm]")
    ax.xaxis.get_major_locator().set_params(integer=True)
    ax.grid(alpha=0.3)
    damping = np.array([h.damping for h in result.history])
    if np.all(damping > 0):
        word = "step size" if result.method == "gd" else "damping λ"
        ax.twinx().semilogy(steps, damping, "s--", color="0.5", ms=4, label=word)[0].axes.set_ylabel(word)
    fig.legend(loc="outside upper center", ncols=4, fontsize=9, frameon=False)


def _plot_singular(fig, result: IdentificationResult) -> None:
    ax = fig.add_subplot()
    s = np.asarray(result.singular_values)
    relative = np.maximum(s / s[0] if s[0] > 0 else s, 1e-17)
    index = np.arange(1, len(s) + 1)
    ax.bar(index, relative, color=[_AFTER if k < result.rank else _FLAG for k in range(len(s))])
    ax.axhline(RANK_RTOL, ls="--", lw=1.2, color="0.25")
    ax.set_yscale("log")
    ax.set(ylim=(0.3 * relative.min(), 3.0), xlabel="singular value index", ylabel="$s_i / s_{max}$", xticks=index)
    ax.set_title(f"rank {result.rank} of {len(s)}, condition number {result.condition_number:.3g}", fontsize=11)
    ax.text(len(s) + 0.4, 2.0 * RANK_RTOL, f"rank threshold {RANK_RTOL:g}", ha="right", va="bottom", fontsize=9)
