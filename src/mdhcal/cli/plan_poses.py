"""``mdhcal plan-poses``: the measurement poses that identify the errors best."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

import numpy as np

from .._file_kinds import PLAN
from ..exceptions import MdhcalError, PoolTooSmall
from ..units import DEG, MM
from ..workflow import DEMO_TARGET_OFFSET_MM, PlanOptions, load_targets, plan_poses
from ._common import Progress, load_model_noted
from ._model import OptionError
from ._outputs import check_output, csv_input, is_stdio, write_output


def run(args: argparse.Namespace) -> int:
    if args.n_poses > args.pool:
        raise OptionError("--n", f"cannot choose {args.n_poses} poses from a pool of {args.pool}")
    rules = {"kind": PLAN, "force": args.force}
    check_output(args.output, **rules)  # before the work
    model = load_model_noted(args.model)
    source, text = (None, None) if args.working is None else csv_input(args.working)  # '-': standard input
    working = None if source is None else load_targets(source, model.table, check_limits=True, text=text).q
    offsets_mm = np.array(args.target_offset_mm or [DEMO_TARGET_OFFSET_MM], dtype=float)
    tracker = None if args.tracker_mm is None else np.array(args.tracker_mm) * MM
    options = PlanOptions(
        args.pool, args.criterion, args.seed, tracker, args.acceptance_deg * DEG, offsets_mm * MM, args.frame
    )
    options = replace(options, working=working, working_source=source, n_working=args.working_poses)
    steps = Progress(3, not args.quiet)
    steps(f"drawing {args.pool} candidate poses{' the tracker can see' if tracker is not None else ''}")
    try:
        planned = plan_poses(
            model, args.n_poses, options=replace(options, sigma=args.sigma_mm * MM), progress=_percent(steps, args)
        )
    except PoolTooSmall as err:
        raise MdhcalError(
            f"cannot plan {args.n_poses} poses: {err} (--tracker-mm, --acceptance-deg, or a smaller --pool)"
        ) from err
    steps(f"writing {'the CSV to standard output' if is_stdio(args.output) else args.output}")
    where, info = write_output(args.output, planned.csv_text(), **rules)
    print(f"wrote {where}: {planned.summary()}", file=info)
    return 0


def _percent(steps: Progress, args: argparse.Namespace):
    steps(f"choosing {args.n_poses} poses (greedy start, then exchanges)")
    enabled = not args.quiet
    shown = [0]

    def report(fraction: float) -> None:
        tenth = int(fraction * 5 + 1e-9) * 20
        if enabled and tenth > shown[0]:
            shown[0] = tenth
            print(f"      {tenth:3d} %", file=sys.stderr, flush=True)

    return report
