"""The flags and help of ``mdhcal import-tracker`` (argparse only; the run: :mod:`mdhcal.cli.import_tracker`)."""

from __future__ import annotations

import argparse

from ._shared import add_output, describe


def add(p: argparse.ArgumentParser) -> None:
    describe(
        p,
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
    add_output(p, "the measurement CSV to write")
