"""The update job: a few new poses refresh an old calibration (``mdhcal update``).

:func:`update` does what ``mdhcal update`` does before it writes: it checks that
the data fit the previous calibration and that its covariance can be a prior,
refuses points that cannot be the arm's, updates
(:func:`mdhcal.calibration.update.update_calibration`), refuses an update that
is not trustworthy (unless accepted), compares the previous and the updated
calibration on the new and the held-out poses, and chooses what the updated
URDF carries (the rigid equivalent). :meth:`UpdateRun.save` writes the set.
"""

from __future__ import annotations

import html
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._text import as_path, brief
from ..calibration import Calibration
from ..calibration.evaluation import Evaluation, evaluate
from ..calibration.files import load_calibration
from ..calibration.records import Comparison, ParentRecord, ValidationRecord
from ..calibration.update import (
    carried_prior,
    changes_beyond_prior,
    check_prior_covariance,
    update_calibration,
    update_problem,
)
from ..calibration.urdf_choice import updated_urdf_model, with_urdf_model
from ..exceptions import IdentificationError, InputError, OptionsError
from ..identification.result import IdentificationResult
from ..identification.trust import Finding
from ..measurements import MeasurementSet
from ..report.summary import comparison_line, identifiability_text, outlier_line
from ..units import MM_PER_M
from ._inputs import as_measurements, check_poses, with_overrides
from .calibrating import LOSSES, METHODS
from .reports import report_source, write_identification_report
from .run import corrected_urdf_text
from .saved_calibration import SavedCalibration
from .sets import write_calibration_set
from .trust import refuse_impossible_points, refuse_untrusted
from .updating import changes, check_fit, compare, drift, largest

UNTRUSTED_PRIOR = "untrusted_prior"  # the code of the finding that the prior was not trustworthy

Progress = Callable[[str], None]


def _silent(_: str) -> None:
    pass


@dataclass(frozen=True)
class UpdateOptions:
    """How to update a calibration.

    Attributes:
        method: ``damped`` least squares, ``ls`` or ``gd`` (gradient descent).
        loss: ``linear``, or a robust ``huber`` or ``cauchy`` loss.
        accept_untrusted: Keep an update that is not trustworthy (its problems go into every output).
    """

    method: str = "damped"
    loss: str = "linear"
    accept_untrusted: bool = False

    def __post_init__(self) -> None:
        for name, allowed in (("method", METHODS), ("loss", LOSSES)):
            if getattr(self, name) not in allowed:
                raise OptionsError(name, f"{brief(getattr(self, name))} is none of {', '.join(allowed)}")


