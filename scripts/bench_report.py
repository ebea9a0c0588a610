"""What the HTML report costs: ``mdhcal identify`` with its report against ``--no-report``, in one run.

Simulates the poses with ``mdhcal simulate`` (not timed) in a temporary folder,
then times the two commands alternately (with, without, with, ...), so a change
in the machine's load hits both alike, and prints the median wall and CPU time
(user + system of the child, steadier on a busy machine) of each and their ratio.
Target: the report costs at most 1.3x (issue 14).

Like ``bench_startup.py`` (whose timing it reuses), every child writes its
bytecode into a temporary ``PYTHONPYCACHEPREFIX`` and one warm-up pair precedes
the timed runs; the children import this checkout's ``src`` (first on
``PYTHONPATH``). ``--spheres 3`` times the several-spheres case.

    python scripts/bench_report.py [--runs 7] [--poses 50] [--spheres 1]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_startup import mdhcal_command, timed  # noqa: E402  (a sibling script, not a package)

TARGET = 1.3
SOURCE = Path(__file__).resolve().parents[1] / "src"  # time this checkout's mdhcal, whatever is installed


def child_env(work: Path) -> dict[str, str]:
    """The children's environment: bytecode written to ``work``, this checkout's ``src`` first on the path."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPYCACHEPREFIX"] = str(work / "pycache")
    env["PYTHONPATH"] = os.pathsep.join([str(SOURCE), *filter(None, [os.environ.get("PYTHONPATH")])])
    return env


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=7, help="timed runs per command (default 7)")
    parser.add_argument("--poses", type=int, default=50, help="simulated poses (default 50)")
    parser.add_argument("--spheres", type=int, default=1, help="target spheres (default 1)")
    args = parser.parse_args()
    mdhcal = mdhcal_command()
    with tempfile.TemporaryDirectory(prefix="mdhcal-bench-") as tmp:
        work = Path(tmp)
        env = child_env(work)
        data = work / "poses.csv"
        simulate = [
            *mdhcal,
            "-q",
            "simulate",
            "--poses",
            str(args.poses),
            "--spheres",
            str(args.spheres),
            "-o",
            str(data),
        ]
        subprocess.run(simulate, env=env, check=True, stdout=subprocess.DEVNULL)
        identify = [*mdhcal, "-q", "identify", "--data", str(data)]
        commands = {
            "report": [*identify, "--out", str(work / "with")],
            "no-report": [*identify, "--out", str(work / "without"), "--no-report"],
        }
        samples: dict[str, list[tuple[float, float]]] = {key: [] for key in commands}
        for run in range(args.runs + 1):  # the first pair warms up
            for key, command in commands.items():
                sample = timed(command, env, work)
                if run:
                    samples[key].append(sample)
        size = (work / "with" / "report.html").stat().st_size
    medians = {key: tuple(statistics.median(s[k] for s in runs) for k in (0, 1)) for key, runs in samples.items()}
    (wall, cpu), (wall_0, cpu_0) = medians["report"], medians["no-report"]
    print(f"{sys.executable}, {args.poses} poses x {args.spheres} sphere(s), median of {args.runs} interleaved runs\n")
    print(f"{'command':<38} {'wall [s]':>9} {'cpu [s]':>8}")
    print(f"{'mdhcal identify --no-report':<38} {wall_0:9.3f} {cpu_0:8.3f}")
    print(f"{'mdhcal identify (with report.html)':<38} {wall:9.3f} {cpu:8.3f}")
    verdict = "ok" if wall / wall_0 <= TARGET else "MISSED"
    print(f"\nratio with/without: wall {wall / wall_0:.2f}x, cpu {cpu / cpu_0:.2f}x (target <= {TARGET:g}x: {verdict})")
    print(f"the report adds {wall - wall_0:.3f} s wall, {cpu - cpu_0:.3f} s cpu; report.html is {size / 1024:.0f} KiB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
