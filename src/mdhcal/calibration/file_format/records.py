"""The calibration file's form of the records (provenance, identification, validation), and its checks.

Part of :mod:`mdhcal.calibration.file_format`: mm in the file, metres in
the records; out ``x * 1000``, in ``x / 1000`` (see there).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import numpy.typing as npt

from ..._text import brief
from ..._yaml import get_count, get_entry, get_flag, get_mapping, get_number, get_text, is_finite_number, line_of
from ...exceptions import InputError
from ...identification.metrics import Metrics
from ...identification.parameters import parameter_from_name
from ...units import MM_PER_M
from ..records import (
    Comparison,
    CrossValidationRecord,
    DataRecord,
    IdentificationRecord,
    ParentRecord,
    Provenance,
    UpdateRecord,
    ValidationRecord,
)

Array = npt.NDArray[np.float64]


def to_rows(array: npt.ArrayLike, factor: float) -> list[list[float]]:
    """Rows of ``array * factor`` as lists of floats."""
    return [[float(v * factor) for v in row] for row in np.asarray(array, dtype=float).reshape(-1, 3)]


def _metrics(data: dict, key: str, where: str) -> Metrics:
    record = get_mapping(data, key, where)
    try:
        return Metrics.from_dict(record)
    except ValueError as err:
        raise InputError(str(err), line=line_of(data, key), field=where + key) from None


# --- provenance: created, mdhcal_version, data, target_offsets_source, parent, update ---------------


def read_provenance(data: dict) -> Provenance:
    record = None
    if data.get("data") is not None:
        entry = get_mapping(data, "data")
        where = "data."
        record = DataRecord(
            get_count(entry, "n_poses", where),
            get_text(entry, "file", where, optional=True),
            get_text(entry, "sha256", where, optional=True),
        )
    parent = None
    if data.get("parent") is not None:
        entry, where = get_mapping(data, "parent"), "parent."
        parent = ParentRecord(
            get_text(entry, "created", where, optional=True),
            get_text(entry, "file", where, optional=True),
            get_text(entry, "sha256", where, optional=True),
        )
    return Provenance(
        created=get_text(data, "created", optional=True),
        mdhcal_version=get_text(data, "mdhcal_version", optional=True),
        data=record,
        target_offsets_source=get_text(data, "target_offsets_source", optional=True),
        parent=parent,
        update=None if data.get("update") is None else _read_update(get_mapping(data, "update")),
    )


def _read_update(entry: dict) -> UpdateRecord:
    where = "update."
    start = get_mapping(entry, "drift_start", where)
    learnt = get_mapping(entry, "drift_learnt", where)
    for key, mapping in (("drift_start", start), ("drift_learnt", learnt)):
        for name in mapping:
            if get_number(mapping, name, f"{where}{key}.") < 0.0:
                raise InputError(
                    f"a one-sigma drift must be >= 0, got {brief(mapping[name])}",
                    line=line_of(mapping, name),
                    field=f"{where}{key}.{name}",
                )
    drift_learnt = {}
    for name, value in learnt.items():
        if not isinstance(name, str):
            raise InputError(
                f"a parameter name is text, got {brief(name)}",
                line=line_of(learnt, str(name)),
                field=f"{where}drift_learnt.{name}",
            )
        try:
            drift_learnt[name] = float(value / parameter_from_name(name).to_display)
        except InputError as err:
            raise InputError(err.reason, line=line_of(learnt, name), field=f"{where}drift_learnt.{name}") from None
    return UpdateRecord(
        drift_start={str(unit): float(v) for unit, v in start.items()},
        learn_drift=get_flag(entry, "learn_drift", where),
        drift_learnt=drift_learnt,
        poses=get_count(entry, "poses", where),
    )


def provenance_tail(provenance: Provenance) -> dict:
    """``target_offsets_source``, ``parent`` and ``update``, the ones present."""
    out: dict[str, object] = {}
    if provenance.target_offsets_source is not None:
        out["target_offsets_source"] = provenance.target_offsets_source
    if provenance.parent is not None:
        parent = provenance.parent
        out["parent"] = {"created": parent.created, **_present(file=parent.file, sha256=parent.sha256)}
    if provenance.update is not None:
        update = provenance.update
        out["update"] = {
            "drift_start": {unit: float(v) for unit, v in update.drift_start.items()},
            "learn_drift": update.learn_drift,
            "drift_learnt": {n: float(v * parameter_from_name(n).to_display) for n, v in update.drift_learnt.items()},
            "poses": update.poses,
        }
    return out


def data_dict(record: DataRecord) -> dict:
    return {"n_poses": record.n_poses, **_present(file=record.file, sha256=record.sha256)}


def _present(**values: object) -> dict:
    return {k: v for k, v in values.items() if v is not None}


# --- identification: method .. metrics, loss, outliers ----------------------------------------------


def read_identification(data: dict) -> IdentificationRecord:
    metrics = get_mapping(data, "metrics")
    names = get_entry(
        data,
        "unidentifiable",
        "a list of text",
        lambda v: isinstance(v, list) and all(isinstance(n, str) for n in v),
    )
    entries = get_entry(
        data,
        "outliers",
        "a list of {pose, residual_mm}",
        lambda v: isinstance(v, list) and all(isinstance(e, dict) for e in v),
    )
    outliers = tuple(
        (get_text(e, "pose", "outliers."), get_number(e, "residual_mm", "outliers.") / MM_PER_M) for e in entries
    )
    warnings = data.get("warnings") or []
    if not isinstance(warnings, list) or not all(isinstance(w, str) for w in warnings):
        raise InputError(
            f"expected a list of text, got {brief(warnings)}", line=line_of(data, "warnings"), field="warnings"
        )
    return IdentificationRecord(
        method=get_text(data, "method"),
        loss=get_text(data, "loss"),
        rank=get_count(data, "rank"),
        n_parameters=get_count(data, "n_parameters"),
        condition_number=get_number(data, "condition_number", finite=False),
        iterations=get_count(data, "iterations"),
        converged=get_flag(data, "converged"),
        unidentifiable=tuple(names),
        before=_metrics(metrics, "before", "metrics."),
        after=_metrics(metrics, "after", "metrics."),
        outliers=outliers,
        warnings=tuple(warnings),
        cross_validation=None if data.get("model_selection") is None else read_cross_validation(data),
    )


def identification_head(record: IdentificationRecord) -> dict:
    """The keys before ``frame``: method .. metrics."""
    return {
        "method": record.method,
        "rank": record.rank,
        "n_parameters": record.n_parameters,
        "condition_number": record.condition_number,
        "iterations": record.iterations,
        "converged": record.converged,
        "unidentifiable": list(record.unidentifiable),
        "metrics": {"before": record.before.to_dict(), "after": record.after.to_dict()},
    }


def outliers_list(record: IdentificationRecord) -> list[dict]:
    return [{"pose": pose, "residual_mm": float(r * MM_PER_M)} for pose, r in record.outliers]


# --- model_selection: how identify --select cv chose the parameters ---------------------------------


def cross_validation_dict(record: CrossValidationRecord) -> dict:
    """The ``model_selection`` entry (mm)."""
    return {
        "method": "cross-validation",
        "n_folds": record.n_folds,
        "seed": record.seed,
        "chosen": record.chosen,
        "predicted_rmse_mm": float(record.predicted_rmse * MM_PER_M),
        "candidates": [
            {"name": name, "n_parameters": n, "cv_rmse_mm": float(rmse * MM_PER_M)}
            for name, n, rmse in record.candidates
        ],
        "extrapolation": record.extrapolation,
    }


def read_cross_validation(data: dict) -> CrossValidationRecord:
    entry, where = get_mapping(data, "model_selection"), "model_selection."
    entries = get_entry(
        entry,
        "candidates",
        "a list of {name, n_parameters, cv_rmse_mm}",
        lambda v: isinstance(v, list) and all(isinstance(e, dict) for e in v),
        where,
    )
    inner = where + "candidates."
    candidates = tuple(
        (
            get_text(e, "name", inner),
            get_count(e, "n_parameters", inner),
            get_number(e, "cv_rmse_mm", inner, finite=False) / MM_PER_M,
        )
        for e in entries
    )
    return CrossValidationRecord(
        n_folds=get_count(entry, "n_folds", where),
        seed=get_count(entry, "seed", where),
        chosen=get_text(entry, "chosen", where),
        predicted_rmse=get_number(entry, "predicted_rmse_mm", where) / MM_PER_M,
        candidates=candidates,
        extrapolation=get_text(entry, "extrapolation", where, optional=True) or "",
    )


# --- validation ----------------------------------------------------------------------------------------


def read_validation(data: dict) -> ValidationRecord:
    entry, where = get_mapping(data, "validation"), "validation."
    eta = entry.get("improvement_percent")
    if eta is not None and not _is_percent_mapping(eta):
        raise InputError(
            "expected a mapping of percentages",
            line=line_of(entry, "improvement_percent"),
            field=where + "improvement_percent",
        )
    previous = None
    if entry.get("previous") is not None:
        record, inner = get_mapping(entry, "previous", where), where + "previous."
        previous = Comparison(
            get_count(record, "n_points", inner),
            _metrics(record, "previous", inner),
            _metrics(record, "updated", inner),
        )
    predicted = None
    if entry.get("predicted_rmse_mm") is not None:
        predicted = get_number(entry, "predicted_rmse_mm", where) / MM_PER_M
    return ValidationRecord(
        n_poses=get_count(entry, "n_poses", where),
        n_points=get_count(entry, "n_points", where),
        before=_metrics(entry, "before", where),
        after=_metrics(entry, "after", where),
        improvement_percent=None if eta is None else _plain(eta),
        predicted_rmse=predicted,
        previous=previous,
    )


def _is_percent_mapping(value: object) -> bool:
    return isinstance(value, dict) and all(
        is_finite_number(v)
        or (isinstance(v, dict) and all(is_finite_number(w) or isinstance(w, float) for w in v.values()))
        for v in value.values()
    )


def _plain(value: Mapping) -> dict:
    """Nested mappings of numbers as plain dicts of floats."""
    return {str(k): _plain(v) if isinstance(v, Mapping) else float(v) for k, v in value.items()}


def validation_dict(record: ValidationRecord) -> dict:
    """An identification's validation carries its predicted RMSE, an update's the previous calibration."""
    out: dict[str, object] = {
        "n_poses": record.n_poses,
        "n_points": record.n_points,
        "before": record.before.to_dict(),
        "after": record.after.to_dict(),
        "improvement_percent": None if record.improvement_percent is None else _plain(record.improvement_percent),
    }
    if record.previous is not None:
        out["previous"] = record.previous.to_dict()
    else:
        out["predicted_rmse_mm"] = None if record.predicted_rmse is None else float(record.predicted_rmse * MM_PER_M)
    return out
