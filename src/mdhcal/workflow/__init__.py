"""The jobs a user runs, end to end, each one function with one frozen options type.

The last stage before the command line: it composes the stages before it
(model, measurements, identification, calibration, analysis, simulation,
report) into the jobs ``mdhcal`` runs, so that a script does with
``import mdhcal`` whatever a command does. Values are SI; errors are
:class:`mdhcal.MdhcalError` subclasses that name data, never flags.
"""

from __future__ import annotations

from .commands import Commands, CompensateOptions, compensate, load_targets
from .error_sensitivity import SensitivityOptions, sensitivity
from .planning import PlannedPoses, PlanOptions, plan_poses
from .simulating import SimulateOptions, Simulation, simulate
from .viewing import ViewOptions, view

__all__ = [
    "Commands",
    "CompensateOptions",
    "PlanOptions",
    "PlannedPoses",
    "SensitivityOptions",
    "SimulateOptions",
    "Simulation",
    "ViewOptions",
    "compensate",
    "load_targets",
    "plan_poses",
    "sensitivity",
    "simulate",
    "view",
]
