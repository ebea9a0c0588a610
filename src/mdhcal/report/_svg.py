"""A small SVG plotting toolkit for the report: axes, ticks, bars, lines, bands and a legend, as text.

The report's charts are drawn here rather than with matplotlib: importing matplotlib alone costs about
0.7 s, more than the whole report may add to ``mdhcal identify`` (see ``scripts/bench_report.py``), and the
charts are simple. Every chart is an inline ``<svg>`` with a ``viewBox``, scaled to the page width, so it
never scrolls sideways; bars and points carry a ``<title>`` (the browser's tooltip) with their numbers.
"""

from __future__ import annotations

import html
import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
FONT = 12.0  # px in the viewBox
_CHAR = 0.58  # mean glyph width / font size, for placing text without measuring it


def _f(value: float) -> str:
    """A coordinate with at most one decimal."""
    return f"{value:.1f}".rstrip("0").rstrip(".")


def _esc(text: str) -> str:
    return html.escape(text, quote=True)


def text_width(text: str, size: float = FONT) -> float:
    """Estimated width of ``text`` at ``size`` [px]."""
    return len(text) * _CHAR * size


def nice_ticks(low: float, high: float, count: int = 6) -> list[float]:
    """Round tick values (1, 2, 5 x 10^k steps) within [low, high], about ``count`` of them."""
    if not high > low:
        return [low]
    raw = (high - low) / max(count - 1, 1)
    power = 10.0 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1.0, 2.0, 5.0, 10.0) if m * power >= raw / 1.5)
    first = math.ceil(low / step - 1e-9) * step
    return [round(first + k * step, 12) for k in range(int((high - first) / step + 1e-9) + 1)]


def log_ticks(low: float, high: float) -> list[float]:
    """Decades within [low, high] (at most 8: every k-th over a wide range); 1-2-5 steps when fewer than 3 fit."""
    decades = range(math.floor(math.log10(low)), math.ceil(math.log10(high)) + 1)
    ticks = [10.0**k for k in decades if low * 0.999 <= 10.0**k <= high * 1.001]
    if len(ticks) > 8:  # every second, third, ... decade, counted from the top one
        ticks = ticks[::-1][:: math.ceil(len(ticks) / 8)][::-1]
    if len(ticks) < 3:
        ticks = sorted(m * 10.0**k for k in decades for m in (1, 2, 5) if low * 0.999 <= m * 10.0**k <= high * 1.001)
    return ticks


def tick_label(value: float) -> str:
    """A tick value, short: ``0.05``, ``1e-5``, ``200``."""
    if value == 0:
        return "0"
    if not 1e-4 < abs(value) < 1e5:
        return f"{value:.0e}".replace("e-0", "e-").replace("e+0", "e")
    return f"{value:.6g}"


