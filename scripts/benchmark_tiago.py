"""Real data: TIAGo motion capture, FIGAROH's public benchmark, side by side.

    python scripts/benchmark_tiago.py            # the fixed models and `identify --select cv` (about 30 s)
    python scripts/benchmark_tiago.py --select   # also print the cross-validated choice of the library
    python scripts/benchmark_tiago.py --write-csv tiago  # the CLI's inputs (see the README session), then exit

Protocol (FIGAROH's): identify on the 2021-11-30 set (37 poses), validate on
the 2021-11-26 set (62 poses, another day), position of marker BL. The
measurement frame (a Qualisys body on the robot base) and the marker offsets
are unknown and identified; the validation uses the transform and offsets
identified on 11-30, nothing is refitted. mdhcal uses all 4 markers (each
with its own identified offset) to identify, and reports marker BL for the
comparison and all markers beside it.

The "cross-validated" model's parameters were chosen by forward selection with
5-fold cross-validation on the 11-30 set only (``--select`` re-runs it); the
11-26 validation set played no part in choosing them. The last row runs the
command line, ``mdhcal identify --select cv`` on the 11-30 CSV (the model
chosen by cross-validation among the families and their forward subsets: on
TIAGo, MD-H errors plus a few of the gravity columns of arm_2 to arm_7, the
joints whose axis is off gravity), and scores its calibration.yaml on marker
BL of 11-26 the same way.
"""

from __future__ import annotations

import argparse
import csv
import shutil
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "tiago"  # copied from ../shared/data/tiago
URDF = "tiago_48_schunk.urdf"
TRAIN = "qualisys_2021-11-30_static_postures.csv"
VALIDATION = "qualisys_2021-11-26_static_postures.csv"
BASE_FRAME, TIP_FRAME = "base_footprint", "wrist_ft_tool_link"

FIGAROH = [  # from ../shared/data/tiago/README.md (FIGAROH 1.0.2 on these files)
    ("FIGAROH: joint offsets + base + tool", 14, 2.88, 4.23, None, 11.95),
    ("FIGAROH: full joint placements + base + tool", 30, 1.68, 3.22, None, 12.23),
]
# Chosen by `--select` (forward selection, 5-fold CV on 11-30 only), on top of the joint offsets.
SELECTED = ("dalpha1", "dd6", "da4", "dbeta1", "da5")


def data_dir(path: str | Path | None = None) -> Path:
    return Path(path) if path is not None else DATA


def convert(source: Path, target: Path, joint_names: tuple[str, ...], markers: int = 4) -> Path:
    """The published CSV (m, rad, no units in the names) as an mdhcal measurement CSV.

    With ``markers=1`` the cells of BR, TR and TL are left empty (not seen): the
    file then scores marker BL alone, as the benchmark does, through ``mdhcal validate``.
    """
    with source.open(newline="") as stream:
        rows = list(csv.DictReader(stream))
    units = {name: "m" if name == "torso_lift_joint" else "rad" for name in joint_names}
    header = ["pose", *(f"{n}_{units[n]}" for n in joint_names)]
    header += [f"{a}{s}_m" for s in range(1, 5) for a in "xyz"] + ["sigma_mm"]
    with target.open("w", newline="") as stream:
        seen = "markers BL, BR, TR, TL" if markers == 4 else "marker BL (BR, TR, TL left empty)"
        stream.write(f"# converted from {source.name}: {seen} of one Qualisys body\n")
        stream.write("# frame: tracker\n")
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(header)
        for i, row in enumerate(rows):
            cells = [f"{source.stem[9:19]}-{i:02d}", *(row[n] for n in joint_names)]
            cells += [row[f"{a}{s}"] if s <= markers else "" for s in range(1, 5) for a in "xyz"]
            cells.append(row["marker_std_mm"])
            writer.writerow(cells)
    return target


def converted_name(source: str) -> str:
    """``qualisys_2021-11-30_static_postures.csv`` -> ``tiago_2021-11-30.csv``."""
    return f"tiago_{Path(source).stem[9:19]}.csv"


def write_csv(target: Path, directory: Path | None = None) -> list[Path]:
    """Both measurement sets as mdhcal CSVs and a copy of the URDF, in ``target``: the CLI's inputs."""
    from mdhcal.model.extract import extract_mdh

    directory = data_dir(directory)
    joint_names = extract_mdh(directory / URDF, BASE_FRAME, TIP_FRAME).table.joint_names
    target.mkdir(parents=True, exist_ok=True)
    written = [convert(directory / name, target / converted_name(name), joint_names) for name in (TRAIN, VALIDATION)]
    written.append(Path(shutil.copyfile(directory / URDF, target / URDF)))
    marker_bl = target / converted_name(VALIDATION).replace(".csv", "_BL.csv")
    written.append(convert(directory / VALIDATION, marker_bl, joint_names, markers=1))
    return written


