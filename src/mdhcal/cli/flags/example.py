"""The flags and help of ``mdhcal example`` (argparse only; the run: :mod:`mdhcal.cli.example`)."""

from __future__ import annotations

import argparse

from ._shared import describe


def add(p: argparse.ArgumentParser) -> None:
    describe(
        p,
        "Write the files the documentation's sessions use into DIR: the shipped heavy-load arm (URDF and MD-H "
        "table), the same arm with a controller map, joint targets and TCP poses for compensate, and real "
        "motion-capture data of the TIAGo arm (FIGAROH's public benchmark, Apache-2.0) with its URDF. "
        "A file that is there already is kept when it is the same, and refused otherwise.",
        "never replaces a file: a file of the same name with other content is an error, and nothing is written",
    )
    p.add_argument("dir", metavar="DIR", help="the folder to write into (created if needed)")