class Panel:
    """One plotting area: data ranges -> pixels of the viewBox, and the marks drawn in it.

    Args:
        box: left, top, width, height of the plotting area [px].
        x_range, y_range: Data ranges shown; ``log_y`` makes y logarithmic (its range must be positive).
    """

    def __init__(
        self,
        box: tuple[float, float, float, float],
        x_range: tuple[float, float],
        y_range: tuple[float, float],
        *,
        log_y: bool = False,
    ) -> None:
        self.left, self.top, self.width, self.height = box
        self.x0, self.x1 = (float(v) for v in x_range)
        self.y0, self.y1 = (float(v) for v in y_range)
        self.log_y = log_y
        self.marks: list[str] = []

    def px(self, x: npt.ArrayLike) -> Array:
        """x data -> px."""
        return self.left + (np.asarray(x, dtype=float) - self.x0) / (self.x1 - self.x0) * self.width

    def py(self, y: npt.ArrayLike) -> Array:
        """y data -> px (clipped to the area)."""
        y = np.asarray(y, dtype=float)
        if self.log_y:
            y = np.log10(np.maximum(y, self.y0))
            low, high = math.log10(self.y0), math.log10(self.y1)
        else:
            low, high = self.y0, self.y1
        frac = np.clip((y - low) / (high - low), -0.02, 1.02)
        return self.top + (1.0 - frac) * self.height

    def bars(self, x: Array, width: float, y: Array, color: str, tips: Sequence[str], cls: str = "bar") -> None:
        """Vertical bars centred at ``x`` [data], ``width`` [data], from the bottom (or 0) to ``y``."""
        base = self.py(self.y0 if self.log_y or self.y0 > 0 else 0.0)
        tops, lefts = self.py(y), self.px(np.asarray(x) - width / 2.0)
        w = _f(max(width / (self.x1 - self.x0) * self.width, 0.3))
        for left, top, tip in zip(lefts, tops, tips, strict=True):
            y_px, h = min(top, base), abs(base - top)
            self.marks.append(
                f'<rect class="{cls}" x="{_f(left)}" y="{_f(y_px)}" width="{w}" height="{_f(h)}" '
                f'fill="{color}"><title>{_esc(tip)}</title></rect>'
            )

    def line(self, x: Array, y: Array, color: str, *, width: float = 1.6, dash: str = "", step: bool = False) -> None:
        """A polyline (``step``: horizontal steps centred on the points)."""
        xs, ys = self.px(x), self.py(y)
        if step and len(xs) > 1:
            first, last = xs[0] - (xs[1] - xs[0]) / 2, xs[-1] + (xs[-1] - xs[-2]) / 2
            mid = np.concatenate([[first], (xs[:-1] + xs[1:]) / 2, [last]])
            xs, ys = np.repeat(mid, 2)[1:-1], np.repeat(ys, 2)
        points = " ".join(f"{_f(a)},{_f(b)}" for a, b in zip(xs, ys, strict=True))
        extra = f' stroke-dasharray="{dash}"' if dash else ""
        self.marks.append(f'<polyline fill="none" stroke="{color}" stroke-width="{width}"{extra} points="{points}"/>')

    def band(self, x: Array, low: Array, high: Array, color: str) -> None:
        """A filled band between ``low`` and ``high``, in steps centred on ``x``."""
        xs = self.px(x)
        half = (xs[1] - xs[0]) / 2 if len(xs) > 1 else 2.0
        edges = np.repeat(np.concatenate([xs - half, [xs[-1] + half]]), 2)[1:-1]
        top, bottom = np.repeat(self.py(high), 2), np.repeat(self.py(low), 2)
        points = [*zip(edges, top, strict=True), *zip(edges[::-1], bottom[::-1], strict=True)]
        text = " ".join(f"{_f(a)},{_f(b)}" for a, b in points)
        self.marks.append(f'<polygon class="band" fill="{color}" fill-opacity="0.25" points="{text}"/>')

    def points(self, x: Array, y: Array, color: str, shape: str, tips: Sequence[str], cls: str = "point") -> None:
        """Markers: ``o`` circle, ``x`` cross, ``v`` down triangle, ``-`` short dash."""
        paths = {"x": "M-4,-4L4,4M-4,4L4,-4", "v": "M-5,-4L5,-4L0,4Z", "-": "M-4,0L4,0"}
        for a, b, tip in zip(self.px(x), self.py(y), tips, strict=True):
            shape_svg = (
                f'<circle r="3.2" fill="{color}"/>'
                if shape == "o"
                else f'<path d="{paths[shape]}" stroke="{color}" stroke-width="2" fill="{color}"/>'
            )
            self.marks.append(
                f'<g class="{cls}" transform="translate({_f(a)},{_f(b)})">{shape_svg}<title>{_esc(tip)}</title></g>'
            )

    def hline(self, y: float, label: str = "", color: str = "#444") -> None:
        """A dashed horizontal line, labelled at its right end."""
        a, b = self.left, float(self.py(y))
        self.marks.append(
            f'<line x1="{_f(a)}" x2="{_f(a + self.width)}" y1="{_f(b)}" y2="{_f(b)}" stroke="{color}" '
            f'stroke-width="1.2" stroke-dasharray="6 4"/>'
        )
        if label:
            self.marks.append(_text(a + self.width - 4, b - 4, label, anchor="end", size=FONT - 1, color=color))

    def frame(
        self,
        x_ticks: Sequence[tuple[float, str, str]],
        y_ticks: Sequence[float],
        *,
        x_label: str = "",
        y_label: str = "",
        title: str = "",
        gap: float = 32.0,
    ) -> str:
        """The panel as SVG: grid, marks, ticks ((value, label, colour) on x, values on y), labels.

        ``gap``: px from the area's bottom to the x label's baseline (more under rotated tick labels).
        """
        right, bottom = self.left + self.width, self.top + self.height
        out = [
            f'<rect x="{_f(self.left)}" y="{_f(self.top)}" width="{_f(self.width)}" height="{_f(self.height)}" '
            'fill="#fff" stroke="#999"/>'
        ]
        for value in y_ticks:
            b = float(self.py(value))
            out.append(f'<line x1="{_f(self.left)}" x2="{_f(right)}" y1="{_f(b)}" y2="{_f(b)}" stroke="#e4e4e4"/>')
            out.append(_text(self.left - 5, b + 4, tick_label(value), anchor="end", size=FONT - 1))
        out += self.marks
        for value, label, color in x_ticks:
            a = float(self.px(value))
            out.append(f'<line x1="{_f(a)}" x2="{_f(a)}" y1="{_f(bottom)}" y2="{_f(bottom + 4)}" stroke="#666"/>')
            out.append(label_svg(a, bottom + 7, label, color))
        if x_label:
            out.append(_text(self.left + self.width / 2, bottom + gap, x_label, anchor="middle"))
        if y_label:
            at = f"{_f(self.left - 46)},{_f(self.top + self.height / 2)}"
            out.append(
                f'<text transform="translate({at}) rotate(-90)" text-anchor="middle" font-size="{FONT}">'
                f"{_esc(y_label)}</text>"
            )
        if title:
            out.append(_text(self.left + self.width / 2, self.top - 6, title, anchor="middle", size=FONT))
        return "".join(out)


