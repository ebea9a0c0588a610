"""What an update of a calibration changed: drift, changes, previous against updated (``mdhcal update``).

The update itself is :func:`mdhcal.calibration.update.update_calibration`, the
job :func:`mdhcal.workflow.update_run.update`; this
module judges it: the parameters that moved, the drift learnt since the
previous calibration, both calibrations on the new poses and on the held-out
ones, and the report's section that says so.
"""

from __future__ import annotations

import html
from pathlib import Path
from typing import TYPE_CHECKING

from ..calibration import Calibration
from ..calibration.evaluation import calibration_residuals
from ..calibration.records import Comparison, ParentRecord
from ..exceptions import InputError
from ..identification.metrics import compute_metrics
from ..identification.parameters import DEFLECTION_GROUPS, KINEMATIC
from ..identification.result import pose_errors
from ..measurements import MeasurementSet
from ..units import MM_PER_M

if TYPE_CHECKING:
    from .update_run import UpdateRun

__all__ = ["Comparison", "changes", "check_fit", "compare", "drift", "largest", "update_report_html"]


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


def update_report_html(outcome: UpdateRun, previous_path: Path | None) -> str:
    """The report's update section: parent, learnt drift, changes, previous against updated."""
    parent = outcome.calibration.provenance.parent or ParentRecord(None)
    units = {p.name: p.display_unit for p in outcome.calibration.parameters}
    rows = [
        f"<tr><td>{html.escape(n)}</td><td>{outcome.drift.get(n, 0.0):.4g}</td><td>{c:+.4g}</td>"
        f"<td>{html.escape(units[n])}</td></tr>"
        for n, c in outcome.changes.items()
    ]
    lines = [
        f"<p>Previous calibration: {html.escape(str(previous_path))} (created {html.escape(str(parent.created))}"
        f", sha256 {html.escape(str(parent.sha256 or ''))[:12]}...), updated with {outcome.n_poses} new poses. "
        "The previous values and covariance are the prior; the drift since is learnt from the new poses.</p>",
        *(
            f'<p class="verdict warn"><b>Not trustworthy</b> (written on request): {html.escape(f.message)}</p>'
            for f in outcome.beyond_prior
        ),
    ]
    compared = (("the update poses (fit)", outcome.on_new), ("the validation poses", outcome.on_validation))
    for label, comparison in compared:
        if comparison is not None:
            lines.append(
                f"<p>Comprehensive RMSE on {label}: previous {comparison.previous.total.rmse * MM_PER_M:.4f} mm, "
                f"updated {comparison.updated.total.rmse * MM_PER_M:.4f} mm ({comparison.n_points} points).</p>"
            )
    lines.append(
        "<table><tr><th>parameter</th><th>drift learnt (1 sigma)</th><th>change</th><th>unit</th></tr>"
        + "".join(rows)
        + "</table>"
    )
    return "<div>" + "\n".join(lines) + "</div>"


def largest(values: dict[str, float], k: int = 6) -> list[tuple[str, float]]:
    """The ``k`` entries of largest magnitude."""
    return sorted(values.items(), key=lambda item: -abs(item[1]))[:k]
