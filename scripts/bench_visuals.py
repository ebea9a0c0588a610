"""Time of loading a URDF's visuals and placing them (issue 14, the exported URDF drawn).

Prints, for the default KR210 URDF and, when they are installed, TIAGo (the
tests' data, meshes from example-robot-data), UR10 and Panda: the best of
``--repeat`` runs of :func:`mdhcal.model.visuals.load_visuals` (no mesh file is
read, only resolved), the number of visuals and stand-ins, and the time of
``placements`` for 100 configurations. The import of Pinocchio is timed apart.

    python scripts/bench_visuals.py [--repeat 20]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
KR210_TARGET_S = 0.2  # load of the default URDF, after the imports


def _best(function, repeat: int) -> tuple[float, object]:
    best, result = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result


def _robots() -> list[tuple[str, Path, str, str]]:
    """(label, URDF, base link, tip link) of the robots found on this machine."""
    from importlib.metadata import PackageNotFoundError

    from mdhcal.model.packages import installed_robot_dirs

    robots = [("KR210 (urdf/)", ROOT / "urdf" / "kr210_r2700.urdf", "base_link", "flange")]
    tiago = ROOT / "tests" / "data" / "tiago" / "tiago_48_schunk.urdf"
    if tiago.is_file():
        robots.append(("TIAGo (tests/data)", tiago, "base_footprint", "wrist_ft_tool_link"))
    try:
        dirs = installed_robot_dirs()
    except PackageNotFoundError:
        dirs = ()
    if dirs:
        robots.append(("UR10", dirs[0] / "ur_description" / "urdf" / "ur10_robot.urdf", "base_link", "tool0"))
        robots.append(("Panda", dirs[0] / "panda_description" / "urdf" / "panda.urdf", "panda_link0", "panda_hand"))
    return robots


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20)
    args = parser.parse_args()
    start = time.perf_counter()
    import numpy as np

    from mdhcal.model.extract import extract_mdh
    from mdhcal.model.packages import find_package_dirs
    from mdhcal.model.visuals import load_visuals

    print(f"imports (numpy, pinocchio, lxml): {time.perf_counter() - start:.3f} s")
    dirs = find_package_dirs()
    print(f"{'robot':20s} {'load [ms]':>10s} {'visuals':>8s} {'stand-ins':>10s} {'100 placements [ms]':>20s}")
    for label, path, base, tip in _robots():
        joints = extract_mdh(path, base, tip).table.joint_names
        seconds, visuals = _best(lambda: load_visuals(path, joints, base, dirs), args.repeat)  # noqa: B023
        qs = np.zeros((100, len(joints)))
        placing, _ = _best(lambda: visuals.placements(qs), max(1, args.repeat // 4))  # noqa: B023
        counts = f"{len(visuals.visuals):8d} {len(visuals.notes):10d}"
        print(f"{label:20s} {seconds * 1e3:10.1f} {counts} {placing * 1e3:20.1f}")
        if label.startswith("KR210") and seconds > KR210_TARGET_S:
            print(f"  above the {KR210_TARGET_S} s target")


if __name__ == "__main__":
    main()
