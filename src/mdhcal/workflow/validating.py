"""The validation job: accuracy before and after a calibration on measured poses (Tables 6 and 7).

"Before" is the nominal model at its best on these poses (its own registration
and sphere offsets fitted to them), "after" the calibration as identified
(:func:`mdhcal.calibration.evaluation.evaluate`).

A new set-up (the tracker or the probe moved since the calibration session):
``register=K`` registers the session on K spread poses, or on the given pose
ids, with the calibration frozen (:func:`mdhcal.calibration.registration.register`),
and scores the other poses through that registration.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._text import brief, read_text
from ..calibration.evaluation import Evaluation, evaluate
from ..calibration.orientation import OrientationScore, orientation_score
from ..calibration.registration import Registration
from ..calibration.registration import register as register_session
from ..calibration.urdf_only import evaluate_urdf_only
from ..exceptions import ImpossibleData, InputError, OptionsError
from ..identification import temperature_note
from ..identification.metrics import Metrics
from ..identification.trust import Finding, reach, unit_finding
from ..measurements import MeasurementSet
from ..model.mdh import MdhTable
from ..model.urdf_layout import FLANGE_FRAME
from ..report.summary import metric_tables_text, orientation_score_text
from ._inputs import as_calibration, as_measurements

ROWS = ("auto", "all", "validation", "identification")
MOVED_RATIO = 10.0  # after this many times worse than before through the session's tracker: another set-up


@dataclass(frozen=True, eq=False)
class Validation:
    """A calibration checked on measured poses.

    Attributes:
        evaluation: Per-point predictions and the metrics.
        rows: Which rows were evaluated: ``all``, ``validation`` or ``identification``.
        n_poses: Number of poses evaluated.
        includes_identification: Whether the rows include identification poses (the fit, not a check).
        warnings: Why the calibration is not trustworthy, when it was written anyway; ().
        registration: The session's own registration the poses were scored through, or None
            (the calibration session's).
        tracker_frame: Whether the points are in the tracker frame.
        notes: What the user should know about how the rows were predicted (a thermal calibration's
            rows without temperature); ().
        orientation: A 6-DoF probe's rotation RMSE before and after on the oriented poses
            (:mod:`mdhcal.calibration.orientation`), or None (no rotations, or a URDF scored alone).
    """

    evaluation: Evaluation
    rows: str
    n_poses: int
    includes_identification: bool
    warnings: tuple[str, ...] = ()
    registration: Registration | None = None
    tracker_frame: bool = False
    notes: tuple[str, ...] = ()
    orientation: OrientationScore | None = None

    @property
    def set_up_moved(self) -> bool:
        """Whether the points look measured on another set-up: tracker-frame points scored through the
        calibration session's registration, with the calibration more than ``MOVED_RATIO`` times worse
        than the nominal model at its best (which registers itself). ``register`` is the way out."""
        own = self.registration is None and self.tracker_frame
        return bool(own and self.after.total.rmse > MOVED_RATIO * self.before.total.rmse)

    @property
    def before(self) -> Metrics:
        """The nominal model's accuracy (SI)."""
        return self.evaluation.before

    @property
    def after(self) -> Metrics:
        """The calibration's accuracy (SI)."""
        return self.evaluation.after

    @property
    def trusted(self) -> bool:
        """Whether the calibration checked is trustworthy (not written with ``accept_untrusted``)."""
        return not self.warnings

    def remarks(self, register: str = "register=K") -> tuple[str, ...]:
        """What to know before reading the figures, one line each: points that look measured on another set-up
        (:attr:`set_up_moved`), rows that include the fit's own, then :attr:`notes`.

        Args:
            register: How the remark names the way to register a new set-up (a command line: its flag).
        """
        lines = []
        if self.set_up_moved:
            lines.append(
                "the calibration is far worse than the nominal model on these points: if the tracker or the probe "
                f"moved since the calibration session, {register} registers this session (calibration frozen)"
            )
        if self.includes_identification:
            lines.append("these rows include identification poses: that part is the fit, not an independent check")
        return (*lines, *self.notes)

    def to_dict(self) -> dict:
        """``{before, after, improvement_percent, ..., trusted, warnings}`` in mm (the ``validate --json`` keys);
        ``registration`` (:meth:`Registration.to_dict`) when the session was registered, and
        ``orientation`` in deg with a 6-DoF probe's rotations.

        ``trusted`` false and ``warnings`` non-empty: the calibration was written although not trustworthy.
        """
        out = {**self.evaluation.to_dict(), "trusted": self.trusted, "warnings": list(self.warnings)}
        if self.registration is not None:
            out["registration"] = self.registration.to_dict()
        if self.orientation is not None:
            out["orientation"] = self.orientation.to_dict()
        return out

    def text(self, data_name: str, urdf: str | Path | None = None) -> str:
        """What ``mdhcal validate`` prints: the session's registration, a calibration's WARNING lines, Tables 6
        and 7 before and after on these poses of ``data_name``, and a 6-DoF probe's rotation scores.

        Args:
            data_name: How the tables name the data file.
            urdf: The URDF scored alone as "after", when it was (``urdf`` of :func:`validate`).
        """
        where = f"the {self.n_poses} {'' if self.rows == 'all' else self.rows + ' '}poses of {data_name}"
        lines = []
        if urdf is not None:
            where += f"; after: {urdf} alone (a URDF-only tool: no deflection, no scale)"
        if self.registration is not None:
            lines += self.registration.lines()
            where += f", through the session's own registration on {len(self.registration.pose_ids)} others"
        lines += [f"WARNING: {warning}" for warning in self.warnings]  # the calibration's mark, before its figures
        lines.append(metric_tables_text(self.before, self.after, where))
        if self.orientation is not None:
            lines.append(orientation_score_text(self.orientation))
        return "\n".join(lines)


def select_rows(data: MeasurementSet, which: str = "auto") -> tuple[MeasurementSet, str]:
    """Rows to evaluate: ``auto`` (validation rows if any, else all), ``all``, ``validation``, ``identification``.

    Raises:
        InputError: when the selection is empty.
        OptionsError: on another ``which``.
    """
    if which not in ROWS:
        raise OptionsError("rows", f"{brief(which)} is none of {', '.join(ROWS)}")
    validation = np.array([s == "validation" for s in data.sets], dtype=bool)
    if which == "auto":
        which = "validation" if validation.any() else "all"
    mask = {"all": np.ones(len(data), bool), "validation": validation, "identification": ~validation}[which]
    if not mask.any():
        what = "rows at all" if which == "all" else f"{which} rows (see the 'set' column)"  # it said "no all rows"
        raise InputError(f"no {what}", path=data.source, field=None if which == "all" else "set")
    return data.subset(mask), which


def validate(
    calibration: object,
    data: MeasurementSet,
    *,
    rows: str = "auto",
    urdf: str | Path | None = None,
    flange_frame: str = FLANGE_FRAME,
    register: int | Sequence[str] | Registration | None = None,
) -> Validation:
    """The accuracy of a calibration on measured poses, before and after.

    Args:
        calibration: A :class:`~mdhcal.calibration.Calibration` or the run :func:`mdhcal.calibrate` returned.
        data: The measurements (:func:`mdhcal.load_measurements`).
        rows: ``auto`` (the validation rows if there are any, else all), ``all``,
            ``validation`` or ``identification``.
        urdf: Score this URDF alone as "after", as a tool that reads only the URDF sees it
            (Pinocchio, with the calibration's registration and sphere offsets): e.g. the
            set's ``corrected.urdf``. None: the calibration's full model.
        flange_frame: With ``urdf``: the URDF frame that carries the spheres.
        register: A new set-up: ``K`` registers the session's tracker and sphere offsets on K
            spread poses of ``data``, pose ids on those poses, a :class:`Registration` is used as
            it is; the registering poses are then left out of the scored rows. None: the
            calibration's own registration.

    Raises:
        InputError: when no row is selected, or the data do not fit the calibration.
        ImpossibleData: when the points are in another unit than the calibration's model (mm read as m),
            or the registration finds points that cannot be the arm's.
    """
    calibration, data = as_calibration(calibration), as_measurements(data)
    registration = None
    if register is not None:
        given = isinstance(register, Registration)
        registration = register if given else register_session(calibration, data, register)
        calibration = registration.apply(calibration)
        used = np.isin(np.asarray(data.pose_ids, dtype=object), registration.pose_ids)  # a given one: by id
        left = ~used if given else ~np.isin(np.arange(len(data)), registration.rows)
        if not left.any():
            raise InputError(f"all {len(data)} poses register the session: none is left to score", path=data.source)
        data = data.subset(left)
    selected, which = select_rows(data, rows)
    evaluation = (
        evaluate(selected, calibration) if urdf is None else _urdf_only(selected, calibration, urdf, flange_frame)
    )
    _refuse_another_unit(evaluation, calibration.nominal_table, calibration.target_offsets, selected)
    return Validation(
        evaluation=evaluation,
        rows=which,
        n_poses=len(selected),
        includes_identification=which == "all" and any(s == "identification" for s in data.sets),
        warnings=calibration.untrusted,
        registration=registration,
        tracker_frame=data.frame == "tracker",
        notes=tuple(n for n in [temperature_note(calibration.thermal, selected.temperature_c)] if n),
        orientation=orientation_score(calibration, selected) if urdf is None else None,
    )


def _refuse_another_unit(
    evaluation: Evaluation, table: MdhTable, target_offsets: npt.ArrayLike, data: MeasurementSet
) -> None:
    """Refuse points in another unit, as identify does (:func:`mdhcal.identification.trust.check_points`): the
    measured cloud ``UNIT_RATIO`` times wider or narrower than the calibrated model's (both in the base frame).
    Their score (a 'RMSE' of kilometres) measures the unit, not the calibration."""
    if not len(evaluation.measured):
        return
    found = unit_finding(evaluation.measured, evaluation.predicted_after, reach(table, target_offsets), "base")
    if found is not None:
        raise ImpossibleData(found[1], findings=(Finding(*found),), path=data.source)


def _urdf_only(data: MeasurementSet, calibration, urdf: str | Path, flange_frame: str) -> Evaluation:
    """The evaluation with "after" the URDF file alone (:func:`mdhcal.calibration.urdf_only.evaluate_urdf_only`)."""
    if not isinstance(urdf, (str, Path)):
        raise InputError(f"expected the URDF file's path, got {type(urdf).__name__}", field="urdf")
    path = Path(urdf)
    if not path.is_file():
        raise InputError("URDF file not found", path=path)
    return evaluate_urdf_only(data, calibration, read_text(path), flange_frame, str(path))


def register(calibration: object, data: MeasurementSet, poses: int | Sequence[str] | None = None) -> Registration:
    """Register a session on ``poses`` (K spread ones, the given ids, or all) with the calibration frozen.

    :func:`mdhcal.calibration.registration.register` for a calibration or a calibration run;
    pass the result on as ``validate(..., register=registration)`` or ``registration.apply(calibration)``.
    """
    return register_session(as_calibration(calibration), as_measurements(data), poses)
