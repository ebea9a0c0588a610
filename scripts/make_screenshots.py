"""Regenerate the README's scene screenshots: docs/img/scene-kr210.png and docs/img/scene-tiago.png (800x600).

    python scripts/make_screenshots.py [--out docs/img]

KR210: the scene.html of ``mdhcal demo`` (the paper's experiment, simulated).
TIAGo: the README's TIAGo session (``mdhcal identify --urdf`` on the 2021-11-30
motion-capture set), then ``mdhcal view --html`` of it, its meshes from example-robot-data;
TIAGo's base meshes sit there under ``tiago_description/meshes/pmb2``, so a
package folder with ``pmb2_description/meshes`` pointing at them is passed as
``--package-dir``. Both are rendered by headless Chromium (tests/chromium.py).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "src"), str(ROOT)]

import matplotlib.image  # noqa: E402
import numpy as np  # noqa: E402
from tests.chromium import screenshot  # noqa: E402

from mdhcal.cli import main  # noqa: E402
from mdhcal.model.packages import installed_robot_dirs  # noqa: E402

TIAGO_PARAMS = "theta,dd1,dalpha1,dd6,da4,dbeta1,da5,base,target"


def _mdhcal(*argv: object) -> None:
    code = main([str(a) for a in argv])
    if code != 0:
        raise SystemExit(f"mdhcal {' '.join(map(str, argv))} failed with exit code {code}")


def _pmb2_packages(work: Path) -> Path:
    for robots in installed_robot_dirs():
        meshes = robots / "tiago_description" / "meshes" / "pmb2"
        if meshes.is_dir():
            (work / "packages" / "pmb2_description").mkdir(parents=True)
            (work / "packages" / "pmb2_description" / "meshes").symlink_to(meshes, target_is_directory=True)
            return work / "packages"
    raise SystemExit("example-robot-data (TIAGo's meshes) is not installed")


def _save(page: Path, png: Path, work: Path) -> None:
    rgb = screenshot(page, 800, 600, work, budget_ms=8000)
    png.parent.mkdir(parents=True, exist_ok=True)
    matplotlib.image.imsave(png, rgb.astype(np.uint8))
    print(f"wrote {png}")


def main_(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "img", help="folder of the PNGs")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="mdhcal-screenshots-") as tmp:
        work = Path(tmp)
        _mdhcal("demo", "--out", work / "demo", "-q")
        _save(work / "demo" / "scene.html", args.out / "scene-kr210.png", work)
        _mdhcal_tiago(work)
        _save(work / "tiago" / "scene.html", args.out / "scene-tiago.png", work)
    return 0


def _mdhcal_tiago(work: Path) -> None:
    import os
    import subprocess

    tiago = work / "tiago"
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "benchmark_tiago.py"), "--write-csv", str(tiago)],
        check=True,
        capture_output=True,
        env=env,
    )
    urdf, data = tiago / "tiago_48_schunk.urdf", tiago / "tiago_2021-11-30.csv"
    _mdhcal(
        "identify",
        "--urdf",
        urdf,
        "--base-frame",
        "base_footprint",
        "--tip-frame",
        "wrist_ft_tool_link",
        "--data",
        data,
        "--out",
        tiago / "calib",
        "--limit-margin-mm",
        1,
        "--params",
        TIAGO_PARAMS,
        "-q",
    )
    _mdhcal(
        "view",
        "--calibration",
        tiago / "calib" / "calibration.yaml",
        "--urdf",
        urdf,
        "--base-frame",
        "base_footprint",
        "--data",
        data,
        "--limit-margin-mm",
        1,
        "--package-dir",
        _pmb2_packages(work),
        "--pose",
        "2021-11-30-06",
        "--html",
        tiago / "scene.html",
        "-q",
    )


if __name__ == "__main__":
    sys.exit(main_())