@dataclass(frozen=True, eq=False)
class UpdateRun:
    """What :func:`update` returns: the updated calibration and how it compares with the previous one.

    Attributes:
        previous: The previous calibration.
        previous_path: Its file (the updated one's ``parent``), or None.
        data: The measurement set given (update and validation rows).
        result: The identification of the update.
        calibration: The new calibration, as ``calibration.yaml`` holds it.
        drift: Learnt one-sigma drift per parameter since the previous calibration [mm, deg, ...].
        changes: New minus previous value of each parameter that moved [mm, deg, ...].
        on_new: Previous against updated calibration on the update poses (the fit).
        on_validation: The same on the validation rows, or None.
        validation: Nominal against updated model on the validation rows, or None.
        n_poses: Number of update poses.
        beyond_prior: Parameters that moved far beyond their prior (kept with ``accept_untrusted``).
        untrusted: The reasons not to trust the update, when it was accepted anyway; ().
        identification: The update rows.
        inherited: The previous calibration's own mark (written although not trustworthy): the
            update built on it is not trustworthy either (kept with ``accept_untrusted``); ().
    """

    previous: Calibration
    previous_path: Path | None
    data: MeasurementSet
    result: IdentificationResult
    calibration: Calibration
    drift: dict[str, float]
    changes: dict[str, float]
    on_new: Comparison
    on_validation: Comparison | None
    validation: Evaluation | None
    n_poses: int
    beyond_prior: tuple[Finding, ...]
    untrusted: tuple[Finding, ...]
    identification: MeasurementSet
    inherited: tuple[Finding, ...] = ()

    @property
    def update_findings(self) -> tuple[Finding, ...]:
        """Why the update is not trustworthy besides its fit's own problems: its prior's mark, then the drifts."""
        return (*self.inherited, *self.beyond_prior)

    def summary(self, previous_name: str | None = None, data_name: str | None = None) -> str:
        """The text ``mdhcal update`` prints: what was updated with what, the identifiability, the changes
        beyond their prior, the learnt drift, the largest changes, the comparisons and the outliers.

        Args:
            previous_name, data_name: The previous calibration and the data as the user named them;
                default their paths.
        """
        previous = self.previous_path if previous_name is None else previous_name
        units = {p.name: p.display_unit for p in self.calibration.parameters}
        lines = [
            f"update of {previous} (created {self.previous.provenance.created or 'unknown'}) with {self.n_poses} "
            f"new poses of {self.data.source if data_name is None else data_name} ({self.data.frame} frame)",
            identifiability_text(self.result),
            *(f"WARNING: not trustworthy: {finding.message}" for finding in self.update_findings),
        ]
        drift = ", ".join(f"{n} {v:.4g} {units[n]}" for n, v in largest(self.drift, 10))
        lines.append(f"drift learnt since the previous calibration (one sigma): {drift or 'none, nothing moved'}")
        moved = ", ".join(f"{n} {v:+.4g} {units[n]}" for n, v in largest(self.changes))
        lines.append(f"largest changes (updated - previous): {moved or 'none'}")
        lines.append(comparison_line(f"the {self.n_poses} new poses (the fit)", self.on_new))
        if self.on_validation is not None:
            lines.append(comparison_line("the validation poses", self.on_validation))
        lines.append(outlier_line(self.result))
        return "\n".join(lines)

    def save(self, folder: str | Path, *, report: bool = True) -> dict[str, Path]:
        """Write the set ``mdhcal update`` writes into ``folder``, as a whole.

        ``calibration.yaml`` (its ``parent`` records the previous file's hash and
        date), ``corrected.mdh.yaml``, ``corrected.urdf`` and ``report.html``.

        Returns:
            Kind (``calibration``, ``mdh``, ``urdf``, ``report``) -> path.

        Raises:
            OutputError: as :meth:`mdhcal.workflow.CalibrationRun.save`.
        """
        return self.write(folder, report=report)[0]

    def write(
        self, folder: str | Path, *, report: bool = True, progress: Progress = _silent
    ) -> tuple[dict[str, Path], list[str]]:
        """:meth:`save`, with the notes on what was dealt with and replaced; ``progress`` before each step."""
        return write_calibration_set(
            Path(folder),
            self.calibration,
            [self.data.source, self.previous_path],
            urdf_text=corrected_urdf_text(None, self.calibration),
            report=self._report if report else None,
            progress=progress,
            what="updated calibration",
        )

    def _report(self, path: Path, run_id: str) -> Path:
        section = ("Update of the previous calibration", update_report_html(self, self.previous_path))
        name = self.calibration.nominal_table.name
        source = report_source(name, self.previous_path, self.data, self.calibration, "Previous calibration")
        return write_identification_report(
            path,
            self.result,
            self.previous.nominal_robot(),
            self.identification.q,
            self.validation,
            [section],
            run_id=run_id,
            title="mdhcal calibration update report",
            source=source,
        )


