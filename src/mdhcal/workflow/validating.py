"""The validation job: accuracy before and after a calibration on measured poses (Tables 6 and 7).

"Before" is the nominal model at its best on these poses (its own registration
and sphere offsets fitted to them), "after" the calibration as identified
(:func:`mdhcal.calibration.evaluation.evaluate`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._text import read_text
from ..calibration.evaluation import Evaluation, evaluate
from ..calibration.urdf_only import evaluate_urdf_only
from ..exceptions import InputError, OptionsError
from ..identification.metrics import Metrics
from ..measurements import MeasurementSet
from ..model.urdf_layout import FLANGE_FRAME
from ._inputs import as_calibration, as_measurements

ROWS = ("auto", "all", "validation", "identification")


@dataclass(frozen=True, eq=False)
class Validation:
    """A calibration checked on measured poses.

    Attributes:
        evaluation: Per-point predictions and the metrics.
        rows: Which rows were evaluated: ``all``, ``validation`` or ``identification``.
        n_poses: Number of poses evaluated.
        includes_identification: Whether the rows include identification poses (the fit, not a check).
        warnings: Why the calibration is not trustworthy, when it was written anyway; ().
    """

    evaluation: Evaluation
    rows: str
    n_poses: int
    includes_identification: bool
    warnings: tuple[str, ...] = ()

    @property
    def before(self) -> Metrics:
        """The nominal model's accuracy (SI)."""
        return self.evaluation.before

    @property
    def after(self) -> Metrics:
        """The calibration's accuracy (SI)."""
        return self.evaluation.after

    @property
    def trusted(self) -> bool:
        """Whether the calibration checked is trustworthy (not written with ``accept_untrusted``)."""
        return not self.warnings

    def to_dict(self) -> dict:
        """``{before, after, improvement_percent, ..., trusted, warnings}`` in mm (the ``validate --json`` keys).

        ``trusted`` false and ``warnings`` non-empty: the calibration was written although not trustworthy.
        """
        return {**self.evaluation.to_dict(), "trusted": self.trusted, "warnings": list(self.warnings)}


def select_rows(data: MeasurementSet, which: str = "auto") -> tuple[MeasurementSet, str]:
    """Rows to evaluate: ``auto`` (validation rows if any, else all), ``all``, ``validation``, ``identification``.

    Raises:
        InputError: when the selection is empty.
        OptionsError: on another ``which``.
    """
    if which not in ROWS:
        raise OptionsError("rows", f"{which!r} is none of {', '.join(ROWS)}")
    validation = np.array([s == "validation" for s in data.sets], dtype=bool)
    if which == "auto":
        which = "validation" if validation.any() else "all"
    mask = {"all": np.ones(len(data), bool), "validation": validation, "identification": ~validation}[which]
    if not mask.any():
        raise InputError(f"no {which} rows (see the 'set' column)", path=data.source, field="set")
    return data.subset(mask), which


def validate(
    calibration: object,
    data: MeasurementSet,
    *,
    rows: str = "auto",
    urdf: str | Path | None = None,
    flange_frame: str = FLANGE_FRAME,
) -> Validation:
    """The accuracy of a calibration on measured poses, before and after.

    Args:
        calibration: A :class:`~mdhcal.calibration.Calibration` or the run :func:`mdhcal.calibrate` returned.
        data: The measurements (:func:`mdhcal.load_measurements`).
        rows: ``auto`` (the validation rows if there are any, else all), ``all``,
            ``validation`` or ``identification``.
        urdf: Score this URDF alone as "after", as a tool that reads only the URDF sees it
            (Pinocchio, with the calibration's registration and sphere offsets): e.g. the
            set's ``corrected.urdf``. None: the calibration's full model.
        flange_frame: With ``urdf``: the URDF frame that carries the spheres.

    Raises:
        InputError: when no row is selected, or the data do not fit the calibration.
    """
    calibration, data = as_calibration(calibration), as_measurements(data)
    selected, which = select_rows(data, rows)
    evaluation = (
        evaluate(selected, calibration) if urdf is None else _urdf_only(selected, calibration, urdf, flange_frame)
    )
    return Validation(
        evaluation=evaluation,
        rows=which,
        n_poses=len(selected),
        includes_identification=which == "all" and any(s == "identification" for s in data.sets),
        warnings=calibration.untrusted,
    )


def _urdf_only(data: MeasurementSet, calibration, urdf: str | Path, flange_frame: str) -> Evaluation:
    """The evaluation with "after" the URDF file alone (:func:`mdhcal.calibration.urdf_only.evaluate_urdf_only`)."""
    if not isinstance(urdf, (str, Path)):
        raise InputError(f"expected the URDF file's path, got {type(urdf).__name__}", field="urdf")
    path = Path(urdf)
    if not path.is_file():
        raise InputError("URDF file not found", path=path)
    return evaluate_urdf_only(data, calibration, read_text(path), flange_frame, str(path))