def load(directory: Path | None = None):
    """Extracted MD-H model, nominal robot and both measurement sets."""
    from mdhcal import MdhRobot, load_measurements
    from mdhcal.model.extract import extract_mdh

    directory = data_dir(directory)
    extraction = extract_mdh(directory / URDF, BASE_FRAME, TIP_FRAME)
    # The robot reported torso_lift_joint = 0.350181 m, 0.18 mm past the URDF's 0.35 m
    # limit: widen the limits by 1 mm / 0.1 deg so the loader (which refuses values
    # outside the limits) accepts the data as published.
    links = tuple(
        replace(link, q_min=link.q_min - margin, q_max=link.q_max + margin)
        for link in extraction.table.links
        for margin in [1e-3 if link.is_prismatic else np.radians(0.1)]
    )
    extraction = replace(extraction, table=replace(extraction.table, links=links))
    table = extraction.table
    work = Path(tempfile.mkdtemp(prefix="mdhcal-tiago-"))
    train = load_measurements(convert(directory / TRAIN, work / "train.csv", table.joint_names), table)
    check = load_measurements(convert(directory / VALIDATION, work / "validation.csv", table.joint_names), table)
    return extraction, MdhRobot.from_table(table), train, check


def models(table) -> dict[str, object]:
    """Parameter sets compared (registration = tracker transform + 4 marker offsets)."""
    from mdhcal.identification.parameters import ParameterSet, base_parameters, kinematic_parameter, target_parameters

    registration = base_parameters() + target_parameters(4)
    offsets = ParameterSet(
        tuple(kinematic_parameter("d" if link.is_prismatic else "theta", i) for i, link in enumerate(table.links, 1))
    )
    kinematic = ParameterSet.kinematic(table)
    return {
        "mdhcal: registration only": registration,
        "mdhcal: joint offsets": offsets + registration,
        "mdhcal: full MD-H (rank-reduced)": kinematic + registration,
        "mdhcal: cross-validated MD-H subset": offsets + kinematic.select(SELECTED) + registration,
    }


def evaluate(robot, train, check, parameters) -> dict[str, float]:
    """Identify on ``train``, validate on ``check``: numbers in mm."""
    from mdhcal.identification.problem import build_identification_problem
    from mdhcal.identification.result import identify, residuals_in_base

    result = identify(build_identification_problem(robot, train, parameters, frame="tracker"))
    residual = residuals_in_base(
        result.corrected_robot(robot), check, result.target_offsets, result.transform_tracker_to_base
    )
    marker_bl = np.linalg.norm(residual[:, 0], axis=1) * 1e3
    every = np.linalg.norm(residual.reshape(-1, 3), axis=1) * 1e3
    fit = np.linalg.norm(result.residuals_after[:, 0], axis=1) * 1e3
    return {
        "parameters": len(result.free),
        "fit_rmse": float(np.sqrt(np.mean(fit**2))),
        "rmse": float(np.sqrt(np.mean(marker_bl**2))),
        "mean": float(marker_bl.mean()),
        "max": float(marker_bl.max()),
        "rmse_all_markers": float(np.sqrt(np.mean(every**2))),
        "result": result,
    }


def select(robot, train) -> tuple[str, ...]:
    """Re-run the cross-validated choice of MD-H errors on the identification set (geometric family only)."""
    from mdhcal.identification.cross_validation import choose_model, joint_offsets

    geometric = models(robot.table)["mdhcal: full MD-H (rank-reduced)"]
    choice = choose_model(
        robot,
        train,
        geometric,
        frame="tracker",
        progress=lambda c: print(
            f"  {c.name:32s} {len(c.parameters):3d} parameters, CV RMSE {c.cv_rmse * 1e3:.3f} mm", flush=True
        ),
    )
    offsets = joint_offsets(robot).names
    return tuple(p.name for p in choice.best.parameters if p.group == "kinematic" and p.name not in offsets)


