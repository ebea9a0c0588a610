"""Sensitivity of the measured point to each error parameter: the paper's Table 8, with numbers.

A small error dx_k of parameter k moves the measured point of pose j by
J_jk dx_k (Eq. 5), so a unit error u_k moves it by |J_jk| u_k, where J_jk is
the (3,) column of the identification Jacobian. Over the M poses and S
spheres of a workspace sample::

    rms_k = u_k sqrt(mean_j |J_jk|^2)        max_k = u_k max_j |J_jk|

with u = 0.01 deg for angular parameters and 0.1 mm for lengths. Parameters are
ranked by rms_k; values within ``TIE_RTOL`` (or both below ``ZERO_MM``) tie and
share a rank, in the parameter set's order.

Two facts follow from the Jacobian of :mod:`mdhcal.identification.jacobian` and shape the table:
every length column (dd_i along z, da_i along x') is a unit vector, so every
length error moves the point by exactly its own size at every pose, wherever
it sits in the chain; an angular error moves it by the unit times the lever arm
(distance from the rotation axis), so only angles grow along the arm. A point
on axis 6 (a sphere at the flange centre) does not see dtheta6 or dalpha6.

Which parameters make up each row of Table 8 is :mod:`mdhcal.analysis.table8`;
here are the numbers, the table and ranking as text, and the paper's claim.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .._arrays import read_only
from ..exceptions import InputError
from ..identification.jacobian import identification_jacobian
from ..identification.parameters import ParameterSet
from ..model.robot import MdhRobot
from ..units import DEG, MM, MM_PER_M
from .table8 import (
    ANGLE_UNIT,
    ANGLE_UNIT_DEG,
    CLAIM_HIGH,
    CLAIM_WRIST,
    LENGTH_UNIT,
    LENGTH_UNIT_MM,
    EffectPart,
    SensitivityGroup,
    Table8Row,
    compact_names,
    table8_groups,
    text_table,
)

Array = npt.NDArray[np.float64]

_UNITS = {"rad": (ANGLE_UNIT, ANGLE_UNIT_DEG * DEG), "m": (LENGTH_UNIT, LENGTH_UNIT_MM * MM)}
TIE_RTOL = 1e-9  # relative difference below which two rms values tie
ZERO_MM = 1e-9  # [mm per unit] displacements below this count as zero
_BLOCK_ROWS = 1 << 13  # poses whose Jacobian is computed at once


@dataclass(frozen=True)
class Sensitivity:
    """Displacement of the measured point per unit error, over a workspace sample.

    Attributes:
        names: Parameter names, shape (P,).
        units: Unit error of each parameter: ``0.01 deg`` or ``0.1 mm``.
        unit_si: That unit in SI [rad or m], read-only, shape (P,).
        per_point_mm: |J column| x unit at every pose and sphere [mm], read-only, shape (M, S, P).
        rms_mm: RMS over poses and spheres [mm per unit], read-only, shape (P,).
        max_mm: Maximum over poses and spheres [mm per unit], read-only, shape (P,).
        ranking: Names by descending ``rms_mm``; ties in parameter order.
        ranks: 1-based rank of each parameter (aligned with ``names``); ties share the rank.
        groups: Table 8's rows, in the paper's order.
        grouping: ``paper`` or ``kind``.
    """

    names: tuple[str, ...]
    units: tuple[str, ...]
    unit_si: Array
    per_point_mm: Array
    rms_mm: Array
    max_mm: Array
    ranking: tuple[str, ...]
    ranks: tuple[int, ...]
    groups: tuple[SensitivityGroup, ...]
    grouping: str

    @property
    def n_poses(self) -> int:
        return int(self.per_point_mm.shape[0])

    @property
    def n_targets(self) -> int:
        return int(self.per_point_mm.shape[1])

    def index(self, name: str) -> int:
        if name not in self.names:
            raise KeyError(f"no parameter {name!r} (known: {', '.join(self.names)})")
        return self.names.index(name)

    def rms_of(self, name: str) -> float:
        """RMS displacement of ``name`` [mm per unit]."""
        return float(self.rms_mm[self.index(name)])

    def max_of(self, name: str) -> float:
        """Maximum displacement of ``name`` [mm per unit]."""
        return float(self.max_mm[self.index(name)])

    def group_of(self, name: str) -> str:
        """The Table 8 row that holds ``name``."""
        self.index(name)
        return next(g.source for g in self.groups if name in g.names)

    def to_dict(self) -> dict:
        """JSON-ready: units, per-parameter numbers in parameter order, ranking, groups, paper claim."""
        params = [
            {"name": n, "unit": u, "rms_mm": float(r), "max_mm": float(m), "rank": k, "group": self.group_of(n)}
            for n, u, r, m, k in zip(self.names, self.units, self.rms_mm, self.max_mm, self.ranks, strict=True)
        ]
        claim = None
        if _claim_applicable(self):
            holds, text = check_paper_claim(self)
            claim = {"holds": holds, "explanation": text}
        return {
            "angle_unit": ANGLE_UNIT,
            "length_unit": LENGTH_UNIT,
            "n_poses": self.n_poses,
            "n_targets": self.n_targets,
            "grouping": self.grouping,
            "parameters": params,
            "ranking": list(self.ranking),
            "table8": [row.to_dict() for row in table8_rows(self)],
            "paper_claim": claim,
        }


def compute_sensitivity(
    robot: MdhRobot,
    q: npt.ArrayLike,
    parameters: ParameterSet | None = None,
    target_offsets: npt.ArrayLike | None = None,
    *,
    grouping: str = "auto",
) -> Sensitivity:
    """Per-parameter displacement of the measured point, from the analytic Jacobian.

    Args:
        robot: The model, at the parameters to evaluate (usually nominal).
        q: Joint values of the workspace sample [rad], shape (M, n), M >= 1.
        parameters: Kinematic and target parameters; default the full MD-H
            vector of Eq. (4) for ``robot.table``.
        target_offsets: Sphere centres in the flange frame [m], shape (S, 3);
            default ``robot.target_offset``.
        grouping: ``paper`` (Table 8's rows, 6-joint tables), ``kind`` (one
            group per parameter kind) or ``auto`` (paper for 6 joints, else kind).

    Raises:
        ValueError: for an empty sample, a bad grouping, or a parameter that is
            neither an angle nor a length.
    """
    params = ParameterSet.kinematic(robot.table) if parameters is None else parameters
    offsets = robot.target_offset[None, :] if target_offsets is None else np.asarray(target_offsets, float)
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or len(q) == 0:
        raise ValueError(f"expected joint values of shape (M, {robot.table.n_joints}) with M >= 1, got {q.shape}")
    if grouping == "auto":
        grouping = "paper" if robot.table.n_joints == 6 else "kind"
    labels, unit_si = _units(params)
    per_point = np.empty((len(q), len(offsets), len(params)))  # (M, S, P)
    for start in range(0, len(q), _BLOCK_ROWS):  # the (M, S, 3, P) Jacobian a block at a time
        _, jac = identification_jacobian(robot, q[start : start + _BLOCK_ROWS], params, offsets)
        per_point[start : start + _BLOCK_ROWS] = np.linalg.norm(jac, axis=2) * unit_si * MM_PER_M
    rms = np.sqrt(np.mean(per_point**2, axis=(0, 1)))
    ranking, ranks = rank_by_rms(params.names, rms)
    return Sensitivity(
        names=tuple(params.names),
        units=labels,
        unit_si=read_only(unit_si),
        per_point_mm=read_only(per_point),
        rms_mm=read_only(rms),
        max_mm=read_only(per_point.max(axis=(0, 1))),
        ranking=ranking,
        ranks=ranks,
        groups=table8_groups(params, grouping),
        grouping=grouping,
    )


def _units(params: ParameterSet) -> tuple[tuple[str, ...], Array]:
    """Unit label and unit size [rad or m] of each parameter."""
    bad = [p for p in params if p.unit not in _UNITS]
    if bad:
        raise ValueError(f"sensitivity needs angles [rad] or lengths [m]; {bad[0].name} is in {bad[0].unit}")
    return tuple(_UNITS[p.unit][0] for p in params), np.array([_UNITS[p.unit][1] for p in params])


def _tied(one: float, two: float) -> bool:
    return abs(one - two) <= TIE_RTOL * max(abs(one), abs(two)) or max(abs(one), abs(two)) < ZERO_MM


def rank_by_rms(names: Sequence[str], rms_mm: npt.ArrayLike) -> tuple[tuple[str, ...], tuple[int, ...]]:
    """Names by descending RMS, and the 1-based rank of each (ties share the lower rank).

    Values that tie (see :data:`TIE_RTOL`, :data:`ZERO_MM`) with the first of
    their run are listed in the order of ``names``.
    """
    rms = np.asarray(rms_mm, dtype=float)
    order = sorted(range(len(rms)), key=lambda k: (-rms[k], k))
    ranks = [0] * len(rms)
    ranking: list[str] = []
    start = 0
    while start < len(order):
        stop = start + 1
        while stop < len(order) and _tied(rms[order[start]], rms[order[stop]]):
            stop += 1
        for k in sorted(order[start:stop]):
            ranks[k] = start + 1
            ranking.append(names[k])
        start = stop
    return tuple(ranking), tuple(ranks)


# --- Table 8 ----------------------------------------------------------------


def _parts(sensitivity: Sensitivity, names: Sequence[str]) -> tuple[EffectPart, ...]:
    """``names`` split by unit (in the order the units first appear)."""
    units = list(dict.fromkeys(sensitivity.units[sensitivity.index(n)] for n in names))
    parts = []
    for unit in units:
        mine = tuple(n for n in names if sensitivity.units[sensitivity.index(n)] == unit)
        rms = [sensitivity.rms_of(n) for n in mine]
        parts.append(EffectPart(unit, mine, min(rms), max(rms), max(sensitivity.max_of(n) for n in mine)))
    return tuple(parts)


def table8_rows(sensitivity: Sensitivity) -> list[Table8Row]:
    """Table 8's rows with numbers, in the paper's order (rows the paper lacks come last)."""
    return [
        Table8Row(g.source, g.names, _parts(sensitivity, g.names), g.reason, g.in_paper) for g in sensitivity.groups
    ]


def format_table8(sensitivity: Sensitivity) -> str:
    """Table 8 with numbers: Error source | Effect on position | Reason.

    A row whose parameters mix angles and lengths takes one line per unit.
    Rows the paper does not rate are marked ``*``.
    """
    header = ["Error source", "Effect on position (mm per unit error)", "Reason"]
    rows = []
    for row in table8_rows(sensitivity):
        mark = "" if row.in_paper else " *"
        for k, part in enumerate(row.effect):
            effect = f"{part.text} ({compact_names(part.names)})"
            rows.append([row.source + mark if k == 0 else "", effect, row.reason if k == 0 else ""])
    footer = (
        f"RMS and max over {sensitivity.n_poses} poses x {sensitivity.n_targets} sphere(s), per {ANGLE_UNIT} "
        f"(angles) or {LENGTH_UNIT} (lengths); reasons are the paper's; * not rated in the paper.\n"
    )
    return text_table(header, rows) + footer


def format_ranking(sensitivity: Sensitivity) -> str:
    """Every parameter by descending RMS displacement, with its rank, unit and row."""
    header = ["Rank", "Parameter", "RMS (mm)", "Max (mm)", "Per", "Error source"]
    rows = []
    for name in sensitivity.ranking:
        k = sensitivity.index(name)
        rows.append(
            [
                str(sensitivity.ranks[k]),
                name,
                f"{sensitivity.rms_mm[k]:.4f}",
                f"{sensitivity.max_mm[k]:.4f}",
                sensitivity.units[k],
                sensitivity.group_of(name),
            ]
        )
    return text_table(header, rows)


# --- the paper's claim --------------------------------------------------------


def _claim_applicable(sensitivity: Sensitivity) -> bool:
    return set(CLAIM_HIGH) <= set(sensitivity.names) and bool(set(CLAIM_WRIST) & set(sensitivity.names))


def _rank(sensitivity: Sensitivity, name: str) -> int:
    return sensitivity.ranks[sensitivity.index(name)]


def _rms_text(sensitivity: Sensitivity, names: Sequence[str]) -> str:
    """E.g. ``dd5, dd6, da4-6 (0.100 mm RMS per 0.1 mm)``, one part per unit."""
    parts = []
    for part in _parts(sensitivity, names):
        low, high = part.rms_low_mm, part.rms_high_mm
        rms = f"{high:.3f}" if _tied(low, high) else f"{low:.3f}-{high:.3f}"
        parts.append(f"{compact_names(part.names)} ({rms} mm RMS per {part.unit})")
    return "; ".join(parts)


def check_paper_claim(sensitivity: Sensitivity) -> tuple[bool, str]:
    """Whether base, shoulder and elbow angles and the first link lengths rank above the wrist terms.

    "Rank above" means a strictly better rank in ``sensitivity.ranking`` (larger
    RMS displacement per unit error, not tied): the claim holds when every one
    of ``CLAIM_HIGH`` (dtheta1-3, da1, da2) ranks above every wrist term present
    (``CLAIM_WRIST``: dtheta4-6, dd5, dd6, da4-6). The units are 0.01 deg and
    0.1 mm, so a verdict between an angle and a length holds for these units
    only; the sentence also gives the verdict angles-only and lengths-only.

    Returns:
        ``(holds, sentence)``: the verdict and why, with the numbers.

    Raises:
        InputError: when a claim parameter, or every wrist term, is missing.
    """
    if not _claim_applicable(sensitivity):
        missing = sorted(set(CLAIM_HIGH) - set(sensitivity.names))
        need = ", ".join(missing) if missing else f"a wrist term ({compact_names(CLAIM_WRIST)})"
        raise InputError(f"the paper's claim needs {need}, which the sensitivity lacks", field="params")
    high = [n for n in sensitivity.names if n in CLAIM_HIGH]
    wrist = [n for n in sensitivity.names if n in CLAIM_WRIST]
    low = [h for h in high if any(_rank(sensitivity, h) >= _rank(sensitivity, w) for w in wrist)]
    text = (
        f"Claim: each of {compact_names(high)} ranks above every wrist term ({compact_names(wrist)}) "
        f"by RMS displacement per {ANGLE_UNIT} or {LENGTH_UNIT}. "
    )
    if not low:
        weakest = max(high, key=lambda n: _rank(sensitivity, n))
        strongest = min(wrist, key=lambda n: _rank(sensitivity, n))
        text += (
            f"It holds: the weakest of them, {_rms_text(sensitivity, [weakest])}, is above the strongest wrist term, "
            f"{_rms_text(sensitivity, [strongest])}."
        )
    else:
        beaten = [w for w in wrist if any(_rank(sensitivity, w) <= _rank(sensitivity, h) for h in low)]
        tie = all(_rank(sensitivity, w) == _rank(sensitivity, h) for h in low for w in beaten)
        text += (
            f"It does not hold: {_rms_text(sensitivity, low)} {'tie with' if tie else 'do not all rank above'} "
            f"{_rms_text(sensitivity, beaten)}."
        )
    return not low, text + _by_unit(sensitivity, high, wrist)


def _by_unit(sensitivity: Sensitivity, high: list[str], wrist: list[str]) -> str:
    """The claim angles against angles and lengths against lengths, and why lengths tie."""
    out = []
    for unit, word in ((ANGLE_UNIT, "Angles"), (LENGTH_UNIT, "Lengths")):
        mine = [n for n in high if sensitivity.units[sensitivity.index(n)] == unit]
        theirs = [n for n in wrist if sensitivity.units[sensitivity.index(n)] == unit]
        if mine and theirs:
            ok = all(_rank(sensitivity, h) < _rank(sensitivity, w) for h in mine for w in theirs)
            weakest = min(sensitivity.rms_of(n) for n in mine)
            strongest = max(sensitivity.rms_of(n) for n in theirs)
            out.append(
                f" {word} alone: {'holds' if ok else 'does not hold'} (weakest {weakest:.3f} vs strongest wrist "
                f"{strongest:.3f} mm RMS per {unit})."
            )
    lengths = [n for n in (*high, *wrist) if sensitivity.units[sensitivity.index(n)] == LENGTH_UNIT]
    if lengths and all(_tied(sensitivity.rms_of(n), LENGTH_UNIT_MM) for n in lengths):
        out.append(
            " Every length error moves the point by exactly its own size at every pose (its Jacobian column is a "
            "unit vector), so no length error can rank above another; only angular errors grow with the lever arm."
        )
    lever = LENGTH_UNIT_MM * MM / (ANGLE_UNIT_DEG * DEG)  # [m]
    out.append(
        f" Angles against lengths depend on the units: {ANGLE_UNIT} at a {lever:.3f} m lever moves {LENGTH_UNIT}."
    )
    return "".join(out)
