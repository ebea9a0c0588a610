"""What :func:`mdhcal.calibrate` returns: the calibration run, and the set of files it saves.

:meth:`CalibrationRun.save` writes the set ``mdhcal identify`` writes:
``calibration.yaml``, ``corrected.mdh.yaml``, ``corrected.urdf`` (the user's
own URDF corrected when the model came from one) and ``report.html``, as one
set that replaces the folder when complete (:mod:`.sets`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._atomic import StagedSet
from .._text import as_path
from ..calibration.calibration import Calibration
from ..calibration.evaluation import Evaluation
from ..identification.cross_validation import ModelChoice
from ..identification.result import IdentificationResult
from ..identification.trust import Finding
from ..measurements import MeasurementSet
from ..model.loading import RobotModel
from ..model.mdh import MdhTable
from ..model.robot import MdhRobot
from ..model.urdf_layout import table_urdf_text
from ..report.summary import (
    cross_validation_line,
    identifiability_text,
    measurement_model_text,
    metric_tables_text,
    model_choice_text,
    outlier_line,
    outliers_comment_line,
    parameters_text,
    validation_rmse_line,
)
from ..report.urdf_section import urdf_only_lines, urdf_only_section
from .sets import write_calibration_set

Array = npt.NDArray[np.float64]
Progress = Callable[[str], None]

OUTPUT_NAMES = ("calibration.yaml", "corrected.mdh.yaml", "corrected.urdf", "report.html", "manifest.yaml")


def _silent(_: str) -> None:
    pass


@dataclass(frozen=True, eq=False)
class CalibrationRun:
    """A calibration and how it was made: what :func:`mdhcal.calibrate` returns.

    Attributes:
        model: The nominal model.
        data: The measurement set given (identification and validation rows).
        result: The identification on the identification rows.
        calibration: The calibration (SI), as ``calibration.yaml`` holds it.
        validation: Accuracy on the validation rows, or None when there are none.
        predicted_rmse: The comprehensive RMSE the parameter covariance predicts on the
            validation rows [m], or None (no validation rows, or not computable).
        n_identification: Number of identification rows.
        offsets_source: Where the target offsets came from, in words.
        notes: Remarks for the user.
        choice: How cross-validation chose the model (``select="cv"``), or None.
        choice_warning: The choice's extrapolation warning, or ''.
        untrusted: The reasons not to trust the result, when it was accepted anyway; ().
        nominal: The nominal robot the identification started from (with the start sphere offset).
        identification: The identification rows.
    """

    model: RobotModel
    data: MeasurementSet
    result: IdentificationResult
    calibration: Calibration
    validation: Evaluation | None
    predicted_rmse: float | None
    n_identification: int
    offsets_source: str
    notes: tuple[str, ...]
    choice: ModelChoice | None
    choice_warning: str
    untrusted: tuple[Finding, ...]
    nominal: MdhRobot
    identification: MeasurementSet

    @property
    def n_validation(self) -> int:
        """Number of validation rows."""
        return len(self.data) - self.n_identification

    @property
    def urdf_warning(self) -> str:
        """The warning on what ``corrected.urdf`` cannot carry for a URDF-only tool, or '' (the second value
        of :func:`mdhcal.report.urdf_only_lines`, which :meth:`summary` leaves out)."""
        return urdf_only_lines(self.calibration)[1]

    def summary(self, data_name: str | None = None) -> str:
        """The text ``mdhcal identify`` prints: the data, the model choice, the identification, Tables 6
        and 7 (on the validation rows, else the fit), the outliers, and what ``corrected.urdf`` carries
        (its warning is the second value of :func:`mdhcal.report.urdf_only_lines`).

        Args:
            data_name: The data file as the user named it; default the data's source.
        """
        result, choice, validation = self.result, self.choice, self.validation
        lines = [
            f"data: {self.data.source if data_name is None else data_name}: {self.n_identification} identification "
            f"rows, {self.n_validation} validation rows, {self.data.n_targets} sphere(s), {result.frame} frame"
        ]
        if choice is not None:
            lines.append(model_choice_text(choice, self.choice_warning, self.n_identification))
        lines += [identifiability_text(result), parameters_text(result)]
        lines.append(measurement_model_text(result, self.offsets_source, self.calibration.payload_com))
        if validation is not None:
            lines.append(
                metric_tables_text(validation.before, validation.after, f"the {self.n_validation} validation poses")
            )
            lines.append(validation_rmse_line(validation.after.total.rmse, self.predicted_rmse))
            if choice is not None:
                lines.append(cross_validation_line(validation.after.total.rmse, choice))
            lines.append("")
        else:
            lines.append("no validation rows: Tables 6 and 7 below are the fit on the identification poses\n")
            where = f"the {len(result.pose_ids)} identification poses"
            lines.append(metric_tables_text(result.before, result.after, where))
        lines += [outlier_line(result), *urdf_only_lines(self.calibration)[0]]
        if self.data.outliers:
            lines.append(outliers_comment_line(result, self.data.outliers))
        return "\n".join(lines)

    def save(self, folder: str | Path, *, report: bool = True) -> dict[str, Path]:
        """Write the set ``mdhcal identify`` writes into ``folder``, as a whole.

        Args:
            folder: The set's folder (created; an earlier mdhcal set there is replaced).
            report: Write ``report.html`` too.

        Returns:
            Kind (``calibration``, ``mdh``, ``urdf``, ``report``) -> path.

        Raises:
            OutputError: when ``folder`` holds a file mdhcal did not write, is a symbolic
                link, or holds an input of the run; nothing is written then.
        """
        return self.write(folder, report=report)[0]

    def write(
        self,
        folder: str | Path,
        *,
        report: bool = True,
        staged: StagedSet | None = None,
        scene: str | None = None,
        progress: Progress = _silent,
    ) -> tuple[dict[str, Path], list[str]]:
        """:meth:`save`, with the notes on what was replaced, into a larger set, with a scene link.

        Args:
            folder: The set's folder.
            report: Write ``report.html`` too.
            staged: Write into this set (which holds more files) instead; its owner commits it.
            scene: File name of the 3-D scene the set holds beside the report (the report links it), or None.
            progress: Called with a line before each step.

        Returns:
            Kind -> path, and notes (leftovers dealt with, an earlier set replaced).
        """
        return write_calibration_set(
            as_path(folder, "folder"),
            self.calibration,
            [self.data.source, self.model.source],
            urdf_text=corrected_urdf_text(self.model, self.calibration),
            nominal_urdf=self.model.urdf,
            report=(lambda path, run_id: self._report(path, run_id, scene)) if report else None,
            progress=progress,
            staged=staged,
        )

    def _report(self, path: Path, run_id: str, scene: str | None) -> Path:
        from .reports import report_source, write_identification_report  # the report's stages: only when written

        source = report_source(self.model.table.name, self.model.source, self.data, self.calibration)
        return write_identification_report(
            path,
            self.result,
            self.nominal,
            self.identification.q,
            self.validation,
            [section for section in (urdf_only_section(self.calibration),) if section],
            run_id=run_id,
            source=source,
            scene=scene,
            model_choice=None if self.choice is None else (self.choice, self.choice_warning),
        )


def corrected_urdf_text(model: RobotModel | None, calibration: Calibration) -> Callable[[MdhTable], str] | None:
    """How ``corrected.urdf`` is written: corrected table -> URDF text, or None for ``export_calibration``'s own way.

    The one place where the text of ``corrected.urdf`` is decided. The user's URDF
    is corrected in place when the table came from it; the URDF generated from the
    table (``model`` None or without a URDF) is written by
    :func:`mdhcal.model.urdf_layout.table_urdf_text`, the text ``export_calibration``
    would write, without importing yourdfpy.
    """
    if model is not None and model.extraction is not None:
        return model.corrected_urdf_text
    if model is not None and model.urdf is not None:
        return None
    offset, nominal = calibration.target_offsets[0], calibration.nominal_table
    return lambda corrected: table_urdf_text(corrected, offset, nominal=nominal)
