"""Measured points against the nominal and a calibrated model, each with its own best registration.

"Before" is the nominal model at its best, as in :attr:`IdentificationResult.before`:
nominal kinematics with its own tracker-to-base registration (tracker-frame
data) and, when the calibration identified them, its own sphere offsets, both
fitted to the data being scored (:func:`nominal_residuals`). "After" is the
calibration as identified, registration and offsets included. So ``evaluate``
on the identification poses reproduces the identification's before and after.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..exceptions import IdentificationError, InputError
from ..identification.metrics import Metrics, compute_metrics
from ..identification.parameters import TARGET, ParameterSet, base_parameters
from ..identification.problem import build_identification_problem
from ..identification.solvers import refine_start
from ..measurements import MeasurementSet
from ..model.mdh import MdhTable
from .calibration import Calibration

Array = npt.NDArray[np.float64]


def payload_com(calibration: Calibration) -> Array:
    """The payload centre of mass in the flange frame the calibration's compliances assume [m], shape (3,)."""
    return calibration.payload_com


def calibration_residuals(
    calibration: Calibration,
    data: MeasurementSet,
    *,
    calibrated: bool = True,
    transform_tracker_to_base: Array | None = None,
) -> Array:
    """measured - predicted in the base frame [m], shape (M, S, 3): :meth:`Calibration.residuals`, their one home.

    ``transform_tracker_to_base`` (shape (4, 4)) replaces the calibration's own
    (an update re-registers the tracker).
    """
    return calibration.residuals(data, calibrated=calibrated, transform_tracker_to_base=transform_tracker_to_base)


def nominal_residuals(calibration: Calibration, data: MeasurementSet) -> Array:
    """measured - predicted of the nominal model at its best on ``data``, base frame [m], shape (M, S, 3).

    The kinematics are nominal (no errors, no compliance). Fitted to ``data``,
    with the kinematics held, as the identification does before it starts
    (:func:`mdhcal.identification.solvers.refine_start`): the tracker-to-base
    transform for tracker-frame data, and the sphere offsets when the
    calibration identified them (its ``target`` parameters; otherwise its
    offsets are taken as known). Base-frame data with known offsets need no fit.

    Raises:
        IdentificationError: when the registration cannot be fitted to ``data`` (too few points).
    """
    parameters = calibration.parameters.group(TARGET)
    if data.frame == "tracker":
        parameters = base_parameters() + parameters
    if not len(parameters):
        return calibration.residuals(data, calibrated=False)
    try:
        problem = build_identification_problem(
            calibration.nominal_robot(),
            data,
            parameters,
            target_offsets=calibration.target_offsets,
            frame=data.frame,
            prior={},
        )
        residuals = refine_start(problem).residuals(np.zeros(len(parameters)))  # no Jacobian: O(N) memory
    except IdentificationError as err:
        where = f"{data.source}: " if data.source else ""
        reason = f"{where}cannot fit the nominal model's registration to {len(data)} poses: {err}"
        raise IdentificationError(reason) from err
    return np.array(residuals)


@dataclass(frozen=True, eq=False)
class Evaluation:
    """Measured points against the nominal and the calibrated model, one row per seen sphere.

    Attributes:
        labels: Pose id of each row (``id/s`` for sphere s when there are several).
        rows: The data row of each row, shape (K,).
        measured: Points in the base frame, through the calibration's registration [m], shape (K, 3).
        predicted_before, predicted_after: ``measured`` minus the residual of the nominal model
            (:func:`nominal_residuals`, its own registration) or of the calibration [m], shape (K, 3).
        before, after: Metrics of those residuals.
    """

    labels: tuple[str, ...]
    rows: npt.NDArray[np.int64]
    measured: Array
    predicted_before: Array
    predicted_after: Array
    before: Metrics
    after: Metrics

    @property
    def residuals_before(self) -> Array:
        return self.measured - self.predicted_before

    @property
    def residuals_after(self) -> Array:
        return self.measured - self.predicted_after

    def to_dict(self) -> dict:
        from ..identification.metrics import improvement_percent

        try:
            eta = improvement_percent(self.before, self.after)
        except ValueError:
            eta = None
        return {
            "n_points": len(self.labels),
            "before": self.before.to_dict(),
            "after": self.after.to_dict(),
            "improvement_percent": eta,
        }


def evaluate(data: MeasurementSet, calibration: Calibration) -> Evaluation:
    """Accuracy of the nominal and the calibrated model of ``calibration`` on ``data``.

    Points are compared in the base frame. After: the calibration as
    identified (tracker-frame data go through its tracker transform). Before:
    the nominal model with its own registration and sphere offsets fitted to
    ``data`` (:func:`nominal_residuals`), the definition of the identification's
    ``before``.

    Raises:
        InputError: when the data's joints, spheres or frame do not fit the calibration.
        IdentificationError: when the nominal model's registration cannot be fitted to ``data``.
    """
    n_joints, offsets = calibration.nominal_table.n_joints, calibration.target_offsets
    if data.n_joints != n_joints or data.n_targets != len(offsets):
        raise InputError(
            f"the data have {data.n_joints} joints and {data.n_targets} spheres, the calibration "
            f"{n_joints} and {len(offsets)}",
            path=data.source,
        )
    if data.frame == "tracker" and calibration.transform_tracker_to_base is None:
        raise InputError(
            "points in the tracker frame, but the calibration has no tracker transform (it was made "
            "from base-frame data)",
            path=data.source,
            field="frame",
        )
    after = calibration.residuals(data, calibrated=True)
    before = nominal_residuals(calibration, data)
    seen = data.visible & np.all(np.isfinite(after), axis=2) & np.all(np.isfinite(before), axis=2)
    after, before = after[seen], before[seen]  # (K, 3): a million poses' (M, S, 3) copies go
    transform = np.eye(4) if data.frame == "base" else calibration.transform_tracker_to_base
    measured = (data.points @ transform[:3, :3].T + transform[:3, 3])[seen]
    labels = _labels(data.pose_ids, seen)
    metrics_before, metrics_after = compute_metrics(before), compute_metrics(after)
    return Evaluation(
        labels=tuple(labels),
        rows=np.nonzero(seen)[0],
        measured=measured,
        predicted_before=np.subtract(measured, before, out=before),  # the residuals' own copies become the predictions
        predicted_after=np.subtract(measured, after, out=after),
        before=metrics_before,
        after=metrics_after,
    )


def _labels(pose_ids: tuple[str, ...], seen: npt.NDArray[np.bool_]) -> tuple[str, ...]:
    """The label of each seen sphere, in row order: the pose id, ``id/s`` for sphere s of several."""
    n_poses, n_targets = seen.shape
    if n_targets == 1 and seen.all():  # a million poses: no per-row work
        return tuple(pose_ids)
    rows, spheres = np.nonzero(seen)
    if n_targets == 1:
        return tuple(pose_ids[i] for i in rows)
    return tuple(f"{pose_ids[i]}/{k + 1}" for i, k in zip(rows, spheres, strict=True))


def representative_row(evaluation: Evaluation) -> int:
    """The data row (pose) whose error before calibration is the median one."""
    norms = np.linalg.norm(evaluation.residuals_before, axis=1)
    return int(evaluation.rows[np.argsort(norms)[len(norms) // 2]])


def nominal_calibration(table: MdhTable, target_offsets: Array) -> Calibration:
    """A calibration that changes nothing: to view or evaluate the nominal model alone."""
    parameters = ParameterSet.kinematic(table)
    zeros = np.zeros(len(parameters))
    return Calibration(table, parameters, zeros, zeros, ("held",) * len(parameters), np.asarray(target_offsets))