def update(
    calibration: Calibration | SavedCalibration | str | Path,
    data: MeasurementSet,
    *,
    options: UpdateOptions | None = None,
    path: str | Path | None = None,
    progress: Progress = _silent,
    **overrides: object,
) -> UpdateRun:
    """Update ``calibration`` with the update rows of ``data``; compare on the rows whose ``set`` is ``validation``.

    The previous values and covariance are the prior, widened by a drift learnt
    from the new poses. Tracker-frame data are registered afresh; the previous
    calibration is then judged through the new registration, so that the
    comparison shows the change of the robot, not of the tracker.

    Args:
        calibration: The previous calibration, its ``calibration.yaml``, or the calibration read from its set
            (:func:`mdhcal.workflow.open_calibration`).
        data: The new poses (:func:`mdhcal.load_measurements` with the calibration's table).
        options: How (:class:`UpdateOptions`); default the defaults.
        path: The previous calibration's file when ``calibration`` is loaded (recorded as the parent).
        progress: Called with a line before each step.
        **overrides: Fields of :class:`UpdateOptions` (``loss="huber"``).

    Raises:
        InputError: data that do not fit the calibration, no update rows, a prior that is not one.
        ImpossibleData: measured points that cannot be this arm's.
        UntrustedResult: an update that is not trustworthy (also: a parameter moved far beyond
            its prior, another arm; a previous calibration itself not trustworthy), unless ``accept_untrusted``.
        MdhcalError: an update that cannot be done.
    """
    options = with_overrides(UpdateOptions, options, overrides)
    previous, previous_path = _previous(calibration, path)
    check_fit(previous, previous_path, data := as_measurements(data))  # None: an AttributeError in check_fit
    check_poses(data, previous.nominal_table)
    ident, held_out = _split(data)
    name = previous_path.name if previous_path is not None else "the calibration"
    progress(f"updating {name} with {len(ident)} new poses ({options.method}, {options.loss} loss)")
    result, raw = _update(previous, previous_path, ident, options)
    inherited, beyond, untrusted = _judged(previous, raw, result, ident, options.accept_untrusted)
    records = _records(data, raw, (*inherited, *beyond))
    updated, on_new, on_validation, evaluation = _compared(previous, result, records, ident, held_out, progress)
    return UpdateRun(
        previous=previous,
        previous_path=previous_path,
        data=data,
        result=result,
        calibration=updated,
        drift=drift(updated),
        changes=changes(previous, updated),
        on_new=on_new,
        on_validation=on_validation,
        validation=evaluation,
        n_poses=len(ident),
        beyond_prior=beyond,
        untrusted=untrusted if options.accept_untrusted else (),
        identification=ident,
        inherited=inherited,
    )


def update_steps(data: MeasurementSet, *, report: bool = True) -> int:
    """How many lines :func:`update` and :meth:`UpdateRun.write` give ``progress``: the update, the comparison
    on the validation rows (when there are any), the export, the report (with ``report``)."""
    return 2 + ("validation" in data.sets) + bool(report)


def _judged(
    previous: Calibration, raw: Calibration, result: IdentificationResult, ident: MeasurementSet, accept: bool
) -> tuple[tuple[Finding, ...], tuple[Finding, ...], tuple[Finding, ...]]:
    """The prior's mark, the drifts beyond the prior, and every reason not to trust the update (raised unless
    ``accept``)."""
    inherited, beyond = inherited_mark(previous), tuple(changes_beyond_prior(previous, raw))
    untrusted = (*inherited, *beyond, *result.problems())  # the prior's mark, then a drift beyond it
    if not accept:
        refuse_untrusted(untrusted, ident, result)
    return inherited, beyond, untrusted


def inherited_mark(previous: Calibration) -> tuple[Finding, ...]:
    """The finding that the previous calibration was written although not trustworthy, or ()."""
    if not previous.untrusted:
        return ()
    first = previous.untrusted[0].removeprefix("not trustworthy: ")
    first = first if len(first) <= 60 else first[:59] + "\u2026"  # the whole reasons are in the details
    more = f"; {len(previous.untrusted) - 1} more" if len(previous.untrusted) > 1 else ""
    message = (
        f"the previous calibration, this update's prior, was itself written although not trustworthy ({first}{more})"
    )
    return (Finding(UNTRUSTED_PRIOR, message, {"reasons": list(previous.untrusted)}),)


