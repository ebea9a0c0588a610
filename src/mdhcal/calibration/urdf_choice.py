"""Which geometry corrected.urdf carries: the rigid equivalent, or the geometric-only fit, by cross-validation.

A URDF-only tool predicts with one rigid table at one payload. For a
calibration whose model moves the joints there are two candidates: the rigid
equivalent of the full model (:func:`.rigid_equivalent.rigid_equivalent`) and
the geometric-only fit of the same data (the kinematic errors alone). On
``K`` seeded folds of the identification poses, each candidate is made from
the other folds (the full model refitted and its rigid equivalent taken; the
geometric-only fit refitted) and scored as a URDF-only tool would use it: the
RMSE on the held-out poses at the URDF's payload. The lower one is the URDF.
Both fits use the calibration's tracker registration and sphere offsets (from
all identification poses), as a URDF-only tool does: the same for both, so
the comparison is fair, though not blind to the held-out poses' registration.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from ..exceptions import IdentificationError
from ..identification.folds import make_folds
from ..identification.parameters import BASE, KINEMATIC, TARGET, ParameterSet
from ..identification.problem import build_identification_problem
from ..identification.result import identify
from ..units import MM_PER_M
from .calibration import Calibration, field_values
from .file_format.document import round_trip
from .rigid_equivalent import (
    PAYLOAD_TOLERANCE_KG,
    fit_rigid_equivalent,
    kinematic_parameters,
    measured_rmse,
    most_common_payload,
    rigid_rmse,
)
from .rigid_record import GEOMETRIC_FIT, JointRegion, RigidEquivalent

Array = npt.NDArray[np.float64]

DEFAULT_URDF_FOLDS = 5
DEFAULT_URDF_SEED = 0
_FOLD_SAMPLE = 500  # configurations of each fold's rigid equivalent


@dataclass(frozen=True)
class UrdfOnlyAccuracy:
    """What a URDF-only tool gets from a calibration's URDF, beside what mdhcal's full model gets.

    Attributes:
        record: What the URDF carries.
        urdf_rmse: The URDF-only figure [m]: measured on the validation rows at its payload, else
            against the full model over the region's sample.
        urdf_on: What ``urdf_rmse`` is measured on, in words.
        full_rmse: mdhcal's full model [m]: on the validation rows, else the fit on the identification poses.
        full_on: What ``full_rmse`` is measured on, in words.
    """

    record: RigidEquivalent
    urdf_rmse: float
    urdf_on: str
    full_rmse: float
    full_on: str

    @property
    def warning(self) -> str:
        """One line when the URDF-only figure is more than twice the full model's, else ''."""
        if self.urdf_rmse <= 2.0 * self.full_rmse:
            return ""
        return (
            f"corrected.urdf holds {self.urdf_rmse * MM_PER_M:.3f} mm for a URDF-only tool, more than twice "
            f"mdhcal's full model ({self.full_rmse * MM_PER_M:.3f} mm): for the full accuracy use "
            "'mdhcal compensate' (corrected joint commands) or the Python API (mdhcal.load_calibration)"
        )


def urdf_only_accuracy(calibration: Calibration) -> UrdfOnlyAccuracy | None:
    """The URDF-only and full-model figures of a calibration with a ``urdf_model``; None without one."""
    record = calibration.urdf_model
    if record is None:
        return None
    if record.validation_rmse is not None:
        urdf = (record.validation_rmse, f"the validation rows at {record.payload_kg:g} kg")
    else:
        urdf = (record.rmse, "the full model over the region's sample")
    if calibration.validation is not None:
        full = (calibration.validation.after.total.rmse, "the validation rows")
    else:
        full = (calibration.identification.after.total.rmse, "the identification poses (the fit)")
    return UrdfOnlyAccuracy(record, *urdf, *full)


def with_urdf_model(calibration: Calibration, record: RigidEquivalent | None) -> Calibration:
    """The calibration with ``record`` as what its URDF carries (the numbers its file will hold)."""
    if record is None and calibration.urdf_model is None:
        return calibration
    return Calibration(**round_trip({**field_values(calibration), "urdf_model": record}))


def choose_urdf_model(
    calibration: Calibration,
    identification,
    validation=None,
    options: dict | None = None,
    *,
    n_folds: int = DEFAULT_URDF_FOLDS,
    seed: int = DEFAULT_URDF_SEED,
) -> RigidEquivalent | None:
    """What corrected.urdf carries for ``calibration``; None for a purely geometric one (the URDF is the model).

    Args:
        calibration: The calibration of ``identification``.
        identification: Its identification rows (a MeasurementSet): the payload (their most common one),
            the region (their joint ranges) and the folds.
        validation: Held-out rows, or None: the record's ``validation_rmse`` is measured on those at the payload.
        options: The keywords :func:`mdhcal.identification.problem.build_identification_problem` was
            given (``payload_com``, ``gravity``, ...); their target and frame entries are replaced.
        n_folds, seed: The folds (fewer folds when there are fewer poses; no choice below 2 poses at the payload).
    """
    if not calibration.moves_joints:
        return None
    payload = most_common_payload(identification.payload_kg)
    region = JointRegion.of(identification.q)
    rigid = fit_rigid_equivalent(calibration, payload, region, validation=validation)
    base_rows = _in_base(calibration, identification)
    at = np.abs(base_rows.payload_kg - payload) <= PAYLOAD_TOLERANCE_KG
    folds = min(n_folds, int(at.sum()))
    if folds < 2:
        return replace(rigid, reason=f"no cross-validation: fewer than 2 identification poses at {payload:g} kg")
    try:
        scores = _cross_validate(calibration, base_rows, payload, dict(options or {}), folds, seed)
    except IdentificationError as err:
        return replace(rigid, reason=f"no cross-validation: {err}")
    reason = (
        f"{folds}-fold cross-validation on the identification poses at {payload:g} kg, as a URDF-only tool "
        f"predicts: rigid equivalent {scores[0] * MM_PER_M:.3f} mm, "
        f"geometric-only fit {scores[1] * MM_PER_M:.3f} mm RMSE"
    )
    if scores[0] <= scores[1]:
        return replace(rigid, reason=reason)
    parameters, values = _geometric_fit(calibration, base_rows, dict(options or {}))
    fitted = RigidEquivalent(parameters, values, payload, region, 0.0, model=GEOMETRIC_FIT, n_sample=rigid.n_sample)
    return replace(
        fitted,
        rmse=rigid_rmse(calibration, fitted, region.sample(rigid.n_sample)),
        validation_rmse=None if validation is None else measured_rmse(calibration, fitted, validation),
        reason=reason,
    )


