"""A virtual robot and laser tracker: true tables, pose sampling, measurements.

The paper's experiment in simulation: a "true" robot is the nominal MD-H table
plus known parameter errors (by default the paper's Table 5, :mod:`.truth`); the
controller reports joint values; the tracker measures the target-sphere centre
with Gaussian noise of 0.01 mm per axis (notes on the paper, item 6;
:mod:`.measuring`). :mod:`.cell` adds what a real cell does to the data: a
tracker frame, a 6-DoF probe, missing cells, outliers.

Table 5's errors alone give about 2-3 mm mean error before calibration over
the workspace, not the paper's 5.78 mm (notes, item 3): the measured errors of
the paper also held non-geometric sources. The simulator does not inflate them.
"""

from __future__ import annotations

from ..analysis.sampling import pose_constraints, sample_poses
from .cell import corrupt, hide_cells, in_tracker_frame, tracker_position, tracker_transform, with_orientations
from .measuring import Experiment, JointEffects, simulate_experiment, simulate_measurements
from .truth import PAPER_TABLE5_MM_DEG, load_errors, true_table

__all__ = [
    "PAPER_TABLE5_MM_DEG",
    "Experiment",
    "JointEffects",
    "corrupt",
    "hide_cells",
    "in_tracker_frame",
    "load_errors",
    "pose_constraints",
    "sample_poses",
    "simulate_experiment",
    "simulate_measurements",
    "tracker_position",
    "tracker_transform",
    "true_table",
    "with_orientations",
]
