"""How fast the CSV reader is: a measurement file and a targets file of N rows (default 100,000), best of 3.

Usage: ``python scripts/bench_read.py [N]``. Prints the seconds and rows per second of each.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from mdhcal import load_default_table
from mdhcal.measurements import MeasurementSet, load_measurements, save_measurements
from mdhcal.measurements.targets import load_targets, targets_csv


def _best(read, repeat: int = 3) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        read()
        times.append(time.perf_counter() - start)
    return min(times)


def main(n_rows: int = 100_000) -> None:
    table = load_default_table()
    rng = np.random.default_rng(0)
    q = rng.uniform(table.lower_limits, table.upper_limits, size=(n_rows, table.n_joints))
    data = MeasurementSet(
        q=q,
        points=rng.normal(0.0, 1.5, size=(n_rows, 1, 3)),
        pose_ids=tuple(f"P{i}" for i in range(n_rows)),
        sets=tuple(rng.choice(["identification", "validation"], size=n_rows)),
        sigma=np.full(n_rows, 1e-5),
    )
    with tempfile.TemporaryDirectory() as folder:
        measurements = Path(folder) / "measurements.csv"
        save_measurements(data, measurements)
        targets = Path(folder) / "targets.csv"
        targets.write_text(targets_csv(table, q, data.pose_ids), encoding="utf-8")
        for name, read in (
            ("measurements", lambda: load_measurements(measurements, table)),
            ("targets", lambda: load_targets(targets, table)),
        ):
            seconds = _best(read)
            print(f"{name:13s} {n_rows} rows: {seconds:.3f} s ({n_rows / seconds:,.0f} rows/s)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000)
