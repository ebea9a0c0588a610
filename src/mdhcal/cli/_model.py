"""The nominal model of a run and the parameters the command line names.

:func:`load_model` reads an MD-H table, or a URDF with its table beside it;
:func:`select_parameters` turns ``--params`` into a parameter set;
:func:`load_errors` reads the true errors the simulator applies.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .._text import brief
from .._yaml import is_finite_number, line_of, read_yaml
from ..calibration.files import CALIBRATION_FORMAT
from ..exceptions import InputError, MdhcalError, ModelError
from ..identification.parameters import (
    KINEMATIC,
    Parameter,
    ParameterSet,
    group_parameters,
    parameter_from_name,
    parameter_misfit,
)
from ..model.mdh import MdhTable
from ..model.mdh_yaml import load_mdh_yaml
from ..model.urdf import POINT_JOINT, apply_table, joint_origins, load_urdf
from ..resources import default_model_path
from ..units import DEG, MM

if TYPE_CHECKING:
    import yourdfpy

_KINDS = ("theta", "d", "a", "alpha", "beta")


class OptionError(MdhcalError):
    """A command-line value that is wrong (the command line exits with 2).

    Attributes:
        option: The option, e.g. ``--params``.
    """

    def __init__(self, option: str, reason: str) -> None:
        self.option = option
        super().__init__(f"argument {option}: {reason}")


# --- model --------------------------------------------------------------------


@dataclass(frozen=True)
class Model:
    """The nominal model of a run.

    Attributes:
        table: The nominal MD-H table.
        source: The file it came from (the MD-H YAML, or the URDF).
        urdf: The user's URDF, the base of the corrected URDF; None to
            generate the URDF from the table.
        notes: Remarks for the user (printed on stderr).
    """

    table: MdhTable
    source: Path
    urdf: yourdfpy.URDF | None = None
    notes: tuple[str, ...] = ()
    extraction: object = None  # mdhcal.model.extract.MdhExtraction when the table came from any URDF

    def corrected_urdf_text(self, corrected: MdhTable) -> str | None:
        """The user's own URDF with the corrected chain, every other element kept (or None)."""
        if self.extraction is None:
            return None
        from ..model.urdf_correction import corrected_urdf_xml

        return corrected_urdf_xml(self.source, self.extraction, corrected)


def widen_limits(table: MdhTable, margin_deg: float = 0.0, margin_mm: float = 0.0) -> MdhTable:
    """The table with joint limits widened by a margin, to read data that sit just past a limit.

    A reading tolerance only: identify, validate and write with the real table.

    Args:
        table: The model's table.
        margin_deg: Added to both limits of each revolute joint [deg].
        margin_mm: Added to both limits of each prismatic joint [mm].
    """
    if margin_deg == 0.0 and margin_mm == 0.0:
        return table
    from dataclasses import replace

    links = tuple(
        replace(link, q_min=link.q_min - m, q_max=link.q_max + m)
        for link in table.links
        for m in [margin_mm * MM if link.joint_type == "prismatic" else margin_deg * DEG]
    )
    return replace(table, links=links)


def load_urdf_model(path: str | Path, base_frame: str, tip_frame: str) -> Model:
    """The MD-H model of the chain ``base_frame`` -> ``tip_frame`` of any URDF.

    Raises:
        InputError: on a missing or unreadable URDF or unknown frames.
    """
    from ..model.extract import extract_mdh

    path = Path(path)
    if not path.is_file():
        raise InputError("URDF file not found", path=path)
    try:
        extraction = extract_mdh(path, base_frame, tip_frame)
    except ModelError as err:
        raise InputError(str(err), path=path, field="--base-frame/--tip-frame") from err
    note = (
        f"{path.name}: chain {base_frame} -> {tip_frame}, joints {', '.join(extraction.table.joint_names)}; "
        "other joints stay at 0"
    )
    return Model(extraction.table, path, None, (note,), extraction)


