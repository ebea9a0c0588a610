"""What the jobs accept: a calibration loaded from its file or the run that just made it; a robot or its table."""

from __future__ import annotations

from dataclasses import fields, replace
from typing import Any, TypeVar

from ..calibration import Calibration
from ..exceptions import InputError
from ..model.loading import RobotModel
from ..model.mdh import MdhTable

Options = TypeVar("Options", bound=Any)


def as_calibration(calibration: object) -> Calibration:
    """The :class:`~mdhcal.calibration.Calibration` of a loaded calibration or of a calibration run.

    Args:
        calibration: A :class:`Calibration`, or any object with a ``calibration``
            attribute that is one (the run :func:`mdhcal.calibrate` returns).

    Raises:
        InputError: when it is neither.
    """
    if isinstance(calibration, Calibration):
        return calibration
    inner = getattr(calibration, "calibration", None)
    if isinstance(inner, Calibration):
        return inner
    raise InputError(f"expected a Calibration or a calibration run, got {type(calibration).__name__}")


def as_table(robot: object) -> MdhTable:
    """The nominal MD-H table of a robot: a :class:`~mdhcal.model.loading.RobotModel` or an :class:`MdhTable`.

    Raises:
        InputError: when it is neither.
    """
    if isinstance(robot, MdhTable):
        return robot
    if isinstance(robot, RobotModel):
        return robot.table
    raise InputError(f"expected a RobotModel (mdhcal.load_robot) or an MdhTable, got {type(robot).__name__}")


def with_overrides(kind: type[Options], options: Options | None, overrides: dict[str, object]) -> Options:
    """``options`` (default ``kind()``) with the keyword ``overrides`` replaced.

    Raises:
        InputError: on a name ``kind`` does not have.
    """
    base = kind() if options is None else options
    if not isinstance(base, kind):
        raise InputError(f"expected {kind.__name__} options, got {type(base).__name__}")
    known = {f.name for f in fields(kind)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise InputError(f"{kind.__name__} has no option {', '.join(unknown)} (options: {', '.join(sorted(known))})")
    return replace(base, **overrides)
