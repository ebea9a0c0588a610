"""The calibration report of a run: report.html with its header, Tables 6 to 8 and figures."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from ..calibration.calibration import Calibration
from ..calibration.evaluation import Evaluation
from ..identification.cross_validation import ModelChoice
from ..identification.parameters import KINEMATIC, ParameterSet
from ..identification.result import IdentificationResult
from ..measurements import MeasurementSet
from ..model.robot import MdhRobot
from ..units import MM
from .error_sensitivity import sensitivity_report_html, workspace_sensitivity

Array = npt.NDArray[np.float64]


def report_source(
    robot: str, model_file: str | Path, data: MeasurementSet, calibration: Calibration, kind: str = "Model file"
):
    """The report header's :class:`mdhcal.report.html.ReportSource`: the data's hash is the calibration's record."""
    from ..report.html import ReportSource

    record = calibration.provenance.data
    sha256 = None if record is None else record.sha256
    return ReportSource(robot, str(model_file), str(data.source or "-"), sha256, kind)


def write_identification_report(
    path: Path,
    result: IdentificationResult,
    nominal: MdhRobot,
    q: Array,
    evaluation: Evaluation | None,
    extra_sections: Sequence[tuple[str, str]] = (),
    title: str = "mdhcal calibration report",
    run_id: str | None = None,
    source=None,
    scene: str | None = None,
    model_choice: tuple[ModelChoice, str] | None = None,
) -> Path:
    """report.html: header, headline, flagged poses, Tables 6 and 7, figures, parameters, Table 8.

    ``source`` (a :class:`mdhcal.report.html.ReportSource`) fills the header; ``scene``
    names the 3-D scene beside the report, which it links.

    Table 8 (sensitivity) is computed over the identification poses ``q`` [rad],
    shape (M, n), at the nominal model with the result's sphere offsets.
    """
    from ..report.html import write_report

    kinematic = ParameterSet(tuple(p for p in result.parameters if p.group == KINEMATIC))
    sensitivity = workspace_sensitivity(nominal, q, kinematic, np.asarray(result.target_offsets))
    common = {
        "outliers": [(pose, residual / MM) for pose, residual in result.outliers],  # the report shows mm
        "sensitivity_table": sensitivity_report_html(sensitivity),
        "extra_sections": list(extra_sections) or None,
        "title": title,
        "run_id": run_id,
        "source": source,
        "scene": scene,
        "model_choice": model_choice,
    }
    if evaluation is None:
        return write_report(path, result, **common)
    return write_report(
        path,
        result,
        validation_before=evaluation.before,
        validation_after=evaluation.after,
        validation_residuals_before=evaluation.residuals_before,
        validation_residuals_after=evaluation.residuals_after,
        validation_pose_ids=evaluation.labels,
        **common,
    )
