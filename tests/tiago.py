"""Test harness: the TIAGo motion-capture data set (FIGAROH's public benchmark) in ``tests/data/tiago``.

The tests' own copy of the protocol that ``scripts/benchmark_tiago.py`` prints
(tests never import scripts): identify on the 2021-11-30 set (37 poses, 4
markers), validate on the 2021-11-26 set (62 poses) with the 11-30
registration; the measurement frame and marker offsets are identified.
"""

from __future__ import annotations

import csv
from dataclasses import replace
from pathlib import Path

import numpy as np

from mdhcal import MdhRobot, load_measurements
from mdhcal.identification.parameters import ParameterSet, base_parameters, kinematic_parameter, target_parameters
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify, residuals_in_base
from mdhcal.measurements import MeasurementSet
from mdhcal.model.extract import MdhExtraction, extract_mdh
from mdhcal.units import DEG, MM

DATA = Path(__file__).resolve().parent / "data" / "tiago"
URDF = "tiago_48_schunk.urdf"
TRAIN = "qualisys_2021-11-30_static_postures.csv"
VALIDATION = "qualisys_2021-11-26_static_postures.csv"
BASE_FRAME, TIP_FRAME = "base_footprint", "wrist_ft_tool_link"
# Chosen by forward selection with 5-fold CV on 11-30 only (scripts/benchmark_tiago.py --select).
SELECTED = ("dalpha1", "dd6", "da4", "dbeta1", "da5")


def available() -> bool:
    """Whether the data files are present."""
    return (DATA / TRAIN).is_file() and (DATA / URDF).is_file()


def convert(source: Path, target: Path, joint_names: tuple[str, ...]) -> Path:
    """The published CSV (m, rad, no units in the names) as an mdhcal measurement CSV (tracker frame)."""
    with source.open(newline="") as stream:
        rows = list(csv.DictReader(stream))
    units = {name: "m" if name == "torso_lift_joint" else "rad" for name in joint_names}
    header = ["pose", *(f"{n}_{units[n]}" for n in joint_names)]
    header += [f"{a}{s}_m" for s in range(1, 5) for a in "xyz"] + ["sigma_mm"]
    with target.open("w", newline="") as stream:
        stream.write(f"# converted from {source.name}: markers BL, BR, TR, TL of one Qualisys body\n")
        stream.write("# frame: tracker\n")
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(header)
        for i, row in enumerate(rows):
            cells = [f"{source.stem[9:19]}-{i:02d}", *(row[n] for n in joint_names)]
            cells += [row[f"{a}{s}"] for s in range(1, 5) for a in "xyz"] + [row["marker_std_mm"]]
            writer.writerow(cells)
    return target


def load(work: Path) -> tuple[MdhExtraction, MdhRobot, MeasurementSet, MeasurementSet]:
    """Extracted MD-H model, nominal robot, identification and validation sets (CSVs written to ``work``).

    The robot reported torso_lift_joint = 0.350181 m, 0.18 mm past the URDF's
    0.35 m limit: the limits are widened by 1 mm / 0.1 deg so that the loader
    (which refuses values outside the limits) accepts the data as published.
    """
    extraction = extract_mdh(DATA / URDF, BASE_FRAME, TIP_FRAME)
    links = tuple(
        replace(link, q_min=link.q_min - margin, q_max=link.q_max + margin)
        for link in extraction.table.links
        for margin in [1.0 * MM if link.is_prismatic else 0.1 * DEG]
    )
    extraction = replace(extraction, table=replace(extraction.table, links=links))
    table = extraction.table
    train = load_measurements(convert(DATA / TRAIN, work / "train.csv", table.joint_names), table)
    check = load_measurements(convert(DATA / VALIDATION, work / "validation.csv", table.joint_names), table)
    return extraction, MdhRobot.from_table(table), train, check


def models(table) -> dict[str, ParameterSet]:
    """Parameter sets compared (registration = tracker transform + 4 marker offsets)."""
    registration = base_parameters() + target_parameters(4)
    offsets = ParameterSet(
        tuple(kinematic_parameter("d" if link.is_prismatic else "theta", i) for i, link in enumerate(table.links, 1))
    )
    kinematic = ParameterSet.kinematic(table)
    return {
        "registration only": registration,
        "joint offsets": offsets + registration,
        "cross-validated MD-H subset": offsets + kinematic.select(SELECTED) + registration,
    }


def evaluate(robot: MdhRobot, train: MeasurementSet, check: MeasurementSet, parameters: ParameterSet) -> dict:
    """Identify on ``train``, validate on ``check``: ``parameters`` (count), ``rmse``, ``max`` of marker BL [mm]."""
    result = identify(build_identification_problem(robot, train, parameters, frame="tracker"))
    residual = residuals_in_base(
        result.corrected_robot(robot), check, result.target_offsets, result.transform_tracker_to_base
    )
    marker_bl = np.linalg.norm(residual[:, 0], axis=1) / MM
    return {
        "parameters": len(result.free),
        "rmse": float(np.sqrt(np.mean(marker_bl**2))),
        "max": float(marker_bl.max()),
        "result": result,
    }
