"""Judging poses: sensitivity of the measured point to each error (Table 8), and pose planning."""

from __future__ import annotations

from .candidates import candidate_pool
from .planning import PosePlan, plan_poses
from .sensitivity import Sensitivity, compute_sensitivity

__all__ = ["PosePlan", "Sensitivity", "candidate_pool", "compute_sensitivity", "plan_poses"]
