"""The calibration file's form of the records (provenance, identification, validation), and its checks.

Private to :mod:`mdhcal.calibration._file_format`: mm in the file, metres in
the records; out ``x * 1000``, in ``x / 1000`` (see there).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .._text import brief
from .._yaml import is_finite_number, line_of
from ..exceptions import InputError
from ..identification.metrics import Metrics
from ..identification.parameters import parameter_from_name
from ..units import MM_PER_M
from .records import (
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


@dataclass
class FileError(Exception):
    """A bad entry: why, its line and its key (the reader adds the file)."""

    reason: str
    line: int | None
    field: str


def number_rows(
    data: dict, key: str, *, default: list | None = None, size: int = 3, where: str = "", one: bool = False
) -> Array:
    """A list of rows of ``size`` finite numbers (or one row), as an array (N, size).

    With ``one``, exactly one flat row, returned with shape (size,). The error
    names the first bad entry (``... but matrix[3][4] is nan``), not the whole value.
    """
    value = data.get(key, default)
    problem = _rows_problem(value, size, one, key)
    if problem:
        raise FileError(problem, line_of(data, key), where + key)
    array = np.array(value, dtype=float)
    return array.reshape(size) if one else array.reshape(-1, size)


def _rows_problem(value: object, size: int, one: bool, name: str) -> str | None:
    """What is wrong with ``value`` as rows of ``size`` finite numbers, or None."""
    flat = isinstance(value, list) and not any(isinstance(row, list) for row in value)
    wanted = f"a list of {size} finite numbers" if one or flat else f"rows of {size} finite numbers"
    if not isinstance(value, list) or not value:
        return f"expected {wanted}, got {brief(value)}"
    if one and not flat:
        return f"expected one row of {size} finite numbers, got {len(value)} rows"
    rows = [value] if flat else value
    for i, row in enumerate(rows):
        at = name if flat else f"{name}[{i}]"
        if not isinstance(row, list):
            return f"expected {wanted}, but {at} is {brief(row)}"
        if len(row) != size:
            return f"expected {wanted}, but {at} has {len(row)}"
        for j, entry in enumerate(row):
            if not is_finite_number(entry):
                return f"expected {wanted}, but {at}[{j}] is {brief(entry)}"
    return None


def to_rows(array: npt.ArrayLike, factor: float) -> list[list[float]]:
    """Rows of ``array * factor`` as lists of floats."""
    return [[float(v * factor) for v in row] for row in np.asarray(array, dtype=float).reshape(-1, 3)]


def _is_float(value: object) -> bool:
    """A float, finite or not (nan, inf)."""
    return isinstance(value, float)


def _get(data: dict, key: str, where: str, kind: str, check) -> object:
    if key not in data:
        raise FileError("missing key", line_of(data), where + key)
    value = data[key]
    if not check(value):
        raise FileError(f"expected {kind}, got {brief(value)}", line_of(data, key), where + key)
    return value


def _text(data: dict, key: str, where: str = "", optional: bool = False) -> str | None:
    if optional and data.get(key) is None:
        return None
    return str(_get(data, key, where, "text", lambda v: isinstance(v, str)))


def _integer(data: dict, key: str, where: str = "") -> int:
    return int(
        _get(
            data, key, where, "a whole number >= 0", lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 0
        )
    )


def _number(data: dict, key: str, where: str = "", finite: bool = True) -> float:
    return float(_get(data, key, where, "a number", lambda v: is_finite_number(v) or (not finite and _is_float(v))))


def _flag(data: dict, key: str, where: str = "") -> bool:
    return bool(_get(data, key, where, "true or false", lambda v: isinstance(v, bool)))


def _mapping(data: dict, key: str, where: str = "") -> dict:
    return _get(data, key, where, "a mapping", lambda v: isinstance(v, dict))  # type: ignore[return-value]


def _metrics(data: dict, key: str, where: str) -> Metrics:
    record = _mapping(data, key, where)
    try:
        return Metrics.from_dict(record)
    except ValueError as err:
        raise FileError(str(err), line_of(data, key), where + key) from None


# --- provenance: created, mdhcal_version, data, target_offsets_source, parent, update ---------------


def read_provenance(data: dict) -> Provenance:
    record = None
    if data.get("data") is not None:
        entry = _mapping(data, "data")
        where = "data."
        record = DataRecord(
            _integer(entry, "n_poses", where),
            _text(entry, "file", where, optional=True),
            _text(entry, "sha256", where, optional=True),
        )
    parent = None
    if data.get("parent") is not None:
        entry, where = _mapping(data, "parent"), "parent."
        parent = ParentRecord(
            _text(entry, "created", where, optional=True),
            _text(entry, "file", where, optional=True),
            _text(entry, "sha256", where, optional=True),
        )
    return Provenance(
        created=_text(data, "created", optional=True),
        mdhcal_version=_text(data, "mdhcal_version", optional=True),
        data=record,
        target_offsets_source=_text(data, "target_offsets_source", optional=True),
        parent=parent,
        update=None if data.get("update") is None else _read_update(_mapping(data, "update")),
    )


def _read_update(entry: dict) -> UpdateRecord:
    where = "update."
    start = _mapping(entry, "drift_start", where)
    learnt = _mapping(entry, "drift_learnt", where)
    for key, mapping in (("drift_start", start), ("drift_learnt", learnt)):
        for name in mapping:
            if _number(mapping, name, f"{where}{key}.") < 0.0:
                raise FileError(
                    f"a one-sigma drift must be >= 0, got {mapping[name]!r}",
                    line_of(mapping, name),
                    f"{where}{key}.{name}",
                )
    drift_learnt = {}
    for name, value in learnt.items():
        if not isinstance(name, str):
            raise FileError(
                f"a parameter name is text, got {brief(name)}",
                line_of(learnt, str(name)),
                f"{where}drift_learnt.{name}",
            )
        try:
            drift_learnt[name] = float(value / parameter_from_name(name).to_display)
        except InputError as err:
            raise FileError(err.reason, line_of(learnt, name), f"{where}drift_learnt.{name}") from None
    return UpdateRecord(
        drift_start={str(unit): float(v) for unit, v in start.items()},
        learn_drift=_flag(entry, "learn_drift", where),
        drift_learnt=drift_learnt,
        poses=_integer(entry, "poses", where),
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
    metrics = _mapping(data, "metrics")
    names = _get(
        data,
        "unidentifiable",
        "",
        "a list of text",
        lambda v: isinstance(v, list) and all(isinstance(n, str) for n in v),
    )
    entries = _get(
        data,
        "outliers",
        "",
        "a list of {pose, residual_mm}",
        lambda v: isinstance(v, list) and all(isinstance(e, dict) for e in v),
    )
    outliers = tuple(
        (_text(e, "pose", "outliers."), _number(e, "residual_mm", "outliers.") / MM_PER_M) for e in entries
    )
    warnings = data.get("warnings") or []
    if not isinstance(warnings, list) or not all(isinstance(w, str) for w in warnings):
        raise FileError(f"expected a list of text, got {warnings!r}", line_of(data, "warnings"), "warnings")
    return IdentificationRecord(
        method=_text(data, "method"),
        loss=_text(data, "loss"),
        rank=_integer(data, "rank"),
        n_parameters=_integer(data, "n_parameters"),
        condition_number=_number(data, "condition_number", finite=False),
        iterations=_integer(data, "iterations"),
        converged=_flag(data, "converged"),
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
    entry, where = _mapping(data, "model_selection"), "model_selection."
    entries = _get(
        entry,
        "candidates",
        where,
        "a list of {name, n_parameters, cv_rmse_mm}",
        lambda v: isinstance(v, list) and all(isinstance(e, dict) for e in v),
    )
    inner = where + "candidates."
    candidates = tuple(
        (_text(e, "name", inner), _integer(e, "n_parameters", inner), _number(e, "cv_rmse_mm", inner, False) / MM_PER_M)
        for e in entries
    )
    return CrossValidationRecord(
        n_folds=_integer(entry, "n_folds", where),
        seed=_integer(entry, "seed", where),
        chosen=_text(entry, "chosen", where),
        predicted_rmse=_number(entry, "predicted_rmse_mm", where) / MM_PER_M,
        candidates=candidates,
        extrapolation=_text(entry, "extrapolation", where, optional=True) or "",
    )


# --- validation ----------------------------------------------------------------------------------------


def read_validation(data: dict) -> ValidationRecord:
    entry, where = _mapping(data, "validation"), "validation."
    eta = entry.get("improvement_percent")
    if eta is not None and not _is_percent_mapping(eta):
        raise FileError(
            "expected a mapping of percentages", line_of(entry, "improvement_percent"), where + "improvement_percent"
        )
    previous = None
    if entry.get("previous") is not None:
        record, inner = _mapping(entry, "previous", where), where + "previous."
        previous = Comparison(
            _integer(record, "n_points", inner), _metrics(record, "previous", inner), _metrics(record, "updated", inner)
        )
    predicted = None
    if entry.get("predicted_rmse_mm") is not None:
        predicted = _number(entry, "predicted_rmse_mm", where) / MM_PER_M
    return ValidationRecord(
        n_poses=_integer(entry, "n_poses", where),
        n_points=_integer(entry, "n_points", where),
        before=_metrics(entry, "before", where),
        after=_metrics(entry, "after", where),
        improvement_percent=None if eta is None else _plain(eta),
        predicted_rmse=predicted,
        previous=previous,
    )


def _is_percent_mapping(value: object) -> bool:
    return isinstance(value, dict) and all(
        is_finite_number(v) or (isinstance(v, dict) and all(is_finite_number(w) or _is_float(w) for w in v.values()))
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
