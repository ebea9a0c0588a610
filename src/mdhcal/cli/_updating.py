"""``mdhcal update`` as a function: a few new poses refresh an old calibration (mdhcal.calibration.update)."""

from __future__ import annotations

import html
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from ..calibration.calibration import Calibration
from ..calibration.evaluation import Evaluation, calibration_residuals, evaluate
from ..calibration.files import export_calibration
from ..calibration.records import Comparison, ParentRecord, ValidationRecord
from ..calibration.update import changes_beyond_prior, check_prior_covariance, update_calibration, update_problem
from ..exceptions import IdentificationError, InputError
from ..identification.metrics import compute_metrics
from ..identification.parameters import DEFLECTION_GROUPS, KINEMATIC
from ..identification.result import IdentificationResult, pose_errors
from ..identification.trust import Finding
from ..measurements import MeasurementSet
from ..units import MM_PER_M
from ._identification import corrected_urdf_text, report_source, write_identification_report
from ._outputs import prepare_set, text_sha256, write_set
from ._trust import refuse_impossible_points, refuse_untrusted

Progress = Callable[[str], None]


def _silent(_: str) -> None:
    pass


@dataclass(frozen=True, eq=False)
class UpdateOutcome:
    """What :func:`run_update` did.

    Attributes:
        result: The identification of the update.
        calibration: The new calibration, as written (its ``parent`` is the previous file).
        drift: Learnt one-sigma drift per parameter since the previous calibration [mm, deg, ...].
        changes: New minus previous value of each parameter that moved [mm, deg, ...].
        on_new: Previous against updated calibration on the update poses (the fit).
        on_validation: The same on the validation rows, or None.
        validation: Nominal against updated model on the validation rows, or None.
        n_poses: Number of update poses.
        files: Kind -> written path.
        beyond_prior: Parameters that moved far beyond their prior (written with ``accept_untrusted``).
        notes: Remarks for the user (leftovers of an interrupted run, an earlier set replaced).
    """

    result: IdentificationResult
    calibration: Calibration
    drift: dict[str, float]
    changes: dict[str, float]
    on_new: Comparison
    on_validation: Comparison | None
    validation: Evaluation | None
    n_poses: int
    files: dict[str, Path]
    beyond_prior: tuple[Finding, ...] = ()
    notes: tuple[str, ...] = ()


