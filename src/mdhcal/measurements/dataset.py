"""The measurement set: joint values, measured points and their metadata (SI)."""

from __future__ import annotations

from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._text import as_path, brief
from ..exceptions import MeasurementsError
from ..units import MAX_TEMPERATURE_C, MIN_TEMPERATURE_C, target_offset_problem
from ._units import FRAMES, SET_NAMES

Array = npt.NDArray[np.float64]


def _empty() -> Array:
    return np.zeros(0)


def _floats(values: npt.ArrayLike, name: str) -> Array:
    """``values`` as a new array of float; numpy's error named no field."""
    try:
        return np.array(values, dtype=float)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name}: expected numbers, got {brief(values)} ({err})") from None


def _read_only(values: npt.ArrayLike, shape: tuple[int, ...], name: str) -> Array:
    out = _floats(values, name)
    if out.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {out.shape}")
    out.setflags(write=False)
    return out


def pose_id_problem(pose_id: str) -> str | None:
    """Why ``pose_id`` cannot be a pose id (None when it can).

    Ids must be non-empty, without surrounding blanks or line breaks, and must
    not start with ``#`` (the line would read back as a comment).
    """
    if not pose_id:
        return "empty pose id"
    if pose_id != pose_id.strip() or "\n" in pose_id or "\r" in pose_id:
        return f"pose id {brief(pose_id)} has surrounding blanks or a line break"
    if pose_id.startswith("#"):
        return f"pose id {brief(pose_id)} starts with '#'"
    return None


