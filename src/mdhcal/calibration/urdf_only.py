"""A calibration's URDF as a URDF-only tool sees it: the file alone in Pinocchio, no deflection, no scale.

``mdhcal validate --urdf-only`` scores ``corrected.urdf`` (or any URDF of the
calibration) this way: the file is loaded in Pinocchio by itself, the flange
frame's placement at the commanded joints carries the calibration's sphere
offsets, and tracker-frame points go through the calibration's registration.
No prediction code of mdhcal's model is used, so the figure is the one
another tool gets.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import numpy.typing as npt

from ..exceptions import InputError, clipped
from ..identification.metrics import compute_metrics
from ..measurements import MeasurementSet
from ..model.robot import Robot
from ..model.urdf_layout import FLANGE_FRAME
from .calibration import Calibration
from .evaluation import Evaluation, evaluate

Array = npt.NDArray[np.float64]


def urdf_only_residuals(
    calibration: Calibration, data: MeasurementSet, urdf_xml: str, frame: str = FLANGE_FRAME, source: str = "<urdf>"
) -> Array:
    """measured - predicted by the URDF alone, in the base frame [m], shape (M, S, 3).

    Args:
        calibration: Gives the sphere offsets and the tracker registration.
        data: Measured poses (commanded joints [rad, m] in the URDF's joint order).
        urdf_xml: The URDF's text.
        frame: The URDF frame that carries the spheres (the flange).
        source: The URDF's name in errors.

    Raises:
        InputError: for a URDF whose joints are not the data's, or without ``frame``.
    """
    robot = Robot.from_urdf_string(urdf_xml, source=source)
    if frame not in {f.name for f in robot.model.frames}:
        raise InputError(f"has no frame '{clipped(frame)}'", path=source, field="frame")
    flange = robot.frame_placements(_urdf_joints(robot, calibration.nominal_table.joint_names, data.q, source), frame)
    offsets = calibration.target_offsets
    predicted = flange[:, None, :3, 3] + np.einsum("mij,sj->msi", flange[:, :3, :3], offsets)
    measured = np.asarray(data.points, dtype=float)
    if data.frame == "tracker":
        transform = calibration.transform_tracker_to_base
        measured = measured @ transform[:3, :3].T + transform[:3, 3]
    return measured - predicted


def _urdf_joints(robot: Robot, names: tuple[str, ...], q: Array, source: str) -> Array:
    """The data's joints [rad, m] (M, n) as the URDF's coordinates (M, nq): the chain's by name, the others neutral."""
    if robot.nq == len(names) and robot.joint_names[: len(names)] == tuple(names):
        return np.asarray(q, dtype=float)
    missing = [name for name in names if name not in robot.joint_names]
    if missing:
        raise InputError(f"has no joint '{clipped(missing[0])}' of the calibration's chain", path=source)
    return robot.configurations(q, names)


def evaluate_urdf_only(
    data: MeasurementSet, calibration: Calibration, urdf_xml: str, frame: str = FLANGE_FRAME, source: str = "<urdf>"
) -> Evaluation:
    """:func:`.evaluation.evaluate` with "after" the URDF alone (:func:`urdf_only_residuals`); before: nominal."""
    evaluation = evaluate(data, calibration)
    residuals = urdf_only_residuals(calibration, data, urdf_xml, frame, source)
    seen = data.visible & np.all(np.isfinite(residuals), axis=2)
    after = residuals[seen]
    if len(after) != len(evaluation.measured):
        raise InputError("the URDF predicts other points than the calibration sees", path=source)
    return replace(evaluation, predicted_after=evaluation.measured - after, after=compute_metrics(after))


__all__ = ["evaluate_urdf_only", "urdf_only_residuals"]
