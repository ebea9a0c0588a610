"""The flags and help of ``mdhcal demo`` (argparse only; the run: :mod:`mdhcal.cli.demo`)."""

from __future__ import annotations

import argparse

from ._shared import SET_RULE, add_model, add_package_dir, describe, seed

DEFAULT_DIR = "mdhcal-demo"


def add(p: argparse.ArgumentParser) -> None:
    describe(
        p,
        "Simulate the paper's experiment on the heavy-load arm (Table 5 errors, 50 identification and 50 "
        "validation poses, tracker sigma 0.01 mm, target sphere at (60, 40, 100) mm on the flange), then identify, "
        "validate on the held-out poses, export, and write the report (with Table 8, the sensitivity) and the 3-D "
        "scene. Prints Tables 6 and 7.",
        "writes into DIR: data.csv (simulated data, 'set' column), true_errors.yaml, calibration.yaml,\n"
        "corrected.mdh.yaml, corrected.urdf, report.html, scene.html, manifest.yaml\n" + SET_RULE,
    )
    p.add_argument("--out", metavar="DIR", default=DEFAULT_DIR, help=f"output folder (default ./{DEFAULT_DIR})")
    p.add_argument("--seed", metavar="K", type=seed, default=0, help="seed of poses and noise (default 0)")
    add_model(p)
    add_package_dir(p)
