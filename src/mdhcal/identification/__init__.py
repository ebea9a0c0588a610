"""From data to parameters: the error vector, the Jacobian, the problem, the solvers, the result.

Build, then solve: :func:`build_identification_problem` returns the problem
(Jacobian, residual, scaling, names), :func:`identify` solves it.
"""

from __future__ import annotations

from .cross_validation import Candidate, ModelChoice, choose_model, gravity_joints, model_families
from .deflection import (
    combined_payload_com,
    deflection_function,
    gravity_descriptions,
    joint_deflection,
    payload_com_estimates,
)
from .folds import make_folds
from .harmonic import HARMONIC_TERMS, harmonic_columns, harmonic_deflection, harmonic_terms, independent_harmonics
from .identifiability import RANK_RTOL, Identifiability, UnidentifiableDirection, analyse
from .jacobian import identification_jacobian, predict_points
from .metrics import ErrorStats, Metrics, compute_metrics, format_table6, format_table7, improvement_percent
from .options import IdentificationOptions
from .orientation import OrientationObservations, orientation_residuals
from .parameter_spec import parameter_groups, select_parameters
from .parameters import (
    BASE,
    COMPLIANCE,
    DEFLECTION_GROUPS,
    GRAVITY,
    HARMONIC,
    KINEMATIC,
    SCALE,
    TARGET,
    THERMAL,
    Parameter,
    ParameterSet,
    apply_errors,
    base_parameters,
    parameter_from_name,
    parameter_misfit,
    target_parameters,
)
from .problem import DEFAULT_PRIOR, DEFAULT_SIGMA, IdentificationProblem, build_identification_problem
from .result import (
    TRACKER_TO_BASE,
    IdentificationResult,
    identify,
    pose_errors,
    residuals_in_base,
    result_from_solution,
)
from .robust import outlier_level_text
from .selection import Selection, forward_selection
from .solvers import StopReason, refine_start, solve
from .thermal import (
    ThermalModel,
    has_thermal,
    reference_of,
    temperature_note,
    temperature_per_joint,
    thermal_family,
    thermal_model,
    thermal_parameters,
    thermal_reference,
)
from .trust import BAD_ROW, FRAME, Finding, check_points, reach

__all__ = [
    "OrientationObservations",
    "orientation_residuals",
    "ErrorStats",
    "Finding",
    "IdentificationOptions",
    "IdentificationProblem",
    "IdentificationResult",
    "Identifiability",
    "Metrics",
    "Parameter",
    "ParameterSet",
    "Selection",
    "StopReason",
    "UnidentifiableDirection",
    "analyse",
    "apply_errors",
    "build_identification_problem",
    "check_points",
    "reach",
    "compute_metrics",
    "forward_selection",
    "identification_jacobian",
    "identify",
    "improvement_percent",
    "predict_points",
    "parameter_groups",
    "residuals_in_base",
    "select_parameters",
    # used by the later stages
    "result_from_solution",
    "BAD_ROW",
    "BASE",
    "COMPLIANCE",
    "Candidate",
    "DEFAULT_PRIOR",
    "DEFAULT_SIGMA",
    "DEFLECTION_GROUPS",
    "FRAME",
    "GRAVITY",
    "HARMONIC",
    "HARMONIC_TERMS",
    "KINEMATIC",
    "ModelChoice",
    "RANK_RTOL",
    "SCALE",
    "TARGET",
    "TRACKER_TO_BASE",
    "base_parameters",
    "choose_model",
    "combined_payload_com",
    "deflection_function",
    "format_table6",
    "format_table7",
    "gravity_descriptions",
    "gravity_joints",
    "harmonic_columns",
    "harmonic_deflection",
    "harmonic_terms",
    "independent_harmonics",
    "joint_deflection",
    "make_folds",
    "model_families",
    "outlier_level_text",
    "parameter_from_name",
    "parameter_misfit",
    "payload_com_estimates",
    "pose_errors",
    "refine_start",
    "solve",
    "target_parameters",
    # the thermal group (:mod:`.thermal`)
    "THERMAL",
    "ThermalModel",
    "has_thermal",
    "reference_of",
    "temperature_note",
    "temperature_per_joint",
    "thermal_family",
    "thermal_model",
    "thermal_parameters",
    "thermal_reference",
]
