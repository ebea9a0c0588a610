"""How fast and lean the CSV reader is: measurement files of 10k, 100k and 1M rows, and a targets file.

Usage: ``python scripts/bench_read.py [--sizes 10000,100000,1000000] [--dir DIR] [--profile]``.

For each size N it writes a measurement file of N poses (pose ids, six joints, a sphere, a sigma: the
columns ``mdhcal simulate`` writes, the values of ``repr``), then reads it with
:func:`mdhcal.load_measurements` in a child process of this interpreter and prints:

    rows  file MB  wall s  cpu s  rows/s  peak MB  peak/file

where "peak MB" is the child's high-water mark while reading, above the one it had after its imports
(``VmHWM`` of ``/proc/self/status``; MB = 10^6 bytes, as the file's size), and "peak/file" that peak
over the file's size.
Goal at 1M rows (issue 24): about 3 s, and a peak of about 1.5x the file (its bytes, plus the arrays).
The machine may be shared: the figures come with its core count and load average, and the CPU time
beside the wall time. ``--profile`` prints where the reading of the largest file spends its time
(cProfile, the 15 costliest functions). The targets file (N = the smallest size) is read in this process.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from mdhcal import load_default_table
from mdhcal.measurements import MeasurementSet, save_measurements
from mdhcal.measurements.targets import load_targets, targets_csv

_CHILD = r"""
import cProfile, json, pstats, sys, time
from mdhcal import load_default_table
from mdhcal.measurements import load_measurements

def high_water_kb():  # this process's own peak (ru_maxrss would carry the parent's over exec)
    with open("/proc/self/status") as status:
        return int(next(line for line in status if line.startswith("VmHWM")).split()[1])

table = load_default_table()
before = high_water_kb()
wall, cpu = time.perf_counter(), time.process_time()
if sys.argv[2] == "profile":
    profile = cProfile.Profile()
    data = profile.runcall(load_measurements, sys.argv[1], table)
    pstats.Stats(profile, stream=sys.stderr).sort_stats("tottime").print_stats(15)
else:
    data = load_measurements(sys.argv[1], table)
wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
peak = high_water_kb()
print(json.dumps({"rows": len(data), "wall": wall, "cpu": cpu, "before_kb": before, "peak_kb": peak}))
"""


def _measurements(path: Path, n_rows: int) -> None:
    """A measurement file of ``n_rows`` random poses within the default model's limits."""
    table = load_default_table()
    rng = np.random.default_rng(0)
    q = rng.uniform(table.lower_limits, table.upper_limits, size=(n_rows, table.n_joints))
    data = MeasurementSet(
        q=q,
        points=rng.normal(0.0, 1.5, size=(n_rows, 1, 3)),
        pose_ids=tuple(f"P{i:07d}" for i in range(n_rows)),
        sigma=np.full(n_rows, 1e-5),
    )
    save_measurements(data, path)


def _read(path: Path, profile: bool) -> dict[str, float]:
    """Read ``path`` in a child process: its figures (rows, wall, cpu, memory before and at the peak)."""
    source = [str(Path(__file__).resolve().parents[1] / "src"), os.environ.get("PYTHONPATH", "")]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(part for part in source if part))
    done = subprocess.run(
        [sys.executable, "-c", _CHILD, str(path), "profile" if profile else "time"],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    if profile:
        print(done.stderr)
    return json.loads(done.stdout)


def _targets(folder: Path, n_rows: int) -> None:
    """Read a targets file of ``n_rows`` rows here, best of 3."""
    table = load_default_table()
    q = np.random.default_rng(1).uniform(table.lower_limits, table.upper_limits, size=(n_rows, table.n_joints))
    path = folder / "targets.csv"
    path.write_text(targets_csv(table, q, [f"P{i}" for i in range(n_rows)]), encoding="utf-8")
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        load_targets(path, table)
        best = min(best, time.perf_counter() - start)
    print(f"targets {n_rows} rows: {best:.3f} s ({n_rows / best:,.0f} rows/s)")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="10000,100000,1000000", help="rows of each file, comma-separated")
    parser.add_argument("--dir", type=Path, help="where the files are written (kept; reused when there)")
    parser.add_argument("--profile", action="store_true", help="profile the reading of the largest file")
    args = parser.parse_args(argv)
    sizes = [int(size) for size in args.sizes.split(",")]
    print(f"machine: {os.cpu_count()} cores, load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    with tempfile.TemporaryDirectory() as scratch:
        folder = args.dir or Path(scratch)
        folder.mkdir(parents=True, exist_ok=True)
        print(f"{'rows':>9} {'file MB':>8} {'wall s':>7} {'cpu s':>6} {'rows/s':>11} {'peak MB':>8} {'peak/file':>9}")
        for n_rows in sizes:
            path = folder / f"measurements_{n_rows}.csv"
            if not path.exists():
                _measurements(path, n_rows)
            figures = _read(path, args.profile and n_rows == max(sizes))
            size_mb = path.stat().st_size / 1e6
            peak_mb = (figures["peak_kb"] - figures["before_kb"]) * 1024 / 1e6  # VmHWM is in KiB
            print(
                f"{n_rows:9d} {size_mb:8.1f} {figures['wall']:7.2f} {figures['cpu']:6.2f} "
                f"{n_rows / figures['wall']:11,.0f} {peak_mb:8.1f} {peak_mb / size_mb:9.2f}"
            )
        _targets(folder, min(sizes))


if __name__ == "__main__":
    main()