def through_the_cli(directory: Path | None, train, check) -> dict[str, float]:
    """``mdhcal identify --select cv`` on the 11-30 CSV; its calibration.yaml scored as :func:`evaluate` does."""
    import contextlib
    import io
    import json

    from mdhcal.calibration.files import load_calibration
    from mdhcal.cli import main as mdhcal_main

    work = Path(tempfile.mkdtemp(prefix="mdhcal-tiago-cli-"))
    train_csv, _, urdf, _ = write_csv(work, directory)
    argv = [
        "identify",
        "--urdf",
        str(urdf),
        "--base-frame",
        BASE_FRAME,
        "--tip-frame",
        TIP_FRAME,
        "--data",
        str(train_csv),
        "--out",
        str(work / "calib"),
        "--limit-margin-mm",
        "1",
        "--select",
        "cv",
        "--no-report",
        "--json",
        "-q",
    ]
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(io.StringIO()):
        if mdhcal_main(argv) != 0:
            raise SystemExit("mdhcal identify --select cv failed: " + " ".join(argv))
    payload = json.loads(stdout.getvalue())
    calibration = load_calibration(work / "calib" / "calibration.yaml")
    marker_bl = np.linalg.norm(calibration.residuals(check)[:, 0], axis=1) * 1e3
    every = np.linalg.norm(calibration.residuals(check).reshape(-1, 3), axis=1) * 1e3
    fit = np.linalg.norm(calibration.residuals(train)[:, 0], axis=1) * 1e3
    return {
        "parameters": len(payload["identified"]),
        "fit_rmse": float(np.sqrt(np.mean(fit**2))),
        "rmse": float(np.sqrt(np.mean(marker_bl**2))),
        "mean": float(marker_bl.mean()),
        "max": float(marker_bl.max()),
        "rmse_all_markers": float(np.sqrt(np.mean(every**2))),
        "chosen": payload["model_selection"]["chosen"],
        "predicted": payload["model_selection"]["predicted_rmse_mm"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--select", action="store_true", help="re-run the cross-validated parameter selection")
    parser.add_argument("--data", help="folder with the TIAGo files (default tests/data/tiago)")
    parser.add_argument("--out", help="write the corrected TIAGo URDF of the selected model here")
    parser.add_argument(
        "--write-csv",
        metavar="DIR",
        help=f"write {converted_name(TRAIN)}, {converted_name(VALIDATION)} (mdhcal measurement CSVs), "
        f"a copy of {URDF} and the validation set with marker BL alone into DIR, "
        "then exit",
    )
    args = parser.parse_args()
    if args.write_csv:
        for path in write_csv(Path(args.write_csv), args.data):
            print(f"wrote {path}")
        return
    extraction, robot, train, check = load(args.data)
    if args.select:
        print("forward selection (5-fold CV on 11-30):")
        print("  selected:", ", ".join(select(robot, train)))
    columns = (
        ("params", 6),
        ("fit RMSE", 9),
        ("val RMSE", 9),
        ("val mean", 9),
        ("val max", 8),
        ("val RMSE, 4 markers", 20),
    )
    print(f"\n{'model':48s} " + " ".join(f"{title:>{width}s}" for title, width in columns))
    for name, count, fit, rmse, _mean, worst in FIGAROH:
        print(f"{name:48s} {count:6d} {fit:9.2f} {rmse:9.2f} {'-':>9s} {worst:8.2f} {'-':>20s}")
    last = None
    for name, parameters in models(robot.table).items():
        row = evaluate(robot, train, check, parameters)
        last = row
        print(
            f"{name:48s} {row['parameters']:6d} {row['fit_rmse']:9.2f} {row['rmse']:9.2f} {row['mean']:9.2f}"
            f" {row['max']:8.2f} {row['rmse_all_markers']:20.2f}"
        )
    cli = through_the_cli(args.data, train, check)
    print(
        f"{'mdhcal identify --select cv (CLI)':48s} {cli['parameters']:6d} {cli['fit_rmse']:9.2f} {cli['rmse']:9.2f} "
        f"{cli['mean']:9.2f} {cli['max']:8.2f} {cli['rmse_all_markers']:20.2f}"
    )
    print(f"  chosen by 5-fold CV on 11-30: {cli['chosen']}; its CV RMSE (all markers) {cli['predicted']:.2f} mm")
    print(
        "\nmm; validation = marker BL on the 62 poses of 11-26 with the 11-30 registration; "
        "params = parameters estimated (after the rank analysis)"
    )
    if args.out:
        from mdhcal.model.urdf_correction import corrected_urdf_xml

        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        text = corrected_urdf_xml(data_dir(args.data) / URDF, extraction, last["result"].corrected_table)
        (out / "tiago_corrected.urdf").write_text(text)
        print(f"wrote {out / 'tiago_corrected.urdf'}")


if __name__ == "__main__":
    main()
