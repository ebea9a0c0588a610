"""The orientation columns of a measurement CSV: a 6-DoF probe's rotation per pose, and its sigma.

A 6-DoF probe (a Leica T-Mac, a Faro 6Probe) gives each pose's orientation beside its position. The
measurement file carries it in one of two column sets, named by the columns (as in a TCP pose file):

- ``qw, qx, qy, qz``: a unit quaternion, scalar first. A quaternion whose norm is within
  :data:`QUATERNION_NORM_TOLERANCE` of 1 is normalised; a farther one is refused (file, line, column);
- ``roll_deg, pitch_deg, yaw_deg``: URDF fixed-axis roll-pitch-yaw, ``R = Rz(yaw) Ry(pitch) Rx(roll)``.

The rotation is the probe frame's orientation in the frame of the points (``# frame:``). A row may
leave all its orientation cells empty: that pose is position-only, so one file mixes 6-DoF rows with
rows of a plain sphere. Orientation columns go with one probe (``x_mm, y_mm, z_mm``), not with
numbered spheres.

``sigma_deg`` (per row, > 0) is the std of each rotation-vector component [deg]; without the column, a
``# sigma_deg: 0.002`` comment gives it for every row, and without either it is
:data:`DEFAULT_SIGMA_DEG`.
"""

from __future__ import annotations

import re
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from ..exceptions import InputError
from ..model.rotations import rpy_to_matrix
from ..units import DEG
from ._cells import CsvFile, Problems

Array = npt.NDArray[np.float64]
Mask = npt.NDArray[np.bool_]

QUATERNION_COLUMNS = ("qw", "qx", "qy", "qz")
RPY_COLUMNS = ("roll_deg", "pitch_deg", "yaw_deg")
ORIENTATION_SETS = {"quaternion": QUATERNION_COLUMNS, "rpy": RPY_COLUMNS}
ORIENTATION_COLUMNS = (*QUATERNION_COLUMNS, *RPY_COLUMNS, "sigma_deg")
QUATERNION_NORM_TOLERANCE = 5e-4  # a quaternion written with 4 decimals is within 1e-4
DEFAULT_SIGMA_DEG = 0.01  # [deg] a 6-DoF probe's orientation, per axis (Leica T-Mac: about 0.01 deg)
_MIN_SIGMA_DEG = 1e-7  # least sigma: a smaller weight overflows the least squares
_SIGMA_DEG_RE = re.compile(r"#\s*sigma_deg\s*:(.*)$", re.IGNORECASE)


def orientation_layout(
    position: dict[str, int], numbered: bool, fail: Callable[[str, str | None], InputError]
) -> tuple[str, tuple[int, ...], int | None] | None:
    """The orientation columns of a header: (``quaternion`` or ``rpy``, their columns, the sigma_deg column).

    Args:
        position: Column of each header name.
        numbered: The sphere columns are numbered (x1_mm, ...).
        fail: Makes the header's error for (reason, column).

    Returns:
        None without orientation columns.
    """
    present = [kind for kind, names in ORIENTATION_SETS.items() if any(name in position for name in names)]
    sigma = position.get("sigma_deg")
    if not present:
        if sigma is not None:
            raise fail("sigma_deg without orientation columns (qw, qx, qy, qz or roll_deg, pitch_deg, yaw_deg)", None)
        return None
    if len(present) > 1:
        raise fail("give quaternion (qw, qx, qy, qz) or rpy (roll_deg, pitch_deg, yaw_deg) columns, not both", "qw")
    names = ORIENTATION_SETS[present[0]]
    for name in names:
        if name not in position:
            raise fail(f"missing orientation column ({', '.join(names)} go together)", name)
    if numbered:
        raise fail("orientation columns go with one probe (x_mm, y_mm, z_mm), not numbered spheres", names[0])
    return present[0], tuple(position[name] for name in names), sigma


