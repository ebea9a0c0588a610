"""Judging poses: sensitivity of the measured point to each error (Table 8), and pose planning."""

from __future__ import annotations

from .candidates import candidate_pool
from .information import pool_information
from .planning import PosePlan, plan_poses
from .sampling import flange_dexterity, pose_constraints, sample_poses
from .sensitivity import Sensitivity, check_paper_claim, compute_sensitivity, format_ranking, format_table8, table8_rows
from .table8 import ANGLE_UNIT, LENGTH_UNIT, compact_names
from .working import working_criterion

__all__ = [
    "PosePlan",
    "Sensitivity",
    "candidate_pool",
    "compute_sensitivity",
    "plan_poses",
    # used by the later stages
    "ANGLE_UNIT",
    "LENGTH_UNIT",
    "check_paper_claim",
    "compact_names",
    "flange_dexterity",
    "format_ranking",
    "format_table8",
    "pool_information",
    "pose_constraints",
    "sample_poses",
    "table8_rows",
    "working_criterion",
]
