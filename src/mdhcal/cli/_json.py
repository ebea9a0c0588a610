"""The JSON contract of an identification result, in mm and deg (``identify --json``, ``update --json``).

:func:`result_json` is a writer's form of :class:`IdentificationResult`::

    parameters (name -> {value, std, unit}), identified, held, unidentifiable
    (text), unidentifiable_directions ({held, names, coefficients} in mm and deg),
    rank, condition_number, iterations, method, converged, stop_reason, before, after, ...,
    orientation (a 6-DoF fit's, deg) and thermal (reference_temperature_c), None without them

The factors come from :mod:`mdhcal.units` and each parameter's display unit;
the result itself stays in SI.
"""

from __future__ import annotations

import numpy as np

from ..calibration.calibration import Calibration
from ..calibration.file_format.rigid import urdf_only_dict
from ..calibration.urdf_choice import urdf_only_accuracy
from ..identification.cross_validation import ModelChoice
from ..identification.result import IdentificationResult
from ..report.summary import orientation_mm_deg, thermal_mm_deg, tracker_to_base_mm_deg
from ..units import MM_PER_M


def _parameters_json(result: IdentificationResult) -> dict:
    """Identified name -> {value, std, unit} in its display unit (mm, deg, ...)."""
    params = {}
    for i, p in enumerate(result.parameters):
        if p.name in result.identified:
            f = p.to_display
            params[p.name] = {
                "value": float(result.values[i] * f),
                "std": float(result.std[i] * f),
                "unit": p.display_unit,
            }
    return params


def _history_json(result: IdentificationResult) -> list[dict]:
    """One entry per solver iteration, the residual RMS in mm."""
    return [
        {
            "iteration": h.iteration,
            "residual_rms_mm": h.residual_rms * MM_PER_M,
            "lambda": h.damping,
            "step_norm": h.step_norm,
            "accepted": h.accepted,
        }
        for h in result.history
    ]


def _target_offsets_json(result: IdentificationResult) -> list[dict]:
    """Per sphere: its offset in the flange frame and one-sigma, in mm."""
    return [
        {
            "sphere": s + 1,
            "xyz_mm": [float(v * MM_PER_M) for v in row],
            "std_mm": [float(v * MM_PER_M) for v in std],
        }
        for s, (row, std) in enumerate(zip(result.target_offsets, result.target_offsets_std()))
    ]


def result_json(result: IdentificationResult) -> dict:
    """The JSON contract of ``result``: a writer's form, in mm and deg, key order fixed."""
    return {
        "method": result.method,
        "parameters": _parameters_json(result),
        "identified": list(result.identified),
        "held": list(result.held),
        "unidentifiable": [str(d) for d in result.unidentifiable],
        "unidentifiable_directions": [
            {"held": d.held, "names": list(d.names), "coefficients": [float(c) for c in d.display_coefficients()]}
            for d in result.unidentifiable
        ],
        "individually_identifiable": list(result.individually_identifiable),
        "rank": result.rank,
        "n_parameters": len(result.parameters),
        "condition_number": float(result.condition_number),
        "iterations": result.iterations,
        "start_stride": result.start_stride,
        "converged": result.converged,
        "stop_reason": result.stop_reason.value,
        "variance_factor": result.variance_factor,
        "sigma_ratio": result.sigma_ratio,
        "noise_scale": result.noise_scale,
        "history": _history_json(result),
        "target_offsets_mm": _target_offsets_json(result),
        "frame": result.frame,
        "base_transform": tracker_to_base_mm_deg(result),
        "loss": result.loss,
        "outliers": [{"pose": pose, "residual_mm": float(residual * MM_PER_M)} for pose, residual in result.outliers],
        "outlier_level": result.outlier_level,
        "warnings": list(result.warnings),
        "problems": [finding.to_dict() for finding in result.problems()],
        "n_poses": len(result.pose_ids),
        "before": result.before.to_dict(),
        "after": result.after.to_dict(),
        "orientation": orientation_mm_deg(result),
        "thermal": thermal_mm_deg(result),
    }


def choice_dict(choice: ModelChoice, warning: str) -> dict:
    """The ``model_selection`` entry of ``identify --select cv --json`` (mm)."""
    return {
        "method": "cross-validation",
        "n_folds": len(choice.folds),
        "seed": choice.seed,
        "chosen": choice.best.name,
        "parameters": choice.best.parameters.names,
        "predicted_rmse_mm": _mm(choice.predicted_rmse),
        "candidates": [
            {
                "name": c.name,
                "family": c.family,
                "n_parameters": len(c.parameters),
                "cv_rmse_mm": _mm(c.cv_rmse),
                "cv_rmse_se_mm": _mm(c.cv_rmse_se),
                "fold_rmse_mm": [_mm(v) for v in c.fold_rmse],
                **({"failure": c.failure} if c.failure else {}),
            }
            for c in choice.candidates
        ],
        "sweeps": [{"joint": s.joint, "n_poses": len(s.poses)} for s in choice.sweeps],
        "stratified": choice.stratified,
        "extrapolation": warning or None,
    }


def urdf_only_json(calibration: Calibration) -> dict | None:
    """The ``urdf_only`` entry: what corrected.urdf carries (``rmse_mm``, ``payload_kg``, region, choice), and the
    full model's figure (the printed lines: :meth:`mdhcal.CalibrationRun.summary`)."""
    accuracy = urdf_only_accuracy(calibration)
    if accuracy is None:
        return None
    out = urdf_only_dict(accuracy.record, calibration.nominal_table, calibration.parameters)
    del out["errors"]
    return {**out, "full_model_rmse_mm": accuracy.full_rmse * MM_PER_M, "full_model_on": accuracy.full_on}


def _mm(value: float) -> float | None:
    return float(value * MM_PER_M) if np.isfinite(value) else None
