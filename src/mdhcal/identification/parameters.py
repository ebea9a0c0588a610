"""The error-parameter vector: names, units, groups, selection, application.

The kinematic group is Eq. (4) in its order::

    dtheta1..N, dd1..N, da1..N, dalpha1..N, dbeta<k> (for each link k with a beta)

Later blocks join as named groups with their own names: the tracker-to-base
transform (``base``), target-sphere offsets (``target``), joint compliances
(``compliance``), gravity without masses (``gravity``) and joint transmission
errors (``scale``). A :class:`ParameterSet` is an ordered list of
:class:`Parameter`; values are plain arrays in SI units (m, rad, rad/(N m)).

The last three groups bend the joints: the arm sits at ``q + dq`` with
``dq_j = sum_k x_k w_k(q)`` (:mod:`mdhcal.identification.deflection`):

- ``c<j>``: ``dq_j = -c_j tau_j(q)``, torques from the model's masses (:mod:`mdhcal.model.compliance`);
- ``g<j>_<label>``: ``dq_j = -sum_b g_jb W_jb(q)``, with ``W`` a column of the static torque
  regressor (:mod:`mdhcal.model.gravity`): ``g<j>_m<k>`` stands for ``c_j m_k`` [rad kg/(N m)],
  ``g<j>_mx<k>`` (``my``, ``mz``) for ``c_j m_k c_kx`` [rad kg/N], each plus the dependent
  combinations the QR folded into it; ``g<j>_pm`` is ``c_j`` itself, seen through the payload
  (its mass known per row, at the calibration's ``payload_com``), and ``g<j>_pmx`` (``pmy``,
  ``pmz``) is ``c_j`` times the payload's centre-of-mass shift along the flange x (y, z) axis
  [rad/N]. The sign is the compliance's: positive values for a real arm sagging under gravity;
- ``s<j>``: ``dq_j = s_j q_j`` [1]: a gear ratio or encoder scale off by ``s_j``;
- ``h<j>_s1``, ``h<j>_c1``, ``h<j>_s2``, ``h<j>_c2``: ``dq_j = h_s1 sin q_j + h_c1 cos q_j + h_s2 sin 2q_j
  + h_c2 cos 2q_j`` [rad, shown in urad]: reducer cyclic errors, a counterbalance (:mod:`.harmonic`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from .._text import brief
from ..exceptions import InputError
from ..model.mdh import MdhTable
from ..units import DEG_PER_RAD, MM_PER_M

Array = npt.NDArray[np.float64]

KINEMATIC = "kinematic"
BASE = "base"
TARGET = "target"
COMPLIANCE = "compliance"
GRAVITY = "gravity"
SCALE = "scale"
THERMAL = "thermal"  # lengths and joint offsets against the temperature (:mod:`.thermal`)
HARMONIC = "harmonic"  # cyclic joint errors, periodic in each joint's angle (:mod:`.harmonic`)
DEFLECTION_GROUPS = (COMPLIANCE, GRAVITY, SCALE, HARMONIC)  # the groups that move the joints

_KINDS = ("theta", "d", "a", "alpha", "beta")
_ANGULAR = {"theta", "alpha", "beta", "rx", "ry", "rz"}

# Unit of each SI unit at the file / CLI boundary, and the factor SI -> display.
_URAD_PER_KNM = 1e9  # rad/(N m) -> urad/(kN m)
_DISPLAY = {
    "rad": ("deg", DEG_PER_RAD),
    "m": ("mm", MM_PER_M),
    "rad/(N m)": ("urad/(kN m)", _URAD_PER_KNM),
    "rad kg/(N m)": ("urad kg/(kN m)", _URAD_PER_KNM),
    "rad kg/N": ("urad kg m/(kN m)", _URAD_PER_KNM),
    "rad/N": ("urad m/(kN m)", _URAD_PER_KNM),
    "1": ("ppm", 1e6),
    "1/K": ("ppm/K", 1e6),
    "rad/K": ("urad/K", 1e6),
}
_GROUP_DISPLAY = {HARMONIC: ("urad", 1e6)}  # groups shown in another unit than their SI unit's


@dataclass(frozen=True)
class Parameter:
    """One error parameter.

    Attributes:
        name: e.g. ``dtheta2``, ``dd1``, ``dbeta2``, ``base_tx``, ``target1_x``, ``c2``.
        group: ``kinematic``, ``base``, ``target``, ``compliance``, ``gravity``, ``scale`` or ``harmonic``.
        kind: ``theta``, ``d``, ``a``, ``alpha``, ``beta`` for kinematic ones;
            ``tx``..``rz`` for base; ``x``, ``y``, ``z`` for targets; ``c`` for compliance;
            the regressor column (``m4``, ``mx3``, ``pm``, ``pmz``) for gravity; ``s`` for scale;
            the term (``s1``, ``c1``, ``s2``, ``c2``) for harmonic.
        index: 1-based link, sphere or joint number; 0 for base parameters.
        unit: SI unit: ``m``, ``rad``, ``rad/(N m)``, ``rad kg/(N m)``, ``rad kg/N``, ``rad/N`` or ``1``.
    """

    name: str
    group: str
    kind: str
    index: int
    unit: str

    @property
    def display_unit(self) -> str:
        """Unit used in files and on the command line (mm, deg)."""
        return _GROUP_DISPLAY.get(self.group, _DISPLAY[self.unit])[0]

    @property
    def to_display(self) -> float:
        """Factor from SI to the display unit."""
        return _GROUP_DISPLAY.get(self.group, _DISPLAY[self.unit])[1]


def kinematic_parameter(kind: str, link: int) -> Parameter:
    """The MD-H error parameter of ``kind`` on ``link`` (1-based)."""
    if kind not in _KINDS:
        raise ValueError(f"unknown MD-H parameter kind {kind!r}")
    return Parameter(f"d{kind}{link}", KINEMATIC, kind, link, "rad" if kind in _ANGULAR else "m")


@dataclass(frozen=True)
class ParameterSet:
    """An ordered set of error parameters (the columns of the identification Jacobian)."""

    parameters: tuple[Parameter, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "parameters", tuple(self.parameters))
        names = self.names
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise ValueError(f"duplicate parameter names: {dup}")

    # --- construction -----------------------------------------------------

    @classmethod
    def kinematic(cls, table: MdhTable, extra_beta_links: Iterable[int] = ()) -> ParameterSet:
        """The full MD-H error vector of Eq. (4) for ``table``.

        Args:
            table: The nominal table; its beta links get a dbeta parameter.
            extra_beta_links: More 1-based links to give a beta error.
        """
        n = table.n_joints
        beta_links = sorted(set(table.beta_links) | set(extra_beta_links))
        if any(not 1 <= k <= n for k in beta_links):
            raise ValueError(f"beta links must be in 1..{n}, got {beta_links}")
        params = [kinematic_parameter(kind, i) for kind in _KINDS[:4] for i in range(1, n + 1)]
        params += [kinematic_parameter("beta", k) for k in beta_links]
        return cls(tuple(params))

    def __add__(self, other: ParameterSet) -> ParameterSet:
        return ParameterSet(self.parameters + other.parameters)

    def __len__(self) -> int:
        return len(self.parameters)

    def __iter__(self):
        return iter(self.parameters)

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.parameters]

    def index(self, name: str) -> int:
        """Position of parameter ``name``."""
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no parameter {name!r} (known: {', '.join(self.names)})") from None

    def select(self, names: Sequence[str]) -> ParameterSet:
        """The subset ``names``, kept in this set's order.

        Raises:
            InputError: naming the first unknown parameter.
        """
        unknown = [n for n in names if n not in self.names]
        if unknown:
            raise InputError(f"unknown parameter {brief(unknown[0])} (known: {', '.join(self.names)})", field="params")
        wanted = set(names)
        return ParameterSet(tuple(p for p in self.parameters if p.name in wanted))

    def without(self, names: Iterable[str]) -> ParameterSet:
        drop = set(names)
        return ParameterSet(tuple(p for p in self.parameters if p.name not in drop))

    def group_indices(self, group: str) -> Array:
        """Positions of the parameters of ``group``, shape (k,)."""
        return np.array([i for i, p in enumerate(self.parameters) if p.group == group], dtype=int)

    def group(self, group: str) -> ParameterSet:
        return ParameterSet(tuple(p for p in self.parameters if p.group == group))

    # --- values -----------------------------------------------------------

    def display_factors(self) -> Array:
        """SI -> display (mm, deg) factor per parameter, shape (n,)."""
        return np.array([p.to_display for p in self.parameters])

    def to_dict(self, values: npt.ArrayLike) -> dict[str, float]:
        """name -> value in SI units."""
        values = np.asarray(values, dtype=float)
        return {p.name: float(v) for p, v in zip(self.parameters, values)}

    def from_dict(self, values: Mapping[str, float], *, display_units: bool = False) -> Array:
        """Vector from name -> value; names not given are 0.

        Args:
            values: name -> value, in SI, or in mm/deg when ``display_units``.
        """
        unknown = sorted(set(values) - set(self.names))
        if unknown:
            raise InputError(
                f"unknown parameter {brief(unknown[0])} (known: {', '.join(self.names)})", field=unknown[0]
            )
        out = np.zeros(len(self))
        for i, p in enumerate(self.parameters):
            if p.name in values:
                out[i] = float(values[p.name]) / (p.to_display if display_units else 1.0)
        return out


def apply_errors(table: MdhTable, parameters: ParameterSet, values: npt.ArrayLike) -> MdhTable:
    """The table corrected by the kinematic errors in ``values`` (nominal + dx).

    Parameters of other groups are ignored here; their owners apply them.
    A beta error on a link without beta gives that link a beta.

    Args:
        table: The nominal table.
        parameters: Layout of ``values``.
        values: Errors in SI units, shape (len(parameters),).
    """
    values = np.asarray(values, dtype=float)
    if values.shape != (len(parameters),):
        raise ValueError(f"expected {len(parameters)} values, got shape {values.shape}")
    deltas: list[dict[str, float]] = [dict.fromkeys(_KINDS, 0.0) for _ in table.links]
    has_beta = [link.has_beta for link in table.links]
    for p, v in zip(parameters, values):
        if p.group != KINEMATIC:
            continue
        if not 1 <= p.index <= table.n_joints:
            raise ValueError(f"parameter {p.name} refers to link {p.index}; the table has {table.n_joints}")
        deltas[p.index - 1][p.kind] += v
        has_beta[p.index - 1] |= p.kind == "beta"
    links = []
    for link, delta, beta_on in zip(table.links, deltas, has_beta):
        links.append(
            replace(
                link,
                theta_offset=link.theta_offset + delta["theta"],
                d=link.d + delta["d"],
                a=link.a + delta["a"],
                alpha=link.alpha + delta["alpha"],
                beta=((link.beta or 0.0) + delta["beta"]) if beta_on else None,
            )
        )
    return replace(table, links=tuple(links))


def parameter_from_name(name: str) -> Parameter:
    """The parameter a name stands for: ``dtheta3``, ``dbeta2``, ``target1_x``, ...

    Raises:
        InputError: for a name that follows none of the patterns.
    """
    import re

    match = re.fullmatch(r"d(theta|d|a|alpha|beta)([1-9]\d*)", name)
    if match:
        return kinematic_parameter(match.group(1), int(match.group(2)))
    match = re.fullmatch(r"target([1-9]\d*)_([xyz])", name)
    if match:
        return Parameter(name, TARGET, match.group(2), int(match.group(1)), "m")
    match = re.fullmatch(r"probe_(rx|ry|rz)", name)
    if match:  # the 6-DoF probe's rotation in the flange (:mod:`.orientation`), beside sphere 1's offset
        return Parameter(name, TARGET, match.group(1), 1, "rad")
    match = re.fullmatch(r"c([1-9]\d*)", name)
    if match:
        return Parameter(name, COMPLIANCE, "c", int(match.group(1)), "rad/(N m)")
    match = re.fullmatch(r"g([1-9]\d*)_((?:m|mx|my|mz)[1-9]\d*|pm|pmx|pmy|pmz)", name)
    if match:
        return Parameter(name, GRAVITY, match.group(2), int(match.group(1)), _gravity_unit(match.group(2)))
    match = re.fullmatch(r"s([1-9]\d*)", name)
    if match:
        return Parameter(name, SCALE, "s", int(match.group(1)), "1")
    match = re.fullmatch(r"thermal_(theta|d|a)([1-9]\d*)", name)
    if match:  # a joint offset's rate [rad/K], a length's relative rate [1/K]
        unit = "rad/K" if match.group(1) == "theta" else "1/K"
        return Parameter(name, THERMAL, match.group(1), int(match.group(2)), unit)
    match = re.fullmatch(r"h([1-9]\d*)_([sc][12])", name)
    if match:
        return Parameter(name, HARMONIC, match.group(2), int(match.group(1)), "rad")
    match = re.fullmatch(r"base_(tx|ty|tz|rx|ry|rz)", name)
    if match:
        kind = match.group(1)
        return Parameter(name, BASE, kind, 0, "m" if kind[0] == "t" else "rad")
    raise InputError(f"unknown parameter name {brief(name)}", field=name)


def parameter_misfit(parameter: Parameter, n_joints: int, n_targets: int | None = None) -> str | None:
    """Why ``parameter`` does not fit a robot of ``n_joints`` joints (and ``n_targets`` spheres), or None.

    Joints, links and spheres count from 1; the words name the parameter and the count, e.g.
    ``dd9 is for joint 9, but the robot has 6 joints``.
    """
    if parameter.group in (KINEMATIC, THERMAL, *DEFLECTION_GROUPS) and not 1 <= parameter.index <= n_joints:
        return f"{parameter.name} is for joint {parameter.index}, but the robot has {n_joints} joints"
    body = parameter.kind.lstrip("mxyz") if parameter.group == GRAVITY and parameter.kind[0] == "m" else ""
    if body and not 1 <= int(body) <= n_joints:
        return f"{parameter.name} is for body {body}, but the robot has {n_joints} moving bodies"
    if parameter.group == TARGET and n_targets is not None and not 1 <= parameter.index <= n_targets:
        spheres = "is 1 target sphere" if n_targets == 1 else f"are {n_targets} target spheres"
        return f"{parameter.name} is for target sphere {parameter.index}, but there {spheres}"
    return None


def target_parameters(n_targets: int) -> ParameterSet:
    """Offsets of ``n_targets`` spheres in the flange frame: target<s>_x, _y, _z."""
    return ParameterSet(tuple(parameter_from_name(f"target{s}_{a}") for s in range(1, n_targets + 1) for a in "xyz"))


def probe_parameters() -> ParameterSet:
    """The 6-DoF probe's rotation in the flange frame: probe_rx, probe_ry, probe_rz [rad] (right perturbation)."""
    return ParameterSet(tuple(parameter_from_name(f"probe_{k}") for k in ("rx", "ry", "rz")))


