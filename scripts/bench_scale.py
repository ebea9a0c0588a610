"""Time and peak memory of mdhcal on large measurement files (issue 13, "Scale"; issue 24, "Linear cost").

For each size N (default 10k, 100k and 1M rows) it runs, each in a child
process of this interpreter, and prints wall time, CPU time and peak memory
(the child's ``ru_maxrss``; MB = 10^6 bytes, as the file's size):

    simulate     mdhcal simulate --poses N -o poses_N.csv     (writes the data; no target)
    validate     mdhcal validate --calibration ... --data ...  target: peak < 3x the file's size
    identify     mdhcal identify --data ... --no-report        target at 1M rows: <= 15 s, peak <= 2.5x the file
    report       the report of mdhcal identify alone           target: <= 10 s (issue 24: also at 1M rows)

and, at the end, the targets of issue 24 at the largest size, each "ok" or
"over". The machine may be shared: the figures are wall times of that moment,
so they come with the machine's core count and load average.

"report" runs ``mdhcal identify`` with the report in a child that times
:func:`mdhcal.workflow.write_identification_report` alone; its
peak is the process's high-water mark from the start of the report (reset
through ``/proc/self/clear_refs``; where that is refused, the whole run's).
The calibration validate uses is the one identify wrote. Identification is
linear in the rows (blocked normal equations and a stacked-R QR, no N x P
factorisation); choose the sizes with ``--sizes``.

    python scripts/bench_scale.py [--sizes 10000,100000,1000000] [--dir DIR] [--keep] [--one-thread]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

TARGET_MEMORY_RATIO = 3.0  # peak memory / file size, reading and validating
TARGET_REPORT_S = 10.0  # the report alone, and validate (issue 24: at 1M rows)
TARGET_IDENTIFY_S = 15.0  # identify --no-report at 1M rows (issue 24)
TARGET_IDENTIFY_RATIO = 2.5  # its peak memory / file size (issue 24)
LARGE_MB = 100.0  # files from which the memory target is judged (below, the ~100 MB of imports dominate)

# Run in the child of the "report" step: identify with the report, the report timed alone.
_REPORT_CHILD = r"""
import json, sys, time
import mdhcal.workflow.reports as identification  # the set writer imports the report writer from here when it writes

def _high_water_kb():
    with open("/proc/self/status") as status:
        return int(next(line for line in status if line.startswith("VmHWM")).split()[1])

original, measured = identification.write_identification_report, {}

def timed(*args, **kwargs):
    try:
        with open("/proc/self/clear_refs", "w") as refs:
            refs.write("5")  # reset the high-water mark to the current size
        measured["reset"] = True
    except OSError:
        measured["reset"] = False
    start, cpu = time.perf_counter(), time.process_time()
    try:
        return original(*args, **kwargs)
    finally:
        measured["wall"], measured["cpu"] = time.perf_counter() - start, time.process_time() - cpu
        measured["peak_kb"] = _high_water_kb()

