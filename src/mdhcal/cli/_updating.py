"""``mdhcal update`` as a function: a few new poses refresh an old calibration (mdhcal.calibration.update).

The judging of the update is :mod:`mdhcal.workflow.updating`'s; this run moves there with the
library's trust refusal and report writer.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from ..calibration.calibration import Calibration
from ..calibration.evaluation import evaluate
from ..calibration.files import export_calibration
from ..calibration.records import ValidationRecord
from ..calibration.update import changes_beyond_prior, check_prior_covariance, update_calibration, update_problem
from ..calibration.urdf_choice import updated_urdf_model, with_urdf_model
from ..exceptions import IdentificationError, InputError
from ..measurements import MeasurementSet
from ..workflow.updating import UpdateOutcome, changes, check_fit, compare, drift, update_report_html
from ._identification import corrected_urdf_text, report_source, write_identification_report
from ._outputs import prepare_set, text_sha256, write_set
from ._trust import refuse_impossible_points, refuse_untrusted

Progress = Callable[[str], None]


def _silent(_: str) -> None:
    pass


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
    check_fit(previous, previous_path, data)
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
    calibration = with_urdf_model(calibration, updated_urdf_model(calibration, previous, ident, validation))
    drifts, moved = drift(calibration), changes(previous, calibration)
    progress(f"exporting the updated calibration to {out}")
    outcome = UpdateOutcome(
        result, calibration, drifts, moved, on_new, on_validation, evaluation, len(ident), {}, beyond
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
