"""From data to parameters: the error vector, the Jacobian, the problem, the solvers, the result.

Build, then solve: :func:`build_identification_problem` returns the problem
(Jacobian, residual, scaling, names), :func:`identify` solves it.
"""

from __future__ import annotations

from .identifiability import Identifiability, UnidentifiableDirection, analyse
from .jacobian import identification_jacobian, predict_points
from .metrics import ErrorStats, Metrics, compute_metrics, improvement_percent
from .options import IdentificationOptions
from .parameter_spec import parameter_groups, select_parameters
from .parameters import Parameter, ParameterSet, apply_errors
from .problem import IdentificationProblem, build_identification_problem
from .result import IdentificationResult, identify, residuals_in_base
from .selection import Selection, forward_selection
from .solvers import StopReason
from .trust import Finding, check_points

__all__ = [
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
    "compute_metrics",
    "forward_selection",
    "identification_jacobian",
    "identify",
    "improvement_percent",
    "predict_points",
    "parameter_groups",
    "residuals_in_base",
    "select_parameters",
]
