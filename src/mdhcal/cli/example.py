"""``mdhcal example``: the files the documentation's sessions use."""

from __future__ import annotations

import argparse
import sys

from ._common import subparser


def add(sub, common) -> None:
    p = subparser(
        sub,
        common,
        "example",
        "the documentation's example files, into a folder",
        "Write the files the documentation's sessions use into DIR: the shipped heavy-load arm (URDF and MD-H "
        "table), the same arm with a controller map, joint targets and TCP poses for compensate, and real "
        "motion-capture data of the TIAGo arm (FIGAROH's public benchmark, Apache-2.0) with its URDF. "
        "A file that is there already is kept when it is the same, and refused otherwise.",
        "never replaces a file: a file of the same name with other content is an error, and nothing is written",
    )
    p.add_argument("dir", metavar="DIR", help="the folder to write into (created if needed)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from ..workflow import write_example

    files = write_example(args.dir)
    for item in files:
        state = "wrote" if item.written else "kept "
        print(f"{state} {item.path}: {item.what}", file=sys.stdout)
    return 0
