"""The JSON contract of an identification result, in mm and deg (``identify --json``, ``update --json``).

:func:`result_json` is a writer's form of :class:`IdentificationResult`::

    parameters (name -> {value, std, unit}), identified, held, unidentifiable
    (text), unidentifiable_directions ({held, names, coefficients} in mm and deg),
    rank, condition_number, iterations, method, converged, stop_reason, before, after, ...

The factors come from :mod:`mdhcal.units` and each parameter's display unit;
the result itself stays in SI.
"""

from __future__ import annotations

from ..identification.result import TRACKER_TO_BASE, IdentificationResult
from ..model.rotations import matrix_to_rpy
from ..units import DEG_PER_RAD, MM_PER_M


def tracker_to_base_json(result: IdentificationResult) -> dict | None:
    """The identified tracker-to-base transform: xyz_mm, rpy_deg (URDF) and their std; None for base-frame data."""
    std = result.transform_tracker_to_base_std()
    if std is None:
        return None
    transform = result.transform_tracker_to_base
    return {
        "xyz_mm": [float(v * MM_PER_M) for v in transform[:3, 3]],
        "rpy_deg": [float(v * DEG_PER_RAD) for v in matrix_to_rpy(transform[:3, :3])],
        "xyz_std_mm": [float(v * MM_PER_M) for v in std[:3]],
        "rpy_std_deg": [float(v * DEG_PER_RAD) for v in std[3:]],
        "maps": TRACKER_TO_BASE,
    }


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
        "converged": result.converged,
        "stop_reason": result.stop_reason.value,
        "variance_factor": result.variance_factor,
        "sigma_ratio": result.sigma_ratio,
        "noise_scale": result.noise_scale,
        "history": _history_json(result),
        "target_offsets_mm": _target_offsets_json(result),
        "frame": result.frame,
        "base_transform": tracker_to_base_json(result),
        "loss": result.loss,
        "outliers": [{"pose": pose, "residual_mm": float(residual * MM_PER_M)} for pose, residual in result.outliers],
        "outlier_level": result.outlier_level,
        "warnings": list(result.warnings),
        "problems": [finding.to_dict() for finding in result.problems()],
        "n_poses": len(result.pose_ids),
        "before": result.before.to_dict(),
        "after": result.after.to_dict(),
    }