def updated_urdf_model(
    calibration: Calibration, previous: Calibration, rows, validation=None
) -> RigidEquivalent | None:
    """What an updated calibration's URDF carries: its rigid equivalent at the previous record's payload and region.

    Without a previous record, at the update rows' most common payload over their joint ranges. No
    cross-validation on an update's few poses: the rigid equivalent of the updated full model.
    """
    if not calibration.moves_joints:
        return None
    before = previous.urdf_model
    if before is None:
        payload, region = most_common_payload(rows.payload_kg), JointRegion.of(rows.q)
    else:
        payload, region = before.payload_kg, before.region
    record = fit_rigid_equivalent(calibration, payload, region, validation=validation)
    return replace(record, reason="an update: the rigid equivalent of the updated model (no cross-validation)")


def _in_base(calibration: Calibration, rows):
    """``rows`` with their points in the base frame through the calibration's registration."""
    if rows.frame != "tracker":
        return rows
    transform = calibration.transform_tracker_to_base
    points = np.asarray(rows.points) @ transform[:3, :3].T + transform[:3, 3]
    return replace(rows, points=points, frame="base")


def _fixed_options(calibration: Calibration, options: dict) -> dict:
    return {**options, "target_offsets": calibration.target_offsets, "identify_targets": False, "frame": "base"}


def _fit(calibration: Calibration, rows, parameters: ParameterSet, options: dict) -> Calibration:
    """A calibration of ``parameters`` fitted to ``rows`` (base frame), sphere offsets the calibration's."""
    problem = build_identification_problem(
        calibration.nominal_robot(), rows, parameters, **_fixed_options(calibration, options)
    )
    result = identify(problem)
    n = len(result.parameters)
    return Calibration(
        nominal_table=calibration.nominal_table,
        parameters=result.parameters,
        values=result.values,
        std=np.zeros(n),
        status=("identified",) * n,
        target_offsets=calibration.target_offsets,
        payload_com=calibration.payload_com,
    )


def _without(parameters: ParameterSet, groups: tuple[str, ...]) -> ParameterSet:
    return ParameterSet(tuple(p for p in parameters if p.group not in groups))


def _geometric_fit(calibration: Calibration, rows, options: dict) -> tuple[ParameterSet, Array]:
    geometric = _without(calibration.parameters, tuple(g for g in _groups(calibration) if g != KINEMATIC))
    return kinematic_parameters(_fit(calibration, rows, geometric, options))


def _groups(calibration: Calibration) -> tuple[str, ...]:
    return tuple(sorted({p.group for p in calibration.parameters}))


def _cross_validate(calibration: Calibration, rows, payload: float, options: dict, n_folds: int, seed: int):
    """URDF-only CV RMSE [m] of (rigid equivalent, geometric-only fit) on the held-out poses at ``payload``."""
    full = _without(calibration.parameters, (BASE, TARGET))
    geometric = _without(calibration.parameters, tuple(g for g in _groups(calibration) if g != KINEMATIC))
    squares, count = np.zeros(2), 0
    for fold in make_folds(len(rows), n_folds, seed):
        test = np.zeros(len(rows), dtype=bool)
        test[fold] = True
        held = rows.subset(test & (np.abs(rows.payload_kg - payload) <= PAYLOAD_TOLERANCE_KG))
        if len(held) == 0:
            continue
        train = rows.subset(~test)
        model = _fit(calibration, train, full, options)
        region = JointRegion.of(train.q)
        candidates = (
            fit_rigid_equivalent(model, payload, region, n_sample=_FOLD_SAMPLE),
            RigidEquivalent(*kinematic_parameters(_fit(calibration, train, geometric, options)), payload, region, 0.0),
        )
        n = int(np.isfinite(np.asarray(held.points)[..., 0]).sum())
        for k, candidate in enumerate(candidates):
            squares[k] += measured_rmse(model, candidate, held) ** 2 * n
        count += n
    return np.sqrt(squares / count)


__all__ = [
    "DEFAULT_URDF_FOLDS",
    "UrdfOnlyAccuracy",
    "choose_urdf_model",
    "updated_urdf_model",
    "urdf_only_accuracy",
    "with_urdf_model",
]
