"""Issue 20's acceptance: the rigid-equivalent URDF against a geometric-only calibration's URDF.

    python scripts/bench_rigid_urdf.py [--seeds 5] [--poses 60] [--held-out 60] [--scenario gravity|cv|both]

Simulation: sigma 0.01 mm, identification rows mixing 0, 105 and 210 kg, the
true link masses 30 % off the model file's (``simulate --compliance
--mass-factor 1.3``), the payload's centre of mass not given to ``identify``.

- ``gravity``: ``identify --gravity 2,3``;
- ``cv``: the data also have 200 ppm joint scale errors, ``identify --select cv --gravity 2,3``.

For each seed the full model's URDF is written for 0 kg (its corrected.urdf
when 0 kg is the payload it records, else ``export-urdf``) and for 210 kg
(``export-urdf --payload-kg 210``); the geometric-only calibration of the same
data (``identify`` without ``--gravity``) gives its corrected.urdf. Each URDF
is loaded in Pinocchio alone (``pin.buildModelFromXML``, the ``flange`` frame,
the sphere at the data's target offset) and measured against exact points
(``simulate --noise-mm 0``, the same true robot) at ``--held-out`` new poses at
its payload. Prints per seed and payload: the rigid URDF's RMSE, the
geometric-only URDF's, their ratio, the stated ``urdf_only`` figure and its
ratio to the measurement; then the checks (rigid within 2 % of geometric in
every seed, better on average; stated within 25 %).
"""

from __future__ import annotations

import argparse
import csv
import io
import re
import tempfile
from contextlib import redirect_stdout
from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

PAYLOADS_KG = (0.0, 210.0)
SCALE_PPM = "200,200,200,200,200,200"


def mdhcal(*argv: str) -> str:
    """Run an mdhcal command in-process; its standard output."""
    from mdhcal.cli import main

    out = io.StringIO()
    with redirect_stdout(out):
        code = main(["-q", *argv])
    if code != 0:
        raise RuntimeError(f"mdhcal {' '.join(argv)} exited {code}")
    return out.getvalue()


