"""The paper's Table 8 as data: its rows and reasons, which parameters each row holds, and the row types.

Paper grouping (6-joint tables), decided here because Table 8 names rows, not
parameters: "First link length" is dd1 and da1 (both translate the whole chain
after the base); "Second link length" is da2 (the 1150 mm upper arm); "Wrist
joint errors" are dtheta4-6 and the wrist offsets dd5, dd6, da4, da5, da6. dd4
is not a wrist term: in this table d4 is the 1200 mm forearm (elbow to wrist
centre), so it joins dd2, dd3 and da3 (the 41 mm elbow offset) in a row the
paper does not rate. Other tables fall back to one group per kind.

The numbers that fill the rows come from :mod:`mdhcal.analysis.sensitivity`.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import asdict, dataclass

from ..identification.parameters import KINEMATIC, TARGET, Parameter, ParameterSet

ANGLE_UNIT_DEG = 0.01  # unit error of angular parameters [deg]
LENGTH_UNIT_MM = 0.1  # unit error of length parameters [mm]
ANGLE_UNIT = f"{ANGLE_UNIT_DEG:g} deg"
LENGTH_UNIT = f"{LENGTH_UNIT_MM:g} mm"

# (row, parameters, reason) in the paper's order; reasons are the paper's words.
PAPER_TABLE8: tuple[tuple[str, tuple[str, ...], str], ...] = (
    ("Base joint angle error", ("dtheta1",), "Rotates the entire large-stroke industrial robot arm"),
    ("Shoulder joint angle error", ("dtheta2",), "Amplified by long upper arm and forearm"),
    ("Elbow joint angle error", ("dtheta3",), "Changes the main arm plane and reach"),
    ("First link length error", ("dd1", "da1"), "Shifts the whole kinematic chain"),
    ("Second link length error", ("da2",), "Directly changes the radial reach"),
    (
        "Wrist joint errors",
        ("dtheta4", "dtheta5", "dtheta6", "dd5", "dd6", "da4", "da5", "da6"),
        "Mostly affect orientation and short offsets",
    ),
    ("Twist errors", tuple(f"dalpha{i}" for i in range(1, 7)), "Coupled with link lengths and joint angles"),
    ("Beta correction", tuple(f"dbeta{i}" for i in range(1, 7)), "Important when adjacent axes are parallel"),
)
_PAPER_EXTRA = (
    (
        "Other main-arm lengths",
        ("dd2", "dd3", "da3", "dd4"),
        "Not rated in the paper: joint 2 and 3 offsets, elbow offset a3, forearm length d4",
    ),
)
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


def table8_groups(params: ParameterSet, grouping: str) -> tuple[SensitivityGroup, ...]:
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


def text_table(header: list[str], rows: list[list[str]]) -> str:
    """Left-aligned columns two spaces apart, one line per row, header first."""
    widths = [max(len(row[k]) for row in [header, *rows]) for k in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)).rstrip() for cells in [header, *rows]]
    return "\n".join(lines) + "\n"
