"""The README's picture of the report: ``mdhcal demo``'s report.html, the top 1,280 x 1,000 px, as docs/img/report.png.

Runs ``mdhcal demo`` (the paper's experiment, simulated, seed 0) in a temporary folder and
takes the screenshot with headless Chromium through ``tests/chromium.py``, the
harness of the pixel tests.

    python scripts/make_report_screenshot.py [--out docs/img/report.png] [--height 1000]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "src"), str(ROOT)]

import matplotlib.image  # noqa: E402  (after the path: this checkout's mdhcal and tests)
import numpy as np  # noqa: E402
from tests.chromium import screenshot  # noqa: E402

from mdhcal.cli import main  # noqa: E402

WIDTH = 1280


def run() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "img" / "report.png", help="the PNG to write")
    parser.add_argument("--height", type=int, default=1000, help="window height [px] (default 1000)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="mdhcal-shot-") as tmp:
        work, here = Path(tmp), Path.cwd()
        os.chdir(work)  # the header then names the data as the README's session does: mdhcal-demo/data.csv
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                code = main(["-q", "demo"])
            if code != 0:
                return 1
        finally:
            os.chdir(here)
        rgb = screenshot(work / "mdhcal-demo" / "report.html", WIDTH, args.height, work)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    matplotlib.image.imsave(args.out, rgb.astype(np.uint8))
    print(f"wrote {args.out}: {WIDTH} x {args.height} px")
    return 0


if __name__ == "__main__":
    sys.exit(run())
