"""``mdhcal identify`` as one library call: flags -> :class:`mdhcal.CalibrationOptions` -> :func:`mdhcal.calibrate`.

The job is :mod:`mdhcal.workflow.calibrating`'s; this module only words the
options and the refusals the way the command line does, and writes the set.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .._atomic import StagedSet
from ..calibration.calibration import Calibration
from ..calibration.evaluation import Evaluation
from ..identification import IdentificationResult
from ..identification.cross_validation import ModelChoice
from ..measurements import MeasurementSet
from ..units import MM
from ..workflow import (
    DEFAULT_FOLDS,
    DEFAULT_SEED,
    OUTPUT_NAMES,
    CalibrationOptions,
    calibrate,
    corrected_urdf_text,
    prepare_set,
    report_source,
    write_identification_report,
)
from ._model import Model
from ._trust import accepted_note, refusals

Progress = Callable[[str], None]

# OUTPUT_NAMES, corrected_urdf_text, report_source and write_identification_report stay importable here:
# the demo and update (cli/_simulation, cli/_updating) write their sets with them
__all__ = [
    "OUTPUT_NAMES",
    "IdentifyOutcome",
    "corrected_urdf_text",
    "identify_options",
    "report_source",
    "run_identification",
    "write_identification_report",
]


def _silent(_: str) -> None:
    pass


@dataclass(frozen=True, eq=False)
class IdentifyOutcome:
    """What :func:`run_identification` did.

    Attributes:
        result: The identification.
        calibration: As written to ``calibration.yaml``.
        validation: Accuracy on the validation rows, or None when there are none.
        predicted_rmse: The comprehensive RMSE the parameter covariance predicts on
            the validation rows [m], or None (no validation rows, or not computable).
        n_identification: Number of identification rows.
        offsets_source: Where the target offsets came from.
        files: Kind -> written path.
        notes: Remarks for the user.
        choice: How ``--select cv`` chose the model, or None when the parameters were given.
        choice_warning: The choice's extrapolation warning, or ''.
    """

    result: IdentificationResult
    calibration: Calibration
    validation: Evaluation | None
    predicted_rmse: float | None
    n_identification: int
    offsets_source: str
    files: dict[str, Path]
    notes: tuple[str, ...] = ()
    choice: ModelChoice | None = None
    choice_warning: str = ""


def identify_options(
    *,
    method: str = "damped",
    loss: str = "linear",
    params: str | None = None,
    target_offsets_mm: Sequence[Sequence[float]] | None = None,
    identify_targets: bool | None = None,
    frame: str | None = None,
    compliance: Sequence[int] = (),
    payload_com_mm: Sequence[float] | None = None,
    gravity: Sequence[int] = (),
    select: str | None = None,
    seed: int = DEFAULT_SEED,
    n_folds: int = DEFAULT_FOLDS,
    accept_untrusted: bool = False,
) -> CalibrationOptions:
    """The library's options of ``identify``'s flags (mm -> m)."""
    return CalibrationOptions(
        method=method,
        loss=loss,
        params=params,
        target_offsets=np.array(target_offsets_mm, dtype=float) * MM if target_offsets_mm else None,
        target_offsets_source="from --target-offset-mm",
        identify_targets=identify_targets,
        frame=frame,
        compliance=tuple(compliance),
        payload_com=None if payload_com_mm is None else np.asarray(payload_com_mm, dtype=float) * MM,
        gravity=tuple(gravity),
        select=select,
        folds=n_folds,
        seed=seed,
        accept_untrusted=accept_untrusted,
    )


def run_identification(
    model: Model,
    data: MeasurementSet,
    out_dir: str | Path,
    *,
    report: bool = True,
    progress: Progress = _silent,
    staged: StagedSet | None = None,
    scene: str | None = None,
    data_text: str | None = None,
    **flags: object,
) -> IdentifyOutcome:
    """Identify on the identification rows, validate on the validation rows, write the set into ``out_dir``.

    Args:
        flags: Keywords of :func:`identify_options`.
        staged: Write into this set (which holds more files) instead; its owner commits it.
        scene: File name of the 3-D scene the set holds beside the report (the report links it), or None.
        data_text: The data file's text when it is not on disk at ``data.source`` and the set was
            not read from it (its hash is recorded).

    Raises:
        MdhcalError: as :func:`mdhcal.calibrate` and :meth:`mdhcal.CalibrationRun.save`, in command-line words.
    """
    out = Path(out_dir)
    notes = [] if staged is not None else prepare_set(out, [data.source, model.source])
    options = identify_options(**flags)
    if options.frame is not None and options.frame != data.frame:
        notes.append(
            f"--frame {options.frame}: the points are taken as {options.frame}-frame (the data file says {data.frame})"
        )
    if data_text is not None and data.text_sha256 is None:
        data = replace(data, text_sha256=hashlib.sha256(data_text.encode("utf-8")).hexdigest())
    framed = data if options.frame is None else replace(data, frame=options.frame)
    with refusals(framed):
        run = calibrate(model, framed, options=options, progress=progress)
    notes += run.notes
    if run.untrusted:
        notes.append(accepted_note(run.untrusted))
    files, written = run.write(out, report=report, staged=staged, scene=scene, progress=progress)
    return IdentifyOutcome(
        run.result,
        run.calibration,
        run.validation,
        run.predicted_rmse,
        run.n_identification,
        run.offsets_source,
        files,
        (*notes, *written),
        run.choice,
        run.choice_warning,
    )
