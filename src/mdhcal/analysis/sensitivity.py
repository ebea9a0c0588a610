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

Paper grouping (6-joint tables), decided here because Table 8 names rows, not
parameters: "First link length" is dd1 and da1 (both translate the whole chain
after the base); "Second link length" is da2 (the 1150 mm upper arm); "Wrist
joint errors" are dtheta4-6 and the wrist offsets dd5, dd6, da4, da5, da6. dd4
is not a wrist term: in this table d4 is the 1200 mm forearm (elbow to wrist
centre), so it joins dd2, dd3 and da3 (the 41 mm elbow offset) in a row the
paper does not rate. Other tables fall back to one group per kind.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
import numpy.typing as npt

from .._arrays import read_only
from ..exceptions import InputError
from ..identification.jacobian import identification_jacobian
from ..identification.parameters import KINEMATIC, TARGET, Parameter, ParameterSet
from ..model.robot import MdhRobot

Array = npt.NDArray[np.float64]

ANGLE_UNIT_DEG = 0.01  # unit error of angular parameters [deg]
LENGTH_UNIT_MM = 0.1  # unit error of length parameters [mm]
ANGLE_UNIT = f"{ANGLE_UNIT_DEG:g} deg"
LENGTH_UNIT = f"{LENGTH_UNIT_MM:g} mm"
_UNITS = {"rad": (ANGLE_UNIT, np.deg2rad(ANGLE_UNIT_DEG)), "m": (LENGTH_UNIT, LENGTH_UNIT_MM * 1e-3)}
TIE_RTOL = 1e-9  # relative difference below which two rms values tie
ZERO_MM = 1e-9  # [mm per unit] displacements below this count as zero
_TO_MM = 1e3

# (row, parameters, reason) in the paper's order; reasons are the paper's words.
PAPER_TABLE8: tuple[tuple[str, tuple[str, ...], str], ...] = (
    ("Base joint angle error", ("dtheta1",), "Rotates the entire large-stroke industrial robot arm"),
    ("Shoulder joint angle error", ("dtheta2",), "Amplified by long upper arm and forearm"),
    ("Elbow joint angle error", ("dtheta3",), "Changes the main arm plane and reach"),
    ("First link length error", ("dd1", "da1"), "Shifts the whole kinematic chain"),
    ("Second link length error", ("da2",), "Directly changes the radial reach"),
    ("Wrist joint errors", ("dtheta4", "dtheta5", "dtheta6", "dd5", "dd6", "da4", "da5", "da6"),
     "Mostly affect orientation and short offsets"),
    ("Twist errors", tuple(f"dalpha{i}" for i in range(1, 7)), "Coupled with link lengths and joint angles"),
    ("Beta correction", tuple(f"dbeta{i}" for i in range(1, 7)), "Important when adjacent axes are parallel"),
)  # fmt: skip
_PAPER_EXTRA = (
    ("Other main-arm lengths", ("dd2", "dd3", "da3", "dd4"),
     "Not rated in the paper: joint 2 and 3 offsets, elbow offset a3, forearm length d4"),
)  # fmt: skip
_KIND_GROUPS = {
    "theta": ("Joint angle errors", "Rotate everything beyond the joint; grow with the lever arm", False),
    "d": ("Joint offset errors", "Translate everything beyond the link along its z axis", False),
    "a": ("Link length errors", "Translate everything beyond the link along its x axis", False),
    "alpha": ("Twist errors", "Coupled with link lengths and joint angles", True),
    "beta": ("Beta correction", "Important when adjacent axes are parallel", True),
}
_OTHER_GROUPS = {
    TARGET: ("Target-sphere offsets", "Not in the paper: translate the measured point in the flange frame"),
}
# The paper's claim: these rank above every wrist term.
CLAIM_HIGH = ("dtheta1", "dtheta2", "dtheta3", "da1", "da2")
CLAIM_WRIST = PAPER_TABLE8[5][1]


@dataclass(frozen=True)
class SensitivityGroup:
    """One row of Table 8: a named set of parameters.

    Attributes:
        source: Row label, e.g. ``Wrist joint errors``.
        names: Its parameters, in the parameter set's order.
        reason: The paper's reason, or ours when ``in_paper`` is False.
        in_paper: Whether the paper's Table 8 has this row.
    """

    source: str
    names: tuple[str, ...]
    reason: str
    in_paper: bool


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
    _, jac = identification_jacobian(robot, q, params, offsets)
    per_point = np.linalg.norm(jac, axis=2) * unit_si * _TO_MM  # (M, S, P)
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
        groups=_groups(params, grouping),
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


