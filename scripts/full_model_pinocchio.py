"""The full model of a calibration in Pinocchio: ``framesForwardKinematics`` at ``q + dq``.

A URDF holds no joint deflection (compliance, gravity) and no joint scale. A script that
wants mdhcal's full model in Pinocchio builds the model of the corrected MD-H table (the
physical geometry, unloaded) and places it at the deflected joints ``q + dq(q, payload)``::

    calibration = mdhcal.load_calibration("calib/calibration.yaml")
    dq = calibration.joint_deflection(q, payload_kg=105.0)        # [rad or m per joint]
    pin.framesForwardKinematics(model, data, q + dq)              # model: corrected table's URDF
    data.oMf[flange] == calibration.flange_pose(q, payload_kg=105.0)

Run: ``python scripts/full_model_pinocchio.py calib/calibration.yaml --payload-kg 105``.
It prints the largest difference between the two over random joint values within the limits.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin

import mdhcal
from mdhcal.model.urdf import FLANGE_FRAME
from mdhcal.model.urdf_layout import table_urdf_text
from mdhcal.units import MM_PER_M


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("calibration", type=Path, help="calibration.yaml")
    parser.add_argument("--payload-kg", type=float, default=0.0, help="payload [kg] (default 0)")
    parser.add_argument("--poses", type=int, default=100, help="random joint values to compare (default 100)")
    args = parser.parse_args()
    calibration = mdhcal.load_calibration(args.calibration)
    table = calibration.nominal_table
    text = table_urdf_text(calibration.corrected_table, calibration.target_offsets[0], nominal=table)
    with tempfile.TemporaryDirectory() as folder:
        urdf = Path(folder) / "physical.urdf"
        urdf.write_text(text, encoding="utf-8")
        model = pin.buildModelFromUrdf(str(urdf))
    data, flange = model.createData(), model.getFrameId(FLANGE_FRAME)
    low, high = np.maximum(table.lower_limits, -np.pi), np.minimum(table.upper_limits, np.pi)
    q = np.random.default_rng(0).uniform(low, high, (args.poses, table.n_joints))
    dq = calibration.joint_deflection(q, payload_kg=args.payload_kg)
    expected = calibration.flange_pose(q, payload_kg=args.payload_kg)
    worst = 0.0
    for qk, dqk, pose in zip(q, dq, expected, strict=True):
        pin.framesForwardKinematics(model, data, qk + dqk)
        worst = max(worst, float(np.linalg.norm(data.oMf[flange].translation - pose[:3, 3])))
    sag = np.linalg.norm(expected[:, :3, 3] - calibration.corrected_robot().flange_poses(q)[:, :3, 3], axis=1)
    print(f"{args.poses} poses at {args.payload_kg:g} kg: Pinocchio at q + dq vs flange_pose {worst * MM_PER_M:.2e} mm")
    print(f"the deflection moves the flange by up to {sag.max() * MM_PER_M:.3f} mm (mean {sag.mean() * MM_PER_M:.3f})")


if __name__ == "__main__":
    main()
