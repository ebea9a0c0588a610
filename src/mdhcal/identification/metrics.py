"""Accuracy metrics: Eq. (10)-(14) and the paper's Tables 6 and 7.

For position errors e_j = (e_x, e_y, e_z) at m poses [m]:

- comprehensive error e = sqrt(e_x^2 + e_y^2 + e_z^2), Eq. (10);
- mean, maximum and RMSE of e over the poses, Eq. (11)-(13); the per-axis
  statistics apply the same equations to |e_x|, |e_y|, |e_z|;
- improvement eta = (|e_before| - |e_after|) / |e_before| * 100 %, Eq. (14).

Values are in metres inside the package; dictionaries and tables are in mm.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..units import MM_PER_M

Array = npt.NDArray[np.float64]

_STATS = ("mean", "max", "rmse")
_AXES = ("x", "y", "z")
_STAT_WORDS = {"max": "maximum error", "mean": "mean error", "rmse": "RMSE"}


@dataclass(frozen=True)
class ErrorStats:
    """Mean, maximum and RMSE of an error magnitude, Eq. (11)-(13).

    Attributes:
        mean: Mean [m].
        max: Maximum [m].
        rmse: Root mean square [m].
    """

    mean: float
    max: float
    rmse: float

    @classmethod
    def of(cls, magnitudes: npt.ArrayLike) -> ErrorStats:
        """Statistics of non-negative magnitudes [m], shape (M,)."""
        values = np.asarray(magnitudes, dtype=float)
        return cls(
            mean=float(np.mean(values)),
            max=float(np.max(values)),
            rmse=float(np.sqrt(np.mean(values**2))),
        )

    def to_dict(self) -> dict[str, float]:
        """``{"mean_mm", "max_mm", "rmse_mm"}`` in mm."""
        return {f"{name}_mm": float(getattr(self, name) * MM_PER_M) for name in _STATS}

    @classmethod
    def from_dict(cls, data: Mapping[str, float], where: str = "") -> ErrorStats:
        """Inverse of :meth:`to_dict` (mm)."""
        values = {}
        for name in _STATS:
            key = f"{name}_mm"
            if key not in data:
                raise ValueError(f"missing key {where}{key!r}")
            value = data[key]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
                raise ValueError(f"{where}{key!r} must be a finite number, got {value!r}")
            values[name] = float(value) / MM_PER_M
        return cls(**values)


@dataclass(frozen=True)
class Metrics:
    """Accuracy over a set of poses.

    Attributes:
        x, y, z: Statistics of |e_x|, |e_y|, |e_z| [m].
        total: Statistics of the comprehensive error of Eq. (10) [m].
    """

    x: ErrorStats
    y: ErrorStats
    z: ErrorStats
    total: ErrorStats

    def to_dict(self) -> dict[str, float | dict[str, float]]:
        """``{"mean_mm", "max_mm", "rmse_mm", "x": {...}, "y": {...}, "z": {...}}``, in mm.

        The top-level values are the comprehensive error's.
        """
        out: dict[str, float | dict[str, float]] = dict(self.total.to_dict())
        for axis in _AXES:
            out[axis] = getattr(self, axis).to_dict()
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, object]) -> Metrics:
        """Inverse of :meth:`to_dict`.

        Raises:
            ValueError: naming the missing or bad key.
        """
        axes = {}
        for axis in _AXES:
            entry = data.get(axis)
            if not isinstance(entry, Mapping):
                raise ValueError(f"missing mapping {axis!r}")
            axes[axis] = ErrorStats.from_dict(entry, where=f"{axis}.")
        return cls(total=ErrorStats.from_dict(data), **axes)  # type: ignore[arg-type]


def compute_metrics(errors: npt.ArrayLike) -> Metrics:
    """Per-axis and comprehensive statistics of position errors, Eq. (10)-(13).

    Args:
        errors: Position errors e_j, e.g. measured - model [m], shape (M, 3).

    Raises:
        ValueError: when ``errors`` is empty, not (M, 3), or not finite.
    """
    values = np.asarray(errors, dtype=float)
    if values.ndim != 2 or values.shape[1] != 3:
        raise ValueError(f"expected errors of shape (M, 3), got {values.shape}")
    if len(values) == 0:
        raise ValueError("no errors to evaluate (M = 0)")
    if not np.all(np.isfinite(values)):
        rows = np.flatnonzero(~np.all(np.isfinite(values), axis=1))
        raise ValueError(f"errors are not finite in rows {rows[:10].tolist()}")
    magnitude = np.square(values[:, 0])  # Eq. (10), a coordinate at a time: no (M, 3) temporary
    for k in (1, 2):
        magnitude += np.square(values[:, k])
    np.sqrt(magnitude, out=magnitude)
    per_axis = {axis: ErrorStats.of(np.abs(values[:, k])) for k, axis in enumerate(_AXES)}
    return Metrics(total=ErrorStats.of(magnitude), **per_axis)


def _eta(before: float, after: float, what: str) -> float:
    """Eq. (14) in percent."""
    if before == 0.0:
        raise ValueError(f"the {what} before calibration is 0: the improvement is undefined")
    return float((abs(before) - abs(after)) / abs(before) * 100.0)


def improvement_percent(before: Metrics, after: Metrics) -> dict[str, float | dict[str, float]]:
    """Eq. (14) for every statistic, in percent, keyed as :meth:`Metrics.to_dict`.

    Raises:
        ValueError: when a statistic before calibration is 0.
    """
    out: dict[str, float | dict[str, float]] = {}
    for name in _STATS:
        out[f"{name}_mm"] = _eta(getattr(before.total, name), getattr(after.total, name), f"comprehensive {name}")
    for axis in _AXES:
        one, two = getattr(before, axis), getattr(after, axis)
        out[axis] = {f"{name}_mm": _eta(getattr(one, name), getattr(two, name), f"{axis} {name}") for name in _STATS}
    return out


def _layout(header: list[str], rows: list[list[str]], n_text: int) -> str:
    """Columns padded to their widest cell: text left-aligned, numbers right-aligned."""
    widths = [max(len(row[k]) for row in [header, *rows]) for k in range(len(header))]

    def line(cells: list[str]) -> str:
        padded = [c.ljust(w) if k < n_text else c.rjust(w) for k, (c, w) in enumerate(zip(cells, widths, strict=True))]
        return "  ".join(padded).rstrip()

    return "\n".join([line(header), *(line(row) for row in rows)]) + "\n"


def format_table6(before: Metrics, after: Metrics) -> str:
    """The paper's Table 6: maximum, mean and RMSE before and after, mm with 3 decimals."""
    header = ["Error type", "Stage", *(f"{axis}-axis error (mm)" for axis in _AXES), "Comprehensive error (mm)"]
    rows = []
    for name in ("max", "mean", "rmse"):
        for stage, metrics in (("Before calibration", before), ("After calibration", after)):
            stats = [getattr(metrics, axis) for axis in (*_AXES, "total")]
            word = _STAT_WORDS[name][:1].upper() + _STAT_WORDS[name][1:]
            rows.append([word, stage, *(f"{getattr(s, name) * MM_PER_M:.3f}" for s in stats)])
    return _layout(header, rows, n_text=2)


def format_table7(before: Metrics, after: Metrics) -> str:
    """The paper's Table 7: 12 metrics before and after (mm, 3 decimals) and Eq. (14) (%, 2 decimals)."""
    header = ["Metric", "Before calibration (mm)", "After calibration (mm)", "Improvement (%)"]
    rows = []
    for name in ("max", "mean", "rmse"):
        for axis in (*_AXES, "total"):
            one, two = getattr(getattr(before, axis), name), getattr(getattr(after, axis), name)
            label = "Comprehensive" if axis == "total" else f"{axis}-axis"
            eta = _eta(one, two, f"{label} {_STAT_WORDS[name]}")
            rows.append(
                [f"{label} {_STAT_WORDS[name]}", f"{one * MM_PER_M:.3f}", f"{two * MM_PER_M:.3f}", f"{eta:.2f}"]
            )
    return _layout(header, rows, n_text=1)


__all__ = ["ErrorStats", "Metrics", "compute_metrics", "format_table6", "format_table7", "improvement_percent"]
