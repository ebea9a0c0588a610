"""``mdhcal identify``: flags -> :class:`mdhcal.CalibrationOptions` -> :func:`mdhcal.calibrate` -> the set, printed."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..units import MM, MM_PER_M
from ..workflow import CalibrationOptions, calibrate, calibrate_steps, prepare_set
from ._common import (
    Progress,
    load_model_of,
    note,
    reading_table,
)
from ._json import choice_dict, result_json, urdf_only_json
from ._outputs import load_data, print_json, shown
from ._trust import accepted_note, refusals


def run(args: argparse.Namespace) -> int:
    text = sys.stderr if args.json else sys.stdout
    options = _options(args)  # checked before the work
    model = load_model_of(args)
    data, _ = load_data(args.data, reading_table(model.table, args))
    progress = Progress(calibrate_steps(data, options, report=not args.no_report), not args.quiet)
    notes = prepare_set(Path(args.out), [data.source, model.source])  # refused before the work
    if args.frame is not None and args.frame != data.frame:
        notes.append(
            f"--frame {args.frame}: the points are taken as {args.frame}-frame (the data file says {data.frame})"
        )
    with refusals(data if args.frame is None else replace(data, frame=args.frame)):
        outcome = calibrate(model, data, options=options, progress=progress)
    notes += outcome.notes
    if outcome.untrusted:
        notes.append(accepted_note(outcome.untrusted))
    files, written = outcome.write(Path(args.out), report=not args.no_report, progress=progress)
    for line in (*notes, *written):
        note(line)
    print(outcome.summary(shown(args.data)), file=text)
    if outcome.urdf_warning:
        print(f"mdhcal: warning: {outcome.urdf_warning}", file=sys.stderr)
    print("wrote: " + ", ".join(str(p) for p in files.values()), file=text)
    if args.json:
        print_json(_payload(args, outcome, files))
    return 0


def _options(args: argparse.Namespace) -> CalibrationOptions:
    """The library's options of the flags (mm -> m)."""
    return CalibrationOptions(
        method=args.method,
        loss=args.loss,
        params=args.params,
        target_offsets=np.array(args.target_offset_mm, dtype=float) * MM if args.target_offset_mm else None,
        target_offsets_source="from --target-offset-mm",
        identify_targets=True if args.identify_targets else None,
        frame=args.frame,
        compliance=tuple(args.compliance or ()),
        payload_com=None if args.payload_com_mm is None else np.asarray(args.payload_com_mm, dtype=float) * MM,
        gravity=tuple(args.gravity or ()),
        select=args.select,
        folds=args.folds,
        seed=args.seed,
        accept_untrusted=args.accept_untrusted,
    )


def _payload(args: argparse.Namespace, outcome, files: dict) -> dict:
    payload = result_json(outcome.result)
    validation = None
    if outcome.validation is not None:
        predicted = None if outcome.predicted_rmse is None else outcome.predicted_rmse * MM_PER_M
        validation = {**outcome.validation.to_dict(), "predicted_rmse_mm": predicted}
    payload["validation"] = validation
    payload["data"] = {
        "file": shown(args.data),
        "n_identification": outcome.n_identification,
        "n_validation": outcome.n_validation,
        "target_offsets_source": outcome.offsets_source,
    }
    payload["outputs"] = {kind: str(path) for kind, path in files.items()}
    if outcome.calibration.urdf_model is not None:
        payload["urdf_only"] = urdf_only_json(outcome.calibration)
    if outcome.choice is not None:
        payload["model_selection"] = choice_dict(outcome.choice, outcome.choice_warning)
    return payload