@dataclass(frozen=True, eq=False)
class MeasurementSet:
    """Joint values and measured target-sphere centres, one row per pose.

    Rows keep the order of the file. Arrays are read-only. Equality is
    identity (compare the fields to compare two sets).

    Attributes:
        q: Joint values from the controller [rad], shape (M, N).
        points: Measured sphere centres [m], shape (M, S, 3); NaN where a
            sphere was not seen. A (M, 3) array is taken as S = 1.
        pose_ids: Pose id of each row; default "1", "2", ...
        sets: ``identification``, ``validation`` or '' for each row; default ''.
        payload_kg: Payload of each row [kg], shape (M,); default zeros.
        temperature_c: Temperature of each row [deg C], shape (M,) (``temp_c``), or of each row and
            joint, shape (M, N) (``temp1_c``..``tempN_c``), or None.
        sigma: Measurement std [m] of each row, shape (M,), or of each row and
            sphere, shape (M, S) (NaN where the sphere was not seen), or None.
        frame: ``base`` or ``tracker``: the frame the points are given in.
        source: The file the set was read from, or None.
        lines: 1-based file line of each row; () when not read from a file.
        target_offsets: The sphere offsets in the flange frame the file gives (its
            ``# target_offset_mm:`` comment) [m], shape (S, 3), or None.
        outliers: The poses the file names as gross (its ``# outliers:`` comment); ().
        text_sha256: SHA-256 of the file's text when it was read from a text, not from
            ``source`` on disk (standard input); None else.
        orientations: The 6-DoF probe's measured rotation in the points' frame (:mod:`.orientation`),
            shape (M, 3, 3), NaN rows where a pose is position-only; None without orientation data.
        orientation_sigma: Std of each rotation-vector component [rad], shape (M,), NaN where
            position-only; None without orientation data.
    """

    q: Array
    points: Array
    pose_ids: tuple[str, ...] = ()
    sets: tuple[str, ...] = ()
    payload_kg: Array = field(default_factory=_empty)
    temperature_c: Array | None = None
    sigma: Array | None = None
    frame: str = "base"
    source: Path | None = None
    lines: tuple[int, ...] = ()
    target_offsets: Array | None = None
    outliers: tuple[str, ...] = ()
    text_sha256: str | None = None
    orientations: Array | None = None
    orientation_sigma: Array | None = None

    def __post_init__(self) -> None:
        """Check and freeze the fields.

        Raises:
            MeasurementsError: naming the field that does not fit (a ValueError too).
        """
        try:
            self._check_fields()
        except (TypeError, ValueError) as err:  # numpy's "could not convert string to float" too
            if isinstance(err, MeasurementsError):
                raise
            reason = str(err)
            name = next((f.name for f in fields(self) if reason.startswith(f.name)), None)
            if name is not None and reason.startswith(f"{name}: "):
                reason = reason[len(name) + 2 :]
            raise MeasurementsError(reason, field=name) from None

    def _check_fields(self) -> None:
        q = _floats(self.q, "q")  # q and points are copies of their own: frozen, not copied again
        if q.ndim != 2:
            raise ValueError(f"q: expected shape (M, N), got {q.shape}")
        m = len(q)
        points = _floats(self.points, "points")
        if points.ndim == 2:
            points = points[:, None, :].copy()
        if points.ndim != 3 or points.shape[0] != m or points.shape[1] < 1 or points.shape[2] != 3:
            raise ValueError(f"points: expected shape ({m}, S, 3), got {np.shape(self.points)}")
        if not np.all(np.isfinite(q)):
            raise ValueError("q: joint values must be finite")
        seen = np.isfinite(points)
        if np.any(seen.any(axis=2) != seen.all(axis=2)) or np.any(np.isinf(points)):
            raise ValueError("points: each sphere's x, y, z must be all finite or all NaN")
        q.setflags(write=False)
        points.setflags(write=False)
        self._set("q", q)
        self._set("points", points)
        self._check_ids(m)
        payload = np.zeros(m) if np.size(self.payload_kg) == 0 and m > 0 else self.payload_kg
        payload = _read_only(payload, (m,), "payload_kg")
        if not np.all(np.isfinite(payload)) or np.any(payload < 0.0):
            raise ValueError("payload_kg must be finite and >= 0")
        self._set("payload_kg", payload)
        if self.temperature_c is not None:
            per_joint = np.ndim(self.temperature_c) == 2
            temperature = _read_only(self.temperature_c, (m, q.shape[1]) if per_joint else (m,), "temperature_c")
            low, high = MIN_TEMPERATURE_C, MAX_TEMPERATURE_C
            if not np.all((temperature >= low) & (temperature <= high)):  # NaN fails too
                raise ValueError(f"temperature_c must be finite and within {low:g} to {high:g} deg C")
            self._set("temperature_c", temperature)
        if self.sigma is not None:
            per_sphere = np.ndim(self.sigma) == 2
            sigma = _read_only(self.sigma, (m, self.points.shape[1]) if per_sphere else (m,), "sigma")
            seen = np.all(np.isfinite(self.points), axis=2) if per_sphere else np.ones(m, dtype=bool)
            if not np.all(np.isfinite(sigma[seen]) & (sigma[seen] > 0.0)):
                raise ValueError("sigma must be finite and > 0 (for every sphere seen)")
            self._set("sigma", sigma)
        if self.frame not in FRAMES:
            raise ValueError(f"frame must be one of {FRAMES}, got {self.frame!r}")
        self._set("source", None if self.source is None else as_path(self.source, "source"))
        self._set("lines", tuple(int(n) for n in self.lines))
        if self.lines and len(self.lines) != m:
            raise ValueError(f"lines: expected {m} line numbers or none, got {len(self.lines)}")
        if self.target_offsets is not None:
            n = self.points.shape[1]
            self._set("target_offsets", _read_only(self.target_offsets, (n, 3), "target_offsets"))
            if problem := target_offset_problem(self.target_offsets):  # NaN reached the URDF parser
                raise ValueError(f"target_offsets: {problem}")
        self._set("outliers", tuple(str(p) for p in self.outliers))
        self._check_orientations(m)

    @classmethod
    def _checked(cls, **values: object) -> MeasurementSet:
        """A set of fields in their final form that their reader has checked (:mod:`.reader`): no second check.

        Each value must be what :meth:`__post_init__` would make of it (arrays of float, shapes, tuples of
        str and int, a :class:`~pathlib.Path`); the arrays are made read-only, not copied.
        """
        data = object.__new__(cls)
        for item in fields(cls):
            if item.name in values:
                value = values.pop(item.name)
            else:
                value = item.default_factory() if item.default_factory is not MISSING else item.default
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(data, item.name, value)
        if values:
            raise TypeError(f"unknown fields: {sorted(values)}")
        return data

    def _check_orientations(self, m: int) -> None:
        """Rotations (M, 3, 3), all finite or all NaN per row, with a sigma > 0 where given (both or neither)."""
        if (self.orientations is None) != (self.orientation_sigma is None):
            raise ValueError("orientations and orientation_sigma go together")
        if self.orientations is None:
            return
        rotations = _read_only(self.orientations, (m, 3, 3), "orientations")
        sigma = _read_only(self.orientation_sigma, (m,), "orientation_sigma")
        seen = np.isfinite(rotations).reshape(m, 9)
        if np.any(seen.any(axis=1) != seen.all(axis=1)):
            raise ValueError("orientations: each row must be a whole rotation or all NaN")
        given = seen.all(axis=1)
        if np.any(given != np.isfinite(sigma)) or np.any(sigma[given] <= 0.0):
            raise ValueError("orientation_sigma must be > 0 where a rotation is given and NaN elsewhere")
        orthogonal = np.einsum("mji,mjk->mik", rotations[given], rotations[given]) - np.eye(3)
        if orthogonal.size and np.abs(orthogonal).max() > 1e-6:
            raise ValueError("orientations must be rotation matrices")
        self._set("orientations", rotations)
        self._set("orientation_sigma", sigma)

    def _set(self, name: str, value: object) -> None:
        object.__setattr__(self, name, value)

    def _check_ids(self, m: int) -> None:
        ids = tuple(self.pose_ids) or tuple(str(i + 1) for i in range(m))
        sets = tuple(self.sets) or ("",) * m
        if len(ids) != m or len(sets) != m:
            raise ValueError(f"expected {m} pose ids and sets, got {len(ids)} and {len(sets)}")
        for pose_id in ids:
            problem = pose_id_problem(pose_id) if isinstance(pose_id, str) else "pose ids must be strings"
            if problem:
                raise ValueError(problem)
        if len(set(ids)) != m:
            raise ValueError(f"duplicate pose ids: {sorted({i for i in ids if ids.count(i) > 1})}")
        bad = sorted({s for s in sets if s not in ("", *SET_NAMES)})
        if bad:
            raise ValueError(f"sets must be '', 'identification' or 'validation', got {bad}")
        self._set("pose_ids", ids)
        self._set("sets", sets)

    # --- views --------------------------------------------------------------

    def __len__(self) -> int:
        return len(self.q)

    @property
    def n_joints(self) -> int:
        return int(self.q.shape[1])

    @property
    def n_targets(self) -> int:
        """Number of target spheres S."""
        return int(self.points.shape[1])

    @property
    def oriented(self) -> npt.NDArray[np.bool_]:
        """True where a pose has a measured orientation, shape (M,); all False without orientation data."""
        if self.orientations is None:
            return np.zeros(len(self), dtype=bool)
        return np.isfinite(self.orientations[:, 0, 0])

    @property
    def visible(self) -> npt.NDArray[np.bool_]:
        """True where a sphere was seen, shape (M, S)."""
        return ~np.isnan(self.points[:, :, 0])

    def single_point(self) -> Array:
        """The points of a one-sphere set [m], shape (M, 3) (NaN rows where not seen)."""
        if self.n_targets != 1:
            raise ValueError(f"the set has {self.n_targets} target spheres, not one")
        return self.points[:, 0, :]

    def row_label(self, index: int) -> str:
        """``pose 'P001' (file.csv line 5)``: where row ``index`` comes from, for messages."""
        label = f"pose {brief(self.pose_ids[index])}"
        if self.lines and self.source:  # a line of no file (a set made in memory) points nowhere
            label += f" ({self.source} line {self.lines[index]})"
        return label

    def subset(self, indices_or_mask: npt.ArrayLike) -> MeasurementSet:
        """The rows selected by a boolean mask (M,) or by integer indices.

        Rows keep this set's order whatever the order of the indices; selecting
        every row gives the set itself.

        Raises:
            ValueError: on a mask of the wrong length or repeated indices.
            IndexError: on an index out of range.
        """
        selector = np.asarray(indices_or_mask)
        m = len(self)
        if selector.dtype == bool:
            if selector.shape != (m,):
                raise ValueError(f"mask: expected shape ({m},), got {selector.shape}")
            rows = np.flatnonzero(selector)
        else:
            if selector.size and not np.issubdtype(selector.dtype, np.integer):
                raise ValueError(f"indices must be integers or a boolean mask, got dtype {selector.dtype}")
            index = selector.astype(int).reshape(-1)
            if np.any((index < -m) | (index >= m)):
                raise IndexError(f"row index out of range for {m} rows")
            index = np.where(index < 0, index + m, index)
            if len(np.unique(index)) != len(index):
                raise ValueError("repeated row indices")
            rows = np.sort(index)
        if len(rows) == m:  # every row, in order: the set itself (it cannot change)
            return self
        return MeasurementSet(
            q=self.q[rows],
            points=self.points[rows],
            pose_ids=tuple(self.pose_ids[i] for i in rows),
            sets=tuple(self.sets[i] for i in rows),
            payload_kg=self.payload_kg[rows],
            temperature_c=None if self.temperature_c is None else self.temperature_c[rows],
            sigma=None if self.sigma is None else self.sigma[rows],
            frame=self.frame,
            source=self.source,
            lines=tuple(self.lines[i] for i in rows) if self.lines else (),
            target_offsets=self.target_offsets,
            outliers=self.outliers,
            text_sha256=self.text_sha256,
            orientations=None if self.orientations is None else self.orientations[rows],
            orientation_sigma=None if self.orientation_sigma is None else self.orientation_sigma[rows],
        )

    def split(self) -> tuple[MeasurementSet, MeasurementSet]:
        """(identification, validation) rows; rows whose set is '' are identification."""
        validation = np.array([s == "validation" for s in self.sets], dtype=bool)
        return self.subset(~validation), self.subset(validation)
