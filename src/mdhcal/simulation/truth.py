"""The true robot of a simulation: the nominal table plus known kinematic errors.

By default the errors are the paper's Table 5 (mm and deg); they may be random, given by name,
or read from an errors file (:func:`load_errors`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._text import brief
from .._yaml import is_finite_number, line_of, read_yaml
from ..calibration.files import CALIBRATION_FORMAT
from ..exceptions import InputError
from ..identification import reach
from ..identification.parameters import KINEMATIC, ParameterSet, apply_errors
from ..model.mdh import MdhTable
from ..units import DEG, MM

Array = npt.NDArray[np.float64]

# The paper's Table 5 (mm and deg), the default true error of the simulator.
PAPER_TABLE5_MM_DEG: dict[str, float] = {
    "dtheta1": 0.000,
    "dtheta2": 0.000,
    "dtheta3": -0.102,
    "dtheta4": -0.021,
    "dtheta5": -0.018,
    "dtheta6": 0.023,
    "dd1": 0.626,
    "dd2": 0.208,
    "dd3": 0.162,
    "dd4": 0.246,
    "dd5": 0.028,
    "dd6": 0.203,
    "da1": 2.235,
    "da2": -1.838,
    "da3": -1.396,
    "da4": 0.208,
    "da5": 0.032,
    "da6": -0.027,
    "dalpha1": 0.000,
    "dalpha2": 0.012,
    "dalpha3": 0.021,
    "dalpha4": -0.086,
    "dalpha5": -0.075,
    "dalpha6": 0.032,
    "dbeta2": 0.000,
}


def true_table(
    nominal: MdhTable,
    errors: str | Mapping[str, float] = "table5",
    *,
    rng: np.random.Generator | None = None,
    scale_mm: float = 0.5,
    scale_deg: float = 0.05,
    parameters: ParameterSet | None = None,
) -> tuple[MdhTable, ParameterSet, Array]:
    """The "true" robot's table: nominal plus known kinematic errors.

    Args:
        nominal: The nominal table.
        errors: ``"table5"`` (the paper's Table 5), ``"random"`` (normal errors
            with std ``scale_mm`` on lengths and ``scale_deg`` on angles, drawn
            from ``rng``), or name -> error in mm / deg (others are 0).
        rng: Random generator, needed for ``"random"``.
        scale_mm: Std of random length errors [mm].
        scale_deg: Std of random angle errors [deg].
        parameters: The error layout; default ``ParameterSet.kinematic(nominal)``.
            Kinematic parameters only.

    Returns:
        (true table, parameters, error values [m, rad], read-only, shape (len(parameters),)).

    Raises:
        ValueError: on an unknown ``errors`` keyword, a missing ``rng`` or
            non-kinematic parameters.
        InputError: on an error name that ``parameters`` does not hold.
    """
    parameters = ParameterSet.kinematic(nominal) if parameters is None else parameters
    other = [p.name for p in parameters if p.group != KINEMATIC]
    if other:
        raise ValueError(f"true_table makes kinematic errors only; got {other}")
    if isinstance(errors, str):
        if errors == "table5":
            values = parameters.from_dict(PAPER_TABLE5_MM_DEG, display_units=True)
        elif errors == "random":
            if rng is None:
                raise ValueError("errors='random' needs rng")
            scales = np.array([scale_mm * MM if p.unit == "m" else scale_deg * DEG for p in parameters])
            values = rng.normal(0.0, 1.0, size=len(parameters)) * scales
        else:
            raise ValueError(f"errors must be 'table5', 'random' or a mapping, got {errors!r}")
    else:
        values = parameters.from_dict(errors, display_units=True)
    values = np.array(values, dtype=float)
    if not np.all(np.isfinite(values)):  # a file's are checked on reading; a mapping's NaN simulated no point
        bad = int(np.flatnonzero(~np.isfinite(values))[0])
        raise InputError(f"expected a finite number (mm or deg), got {values[bad]}", field=parameters.names[bad])
    values.setflags(write=False)
    return apply_errors(nominal, parameters, values), parameters, values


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
    parameters = {p.name: p for p in ParameterSet.kinematic(table)}
    size_mm = reach(table, np.zeros((1, 3))) / MM
    out = {}
    for name, value in data.items():
        where = {"path": path, "line": line_of(lines, str(name)), "field": str(name)}
        if name not in parameters:
            raise InputError(f"unknown MD-H error (known: {', '.join(sorted(parameters))})", **where)
        if not is_finite_number(value):
            raise InputError(f"expected a finite number (mm or deg), got {brief(value)}", **where)
        angle = parameters[str(name)].unit == "rad"
        bound, unit = (180.0, "deg") if angle else (size_mm, "mm")
        if abs(float(value)) > bound:  # an error larger than the arm (or a turn) is another robot, not an error
            what = "half a turn" if angle else "the arm's reach"
            raise InputError(
                f"{float(value):g} {unit} is not a plausible error: within +-{bound:.4g} {unit} ({what})", **where
            )
        out[str(name)] = float(value)
    return out


__all__ = ["PAPER_TABLE5_MM_DEG", "load_errors", "true_table"]