def load_model(path: str | Path | None) -> Model:
    """The nominal model from an MD-H YAML, or a URDF with ``<name>.mdh.yaml`` beside it.

    Args:
        path: ``robot.mdh.yaml`` (any ``.yaml``/``.yml``), ``robot.urdf``
            (its table is ``robot.mdh.yaml`` in the same folder), or None for
            the arm shipped with mdhcal.

    Raises:
        InputError: on a missing or bad file, or a URDF without its table or
            without the table's joints.
    """
    if path is None:
        return Model(load_mdh_yaml(default_model_path()), default_model_path())
    path = Path(path)
    if not path.is_file():
        raise InputError("model file not found", path=path)
    suffix = path.suffix.lower()
    if suffix in (".yaml", ".yml"):
        return Model(load_mdh_yaml(path), path)
    if suffix != ".urdf":
        raise InputError("unknown model file type: give an MD-H table (.mdh.yaml) or a URDF (.urdf)", path=path)
    yaml_path = path.with_name(path.name[: -len(".urdf")] + ".mdh.yaml")
    if not yaml_path.is_file():
        reason = f"a URDF model needs its MD-H table beside it, but {yaml_path} does not exist"
        raise InputError(reason, path=path)
    table = load_mdh_yaml(yaml_path)
    urdf = load_urdf(path)
    try:
        apply_table(urdf, table)
    except ModelError as err:
        raise InputError(f"does not match {yaml_path.name}: {err}", path=path) from err
    notes = []
    origins = {joint.name: joint.origin for joint in urdf.robot.joints}
    if any(not np.allclose(origins[n], o, atol=1e-9) for n, o in joint_origins(table).items()):
        notes.append(f"{path.name}: joint origins differ from {yaml_path.name}; the MD-H table is the nominal model")
    if POINT_JOINT not in origins:
        notes.append(f"{path.name} has no '{POINT_JOINT}': corrected.urdf is generated from the MD-H table")
        urdf = None
    return Model(table, path, urdf, tuple(notes))


# --- parameters ---------------------------------------------------------------


def parameter_groups(table: MdhTable, n_targets: int = 1) -> dict[str, list[str]]:
    """Group name -> parameter names: the package's groups, the MD-H kinds, ``link<k>``."""
    groups = {}
    for group in ("kinematic", "base", "target", "compliance", "scale"):
        try:
            groups[group] = group_parameters(group, table, n_targets).names
        except InputError:  # a group this version of the package does not have
            continue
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
        OptionError: on an unknown name or an empty selection.
    """
    groups = parameter_groups(table, n_targets)
    tokens = [t.strip() for t in spec.split(",") if t.strip()]
    only_drops = all(t.startswith("-") for t in tokens)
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
        raise OptionError("--params", f"{spec!r} selects no parameter")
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
            raise OptionError("--params", misfit)
        return parameter
    groups = ", ".join(parameter_groups(table, n_targets))
    raise OptionError("--params", f"unknown parameter or group {name!r} (groups: {groups}; names like dd3)")


def load_errors(path: str | Path, table: MdhTable) -> dict[str, float]:
    """True kinematic errors for the simulator: name -> value in mm / deg.

    The file is YAML or JSON: a mapping ``name: value`` (``dd2: 0.208``), or an
    mdhcal calibration file (its parameter values; target offsets are ignored).

    Raises:
        InputError: naming the file, line and key of a bad entry.
    """
    path = Path(path)
    data = read_yaml(path)
    if isinstance(data, dict) and data.get("format") == CALIBRATION_FORMAT:
        entries = data.get("parameters") or {}
        data = {
            k: v.get("value") if isinstance(v, dict) else v for k, v in entries.items() if not k.startswith("target")
        }
        lines = entries
    else:
        lines = data
    if not isinstance(data, dict) or not data:
        raise InputError("expected a mapping of MD-H error names to values in mm / deg", path=path, line=1)
    known = set(ParameterSet.kinematic(table).names)
    out = {}
    for name, value in data.items():
        where = {"path": path, "line": line_of(lines, str(name)), "field": str(name)}
        if name not in known:
            raise InputError(f"unknown MD-H error (known: {', '.join(sorted(known))})", **where)
        if not is_finite_number(value):
            raise InputError(f"expected a finite number (mm or deg), got {brief(value)}", **where)
        out[str(name)] = float(value)
    return out