LABEL_CHARS = 24  # characters of a tick label (a pose id) drawn; the rest in its tooltip


def label_svg(x: float, y: float, label: str, color: str = "#222") -> str:
    """A tick label: horizontal below the tick, or rotated when it starts with ``|`` (the mark is dropped).

    A label longer than ``LABEL_CHARS`` is cut, whole in its ``<title>`` (the tooltip).
    """
    if label.startswith("|"):
        whole = label[1:]
        shown = whole if len(whole) <= LABEL_CHARS else whole[: LABEL_CHARS - 1] + "\u2026"
        title = "" if shown == whole else f"<title>{_esc(whole)}</title>"
        return (
            f'<text transform="translate({_f(x + 3)},{_f(y)}) rotate(-90)" text-anchor="end" font-size="8.5" '
            f'fill="{color}">{title}{_esc(shown)}</text>'
        )
    if len(label) > LABEL_CHARS:
        return f"<g><title>{_esc(label)}</title>{label_svg(x, y, label[: LABEL_CHARS - 1] + chr(0x2026), color)}</g>"
    return _text(x, y + 10, label, anchor="middle", size=FONT - 1, color=color)


def _text(x: float, y: float, text: str, *, anchor: str = "start", size: float = FONT, color: str = "#222") -> str:
    return (
        f'<text x="{_f(x)}" y="{_f(y)}" text-anchor="{anchor}" font-size="{_f(size)}" fill="{color}">'
        f"{_esc(text)}</text>"
    )


def legend(entries: Sequence[tuple[str, str, str]], width: float, y: float = 16.0) -> str:
    """Entries (kind ``bar``/``line``/``dash``/``v``, colour, text) in centred rows; returns SVG."""
    widths = [28 + text_width(text) + 18 for _, _, text in entries]
    rows, row, used = [], [], 0.0
    for entry, w in zip(entries, widths, strict=True):
        if row and used + w > width - 20:
            rows.append((row, used))
            row, used = [], 0.0
        row.append((entry, w))
        used += w
    rows.append((row, used))
    out = []
    for k, (items, used) in enumerate(rows):
        x = (width - used) / 2
        for (kind, color, text), w in items:
            b = y + 18 * k
            out.append(_swatch(kind, color, x, b) + _text(x + 26, b + 4, text))
            x += w
    return "".join(out)


def _swatch(kind: str, color: str, x: float, y: float) -> str:
    if kind == "bar":
        return f'<rect x="{_f(x)}" y="{_f(y - 5)}" width="20" height="10" fill="{color}"/>'
    if kind == "band":
        return (
            f'<rect x="{_f(x)}" y="{_f(y - 6)}" width="20" height="12" fill="{color}" fill-opacity="0.25"/>'
            f'<line x1="{_f(x)}" x2="{_f(x + 20)}" y1="{_f(y)}" y2="{_f(y)}" stroke="{color}" stroke-width="2"/>'
        )
    if kind == "v":
        return f'<path d="M{_f(x + 5)},{_f(y - 4)}h10l-5,8z" fill="{color}"/>'
    if kind == "x":
        return f'<path d="M{_f(x + 6)},{_f(y - 4)}l8,8m0,-8l-8,8" stroke="{color}" stroke-width="2"/>'
    dash = ' stroke-dasharray="6 4"' if kind == "dash" else ""
    return f'<line x1="{_f(x)}" x2="{_f(x + 20)}" y1="{_f(y)}" y2="{_f(y)}" stroke="{color}" stroke-width="2"{dash}/>'


def svg(width: float, height: float, body: str, label: str, cls: str) -> str:
    """An inline ``<svg>`` scaled to its container's width (never wider), with an accessible label."""
    return (
        f'<svg class="chart {cls}" viewBox="0 0 {_f(width)} {_f(height)}" role="img" aria-label="{_esc(label)}" '
        f'font-family="system-ui,sans-serif">{body}</svg>'
    )
