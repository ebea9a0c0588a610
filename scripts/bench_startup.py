"""How fast mdhcal starts, against ``python -c "import pinocchio"``.

Runs each command several times in a subprocess of this interpreter and
prints the median wall time, the median CPU time (user + system of the child,
steadier on a busy machine) and their ratios to the baseline:

    python -c "import pinocchio"            baseline (mdhcal needs Pinocchio)
    mdhcal --help                           goal <= 1.0x (it imports neither numpy nor Pinocchio)
    mdhcal --version                        goal <= 1.0x
    mdhcal identify --no-report, 50 poses   goal <= 3x

and last the two ratios issue 24 sets goals for, each as wall-time and CPU-time ratio.

The data of the identify run are simulated first (``mdhcal simulate --poses
50``, not timed) in a temporary folder. Every child writes its bytecode into
a temporary ``PYTHONPYCACHEPREFIX`` and one warm-up run precedes the timed
ones, so a source checkout is timed with compiled modules, as an installed
package is.

    python scripts/bench_startup.py [--runs 9] [--poses 50]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGETS = {"--help": 1.0, "--version": 1.0, "identify": 3.0}


def mdhcal_command() -> list[str]:
    """The console script beside this interpreter (run by it), else ``python -m mdhcal``."""
    script = Path(sys.executable).with_name("mdhcal")
    if script.is_file():
        return [sys.executable, str(script)]
    return [sys.executable, "-m", "mdhcal"]


def timed(command: list[str], env: dict[str, str], cwd: Path) -> tuple[float, float]:
    """Wall and CPU time [s] of one run of ``command`` (its output discarded)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(command, env=env, cwd=cwd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def median_times(command: list[str], env: dict[str, str], cwd: Path, runs: int) -> tuple[float, float]:
    """Median wall and CPU time [s] over ``runs`` runs, after one warm-up run."""
    timed(command, env, cwd)
    samples = [timed(command, env, cwd) for _ in range(runs)]
    return statistics.median(s[0] for s in samples), statistics.median(s[1] for s in samples)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=9, help="timed runs per command (default 9)")
    parser.add_argument("--poses", type=int, default=50, help="simulated poses for identify (default 50)")
    args = parser.parse_args()
    mdhcal = mdhcal_command()
    with tempfile.TemporaryDirectory(prefix="mdhcal-bench-") as tmp:
        work = Path(tmp)
        env = dict(os.environ, PYTHONPYCACHEPREFIX=str(work / "pycache"))
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        if env.get("PYTHONPATH"):  # the children run in the temporary folder: PYTHONPATH=src must stay this tree's
            env["PYTHONPATH"] = os.pathsep.join(str(Path(p).resolve()) for p in env["PYTHONPATH"].split(os.pathsep))
        where = [sys.executable, "-c", "import mdhcal; print(mdhcal.__file__)"]
        package = subprocess.run(where, env=env, cwd=work, check=True, capture_output=True, text=True).stdout.strip()
        data = work / "poses.csv"
        simulate = [*mdhcal, "-q", "simulate", "--poses", str(args.poses), "-o", str(data)]
        subprocess.run(simulate, env=env, check=True, stdout=subprocess.DEVNULL)
        commands = {
            "baseline": [sys.executable, "-c", "import pinocchio"],
            "--help": [*mdhcal, "--help"],
            "--version": [*mdhcal, "--version"],
            "identify": [*mdhcal, "-q", "identify", "--data", str(data), "--out", str(work / "out"), "--no-report"],
        }
        labels = {
            "baseline": 'python -c "import pinocchio"',
            "--help": "mdhcal --help",
            "--version": "mdhcal --version",
            "identify": f"mdhcal identify --no-report ({args.poses} poses)",
        }
        results = {}
        for key, command in commands.items():
            results[key] = median_times(command, env, work, args.runs)
    base_wall, base_cpu = results["baseline"]
    print(f"{sys.executable}, {package}, median of {args.runs} runs\n")
    print(f"{'command':<42} {'wall [s]':>9} {'ratio':>6} {'cpu [s]':>8} {'ratio':>6}  target")
    for key, (wall, cpu) in results.items():
        target = f"<= {TARGETS[key]:g}x" if key in TARGETS else ""
        verdict = "" if key not in TARGETS else ("ok" if wall / base_wall <= TARGETS[key] else "MISSED")
        ratios = f"{wall:9.3f} {wall / base_wall:5.2f}x {cpu:8.3f} {cpu / base_cpu:5.2f}x"
        print(f"{labels[key]:<42} {ratios}  {target} {verdict}")
    print()
    for key in ("--help", "identify"):
        wall, cpu = results[key]
        print(
            f"{labels[key]} / {labels['baseline']}: {wall / base_wall:.2f}x wall, {cpu / base_cpu:.2f}x cpu "
            f"(goal <= {TARGETS[key]:g}x)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
