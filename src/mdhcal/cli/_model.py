"""The nominal model of a run and the parameters the command line names.

:func:`load_model` reads an MD-H table, or a URDF with its table beside it;
:func:`select_parameters` turns ``--params`` into a parameter set;
:func:`load_errors` reads the true errors the simulator applies.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from .._text import brief
from .._yaml import is_finite_number, line_of, read_yaml
from ..calibration.files import CALIBRATION_FORMAT
from ..exceptions import InputError, MdhcalError, OptionsError
from ..identification.parameters import (
    ParameterSet,
)
from ..model.loading import RobotModel, load_urdf_chain
from ..model.mdh import MdhTable

if TYPE_CHECKING:
    pass

_KINDS = ("theta", "d", "a", "alpha", "beta")


class OptionError(MdhcalError):
    """A command-line value that is wrong (the command line exits with 2).

    Attributes:
        option: The option, e.g. ``--params``.
    """

    def __init__(self, option: str, reason: str) -> None:
        self.option = option
        super().__init__(f"argument {option}: {reason}")


# The flag of each library option (an option without one here is ``--`` its name with dashes).
FLAGS = {"payload_com": "--payload-com-mm", "target_offsets": "--target-offset-mm", "folds": "--folds"}


def flag(option: str) -> str:
    """The command-line flag of a library option: ``payload_com`` -> ``--payload-com-mm``."""
    return FLAGS.get(option, "--" + option.replace("_", "-"))


def option_error(err: OptionsError) -> OptionError:
    """A library :class:`~mdhcal.exceptions.OptionsError` in command-line words (its options as flags)."""
    return OptionError(flag(err.option), err.worded(flag))


# --- model --------------------------------------------------------------------

# The model loader is the library's (mdhcal.load_robot); these names remain for the command line's modules.
Model = RobotModel


def load_urdf_model(path: str | Path, base_frame: str, tip_frame: str) -> Model:
    """The chain ``base_frame -> tip_frame`` of any URDF (see :func:`mdhcal.model.loading.load_urdf_chain`)."""
    try:
        return load_urdf_chain(path, base_frame, tip_frame)
    except InputError as err:
        if err.field != "base_frame/tip_frame":
            raise
        raise InputError(err.reason, path=err.path, field="--base-frame/--tip-frame") from err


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