def read_orientations(
    cells: CsvFile, problems: Problems, kind: str, columns: tuple[int, ...], sigma_column: int | None
) -> tuple[Array, Array]:
    """The rotations (NaN where the row gives none) and their sigma [rad] (NaN there too).

    Args:
        cells: The file.
        problems: Where a bad cell is added.
        kind: ``quaternion`` or ``rpy``.
        columns: The orientation columns, in the order of :data:`ORIENTATION_SETS`.
        sigma_column: The ``sigma_deg`` column, or None (the comment or the default).

    Returns:
        Rotations, shape (M, 3, 3), and sigma [rad], shape (M,).
    """
    read = [cells.numbers(k, problems, required=False) for k in columns]
    values = np.stack([v for v, _ in read], axis=1)
    empty = np.stack([e for _, e in read], axis=1)
    none = empty.all(axis=1)
    partly = empty.any(axis=1) & ~none
    for k, column in enumerate(columns):
        problems.add(partly & empty[:, k], column, lambda row: "orientation partly empty: fill every cell or none")
    usable = ~empty.any(axis=1) & np.isfinite(values).all(axis=1)
    rotations = np.full((len(cells), 3, 3), np.nan)
    if kind == "quaternion":
        with np.errstate(over="ignore"):  # finite cells whose norm overflows: a norm of inf, far from 1
            norm = np.linalg.norm(values, axis=1)
        bad = usable & ~(np.abs(norm - 1.0) <= QUATERNION_NORM_TOLERANCE)
        reason = f"the quaternion (qw, qx, qy, qz) has norm {{:.6g}}, not 1 (within {QUATERNION_NORM_TOLERANCE:g})"
        problems.add(bad, columns[0], lambda row: reason.format(norm[row]))
        usable &= ~bad
        rotations[usable] = quaternion_to_matrix(values[usable] / norm[usable, None])
    else:
        rotations[usable] = [rpy_to_matrix(row * DEG) for row in values[usable]]
    sigma = _sigma_rad(cells, problems, sigma_column, ~none)
    return rotations, np.where(none, np.nan, sigma)


def _sigma_rad(cells: CsvFile, problems: Problems, column: int | None, oriented: Mask) -> Array:
    """sigma [rad] of each row: the ``sigma_deg`` column (filled where a row has an orientation), the comment,
    or the default."""
    if column is None:
        return np.full(len(cells), sigma_deg_comment(cells) * DEG)
    values, empty = cells.numbers(column, problems, required=False)
    problems.add(empty & oriented, column, lambda row: "empty cell (the row has an orientation)")
    problems.add(oriented & (values <= 0.0), column, lambda row: f"sigma must be > 0, got {values[row]:g}")
    small = oriented & (values > 0.0) & (values < _MIN_SIGMA_DEG)
    problems.add(small, column, lambda row: f"sigma must be at least {_MIN_SIGMA_DEG:g} deg, got {values[row]:g}")
    return values * DEG


def sigma_deg_comment(cells: CsvFile) -> float:
    """The ``# sigma_deg: S`` comment's value [deg] (> 0), or :data:`DEFAULT_SIGMA_DEG` without it.

    Raises:
        InputError: on a comment whose value is not a number > 0, naming its line.
    """
    for number, text in cells.comments:
        match = _SIGMA_DEG_RE.match(text)
        if not match:
            continue
        value = match.group(1).strip()
        try:
            sigma = float(value)
        except ValueError:
            sigma = float("nan")
        if not (np.isfinite(sigma) and sigma >= _MIN_SIGMA_DEG):
            reason = f"expected a sigma in deg, at least {_MIN_SIGMA_DEG:g}, got {value!r}"
            raise InputError(reason, path=cells.path, line=number, field="sigma_deg")
        return sigma
    return DEFAULT_SIGMA_DEG


def quaternion_to_matrix(quaternion: npt.ArrayLike) -> Array:
    """Rotation of unit quaternions (w, x, y, z), shape (..., 4) -> (..., 3, 3)."""
    w, x, y, z = np.moveaxis(np.asarray(quaternion, dtype=float), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=-2,
    )


def matrix_to_quaternion(rotation: npt.ArrayLike, like: npt.ArrayLike | None = None) -> Array:
    """Unit quaternions (w, x, y, z) of rotations (..., 3, 3), shape (..., 4).

    Args:
        rotation: Rotation matrices, shape (..., 3, 3).
        like: Quaternions whose sign to keep, shape (..., 4) (a quaternion and its negative are one
            rotation); default: ``w >= 0``.
    """
    from scipy.spatial.transform import Rotation

    matrices = np.asarray(rotation, dtype=float)
    xyzw = Rotation.from_matrix(matrices.reshape(-1, 3, 3)).as_quat()
    wxyz = np.column_stack([xyzw[:, 3], xyzw[:, :3]]).reshape(*matrices.shape[:-2], 4)
    reference = np.broadcast_to([1.0, 0.0, 0.0, 0.0], wxyz.shape) if like is None else np.asarray(like, dtype=float)
    return np.where(np.sum(wxyz * reference, axis=-1, keepdims=True) < 0.0, -wxyz, wxyz)
