"""How fast mdhcal starts, against ``python -c "import pinocchio"``.

Runs each command several times in a subprocess of this interpreter and
prints the median wall time, the median CPU time (user + system of the child,
steadier on a busy machine) and their ratios to the baseline:

    python -c "import pinocchio"            baseline (mdhcal needs Pinocchio)
    mdhcal --help                           goal <= 1.0x (it imports neither numpy nor Pinocchio)
    mdhcal --version                        goal <= 1.0x
    mdhcal identify --no-report, 50 poses   goal <= 3x
    mdhcal identify --select cv --no-report, 50 poses   goal <= 3 s, the whole command (not a ratio)

and last the two ratios issue 24 sets goals for, each as wall-time and CPU-time ratio, and the
load average of the machine at the end and at the start (on a shared machine the wall times grow
with it; the CPU times less).

The commands run in turn, one run of each per round (baseline, --help, --version, identify,
--select cv while its runs last), so that a change of the machine's load during the run
shifts all of them alike: each ratio is the median of the ratios within a round (paired),
each time the median of the runs of its command.

The data of the identify run are simulated first (``mdhcal simulate --poses
50``, not timed) in a temporary folder. Every child writes its bytecode into
a temporary ``PYTHONPYCACHEPREFIX`` and one warm-up run precedes the timed
ones, so a source checkout is timed with compiled modules, as an installed
package is.

    python scripts/bench_startup.py [--runs 9] [--poses 50] [--select-runs 3]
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

TARGETS = {"--help": 1.0, "--version": 1.0, "identify": 3.0}  # ratios to the baseline
SECONDS = {"select": 3.0}  # whole-command times [s]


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


def interleaved_times(
    commands: dict[str, list[str]], env: dict[str, str], cwd: Path, runs: dict[str, int]
) -> dict[str, list[tuple[float, float]]]:
    """Wall and CPU times [s] of each command, ``runs[key]`` runs, one of each per round, after a warm-up run each."""
    for command in commands.values():
        timed(command, env, cwd)
    samples: dict[str, list[tuple[float, float]]] = {key: [] for key in commands}
    for round_ in range(max(runs.values())):
        for key, command in commands.items():
            if round_ < runs[key]:
                samples[key].append(timed(command, env, cwd))
    return samples


def paired_ratios(samples: list[tuple[float, float]], baseline: list[tuple[float, float]]) -> tuple[float, float]:
    """Median over the rounds of (wall, CPU) time over the baseline's in the same round."""
    pairs = list(zip(samples, baseline))
    return statistics.median(a[0] / b[0] for a, b in pairs), statistics.median(a[1] / b[1] for a, b in pairs)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=9, help="timed runs per command (default 9)")
    parser.add_argument("--poses", type=int, default=50, help="simulated poses for identify (default 50)")
    parser.add_argument("--select-runs", type=int, default=3, help="timed runs of --select cv (default 3)")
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
            "select": [*mdhcal, "-q", "identify", "--data", str(data), "--out", str(work / "cv"), "--no-report"]
            + ["--select", "cv"],
        }
        labels = {
            "baseline": 'python -c "import pinocchio"',
            "--help": "mdhcal --help",
            "--version": "mdhcal --version",
            "identify": f"mdhcal identify --no-report ({args.poses} poses)",
            "select": "  the same with --select cv (whole command)",
        }
        runs = {key: args.runs if key != "select" else args.select_runs for key in commands}
        start_load = os.getloadavg()[0]
        samples = interleaved_times(commands, env, work, runs)
    results = {
        key: (statistics.median(s[0] for s in t), statistics.median(s[1] for s in t)) for key, t in samples.items()
    }
    ratios = {key: paired_ratios(t, samples["baseline"]) for key, t in samples.items()}
    load = os.getloadavg()
    print(f"{sys.executable}, {package}, median of {args.runs} runs ({args.select_runs} with --select cv)")
    print(
        f"{os.cpu_count()} cores, load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} (1, 5, 15 min; "
        f"{start_load:.1f} at the start)\n"
    )
    print(f"{'command':<42} {'wall [s]':>9} {'ratio':>6} {'cpu [s]':>8} {'ratio':>6}  target")
    for key, (wall, cpu) in results.items():
        target, verdict = "", ""
        if key in TARGETS:
            target, verdict = f"<= {TARGETS[key]:g}x", "ok" if ratios[key][0] <= TARGETS[key] else "MISSED"
        if key in SECONDS:
            target, verdict = f"<= {SECONDS[key]:g} s", "ok" if wall <= SECONDS[key] else "MISSED"
            verdict += f" (cpu: {'ok' if cpu <= SECONDS[key] else 'MISSED'})"
        figures = f"{wall:9.3f} {ratios[key][0]:5.2f}x {cpu:8.3f} {ratios[key][1]:5.2f}x"
        print(f"{labels[key]:<42} {figures}  {target} {verdict}")
    print()
    for key in ("--help", "identify"):
        print(
            f"{labels[key]} / {labels['baseline']}: {ratios[key][0]:.2f}x wall, {ratios[key][1]:.2f}x cpu "
            f"(goal <= {TARGETS[key]:g}x)"
        )
    wall, cpu = results["select"]
    print(f"mdhcal identify --select cv ({args.poses} poses): {wall:.2f} s wall, {cpu:.2f} s cpu (goal <= 3 s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
