"""Corrected model files: calibration file, corrected MD-H table, corrected URDF.

The calibration file (YAML, mm and deg) is the record of one calibration: the
nominal table it applies to, every parameter with value, std, unit and status
(identified or held at nominal), the target offsets, the metrics, the data
file's SHA-256, the date and the mdhcal version. :func:`load_calibration`
reads it back into the same corrected model, and exporting a loaded
calibration writes the same files again (a fixed point): the numbers in the
file, in mm and deg, are the source of truth.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt
import yourdfpy

from .._version import __version__
from .._yaml import dump_yaml, line_of, parse_yaml, read_yaml
from ..exceptions import InputError
from ..identification.parameters import COMPLIANCE, ParameterSet, apply_errors, parameter_from_name
from ..identification.result import IdentificationResult, residuals_in_base
from ..model.mdh import MdhTable
from ..model.mdh_yaml import mdh_from_dict, mdh_to_dict, save_mdh_yaml
from ..model.robot import MdhRobot
from ..model.rotations import rpy_to_matrix
from ..model.urdf import apply_table, set_target_offset, table_to_urdf, write_urdf

Array = npt.NDArray[np.float64]

CALIBRATION_FORMAT = "mdhcal-calibration/1"


@dataclass(frozen=True)
class Calibration:
    """A calibration as stored in a file.

    Attributes:
        nominal_table: The table the errors apply to.
        parameters: All candidate parameters, in order.
        values_display: Errors in mm / deg, shape (P,).
        std_display: One-sigma in mm / deg (0 for held), shape (P,).
        status: ``identified`` or ``held`` per parameter.
        target_offsets_mm: Sphere positions in the flange frame, shape (S, 3).
        metadata: Everything else in the file (metrics, hashes, date, version...).
    """

    nominal_table: MdhTable
    parameters: ParameterSet
    values_display: Array
    std_display: Array
    status: tuple[str, ...]
    target_offsets_mm: Array
    metadata: dict = field(default_factory=dict, compare=False)

    @property
    def values(self) -> Array:
        """Errors in SI units, shape (P,)."""
        return self.values_display / self.parameters.display_factors()

    @property
    def target_offsets(self) -> Array:
        """Sphere positions in the flange frame [m], shape (S, 3)."""
        return self.target_offsets_mm / 1e3

    @property
    def corrected_table(self) -> MdhTable:
        return apply_errors(self.nominal_table, self.parameters, self.values)

    def corrected_robot(self) -> MdhRobot:
        """The calibrated model, measured point at the first target offset."""
        return MdhRobot.from_table(self.corrected_table, self.target_offsets[0])

    def nominal_robot(self) -> MdhRobot:
        return MdhRobot.from_table(self.nominal_table, self.target_offsets[0])

    @property
    def frame(self) -> str:
        """``base`` or ``tracker``: the frame of the data this calibration came from."""
        return str(self.metadata.get("frame", "base"))

    @property
    def base_transform(self) -> Array | None:
        """Identified tracker-to-base transform (4, 4), or None for base-frame data."""
        record = self.metadata.get("base_transform")
        if not record:
            return None
        transform = np.eye(4)
        transform[:3, :3] = rpy_to_matrix(np.radians(record["rpy_deg"]))
        transform[:3, 3] = np.asarray(record["xyz_mm"], dtype=float) / 1e3
        return transform

    def covariance(self) -> tuple[list[str], Array]:
        """Names and covariance [SI^2] of the identified parameters (from the file)."""
        record = self.metadata.get("covariance") or {"parameters": [], "matrix": []}
        names = list(record["parameters"])
        factors = np.array([self.parameters.parameters[self.parameters.index(n)].to_display for n in names])
        matrix = np.asarray(record["matrix"], dtype=float).reshape(len(names), len(names))
        return names, matrix / np.outer(factors, factors) if names else matrix

    @property
    def payload_com(self) -> Array:
        """Payload centre of mass in the flange frame [m] (``payload_com_mm`` in the file; default 0)."""
        value = self.metadata.get("payload_com_mm") or (0.0, 0.0, 0.0)
        return np.asarray(value, dtype=float).reshape(3) / 1e3

    @property
    def compliance(self) -> dict[int, float]:
        """Identified joint compliances: 1-based joint -> c [rad/(N m)] (empty when none)."""
        return {p.index: float(v) for p, v in zip(self.parameters, self.values) if p.group == COMPLIANCE}

    def residuals(self, measurements, *, calibrated: bool = True) -> Array:
        """measured - predicted in the base frame [m], shape (M, S, 3), for the calibrated or nominal model.

        Tracker-frame data go through the identified base transform (for the
        nominal model too: registration is not part of the robot).
        """
        robot = self.corrected_robot() if calibrated else self.nominal_robot()
        compliance = self.compliance if calibrated else None
        return residuals_in_base(
            robot, measurements, self.target_offsets, self.base_transform, compliance, self.payload_com
        )

    @classmethod
    def from_result(
        cls, result: IdentificationResult, *, data_path: str | Path | None = None, extra: dict | None = None
    ) -> Calibration:
        """The calibration of an identification result."""
        factors = result.parameters.display_factors()
        metadata = {
            "created": _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat(),
            "mdhcal_version": __version__,
            "data": _data_record(data_path, len(result.pose_ids)),
            "method": result.method,
            "rank": int(result.rank),
            "n_parameters": len(result.parameters),
            "condition_number": float(result.condition_number),
            "iterations": result.iterations,
            "converged": bool(result.converged),
            "unidentifiable": [str(direction) for direction in result.unidentifiable],
            "metrics": {"before": result.before.to_dict(), "after": result.after.to_dict()},
            "frame": result.frame,
            "loss": result.loss,
            "base_transform": result.base_transform_summary(),
            "target_offsets_std_mm": [[float(v * 1e3) for v in row] for row in result.target_offsets_std()],
            "covariance": _covariance_record(result),
            "outliers": [{"pose": pose, "residual_mm": mm} for pose, mm in result.outliers],
            **(extra or {}),
        }
        raw = cls(
            nominal_table=result.nominal_table,
            parameters=result.parameters,
            values_display=np.asarray(result.values) * factors,
            std_display=np.asarray(result.std) * factors,
            status=tuple("identified" if n in result.identified else "held" for n in result.parameters.names),
            target_offsets_mm=np.asarray(result.target_offsets) * 1e3,
            metadata=metadata,
        )
        # Hold exactly the numbers the file will hold, so that the model made
        # now and the one read back from the file are the same to the bit.
        return calibration_from_data(parse_yaml(dump_yaml(calibration_to_dict(raw))), None)


def _covariance_record(result: IdentificationResult) -> dict:
    """Covariance of the identified parameters in display units (mm, deg, ...)."""
    names = list(result.identified)
    factors = np.array([result.parameters.parameters[result.parameters.index(n)].to_display for n in names])
    matrix = np.asarray(result.covariance) * np.outer(factors, factors)
    return {"parameters": names, "matrix": [[float(v) for v in row] for row in matrix]}


def _data_record(data_path: str | Path | None, n_poses: int) -> dict:
    record: dict[str, object] = {"n_poses": n_poses}
    if data_path is not None:
        path = Path(data_path)
        record["file"] = str(path)
        record["sha256"] = hashlib.sha256(path.read_bytes()).hexdigest()
    return record


def calibration_to_dict(calibration: Calibration) -> dict:
    """The YAML form of a calibration."""
    params = {}
    for p, value, std, status in zip(
        calibration.parameters, calibration.values_display, calibration.std_display, calibration.status
    ):
        params[p.name] = {"value": float(value), "std": float(std), "unit": p.display_unit, "status": status}
    meta = dict(calibration.metadata)
    head = {key: meta.pop(key) for key in ("created", "mdhcal_version") if key in meta}
    return {
        "format": CALIBRATION_FORMAT,
        **head,
        "parameters": params,
        "target_offsets_mm": [[float(v) for v in row] for row in calibration.target_offsets_mm],
        **meta,
        "nominal_table": mdh_to_dict(calibration.nominal_table),
    }


def save_calibration(calibration: Calibration, path: str | Path) -> Path:
    """Write the calibration file."""
    header = (
        "# mdhcal calibration file. Values are errors added to the nominal MD-H table\n"
        "# below (mm and deg). 'held' parameters were not estimated because the data\n"
        "# cannot separate them (see 'unidentifiable'): they stay at nominal, or, after\n"
        "# an update, at the previous calibration's value.\n"
    )
    path = Path(path)
    path.write_text(dump_yaml(calibration_to_dict(calibration), header=header), encoding="utf-8")
    return path


def load_calibration(path: str | Path) -> Calibration:
    """Read a calibration file.

    Raises:
        InputError: naming the file, line and key of the first bad entry.
    """
    path = Path(path)
    return calibration_from_data(read_yaml(path), path)


def calibration_from_data(data: object, path: Path | None) -> Calibration:
    """A calibration from parsed YAML (``path`` is named in errors)."""
    if not isinstance(data, dict) or data.get("format") != CALIBRATION_FORMAT:
        raise InputError(
            f"not an mdhcal calibration file (expected format: {CALIBRATION_FORMAT})", path=path, line=1, field="format"
        )
    table = _nominal_table(data, path)
    entries = _mapping(data, "parameters", path)
    parameters, values, stds, status = [], [], [], []
    for name, entry in entries.items():
        where = {"path": path, "line": line_of(entries, name), "field": name}
        try:
            parameter = parameter_from_name(name)
        except InputError as err:
            raise InputError(err.reason, **where) from None
        if not isinstance(entry, dict) or entry.get("status") not in ("identified", "held"):
            raise InputError("expected {value, std, unit, status: identified|held}", **where)
        if entry.get("unit") != parameter.display_unit:
            raise InputError(f"unit must be {parameter.display_unit!r}, got {entry.get('unit')!r}", **where)
        for key in ("value", "std"):
            value = entry.get(key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
                raise InputError(f"'{key}' must be a finite number, got {value!r}", **where)
        if entry["std"] < 0:
            raise InputError("'std' must be >= 0", **where)
        parameters.append(parameter)
        values.append(float(entry["value"]))
        stds.append(float(entry["std"]))
        status.append(entry["status"])
    offsets = _number_rows(data, "target_offsets_mm", path, default=[[0.0, 0.0, 0.0]])
    _check_metadata(data, path)
    unknown = set((data.get("covariance") or {}).get("parameters", [])) - {p.name for p in parameters}
    if unknown:
        reason = f"covariance names parameters that are not in 'parameters': {sorted(unknown)}"
        raise InputError(reason, path=path, line=line_of(data, "covariance"), field="covariance")
    known = {"format", "parameters", "target_offsets_mm", "nominal_table"}
    return Calibration(
        nominal_table=table,
        parameters=ParameterSet(tuple(parameters)),
        values_display=np.array(values),
        std_display=np.array(stds),
        status=tuple(status),
        target_offsets_mm=offsets,
        metadata={k: v for k, v in data.items() if k not in known},
    )


def _number_rows(data: dict, key: str, path: Path | None, default: list | None = None, size: int = 3) -> Array:
    """A list of rows of ``size`` finite numbers (or one row), as an array (N, size)."""
    value = data.get(key, default)
    rows = value if isinstance(value, list) and value and isinstance(value[0], list) else [value]
    good = isinstance(value, list) and all(
        isinstance(row, list)
        and len(row) == size
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) for v in row)
        for row in rows
    )
    if not good:
        raise InputError(
            f"expected rows of {size} finite numbers, got {value!r}", path=path, line=line_of(data, key), field=key
        )
    return np.array(rows, dtype=float).reshape(-1, size)


def _check_metadata(data: dict, path: Path | None) -> None:
    """The parts of the file that change the model: frame, tracker transform, covariance."""
    if data.get("payload_com_mm") is not None:
        _number_rows(data, "payload_com_mm", path)
    frame = data.get("frame", "base")
    if frame not in ("base", "tracker"):
        raise InputError(
            f"frame must be 'base' or 'tracker', got {frame!r}", path=path, line=line_of(data, "frame"), field="frame"
        )
    transform = data.get("base_transform")
    if transform is not None:
        if not isinstance(transform, dict):
            raise InputError(
                "expected xyz_mm and rpy_deg", path=path, line=line_of(data, "base_transform"), field="base_transform"
            )
        for key in ("xyz_mm", "rpy_deg"):
            _number_rows(transform, key, path)
    if frame == "tracker" and transform is None:
        raise InputError(
            "a tracker-frame calibration needs its base_transform",
            path=path,
            line=line_of(data, "frame"),
            field="base_transform",
        )
    covariance = data.get("covariance")
    if covariance is not None:
        names = covariance.get("parameters") if isinstance(covariance, dict) else None
        where = {"path": path, "line": line_of(data, "covariance"), "field": "covariance"}
        if not isinstance(names, list):
            raise InputError("expected {parameters: [...], matrix: [[...]]}", **where)
        matrix = _number_rows(covariance, "matrix", path, size=len(names)) if names else np.zeros((0, 0))
        if matrix.shape != (len(names), len(names)) or not np.allclose(matrix, matrix.T, rtol=1e-9, atol=1e-30):
            raise InputError(f"matrix must be a symmetric {len(names)}x{len(names)} matrix", **where)


def _mapping(data: dict, key: str, path: Path) -> dict:
    value = data.get(key)
    if not isinstance(value, dict) or not value:
        raise InputError("expected a non-empty mapping", path=path, line=line_of(data, key), field=key)
    return value


def _nominal_table(data: dict, path: Path) -> MdhTable:
    return mdh_from_dict(_mapping(data, "nominal_table", path), path)


def corrected_urdf(calibration: Calibration, nominal_urdf: yourdfpy.URDF | None = None) -> yourdfpy.URDF:
    """The corrected URDF: the nominal one with corrected joint origins and target offset."""
    nominal_urdf = nominal_urdf or table_to_urdf(calibration.nominal_table)
    return set_target_offset(apply_table(nominal_urdf, calibration.corrected_table), calibration.target_offsets[0])


def export_calibration(
    calibration: Calibration,
    out_dir: str | Path,
    *,
    nominal_urdf: yourdfpy.URDF | None = None,
    urdf_text=None,
) -> dict[str, Path]:
    """Write calibration.yaml, corrected.mdh.yaml and corrected.urdf into ``out_dir``.

    Args:
        calibration: What to write.
        out_dir: Folder (created).
        nominal_urdf: The URDF to correct (generated from the table by default).
        urdf_text: ``corrected table -> URDF text``, for a robot whose own URDF
            is to be corrected in place (:func:`mdhcal.model.extract.corrected_urdf_xml`).

    Returns:
        Kind -> written path.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        "calibration": out / "calibration.yaml",
        "table": out / "corrected.mdh.yaml",
        "urdf": out / "corrected.urdf",
    }
    save_calibration(calibration, paths["calibration"])
    header = (
        f"Corrected MD-H table of {calibration.nominal_table.name}: nominal + identified errors.\n"
        f"Written by mdhcal {__version__} from {paths['calibration'].name}."
    )
    save_mdh_yaml(calibration.corrected_table, paths["table"], header=header)
    if urdf_text is not None:
        paths["urdf"].write_text(urdf_text(calibration.corrected_table), encoding="utf-8")
    else:
        write_urdf(corrected_urdf(calibration, nominal_urdf), paths["urdf"])
    return paths
