"""``mdhcal demo``: the paper's experiment, simulated, end to end."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ..report.summary import held_explanation, identifiability_text, metric_tables_text, outlier_line
from ..workflow import demo as run_demo
from ..workflow.simulating import DEMO_TARGET_OFFSET_MM
from ._common import Progress, load_model_noted, note

_CAPTIONS = {
    "data": "simulated tracker data (identification + validation rows, 'set' column)",
    "true_errors": "the simulated robot's true MD-H errors",
    "calibration": "identified errors, std, status, metrics",
    "table": "corrected MD-H table",
    "urdf": "corrected URDF",
    "report": "HTML report (open in a browser)",
    "scene": "3-D scene (meshcat, open in a browser)",
    "manifest": "SHA-256 of each file (a file edited by hand is refused)",
}


def run(args: argparse.Namespace) -> int:
    model = load_model_noted(args.model)
    started = time.perf_counter()
    outcome = run_demo(
        args.out, seed=args.seed, robot=model, progress=Progress(6, not args.quiet), package_dirs=args.package_dir
    )
    for line in outcome.notes:
        note(line)
    ident = outcome.calibration_run
    result, validation = ident.result, ident.validation
    offset = ", ".join(f"{v:g}" for v in DEMO_TARGET_OFFSET_MM)
    out = sys.stdout
    print(f"mdhcal demo: the paper's experiment, simulated on {model.table.name} (seed {args.seed})", file=out)
    print(
        f"  true errors: the paper's Table 5; {ident.n_identification} identification + {len(validation.labels)} "
        f"validation poses; tracker sigma 0.01 mm; target sphere at ({offset}) mm on the flange\n",
        file=out,
    )
    print(identifiability_text(result), file=out)
    for line in held_explanation(result, model.table.n_joints):
        print(f"  {line}", file=out)
    print(f"{outlier_line(result)}\n", file=out)
    print(
        metric_tables_text(validation.before, validation.after, f"the {len(validation.labels)} validation poses"),
        file=out,
    )
    print(f"Wrote to {Path(args.out)}{'/' if not str(args.out).endswith('/') else ''}:", file=out)
    for kind, path in outcome.files.items():
        print(f"  {path.name:<20} {_CAPTIONS.get(kind, '')}", file=out)
    print(
        f"Next: mdhcal validate --calibration {outcome.files['calibration']} --data {outcome.files['data']}", file=out
    )
    if not args.quiet:
        print(f"done in {time.perf_counter() - started:.1f} s", file=sys.stderr)
    return 0