def read_points(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint values [rad] (M, 6), points [m] (M, 3) and the target offset [m] (3,) of a simulated CSV."""
    text = path.read_text(encoding="utf-8")
    offset = re.search(r"# target_offset_mm:\s*([-\d.]+),\s*([-\d.]+),\s*([-\d.]+)", text)
    rows = list(csv.DictReader(line for line in text.splitlines() if line and not line.startswith("#")))
    q = np.radians([[float(row[f"q{j}_deg"]) for j in range(1, 7)] for row in rows])
    points = np.array([[float(row[k]) for k in ("x_mm", "y_mm", "z_mm")] for row in rows]) / 1000.0
    return q, points, np.array([float(v) for v in offset.groups()]) / 1000.0


def urdf_rmse(urdf: Path, q: np.ndarray, points: np.ndarray, offset: np.ndarray) -> float:
    """RMSE [m] of the URDF alone in Pinocchio against exact points."""
    model = pin.buildModelFromXML(urdf.read_text(encoding="utf-8"))
    data = model.createData()
    frame = model.getFrameId("flange")
    errors = []
    for qk, pk in zip(q, points, strict=True):
        pin.framesForwardKinematics(model, data, qk)
        placement = data.oMf[frame]
        errors.append(pk - (placement.translation + placement.rotation @ offset))
    return float(np.sqrt(np.mean(np.sum(np.square(errors), axis=1))))


def _urdf_for(calibration: Path, payload: float, out: Path) -> tuple[Path, float]:
    """The full model's URDF at ``payload`` and its stated urdf_only RMSE [m]."""
    record = yaml.safe_load(calibration.read_text(encoding="utf-8"))["urdf_only"]
    if abs(record["payload_kg"] - payload) < 1e-9:
        return calibration.parent / "corrected.urdf", record["rmse_mm"] / 1000.0
    path = out / f"rigid_{payload:g}kg.urdf"
    printed = mdhcal("export-urdf", "--calibration", str(calibration), "--payload-kg", f"{payload:g}", "-o", str(path))
    return path, float(re.search(r"([\d.]+) mm RMSE against the full model", printed).group(1)) / 1000.0


def run_seed(seed: int, scenario: str, n_poses: int, n_held: int, work: Path) -> list[dict]:
    """One seed of one scenario: a row per payload."""
    work.mkdir(parents=True, exist_ok=True)
    truth = ["--compliance", "--mass-factor", "1.3", "--noise-mm", "0.01"]
    scale = ["--scale-ppm", SCALE_PPM] if scenario == "cv" else []
    data = work / "data.csv"
    mdhcal(
        "simulate",
        "--poses",
        str(n_poses),
        "--payloads",
        "0,105,210",
        "--seed",
        str(seed),
        *truth,
        *scale,
        "-o",
        str(data),
        "--force",
    )
    select = ["--select", "cv"] if scenario == "cv" else []
    mdhcal("identify", "--data", str(data), "--out", str(work / "full"), "--gravity", "2,3", *select, "--no-report")
    mdhcal("identify", "--data", str(data), "--out", str(work / "geometric"), "--no-report")
    rows = []
    for payload in PAYLOADS_KG:
        held = work / f"held_{payload:g}.csv"
        mdhcal(
            "simulate",
            "--poses",
            str(n_held),
            "--payloads",
            f"{payload:g}",
            "--seed",
            str(10_000 + seed),
            *truth[:3],
            "--noise-mm",
            "0",
            *scale,
            "-o",
            str(held),
            "--force",
        )
        q, points, offset = read_points(held)
        urdf, stated = _urdf_for(work / "full" / "calibration.yaml", payload, work)
        rigid = urdf_rmse(urdf, q, points, offset)
        geometric = urdf_rmse(work / "geometric" / "corrected.urdf", q, points, offset)
        rows.append({"seed": seed, "payload_kg": payload, "rigid": rigid, "geometric": geometric, "stated": stated})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--poses", type=int, default=60, help="identification poses")
    parser.add_argument("--held-out", type=int, default=60, help="held-out exact poses per payload")
    parser.add_argument("--scenario", choices=("gravity", "cv", "both"), default="both")
    args = parser.parse_args()
    scenarios = ("gravity", "cv") if args.scenario == "both" else (args.scenario,)
    with tempfile.TemporaryDirectory() as tmp:
        for scenario in scenarios:
            print(f"\n{scenario}: rigid URDF vs geometric-only URDF, Pinocchio alone, exact held-out points [mm]")
            print("seed  payload_kg   rigid  geometric  rigid/geom   stated  stated/measured")
            rows = []
            for seed in range(args.seeds):
                for row in run_seed(seed, scenario, args.poses, args.held_out, Path(tmp) / f"{scenario}{seed}"):
                    rows.append(row)
                    print(
                        f"{row['seed']:4d}  {row['payload_kg']:10g}  {row['rigid'] * 1e3:6.3f}  "
                        f"{row['geometric'] * 1e3:9.3f}  {row['rigid'] / row['geometric']:10.3f}  "
                        f"{row['stated'] * 1e3:7.3f}  {row['stated'] / row['rigid']:15.3f}"
                    )
            for payload in PAYLOADS_KG:
                mine = [r for r in rows if r["payload_kg"] == payload]
                ratio = np.array([r["rigid"] / r["geometric"] for r in mine])
                stated = np.array([r["stated"] / r["rigid"] for r in mine])
                print(
                    f"  {payload:g} kg: rigid/geometric max {ratio.max():.3f} (<= 1.02: {ratio.max() <= 1.02}), "
                    f"mean rigid {np.mean([r['rigid'] for r in mine]) * 1e3:.3f} vs geometric "
                    f"{np.mean([r['geometric'] for r in mine]) * 1e3:.3f} mm; stated/measured "
                    f"{stated.min():.2f}..{stated.max():.2f} (within 25 %: {bool(np.all(abs(stated - 1) <= 0.25))})"
                )


if __name__ == "__main__":
    main()
