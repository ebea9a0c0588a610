"""``mdhcal import-tracker``: a tracker's export and the controller's joint file, as a measurement CSV.

The flags: :mod:`mdhcal.cli.flags.import_tracker`.
"""

from __future__ import annotations

import argparse
import sys

from ..measurements import import_tracker, parse_column_map


def run(args: argparse.Namespace) -> int:
    columns = parse_column_map(args.columns) if args.columns else None
    joined = import_tracker(args.export, args.joints, preset=args.preset, columns=columns, join=args.join)
    path = joined.save(args.output, force=args.force)
    how = "pose id" if joined.join == "id" else "row order"
    found = ", ".join(f"{k} <- '{v}'" for k, v in joined.export.columns.items())
    source = f"{joined.export.path.name} ({joined.export.encoding})"
    print(f"wrote {path}: {joined.n_rows} rows, joined by {how}; {source}: {found}")
    print(f"next: mdhcal identify --data {path} --out calib --frame tracker", file=sys.stdout)
    return 0