identification.write_identification_report = timed
from mdhcal.cli import main
code = main(sys.argv[1:])
print(json.dumps(measured), file=sys.stderr)
sys.exit(code)
"""


def mdhcal_command() -> list[str]:
    """The console script beside this interpreter (run by it), else ``python -m mdhcal``."""
    script = Path(sys.executable).with_name("mdhcal")
    if script.is_file():
        return [sys.executable, str(script)]
    return [sys.executable, "-m", "mdhcal"]


def measured_child(command: list[str]) -> tuple[float, float, float, str]:
    """Wall time [s], CPU time [s] and peak memory [MB] of one child (``os.wait4``: its own usage), and its stderr."""
    start = time.perf_counter()
    with tempfile.TemporaryFile("w+") as err:
        pid = os.posix_spawn(command[0], command, os.environ, file_actions=_redirect(err))
        _, status, usage = os.wait4(pid, 0)
        wall = time.perf_counter() - start
        err.seek(0)
        stderr = err.read()
    code = os.waitstatus_to_exitcode(status)
    if code:
        raise SystemExit(f"failed ({code}): {' '.join(command)}\n{stderr}")
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss * 1024 / 1e6, stderr


def _redirect(err) -> list[tuple]:
    """stdout to /dev/null, stderr to ``err``."""
    return [(os.POSIX_SPAWN_OPEN, 1, os.devnull, os.O_WRONLY, 0), (os.POSIX_SPAWN_DUP2, err.fileno(), 2)]


def bench_size(n: int, folder: Path, mdhcal: list[str]) -> list[tuple[str, float, float, float, str]]:
    """The four steps at ``n`` rows: (step, wall [s], CPU [s], peak [MB], note)."""
    data, out = folder / f"poses_{n}.csv", folder / f"out_{n}"
    rows = []
    wall, cpu, peak, _ = measured_child([*mdhcal, "simulate", "--poses", str(n), "-o", str(data), "--force"])
    size_mb = data.stat().st_size / 1e6
    rows.append(("simulate", wall, cpu, peak, f"file {size_mb:.1f} MB"))
    identify = [*mdhcal, "identify", "--data", str(data), "--out", str(out), "--no-report", "-q"]
    wall, cpu, peak, _ = measured_child(identify)
    rows.append(("identify --no-report", wall, cpu, peak, f"{peak / size_mb:.2f}x the file"))
    calibration = out / "calibration.yaml"
    wall, cpu, peak, _ = measured_child([*mdhcal, "validate", "--calibration", str(calibration), "--data", str(data)])
    ratio = peak / size_mb
    verdict = "ok" if ratio < TARGET_MEMORY_RATIO else f"over the {TARGET_MEMORY_RATIO:g}x target"
    if size_mb < LARGE_MB:
        verdict = "the imports' baseline dominates"
    rows.append(("validate", wall, cpu, peak, f"{ratio:.2f}x the file: {verdict}"))
    report_out = folder / f"report_{n}"
    command = [sys.executable, "-c", _REPORT_CHILD, "identify", "--data", str(data), "--out", str(report_out), "-q"]
    _, _, whole_peak, stderr = measured_child(command)
    report = json.loads(stderr.strip().splitlines()[-1])
    note = "" if report["reset"] else f"peak of the whole run ({whole_peak:.0f} MB): no clear_refs"
    rows.append(("report alone", report["wall"], report["cpu"], report["peak_kb"] * 1024 / 1e6, note))
    return rows


def verdicts(rows: list[tuple[str, float, float, float, str]], size_mb: float) -> list[str]:
    """The targets of issue 24 judged on one size's rows (meant for 1M rows).

    The times are wall times (the targets'); each comes with its CPU time, which a loaded machine
    inflates less (the cores shared with other jobs slow the wall time, not the work).
    """
    figures = {step: (wall, cpu, peak) for step, wall, cpu, peak, _ in rows}
    checks = [
        ("identify --no-report", *figures["identify --no-report"][:2], TARGET_IDENTIFY_S, "s"),
        ("identify peak / file", figures["identify --no-report"][2] / size_mb, None, TARGET_IDENTIFY_RATIO, "x"),
        ("validate", *figures["validate"][:2], TARGET_REPORT_S, "s"),
        ("report alone", *figures["report alone"][:2], TARGET_REPORT_S, "s"),
    ]
    return [
        f"{name:<22}{value:>8.2f} {unit}{'' if cpu is None else f' (CPU {cpu:.1f} s)':<15}  "
        f"target <= {target:g} {unit}: {'ok' if value <= target else 'over'}"
        for name, value, cpu, target, unit in checks
    ]


def machine() -> str:
    """Cores and load average, for the caveat that goes with the figures."""
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    threads = os.environ.get("OPENBLAS_NUM_THREADS") or os.environ.get("OMP_NUM_THREADS") or "default"
    return (
        f"{os.cpu_count()} cores, load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} (1, 5, 15 min), "
        f"BLAS threads {threads}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", default="10000,100000,1000000", help="comma-separated row counts")
    parser.add_argument("--dir", type=Path, help="work folder (default: a temporary one, removed after)")
    parser.add_argument("--keep", action="store_true", help="keep the work folder")
    parser.add_argument(
        "--one-thread",
        action="store_true",
        help="run the children with one BLAS thread (OpenBLAS threads spin on a loaded machine: 2x the CPU)",
    )
    args = parser.parse_args(argv)
    if args.one_thread:
        os.environ.update(OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    sizes = [int(text) for text in args.sizes.split(",")]
    folder = args.dir or Path(tempfile.mkdtemp(prefix="mdhcal-scale-"))
    folder.mkdir(parents=True, exist_ok=True)
    mdhcal = mdhcal_command()
    print(f"machine: {machine()}", flush=True)
    print(f"{'rows':>9}  {'step':<22}{'wall [s]':>10}{'CPU [s]':>10}{'peak [MB]':>11}  note", flush=True)
    try:
        for n in sizes:
            rows = bench_size(n, folder, mdhcal)
            for step, wall, cpu, peak, note in rows:
                print(f"{n:>9}  {step:<22}{wall:>10.1f}{cpu:>10.1f}{peak:>11.0f}  {note}", flush=True)
        size_mb = (folder / f"poses_{sizes[-1]}.csv").stat().st_size / 1e6
        print(f"issue 24 targets at {sizes[-1]} rows ({size_mb:.0f} MB file; machine: {machine()}):")
        for line in verdicts(rows, size_mb):
            print(f"  {line}")
    finally:
        if args.dir is None and not args.keep:
            shutil.rmtree(folder, ignore_errors=True)
        elif args.keep:
            print(f"work folder: {folder}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
