"""The meshcat scene of a calibration and its evaluation, for ``view`` and the report link."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._runs import mark_markup
from ..calibration.calibration import Calibration
from ..calibration.evaluation import Evaluation
from ..model.robot import MdhRobot

Array = npt.NDArray[np.float64]


def scene_robots(calibration: Calibration) -> tuple[MdhRobot, MdhRobot]:
    """The nominal and the calibrated robot of a calibration, measured point at the first sphere."""
    return MdhRobot.from_table(calibration.nominal_table, calibration.target_offsets[0]), calibration.corrected_robot()


def scene_points(evaluation: Evaluation | None) -> dict[str, Array]:
    """The keyword arguments of :func:`mdhcal.report.scene.build_scene` for the points of ``evaluation``."""
    if evaluation is None:
        return {}
    return {
        "measured": evaluation.measured,
        "predicted_before": evaluation.predicted_before,
        "predicted_after": evaluation.predicted_after,
    }


def write_scene(
    path: Path, calibration: Calibration, q: Array, evaluation: Evaluation | None, run_id: str | None = None
) -> Path:
    """The meshcat scene at ``q`` [rad], shape (n,), with the points of ``evaluation``, as one HTML file.

    ``run_id``: the run the file belongs to, written as ``<!-- mdhcal run: ID -->``.
    """
    from ..report.scene import write_static_html

    nominal, calibrated = scene_robots(calibration)
    path = write_static_html(path, nominal, calibrated, q, **scene_points(evaluation))
    if run_id is not None:
        path.write_text(mark_markup(path.read_text(encoding="utf-8"), run_id), encoding="utf-8")
    return path
