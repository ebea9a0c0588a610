"""What an update of a calibration changed: drift, changes, previous against updated (``mdhcal update``).

The update itself is :func:`mdhcal.calibration.update.update_calibration`, the
job :func:`mdhcal.workflow.update_run.update`; this
module judges it: the parameters that moved, the drift learnt since the
previous calibration, both calibrations on the new poses and on the held-out
ones.
"""

from __future__ import annotations

from pathlib import Path

from ..calibration import Calibration
from ..calibration.evaluation import calibration_residuals
from ..calibration.records import Comparison
from ..exceptions import InputError
from ..identification.metrics import compute_metrics
from ..identification.parameters import DEFLECTION_GROUPS, KINEMATIC
from ..identification.result import pose_errors
from ..measurements import MeasurementSet

__all__ = ["Comparison", "changes", "check_fit", "compare", "drift", "largest"]


def check_fit(previous: Calibration, previous_path: Path | None, data: MeasurementSet) -> None:
    """Raise when the new data cannot update ``previous`` (joints, spheres).

    Tracker-frame data are fine even for a base-frame calibration: the update
    registers the new tracker placement with the robot's parameters.
    """
    if data.n_joints != previous.nominal_table.n_joints or data.n_targets != len(previous.target_offsets):
        reason = (
            f"the data have {data.n_joints} joints and {data.n_targets} spheres, "
            f"{previous_path.name if previous_path is not None else 'the calibration'} "
            f"{previous.nominal_table.n_joints} and {len(previous.target_offsets)}"
        )
        raise InputError(reason, path=data.source)


def changes(previous: Calibration, updated: Calibration) -> dict[str, float]:
    """Updated minus previous value of the robot's own parameters that moved [mm, deg, ...]."""
    before = dict(zip(previous.parameters.names, previous.values, strict=True))
    change = {
        p.name: float((v - before[p.name]) * p.to_display)
        for p, v in zip(updated.parameters, updated.values)
        if p.group in (KINEMATIC, *DEFLECTION_GROUPS) and p.name in before
    }
    return {name: c for name, c in change.items() if abs(c) > 1e-9}


def drift(calibration: Calibration) -> dict[str, float]:
    """The learnt drift of an updated calibration, per parameter [mm, deg, ...]."""
    parameters = calibration.parameters
    learnt = calibration.provenance.update.drift_learnt
    return {n: float(v * parameters.parameters[parameters.index(n)].to_display) for n, v in learnt.items()}


def compare(previous: Calibration, updated: Calibration, data: MeasurementSet) -> Comparison:
    """Both calibrations on ``data``; tracker-frame points go through the updated registration."""
    transform = updated.transform_tracker_to_base if data.frame == "tracker" else None
    before = pose_errors(calibration_residuals(previous, data, transform_tracker_to_base=transform))
    after = pose_errors(calibration_residuals(updated, data))
    return Comparison(len(after), compute_metrics(before), compute_metrics(after))


def largest(values: dict[str, float], k: int = 6) -> list[tuple[str, float]]:
    """The ``k`` entries of largest magnitude."""
    return sorted(values.items(), key=lambda item: -abs(item[1]))[:k]
