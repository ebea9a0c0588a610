"""``mdhcal identify`` as one library call: flags -> :class:`mdhcal.CalibrationOptions` -> :func:`mdhcal.calibrate`.

The job is :mod:`mdhcal.workflow.calibrating`'s; this module only words the
options and the refusals the way the command line does, and writes the set.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..measurements import MeasurementSet
from ..model.loading import RobotModel
from ..units import MM
from ..workflow import DEFAULT_FOLDS, DEFAULT_SEED, CalibrationOptions, CalibrationRun, calibrate, prepare_set
from ._trust import accepted_note, refusals

Progress = Callable[[str], None]


def _silent(_: str) -> None:
    pass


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
    model: RobotModel,
    data: MeasurementSet,
    out_dir: str | Path,
    *,
    report: bool = True,
    progress: Progress = _silent,
    **flags: object,
) -> tuple[CalibrationRun, dict[str, Path], tuple[str, ...]]:
    """Identify on the identification rows, validate on the validation rows, write the set into ``out_dir``.

    Args:
        flags: Keywords of :func:`identify_options`.

    Returns:
        The run, kind -> written path, and the notes for the user.

    Raises:
        MdhcalError: as :func:`mdhcal.calibrate` and :meth:`mdhcal.CalibrationRun.save`, in command-line words.
    """
    out = Path(out_dir)
    notes = prepare_set(out, [data.source, model.source])
    options = identify_options(**flags)
    if options.frame is not None and options.frame != data.frame:
        notes.append(
            f"--frame {options.frame}: the points are taken as {options.frame}-frame (the data file says {data.frame})"
        )
    framed = data if options.frame is None else replace(data, frame=options.frame)
    with refusals(framed):
        run = calibrate(model, framed, options=options, progress=progress)
    notes += run.notes
    if run.untrusted:
        notes.append(accepted_note(run.untrusted))
    files, written = run.write(out, report=report, progress=progress)
    return run, files, (*notes, *written)
