"""``mdhcal update``: refresh a calibration with a few new poses (the old one is the prior)."""

from __future__ import annotations

import argparse
import dataclasses
import sys

from ..workflow import UpdateOptions, open_calibration, prepare_set, update, update_steps
from ._common import Progress, note, reading_table
from ._json import result_json
from ._outputs import load_data, print_json, shown
from ._trust import accepted_note, refusals


def run(args: argparse.Namespace) -> int:
    text = sys.stderr if args.json else sys.stdout
    previous = open_calibration(args.calibration)
    data, _ = load_data(args.data, reading_table(previous.calibration.nominal_table, args))
    notes = prepare_set(args.out, [data.source, args.calibration])  # refuse before the work
    progress = Progress(update_steps(data, report=not args.no_report), not args.quiet)
    options = UpdateOptions(args.method, args.loss, args.accept_untrusted)
    with refusals(data.split()[0], frame_option=False):
        outcome = update(previous, data, options=options, progress=progress)
    if outcome.untrusted:
        notes.append(accepted_note(outcome.untrusted))
    files, written = outcome.write(args.out, report=not args.no_report, progress=progress)
    for line in (*notes, *written):
        note(line)
    print(outcome.summary(args.calibration, shown(args.data)), file=text)
    print("wrote: " + ", ".join(str(p) for p in files.values()), file=text)
    if args.json:
        payload = result_json(outcome.result)
        payload["warnings"] += [f"not trustworthy: {f.message}" for f in outcome.update_findings]
        payload["problems"] += [f.to_dict() for f in outcome.update_findings]
        payload["update"] = {
            "parent": dataclasses.asdict(parent) if (parent := outcome.calibration.provenance.parent) else None,
            "drift_learnt": outcome.drift,
            "changes": outcome.changes,
            "new_poses": outcome.on_new.to_dict(),
            "validation": None if outcome.on_validation is None else outcome.on_validation.to_dict(),
        }
        payload["outputs"] = {kind: str(path) for kind, path in files.items()}
        print_json(payload)
    return 0