def _groups(params: ParameterSet, grouping: str) -> tuple[SensitivityGroup, ...]:
    """Table 8's rows for ``params``: each parameter in exactly one row; empty rows are dropped."""
    if grouping == "paper":
        spec = [(*row, True) for row in PAPER_TABLE8] + [(*row, False) for row in _PAPER_EXTRA]
    elif grouping == "kind":
        spec = [(source, (), reason, paper) for source, reason, paper in _KIND_GROUPS.values()]
    else:
        raise ValueError(f"grouping must be 'auto', 'paper' or 'kind', got {grouping!r}")
    spec += [(source, (), reason, False) for source, reason in _OTHER_GROUPS.values()]
    spec.append(("Other parameters", (), "Not in the paper", False))
    buckets: dict[str, list[str]] = {source: [] for source, *_ in spec}
    for p in params:
        buckets[_row_of(p, spec, grouping)].append(p.name)
    return tuple(SensitivityGroup(s, tuple(buckets[s]), r, paper) for s, _, r, paper in spec if buckets[s])


def _row_of(p: Parameter, spec: list[tuple[str, tuple[str, ...], str, bool]], grouping: str) -> str:
    """The row that lists ``p``, else its kind's (``kind`` grouping) or its group's row, else 'Other parameters'."""
    for source, names, _, _ in spec:
        if p.name in names:
            return source
    if grouping == "kind" and p.group == KINEMATIC:
        return _KIND_GROUPS[p.kind][0]
    if p.group in _OTHER_GROUPS:
        return _OTHER_GROUPS[p.group][0]
    return "Other parameters"


# --- Table 8 ----------------------------------------------------------------


@dataclass(frozen=True)
class EffectPart:
    """The effect of a row's parameters that share one unit.

    Attributes:
        unit: ``0.01 deg`` or ``0.1 mm``.
        names: The parameters.
        rms_low_mm, rms_high_mm: Smallest and largest RMS among them [mm per unit].
        max_mm: Largest maximum among them [mm per unit].
    """

    unit: str
    names: tuple[str, ...]
    rms_low_mm: float
    rms_high_mm: float
    max_mm: float

    @property
    def text(self) -> str:
        """E.g. ``0.030-0.038 RMS, 0.038 max mm per 0.01 deg``."""
        rms = f"{self.rms_high_mm:.3f}"
        if f"{self.rms_low_mm:.3f}" != rms:
            rms = f"{self.rms_low_mm:.3f}-{rms}"
        return f"{rms} RMS, {self.max_mm:.3f} max mm per {self.unit}"


@dataclass(frozen=True)
class Table8Row:
    """One row of Table 8 with numbers, for text and HTML.

    Attributes:
        source: Error source, e.g. ``Base joint angle error``.
        parameters: Its parameters.
        effect: One part per unit (angles, lengths) among them.
        reason: The paper's reason (ours when ``in_paper`` is False).
        in_paper: Whether the paper rates this row.
    """

    source: str
    parameters: tuple[str, ...]
    effect: tuple[EffectPart, ...]
    reason: str
    in_paper: bool

    @property
    def effect_text(self) -> str:
        return "; ".join(f"{part.text} ({compact_names(part.names)})" for part in self.effect)

    def to_dict(self) -> dict:
        """The fields (effect parts as dicts) and ``effect_text``."""
        return {**asdict(self), "effect_text": self.effect_text}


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


def compact_names(names: Sequence[str]) -> str:
    """``dtheta4, dtheta5, dtheta6, dd5`` -> ``dtheta4-6, dd5`` (runs of three or more)."""
    out: list[str] = []
    run: list[tuple[str, int]] = []

    def flush() -> None:
        if len(run) >= 3:
            out.append(f"{run[0][0]}{run[0][1]}-{run[-1][1]}")
        else:
            out.extend(f"{stem}{i}" for stem, i in run)
        run.clear()

    for name in names:
        match = re.fullmatch(r"(d(?:theta|d|a|alpha|beta))(\d+)", name)
        if match is None:
            flush()
            out.append(name)
            continue
        stem, index = match.group(1), int(match.group(2))
        if run and (run[-1][0] != stem or run[-1][1] + 1 != index):
            flush()
        run.append((stem, index))
    flush()
    return ", ".join(out)


def _layout(header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(row[k]) for row in [header, *rows]) for k in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)).rstrip() for cells in [header, *rows]]
    return "\n".join(lines) + "\n"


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
    return _layout(header, rows) + footer


def format_ranking(sensitivity: Sensitivity) -> str:
    """Every parameter by descending RMS displacement, with its rank, unit and row."""
    header = ["Rank", "Parameter", "RMS (mm)", "Max (mm)", "Per", "Error source"]
    rows = []
    for name in sensitivity.ranking:
        k = sensitivity.index(name)
        rows.append([str(sensitivity.ranks[k]), name, f"{sensitivity.rms_mm[k]:.4f}", f"{sensitivity.max_mm[k]:.4f}",
                     sensitivity.units[k], sensitivity.group_of(name)])  # fmt: skip
    return _layout(header, rows)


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
    lever = LENGTH_UNIT_MM * 1e-3 / np.deg2rad(ANGLE_UNIT_DEG)
    out.append(
        f" Angles against lengths depend on the units: {ANGLE_UNIT} at a {lever:.3f} m lever moves {LENGTH_UNIT}."
    )
    return "".join(out)
