"""``mdhcal demo``: the paper's experiment, simulated, end to end."""

from __future__ import annotations

import argparse
import sys
import time

from ..workflow import demo as run_demo
from ._common import Progress, load_model_noted, note


def run(args: argparse.Namespace) -> int:
    model = load_model_noted(args.model)
    started = time.perf_counter()
    outcome = run_demo(
        args.out, seed=args.seed, robot=model, progress=Progress(6, not args.quiet), package_dirs=args.package_dir
    )
    for line in outcome.notes:
        note(line)
    out = sys.stdout
    print(outcome.summary(args.out), file=out)
    print(
        f"Next: mdhcal validate --calibration {outcome.files['calibration']} --data {outcome.files['data']}", file=out
    )
    if not args.quiet:
        print(f"done in {time.perf_counter() - started:.1f} s", file=sys.stderr)
    return 0
