"""The parameters a list of names and groups selects: ``kinematic,-dbeta2``, ``link3``, ``dd3,c2``.

Groups are the package's (``kinematic``, ``base``, ``target``, ``compliance``,
``scale``, ``thermal``, ``harmonic``), the MD-H kinds (``theta``, ``d``, ``a``, ``alpha``, ``beta``) and
``link<k>``; ``-name`` drops a name or a group.
"""

from __future__ import annotations

from .._text import brief
from ..exceptions import InputError, OptionsError
from ..model.mdh import MdhTable
from .harmonic import harmonic_parameters
from .parameters import (
    KINEMATIC,
    THERMAL,
    Parameter,
    ParameterSet,
    group_parameters,
    parameter_from_name,
    parameter_misfit,
)
from .thermal import thermal_parameters

_KINDS = ("theta", "d", "a", "alpha", "beta")


def parameter_groups(table: MdhTable, n_targets: int = 1) -> dict[str, list[str]]:
    """Group name -> parameter names: the package's groups, the MD-H kinds, ``link<k>``."""
    groups = {}
    for group in ("kinematic", "base", "target", "compliance", "scale"):
        try:
            groups[group] = group_parameters(group, table, n_targets).names
        except InputError:  # a group this version of the package does not have
            continue
    groups[THERMAL] = thermal_parameters(table).names
    revolute = [k for k, link in enumerate(table.links, 1) if not link.is_prismatic]
    groups["harmonic"] = harmonic_parameters(revolute).names  # every term (the problem's rank analysis judges them)
    kinematic = ParameterSet.kinematic(table)
    for kind in _KINDS:
        groups[kind] = [p.name for p in kinematic if p.kind == kind]
    for k in range(1, table.n_joints + 1):
        groups[f"link{k}"] = [p.name for p in kinematic if p.index == k]
    return groups


def select_parameters(spec: str, table: MdhTable, default: ParameterSet, n_targets: int = 1) -> ParameterSet:
    """The parameters named by a comma-separated list of names and groups.

    ``-name`` drops a name or a group; a list of drops only starts from
    ``default``. Kinematic parameters keep the order of Eq. (4), the others
    follow in the order given. ``dbeta<k>`` gives link k a beta error even when
    the nominal table has none.

    Raises:
        OptionsError: on an unknown name or an empty selection.
    """
    groups = parameter_groups(table, n_targets)
    tokens = [t.strip() for t in spec.split(",") if t.strip()]
    only_drops = bool(tokens) and all(t.startswith("-") for t in tokens)  # "" is no list of drops: refused
    chosen: dict[str, Parameter] = {p.name: p for p in default} if only_drops else {}
    for token in tokens:
        name = token.lstrip("-")
        names = groups.get(name, [name])
        for parameter in (parameter_from_option(n, table, n_targets) for n in names):
            if token.startswith("-"):
                chosen.pop(parameter.name, None)
            else:
                chosen.setdefault(parameter.name, parameter)
    if not chosen:
        raise OptionsError("params", f"{brief(spec)} selects no parameter")
    beta_links = [p.index for p in chosen.values() if p.group == KINEMATIC and p.kind == "beta"]
    order = ParameterSet.kinematic(table, beta_links).names
    kinematic = [chosen[n] for n in order if n in chosen]
    return ParameterSet(tuple(kinematic + [p for p in chosen.values() if p.group != KINEMATIC]))


def parameter_from_option(name: str, table: MdhTable, n_targets: int) -> Parameter:
    """The parameter ``name`` stands for, checked against the model and the data."""
    try:
        parameter = parameter_from_name(name)
    except InputError:
        parameter = None
    if parameter is not None:
        misfit = parameter_misfit(parameter, table.n_joints, n_targets)
        if misfit:
            raise OptionsError("params", misfit)
        return parameter
    groups = ", ".join(parameter_groups(table, n_targets))
    raise OptionsError("params", f"unknown parameter or group {brief(name)} (groups: {groups}; names like dd3)")