def _split(data: MeasurementSet) -> tuple[MeasurementSet, MeasurementSet]:
    """(update, validation) rows; at least one update row."""
    ident, held_out = data.split()
    if len(ident) == 0:
        raise InputError("no update rows (every row is in the validation set)", path=data.source, field="set")
    return ident, held_out


def _records(data: MeasurementSet, raw: Calibration, marks: tuple[Finding, ...]) -> dict[str, object]:
    """The keywords of :meth:`Calibration.from_result` that record how the update was made."""
    return {
        "data_path": data.source,
        "data_sha256": data.text_sha256,
        "payload_com": raw.payload_com,
        "payload_range_kg": _widened(raw.payload_range, data),
        "parent": raw.provenance.parent,
        "update": raw.provenance.update,
        "warnings": tuple(f"not trustworthy: {f.message}" for f in marks),
    }


def _widened(identified: tuple[float, float] | None, data: MeasurementSet) -> tuple[float, float] | None:
    """The parent's identified payload range [kg] widened to the update rows' payloads (None: not recorded)."""
    if identified is None:
        return None
    payload = np.asarray(data.payload_kg, dtype=float)[np.asarray(data.sets) != "validation"]
    return min(identified[0], float(payload.min(initial=np.inf))), max(identified[1], float(payload.max(initial=0.0)))


def _compared(
    previous: Calibration,
    result: IdentificationResult,
    records: dict[str, object],
    ident: MeasurementSet,
    held_out: MeasurementSet,
    progress: Progress,
) -> tuple[Calibration, Comparison, Comparison | None, Evaluation | None]:
    """The updated calibration (``records``: keywords of :meth:`Calibration.from_result`) with its
    rigid equivalent, compared with the previous one on the update rows and on the held-out rows."""
    updated = carried_prior(previous, Calibration.from_result(result, **records))
    on_new, on_validation, evaluation = compare(previous, updated, ident), None, None
    if len(held_out):
        progress(f"comparing on {len(held_out)} held-out poses")
        on_validation, evaluation = compare(previous, updated, held_out), evaluate(held_out, updated)
        record = ValidationRecord.of(
            len(held_out), len(evaluation.labels), evaluation.before, evaluation.after, previous=on_validation
        )
        updated = carried_prior(previous, Calibration.from_result(result, **records, validation=record))
    updated = with_urdf_model(updated, updated_urdf_model(updated, previous, ident, held_out))
    return updated, on_new, on_validation, evaluation


def _previous(
    calibration: Calibration | SavedCalibration | str | Path, path: str | Path | None
) -> tuple[Calibration, Path | None]:
    """The previous calibration and its file (read, with its set checked, when a path is given)."""
    if isinstance(calibration, Calibration):
        return calibration, None if path is None else Path(path)
    if isinstance(calibration, SavedCalibration):
        return calibration.calibration, calibration.path if path is None else Path(path)
    calibration = as_path(calibration, "calibration")  # None: pathlib's TypeError; the set is checked on load
    return load_calibration(calibration), calibration


def _update(
    previous: Calibration, previous_path: Path | None, ident: MeasurementSet, options: UpdateOptions
) -> tuple[IdentificationResult, Calibration]:
    """``update_calibration``, once the prior and the points are known to be usable."""
    check_prior_covariance(previous, previous_path)
    failed = f"{ident.source}: cannot update from {len(ident)} poses"
    try:
        problem = update_problem(previous, ident)
    except IdentificationError as err:
        raise IdentificationError(f"{failed}: {err}") from err
    refuse_impossible_points(problem, ident)
    try:
        return update_calibration(previous, ident, method=options.method, loss=options.loss, parent_path=previous_path)
    except IdentificationError as err:
        raise IdentificationError(f"{failed}: {err}") from err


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
            for f in outcome.update_findings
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
