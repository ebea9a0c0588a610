"""mdhcal: kinematic calibration of heavy-load industrial robots.

The data flow is the folder layout, one stage per subpackage; each stage
imports only from the stages before it::

    model -> measurements -> identification -> calibration -> analysis
          -> simulation -> report -> workflow -> cli

This module re-exports the names a script needs; everything else lives in its
stage (``mdhcal.model``, ``mdhcal.identification``, ...).
"""

from __future__ import annotations

from ._lazy import lazy_names


from ._version import __version__

# Each public name and the module it comes from, imported on first use: ``import mdhcal`` (and so
# ``mdhcal --help``) loads neither numpy nor Pinocchio; ``mdhcal.calibrate`` loads the stages it needs.
_STAGES = ("model", "measurements", "identification", "calibration", "analysis", "simulation", "report", "workflow")
_HOMES = {
    "CompensationError": "exceptions",
    "IdentificationError": "exceptions",
    "InputError": "exceptions",
    "MdhcalError": "exceptions",
    "ModelError": "exceptions",
    "UntrustedResult": "exceptions",
    "MdhLink": "model",
    "MdhRobot": "model",
    "MdhTable": "model",
    "Robot": "model",
    "extract_mdh": "model",
    "load_mdh_yaml": "model",
    "save_mdh_yaml": "model",
    "table_to_urdf": "model",
    "load_robot": "model.loading",
    "default_model_path": "resources",
    "load_default_table": "resources",
    "MeasurementSet": "measurements",
    "load_measurements": "measurements",
    "save_measurements": "measurements",
    "IdentificationResult": "identification",
    "ParameterSet": "identification",
    "build_identification_problem": "identification",
    "compute_metrics": "identification",
    "identify": "identification",
    "Calibration": "calibration",
    "corrected_joint_commands": "calibration",
    "evaluate": "calibration",
    "export_calibration": "calibration",
    "load_calibration": "calibration",
    "export_urdf": "calibration",
    "update_calibration": "calibration",
    "CalibrationOptions": "workflow",
    "CalibrationRun": "workflow",
    "calibrate": "workflow",
    "validate": "workflow",
    "compensate": "workflow",
    "demo": "workflow",
    "load_targets": "workflow",
    "plan_poses": "workflow",
    "sensitivity": "workflow",
    "simulate": "workflow",
    "update": "workflow",
    "view": "workflow",
}


__getattr__, __dir__ = lazy_names(__name__, _HOMES, globals(), _STAGES)


__all__ = [
    # the jobs (api-jobs)
    "compensate",
    "demo",
    "load_targets",
    "plan_poses",
    "sensitivity",
    "simulate",
    "update",
    "view",
    # the stages
    "Calibration",
    "CalibrationOptions",
    "CalibrationRun",
    "CompensationError",
    "IdentificationError",
    "IdentificationResult",
    "InputError",
    "MdhLink",
    "MdhRobot",
    "MdhTable",
    "MdhcalError",
    "MeasurementSet",
    "ModelError",
    "ParameterSet",
    "Robot",
    "UntrustedResult",
    "build_identification_problem",
    "calibrate",
    "compute_metrics",
    "corrected_joint_commands",
    "default_model_path",
    "evaluate",
    "export_calibration",
    "export_urdf",
    "extract_mdh",
    "identify",
    "load_calibration",
    "load_default_table",
    "load_mdh_yaml",
    "load_measurements",
    "load_robot",
    "save_mdh_yaml",
    "save_measurements",
    "table_to_urdf",
    "update_calibration",
    "validate",
    "__version__",
]
