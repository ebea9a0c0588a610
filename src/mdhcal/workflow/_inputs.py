"""What the jobs accept: a calibration loaded from its file or the run that just made it; a robot or its table;
measurements and targets already loaded (a path is refused with the loader to call); joint numbers."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import fields, replace
from numbers import Integral, Real
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

from .._text import brief
from ..calibration import Calibration
from ..exceptions import InputError, OptionsError
from ..identification import reach
from ..measurements import MeasurementSet, Targets
from ..model.loading import RobotModel
from ..model.mdh import MdhTable
from ..units import MM_PER_M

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


def as_robot(robot: object) -> RobotModel:
    """``robot`` when it is a :class:`~mdhcal.model.loading.RobotModel`.

    Raises:
        InputError: for anything else (a table, a path: load it with :func:`mdhcal.load_robot`).
    """
    if isinstance(robot, RobotModel):
        return robot
    raise InputError(f"expected a RobotModel (mdhcal.load_robot), got {_kind(robot)}")


def as_measurements(data: object) -> MeasurementSet:
    """``data`` when it is a :class:`~mdhcal.measurements.MeasurementSet`.

    Raises:
        InputError: for anything else (a path: load it with :func:`mdhcal.load_measurements`).
    """
    if isinstance(data, MeasurementSet):
        return data
    raise InputError(f"expected a MeasurementSet (mdhcal.load_measurements), got {_kind(data)}")


def check_every_pose_seen(data: MeasurementSet) -> MeasurementSet:
    """``data``, after refusing a pose where no sphere was seen (every x, y, z NaN): it carries nothing to fit.

    The file reader refuses such a row; a set built in Python can hold one, and the fit then
    refused it as residuals far above sigma, with RuntimeWarnings.

    Raises:
        InputError: naming the pose (and its file and line, when the set has them).
    """
    seen = np.isfinite(data.points).all(axis=2).any(axis=1)
    if seen.all():
        return data
    k = int(np.flatnonzero(~seen)[0])
    line = data.lines[k] if data.lines else None
    reason = f"pose '{data.pose_ids[k]}' has no sphere seen (every x, y, z NaN): drop the pose"
    raise InputError(reason, path=data.source, line=line, field="points")


# How far past a joint limit a value may lie before it cannot be this arm's: a turn (revolute) or a
# metre (prismatic), beyond any limit margin a reading allows; degrees taken as radians go past it
# (30 deg read as 30 rad is 4.8 turns), and so do millimetres taken as metres.
GROSS_JOINT_MARGIN = {"revolute": 2.0 * np.pi, "prismatic": 1.0}


def check_poses(data: MeasurementSet, table: MdhTable) -> MeasurementSet:
    """``data``, after refusing a pose no sphere saw (:func:`check_every_pose_seen`) and a joint value more
    than a turn (a metre) past its joint's limits.

    The file reader refuses any value past a limit (unless told a margin); a set built in Python
    is not read, and the fit blamed such a pose as a far-off row.

    Raises:
        InputError: naming the pose, the joint and the value (and the file and line, when the set has them).
    """
    if data.n_joints != table.n_joints:  # q of (M, 0) was an IndexError below
        raise InputError(
            f"the data have {data.n_joints} joints, the robot {table.n_joints}", path=data.source, field="q"
        )
    q = np.asarray(check_every_pose_seen(data).q, dtype=float)
    for j, link in enumerate(table.links):
        margin = GROSS_JOINT_MARGIN["prismatic" if link.is_prismatic else "revolute"]
        far = np.flatnonzero((q[:, j] < link.q_min - margin) | (q[:, j] > link.q_max + margin))
        if len(far) == 0:
            continue
        k, unit = int(far[0]), "m" if link.is_prismatic else "rad"
        line = data.lines[k] if data.lines else None
        reason = (
            f"pose '{data.pose_ids[k]}': {link.joint_name or f'joint {j + 1}'} = {q[k, j]:g} {unit} is more than "
            f"{'a metre' if link.is_prismatic else 'a turn'} past its limits [{link.q_min:g}, {link.q_max:g}] {unit}"
            f"{'' if link.is_prismatic else ' (degrees given as radians?)'}; joint values are in rad and m"
        )
        raise InputError(reason, path=data.source, line=line, field="q")
    return data


def as_targets(targets: object) -> Targets | MeasurementSet:
    """``targets`` when it is :class:`~mdhcal.measurements.targets.Targets` (or measurements: their joints).

    Raises:
        InputError: for anything else (a path: load it with :func:`mdhcal.load_targets`).
    """
    if isinstance(targets, (Targets, MeasurementSet)):
        return targets
    raise InputError(f"expected Targets (mdhcal.load_targets), got {_kind(targets)}")


def joint_numbers(name: str, joints: object) -> tuple[int, ...]:
    """1-based joint numbers of option ``name``: one integer or a sequence of them, e.g. ``(2, 3)``.

    Raises:
        OptionsError: on a string (``"2,3"``), a float, a bool or anything not a sequence of integers.
    """
    items = (joints,) if isinstance(joints, Integral) and not isinstance(joints, bool) else joints
    if isinstance(items, (str, bytes)) or not isinstance(items, Iterable):
        raise OptionsError(name, f"expected 1-based joint numbers such as (2, 3), got {brief(joints)}")
    out = tuple(items)
    if not all(isinstance(j, Integral) and not isinstance(j, bool) for j in out):
        raise OptionsError(name, f"expected 1-based joint numbers such as (2, 3), got {brief(joints)}")
    return tuple(int(j) for j in out)


def pose_count(n_poses: object) -> int:
    """``n_poses`` when it is a whole number >= 1.

    Raises:
        OptionsError: on anything else (field ``n_poses``).
    """
    if isinstance(n_poses, bool) or not isinstance(n_poses, Integral) or n_poses < 1:
        raise OptionsError("n_poses", f"expected a whole number of poses >= 1, got {brief(n_poses)}")
    return int(n_poses)


def check_payload_com(payload_com: object, table: MdhTable) -> None:
    """Refuse a payload centre of mass [m] (flange frame) farther from the flange than the arm's reach.

    A payload hangs on the flange: its centre of mass a few metres away means mm read as m, or a typo.

    Raises:
        OptionsError: naming ``payload_com``, the value and the bound (in mm).
    """
    if payload_com is None:
        return
    com = real_array("payload_com", payload_com, "a centre of mass [m] of shape (3,)", 3).reshape(-1)
    size = reach(table, np.zeros((1, 3)))
    distance = float(np.linalg.norm(com)) if com.shape == (3,) and np.all(np.isfinite(com)) else np.inf
    if not distance <= size:
        given = ", ".join(f"{v * MM_PER_M:g}" for v in com)
        raise OptionsError(
            "payload_com",
            f"({given}) mm is not a plausible payload centre of mass: within {size * MM_PER_M:.0f} mm of the "
            "flange (the arm's reach)",
        )


def real_array(option: str, value: object, what: str, width: int) -> npt.NDArray[np.float64]:
    """``value`` as rows of ``width`` floats, shape (K, width).

    Raises:
        OptionsError: naming ``option`` and ``what`` it takes, for text, a ragged list or a count not a
            multiple of ``width`` (numpy's 'could not convert string to float' or 'cannot reshape').
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        array = None
    if array is None or array.size == 0 or array.size % width or array.ndim > 2:
        raise OptionsError(option, f"expected {what}, got {brief(value)}")
    return array.reshape(-1, width)


def _kind(value: object) -> str:
    """How an error names a value of the wrong type: a path by its text, else its type."""
    if isinstance(value, (str, Path)):
        return f"the path {str(value)!r} (load the file first)"
    return type(value).__name__


def with_overrides(kind: type[Options], options: Options | None, overrides: dict[str, object]) -> Options:
    """``options`` (default ``kind()``) with the keyword ``overrides`` replaced.

    Raises:
        InputError: on a name ``kind`` does not have.
        OptionsError: on a value not of its field's declared kind (:func:`check_kinds`).
    """
    base = kind() if options is None else options
    if not isinstance(base, kind):
        raise InputError(f"expected {kind.__name__} options, got {type(base).__name__}")
    known = {f.name for f in fields(kind)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise InputError(f"{kind.__name__} has no option {', '.join(unknown)} (options: {', '.join(sorted(known))})")
    return check_kinds(replace(base, **overrides))


# The declared field types whose values are checked (``from __future__ import annotations``: the text).
_KINDS = {"bool": "True or False", "int": "a whole number", "float": "a number (not NaN)"}


def check_kinds(options: Options) -> Options:
    """``options`` after checking each field declared ``bool``, ``int`` or ``float`` (or ``... | None``).

    A truthy string (``accept_untrusted="no"``) accepted an untrusted result, a NaN bound
    (``max_correction=nan``) let every correction pass, ``folds=2.5`` was taken as 2.

    Raises:
        OptionsError: naming the field, what it takes and the value given.
    """
    for item in fields(options):
        kind, *rest = str(item.type).split(" | ")
        value = getattr(options, item.name)
        if kind not in _KINDS or rest not in ([], ["None"]) or (value is None and rest):
            continue
        if kind == "bool":
            fits = isinstance(value, (bool, np.bool_))
        elif kind == "int":
            fits = isinstance(value, Integral) and not isinstance(value, (bool, np.bool_))
        else:
            fits = isinstance(value, Real) and not isinstance(value, (bool, np.bool_)) and not np.isnan(value)
        if not fits:
            raise OptionsError(item.name, f"expected {_KINDS[kind]}, got {brief(value)}")
    return options