def run_update(
    previous: Calibration,
    previous_path: str | Path,
    data: MeasurementSet,
    out_dir: str | Path,
    *,
    method: str = "damped",
    loss: str = "linear",
    report: bool = True,
    accept_untrusted: bool = False,
    progress: Progress = _silent,
    data_text: str | None = None,
) -> UpdateOutcome:
    """Update ``previous`` with the identification rows of ``data``; write the new calibration.

    Rows whose ``set`` is ``validation`` are held out and compared. Writes
    ``calibration.yaml`` (its ``parent`` records the previous file's hash and
    date), ``corrected.mdh.yaml``, ``corrected.urdf`` and ``report.html``: one
    set that replaces ``out_dir`` when complete (:mod:`._outputs`).
    ``data_text``: the data's text when it came from standard input (its hash).

    For tracker-frame data the tracker is registered afresh; the previous
    calibration is then judged through the new registration, so that the
    comparison shows the change of the robot, not of the tracker.

    The update is refused (nothing written) when the points cannot be the arm's,
    and, unless ``accept_untrusted``, when it is not trustworthy: the result's
    problems (rank far below the model's, no convergence, residuals far above
    sigma) or a parameter moved far beyond its prior (another arm).

    Raises:
        MdhcalError: when the data do not fit the calibration or the update cannot be done or is refused.
    """
    out, previous_path = Path(out_dir), Path(previous_path)
    notes = prepare_set(out, [data.source, previous_path])
    _check_fit(previous, previous_path, data)
    ident, validation = data.split()
    if len(ident) == 0:
        raise InputError("no update rows (every row is in the validation set)", path=data.source, field="set")
    progress(f"updating {previous_path.name} with {len(ident)} new poses ({method}, {loss} loss)")
    result, raw = _update(previous, previous_path, ident, method, loss)
    beyond = changes_beyond_prior(previous, raw)
    notes = list(notes)
    refuse_untrusted(beyond + result.problems(), ident, accept_untrusted, notes)  # a drift beyond the prior first
    records = {
        "data_path": data.source,
        "data_sha256": text_sha256(data_text),
        "payload_com": raw.payload_com,
        "parent": raw.provenance.parent,
        "update": raw.provenance.update,
        "warnings": tuple(f"not trustworthy: {f.message}" for f in beyond),
    }
    calibration = Calibration.from_result(result, **records)
    on_new = compare(previous, calibration, ident)
    on_validation, evaluation = None, None
    if len(validation):
        progress(f"comparing on {len(validation)} held-out poses")
        on_validation, evaluation = compare(previous, calibration, validation), evaluate(validation, calibration)
        record = ValidationRecord.of(
            len(validation), len(evaluation.labels), evaluation.before, evaluation.after, previous=on_validation
        )
        calibration = Calibration.from_result(result, **records, validation=record)
    drift, changes = _drift(calibration), _changes(previous, calibration)
    progress(f"exporting the updated calibration to {out}")
    outcome = UpdateOutcome(
        result, calibration, drift, changes, on_new, on_validation, evaluation, len(ident), {}, beyond
    )

    def write(folder: Path, run_id: str) -> dict[str, Path]:
        files = export_calibration(calibration, folder, urdf_text=corrected_urdf_text(None, calibration), run_id=run_id)
        if report:
            progress("writing report.html")
            section = ("Update of the previous calibration", update_report_html(outcome, previous_path))
            source = report_source(
                calibration.nominal_table.name, previous_path, data, calibration, "Previous calibration"
            )
            files["report"] = write_identification_report(
                folder / "report.html",
                result,
                previous.nominal_robot(),
                ident.q,
                evaluation,
                [section],
                run_id=run_id,
                title="mdhcal calibration update report",
                source=source,
            )
        return files

    files, written = write_set(out, write)
    return replace(outcome, files=files, notes=(*notes, *written))


def _update(previous: Calibration, previous_path: Path, ident: MeasurementSet, method: str, loss: str):
    """``update_calibration``, once the prior and the points are known to be usable."""
    check_prior_covariance(previous, previous_path)
    failed = f"{ident.source}: cannot update from {len(ident)} poses"
    try:
        problem = update_problem(previous, ident)
    except IdentificationError as err:
        raise IdentificationError(f"{failed}: {err}") from err
    refuse_impossible_points(problem, ident, frame_option=False)
    try:
        return update_calibration(previous, ident, method=method, loss=loss, parent_path=previous_path)
    except IdentificationError as err:
        raise IdentificationError(f"{failed}: {err}") from err


def _check_fit(previous: Calibration, previous_path: Path, data: MeasurementSet) -> None:
    """Raise when the new data cannot update ``previous`` (joints, spheres).

    Tracker-frame data are fine even for a base-frame calibration: the update
    registers the new tracker placement with the robot's parameters.
    """
    if data.n_joints != previous.nominal_table.n_joints or data.n_targets != len(previous.target_offsets):
        reason = (
            f"the data have {data.n_joints} joints and {data.n_targets} spheres, {previous_path.name} "
            f"{previous.nominal_table.n_joints} and {len(previous.target_offsets)}"
        )
        raise InputError(reason, path=data.source)


def _changes(previous: Calibration, updated: Calibration) -> dict[str, float]:
    """Updated minus previous value of the robot's own parameters that moved [mm, deg, ...]."""
    before = dict(zip(previous.parameters.names, previous.values, strict=True))
    change = {
        p.name: float((v - before[p.name]) * p.to_display)
        for p, v in zip(updated.parameters, updated.values)
        if p.group in (KINEMATIC, *DEFLECTION_GROUPS) and p.name in before
    }
    return {name: c for name, c in change.items() if abs(c) > 1e-9}


def _drift(calibration: Calibration) -> dict[str, float]:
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


def update_report_html(outcome: UpdateOutcome, previous_path: Path) -> str:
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
