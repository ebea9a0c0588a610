"""``mdhcal import-tracker``: a tracker's export and the controller's joint file, as a measurement CSV.

The flags: :mod:`mdhcal.cli.flags.import_tracker`.
"""

from __future__ import annotations

import argparse

from .._file_kinds import IMPORTED
from ..measurements import import_tracker, parse_column_map
from ._outputs import is_stdio, write_output


def run(args: argparse.Namespace) -> int:
    columns = parse_column_map(args.columns) if args.columns else None
    joined = import_tracker(args.export, args.joints, preset=args.preset, columns=columns, join=args.join)
    inputs = [joined.export.path, joined.joints.path]
    where, info = write_output(args.output, joined.text, kind=IMPORTED, force=args.force, inputs=inputs)
    how = "pose id" if joined.join == "id" else "row order"
    found = ", ".join(f"{k} <- '{v}'" for k, v in joined.export.columns.items())
    source = f"{joined.export.path.name} ({joined.export.encoding})"
    print(f"wrote {where}: {joined.n_rows} rows, joined by {how}; {source}: {found}", file=info)
    print(
        f"next: mdhcal identify --data {'-' if is_stdio(args.output) else where} --out calib --frame tracker", file=info
    )
    return 0
