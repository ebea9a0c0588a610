"""``mdhcal import-tracker``: a tracker's export and the controller's joint file, as a measurement CSV."""

from __future__ import annotations

import argparse
import sys


def add(sub, common) -> None:
    from ._common import subparser

    p = subparser(
        sub,
        common,
        "import-tracker",
        "a tracker's export joined with the joint file, as mdhcal's measurement CSV",
        "Read the file a laser tracker's software wrote (Leica, SpatialAnalyzer, or any layout given by "
        "--columns: units in the header's brackets, UTF-8 or Latin-1, commas, semicolons or tabs), join it with "
        "the controller's joint file (a CSV or the first sheet of an .xlsx) row by row or by pose id, and write "
        "mdhcal's measurement CSV in the tracker frame: positions in mm, the probe's quaternion (qw, qx, qy, qz), "
        "temperature, pressure and humidity when the export has them.",
        "fields of --columns: pose, x, y, z, qw, qx, qy, qz, temp, pressure, humidity, e.g.\n"
        "  --columns 'pose=Point ID,x=X [mm],y=Y [mm],z=Z [mm]'\n"
        "never writes over an input, a link, or a file it did not write (--force for the last)",
    )
    p.add_argument("export", metavar="EXPORT", help="the tracker's export file")
    p.add_argument("--joints", metavar="FILE", required=True, help="the joint file (.csv, or .xlsx: its first sheet)")
    p.add_argument("--preset", default="leica", choices=("leica", "spatialanalyzer"), help="the export's layout")
    p.add_argument("--columns", metavar="MAP", help="FIELD=HEADER,... naming columns the preset does not find")
    p.add_argument("--join", default="auto", choices=("auto", "rows", "id"), help="pair rows in order or by pose id")
    p.add_argument("-o", "--output", metavar="FILE", required=True, help="the measurement CSV to write")
    p.add_argument("--force", action="store_true", help="replace an existing file that mdhcal did not write")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from ..measurements import import_tracker, parse_column_map

    columns = parse_column_map(args.columns) if args.columns else None
    joined = import_tracker(args.export, args.joints, preset=args.preset, columns=columns, join=args.join)
    path = joined.save(args.output, force=args.force)
    how = "pose id" if joined.join == "id" else "row order"
    found = ", ".join(f"{k} <- '{v}'" for k, v in joined.export.columns.items())
    source = f"{joined.export.path.name} ({joined.export.encoding})"
    print(f"wrote {path}: {joined.n_rows} rows, joined by {how}; {source}: {found}")
    print(f"next: mdhcal identify --data {path} --out calib --frame tracker", file=sys.stdout)
    return 0
