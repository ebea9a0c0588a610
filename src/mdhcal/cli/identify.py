"""``mdhcal identify``: identify the MD-H errors from tracker data."""

from __future__ import annotations

import argparse
import json
import sys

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
from ..units import MM_PER_M
from ..workflow import DEFAULT_FOLDS, DEFAULT_SEED
from ._common import (
    Progress,
    load_model_of,
    note,
    reading_table,
)
from ._identification import run_identification
from ._json import choice_dict, result_json
from ._model import OptionError
from ._outputs import load_data, shown
from ._urdf_only import print_urdf_only, urdf_only_json


def run(args: argparse.Namespace) -> int:
    text = sys.stderr if args.json else sys.stdout
    for option, value in (("--folds", args.folds), ("--seed", args.seed)):
        if value is not None and args.select is None:
            raise OptionError(option, "only with --select cv (it is the cross-validation's)")
    model = load_model_of(args)
    data, _ = load_data(args.data, reading_table(model.table, args))
    n_validation = sum(s == "validation" for s in data.sets)
    steps = 2 + (n_validation > 0) + (not args.no_report) + (args.select is not None)
    outcome, files, notes = run_identification(
        model, data, args.out, report=not args.no_report, progress=Progress(steps, not args.quiet), **_flags(args)
    )
    for line in notes:
        note(line)
    _print_outcome(args, outcome, data, n_validation, text, files)
    if args.json:
        json.dump(_payload(args, outcome, n_validation, files), sys.stdout, indent=2)
        sys.stdout.write("\n")
    return 0


def _flags(args: argparse.Namespace) -> dict[str, object]:
    """The keywords of :func:`~._identification.identify_options` the flags give."""
    return {
        "method": args.method,
        "loss": args.loss,
        "params": args.params,
        "target_offsets_mm": args.target_offset_mm,
        "identify_targets": True if args.identify_targets else None,
        "frame": args.frame,
        "compliance": args.compliance or (),
        "payload_com_mm": args.payload_com_mm,
        "gravity": args.gravity or (),
        "select": args.select,
        "seed": DEFAULT_SEED if args.seed is None else args.seed,
        "n_folds": DEFAULT_FOLDS if args.folds is None else args.folds,
        "accept_untrusted": args.accept_untrusted,
    }


def _print_outcome(args: argparse.Namespace, outcome, data, n_validation: int, text, files: dict) -> None:
    """The data line, the model choice, the identification, Tables 6 and 7, the outliers and the files."""
    result = outcome.result
    print(
        f"data: {shown(args.data)}: {outcome.n_identification} identification rows, {n_validation} validation rows, "
        f"{data.n_targets} sphere(s), {result.frame} frame",
        file=text,
    )
    if outcome.choice is not None:
        print(model_choice_text(outcome.choice, outcome.choice_warning, outcome.n_identification), file=text)
    print(identifiability_text(result), file=text)
    print(parameters_text(result), file=text)
    print(measurement_model_text(result, outcome.offsets_source, outcome.calibration.payload_com), file=text)
    if outcome.validation is not None:
        validation = outcome.validation
        where = f"the {n_validation} validation poses"
        print(metric_tables_text(validation.before, validation.after, where), file=text)
        print(validation_rmse_line(validation.after.total.rmse, outcome.predicted_rmse), file=text)
        if outcome.choice is not None:
            print(cross_validation_line(validation.after.total.rmse, outcome.choice), file=text)
        print("", file=text)
    else:
        print("no validation rows: Tables 6 and 7 below are the fit on the identification poses\n", file=text)
        where = f"the {len(result.pose_ids)} identification poses"
        print(metric_tables_text(result.before, result.after, where), file=text)
    print(outlier_line(result), file=text)
    print_urdf_only(outcome.calibration, text)
    if data.outliers:
        print(outliers_comment_line(result, data.outliers), file=text)
    print("wrote: " + ", ".join(str(p) for p in files.values()), file=text)


def _payload(args: argparse.Namespace, outcome, n_validation: int, files: dict) -> dict:
    payload = result_json(outcome.result)
    validation = None
    if outcome.validation is not None:
        predicted = None if outcome.predicted_rmse is None else outcome.predicted_rmse * MM_PER_M
        validation = {**outcome.validation.to_dict(), "predicted_rmse_mm": predicted}
    payload["validation"] = validation
    payload["data"] = {
        "file": shown(args.data),
        "n_identification": outcome.n_identification,
        "n_validation": n_validation,
        "target_offsets_source": outcome.offsets_source,
    }
    payload["outputs"] = {kind: str(path) for kind, path in files.items()}
    if outcome.calibration.urdf_model is not None:
        payload["urdf_only"] = urdf_only_json(outcome.calibration)
    if outcome.choice is not None:
        payload["model_selection"] = choice_dict(outcome.choice, outcome.choice_warning)
    return payload
