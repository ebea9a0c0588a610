"""Judging poses: sensitivity of the measured point to each error (Table 8), and pose planning."""

from __future__ import annotations

from .._lazy import lazy_names

# Each exported name and its module, imported on first use (PEP 562): a command loads the modules it
# needs, not the whole stage (issue 24: identify on 50 poses at most 3x `import pinocchio`).
_HOMES = {
    "candidate_pool": "candidates",
    "pool_information": "information",
    "PosePlan": "planning",
    "plan_poses": "planning",
    "flange_dexterity": "sampling",
    "pose_constraints": "sampling",
    "sample_poses": "sampling",
    "Sensitivity": "sensitivity",
    "check_paper_claim": "sensitivity",
    "compute_sensitivity": "sensitivity",
    "format_ranking": "sensitivity",
    "format_table8": "sensitivity",
    "table8_rows": "sensitivity",
    "ANGLE_UNIT": "table8",
    "LENGTH_UNIT": "table8",
    "compact_names": "table8",
    "working_criterion": "working",
}

__getattr__, __dir__ = lazy_names(__name__, _HOMES, globals())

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
