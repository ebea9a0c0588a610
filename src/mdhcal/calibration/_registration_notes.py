"""Words for the directions a registration held: which parameters, why, which value they keep."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..units import DEG_PER_RAD, MM_PER_M
from ._registration_fit import Fit

Array = npt.NDArray[np.float64]

_NAMED = 0.25  # a parameter is named in a held direction when its share is this fraction of the largest
_OFFSET_SHARE = 0.1  # a held direction with this much of its length on the probe (offsets, rotation) is the probe's


def held_notes(
    fit: Fit, names: tuple[str, ...], flange: Array, visible: Array, held_move: float, probe_known: bool = True
) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """One note per kind of held direction, and the parameters they involve.

    Args:
        fit: The registration fit (its ``held`` directions in scaled columns).
        names: The 6 + 3S (+ 3 for a 6-DoF probe's rotation) column names.
        flange: The model's flange poses, shape (M, 4, 4).
        visible: Seen spheres, shape (M, S).
        held_move: The move [m] that the held directions make the points move less than one sigma RMS.
        probe_known: The calibration has the probe's rotation (else it started from the rotations' mean).

    Returns:
        (notes, names of the parameters held).
    """
    held = fit.held
    if held.shape[1] == 0:
        return (), ()
    _, share, vt = np.linalg.svd(held[6:], full_matrices=True) if held.shape[0] > 6 else (None, np.zeros(0), None)
    n_offset = int(np.sum(share > _OFFSET_SHARE))
    basis = np.eye(held.shape[1]) if vt is None else vt.T
    offset_dirs, turn_dirs = held @ basis[:, :n_offset], held @ basis[:, n_offset:]
    why = f"a {held_move * MM_PER_M:g} mm move along them moves the points less than one sigma RMS"
    notes, involved = [], []
    if n_offset:
        named = _named(offset_dirs, names)
        offsets = [n for n in named if n.startswith(("target", "probe"))]
        base = [n for n in named if n.startswith("base")]
        merged = f" merge with {', '.join(base)}" if base else " are not seen"
        turned = any(n.startswith("probe") for n in named)
        measured = "point or rotation" if turned else "point"
        value = "the calibration's value" if probe_known or not turned else "the start's value (the rotations' mean)"
        notes.append(
            f"{', '.join(offsets)}{merged} ({_orientation_spread(flange)}; {why}): kept at {value}, "
            f"which moves no measured {measured} of these poses"
        )
        involved += named
    if turn_dirs.shape[1]:
        named = _named(turn_dirs, names)
        axes = "; ".join(_axis(v) for v in turn_dirs.T)
        notes.append(
            f"{', '.join(named)}: the turn about {axes} through the points' centroid is not seen "
            f"({_line_width(fit, visible)}; {why}): kept at the start's value, which moves no measured point "
            "of these poses"
        )
        involved += [n for n in named if n not in involved]
    return tuple(notes), tuple(involved)


def _named(directions: Array, names: tuple[str, ...]) -> list[str]:
    """The parameters with a share of at least ``_NAMED`` of the largest in any of ``directions`` (P, h)."""
    size = np.abs(directions)
    keep = np.any(size >= _NAMED * size.max(axis=0, keepdims=True), axis=1)
    return [n for n, k in zip(names, keep, strict=True) if k]


def _axis(direction: Array) -> str:
    """The base-frame turn axis of a held direction (its w part), as text."""
    w = direction[3:6]
    w = w / max(np.linalg.norm(w), 1e-300)
    return f"({', '.join(f'{v:.3f}' for v in w)})"


def _orientation_spread(flange: Array) -> str:
    """The largest angle between the flange orientations of the poses, as text."""
    relative = np.einsum("ji,mjk->mik", flange[0, :3, :3], flange[:, :3, :3])
    cosine = np.clip((np.trace(relative, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    return f"the flange orientations span {np.max(np.arccos(cosine)) * DEG_PER_RAD:.3g} deg"


def _line_width(fit: Fit, visible: Array) -> str:
    """How far the points stray from their best line, as text."""
    points = fit.points_in_base[visible]
    spread = np.linalg.svd(points - points.mean(axis=0), compute_uv=False) / np.sqrt(len(points))
    width = float(np.hypot(*spread[1:3])) if len(spread) >= 3 else 0.0
    return f"the points stray {width * MM_PER_M:.3g} mm RMS from a straight line"
