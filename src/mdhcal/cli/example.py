"""``mdhcal example``: the files the documentation's sessions use (the flags: :mod:`mdhcal.cli.flags.example`)."""

from __future__ import annotations

import argparse
import sys

from ..workflow import write_example


def run(args: argparse.Namespace) -> int:
    files = write_example(args.dir)
    for item in files:
        state = "wrote" if item.written else "kept "
        print(f"{state} {item.path}: {item.what}", file=sys.stdout)
    return 0