_BASE_KINDS = ("tx", "ty", "tz", "rx", "ry", "rz")


def base_parameters() -> ParameterSet:
    """The tracker-to-base transform as a left perturbation: base_tx..base_tz [m], base_rx..base_rz [rad]."""
    return ParameterSet(tuple(Parameter(f"base_{k}", BASE, k, 0, "m" if k[0] == "t" else "rad") for k in _BASE_KINDS))


def compliance_parameters(joints: Iterable[int] = (2, 3)) -> ParameterSet:
    """Joint compliances c<i> [rad/(N m)]: dq_i = c_i tau_i (gravity and payload)."""
    return ParameterSet(tuple(parameter_from_name(f"c{i}") for i in joints))


def _gravity_unit(label: str) -> str:
    """SI unit of a gravity coefficient on regressor column ``label`` (see the module docstring)."""
    if label == "pm":
        return "rad/(N m)"
    if label.startswith("p"):
        return "rad/N"
    return "rad kg/(N m)" if label[1].isdigit() else "rad kg/N"


def gravity_parameters(robot, joints: Iterable[int] = (2, 3), *, payload: str = "none", seed: int = 0) -> ParameterSet:
    """The identifiable gravity coefficients ``g<j>_<label>`` of ``joints`` (1-based), from ``robot``'s kinematics.

    The base of each joint's regressor row (:func:`mdhcal.model.gravity.gravity_base`); no mass is needed.

    Args:
        robot: The nominal :class:`~mdhcal.model.robot.Robot`.
        joints: The joints whose gravity deflection to model.
        payload: ``none`` (no payload columns: no row carries a payload, or they all carry the same),
            ``known`` (``g<j>_pm`` only: the centre of mass is given) or ``identified``
            (``g<j>_pm`` and ``g<j>_pmx``..``pmz``: the centre of mass is identified too).
        seed: Seed of the configurations the base is found on.
    """
    from ..model.gravity import gravity_base

    if payload not in ("none", "known", "identified"):
        raise ValueError(f"payload must be 'none', 'known' or 'identified', got {payload!r}")
    names = []
    for joint in joints:
        for column in gravity_base(robot, joint, payload=payload != "none", seed=seed):
            if payload == "known" and column.label in ("pmx", "pmy", "pmz"):
                continue
            names.append(f"g{joint}_{column.label}")
    return ParameterSet(tuple(parameter_from_name(n) for n in names))


def scale_parameters(joints: Iterable[int]) -> ParameterSet:
    """Joint transmission errors s<j> [1]: dq_j = s_j q_j."""
    return ParameterSet(tuple(parameter_from_name(f"s{j}") for j in joints))


def group_parameters(group: str, table: MdhTable, n_targets: int = 1) -> ParameterSet:
    """All parameters of a named group (``kinematic``, ``base``, ``target``, ``compliance``, ``scale``)."""
    if group == KINEMATIC:
        return ParameterSet.kinematic(table)
    if group == BASE:
        return base_parameters()
    if group == TARGET:
        return target_parameters(n_targets)
    if group == COMPLIANCE:
        return compliance_parameters()
    if group == SCALE:
        return scale_parameters(range(1, table.n_joints + 1))
    raise InputError(
        f"unknown parameter group {group!r} (known: kinematic, base, target, compliance, scale)", field="params"
    )
