"""Issue 22's thermal acceptance over 10 seeds (slow): identified at 18-24 deg C, validated at 32 deg C.

Lengths at a hidden 8..15 ppm/K, joint offsets at up to +-20 urad/K, sigma 0.01 mm, 300 poses, the shipped
arm. The --select cv counts take minutes: scripts/bench_thermal.py prints them.
"""

from __future__ import annotations

import pytest

import mdhcal

DRIFT = {
    "temperature_range_c": (18.0, 24.0),
    "validation_temperature_c": 32.0,
    "thermal_lengths": (8e-6, 15e-6),
    "thermal_joints": 20e-6,
}


@pytest.mark.slow
def test_ten_seeds_at_32_c_within_0_03_mm_with_thermal_and_far_without():
    robot = mdhcal.load_robot()
    for seed in range(10):
        simulation = mdhcal.simulate(robot, 300, split=True, seed=seed, **DRIFT)
        given = {"target_offsets": simulation.target_offsets}
        with_thermal = mdhcal.calibrate(robot, simulation.data, params="kinematic,thermal", **given)
        without = mdhcal.calibrate(robot, simulation.data, **given)
        assert with_thermal.validation.after.total.rmse < 3e-5, seed
        assert without.validation.after.total.rmse > 3e-4, seed  # 0.38..0.76 mm: the drift of 8 to 14 K
