"""A new set-up: register the tracker and the probe on a few poses, with the calibration frozen.

The tracker and the probe's mount move between sessions; the arm does not.
:func:`register` fits, on the poses it is given (or on ``K`` spread poses it
chooses, :func:`spread_poses`), the tracker-to-base transform (6 DoF,
tracker-frame data), the sphere offsets in the flange frame and, with a 6-DoF
probe's rotations, the probe's rotation in the flange, with the calibration's
kinematics and full model (compliance, gravity, scale: every group) frozen. The
rotations are residual rows beside the points, each weighted by its
``sigma_deg``. What the poses cannot see is kept at its previous value with a
one-line note (:mod:`._registration_fit`): the offset of a probe held at one
orientation merges with the base translation, the turn about a straight line
of points moves none of them (a 6-DoF probe's rotations see that turn, given
the probe's rotation). Holding them moves no measured point of the session.
What cannot be the arm's (residuals far above the stated sigma and the
calibration's own fit, a gross pose) is refused.

The :class:`Registration` passes on: :meth:`Registration.apply` gives the
calibration with the session's tracker and offsets.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from ..exceptions import InputError, OptionsError
from ..identification import DEFAULT_SIGMA, Metrics, compute_metrics
from ..measurements import MeasurementSet
from ..model.rotations import exp_so3, matrix_to_rpy, xyz_rpy_from_transform
from ..units import DEG_PER_RAD, MM_PER_M
from ._registration_checks import FEATURE_ARM, refuse_impossible, refuse_rotations
from ._registration_fit import HELD_MOVE, Fit, Rotations, fit_registration, move
from ._registration_notes import held_notes
from .calibration import Calibration
from .records import TrackerRegistration

Array = npt.NDArray[np.float64]

_LINE_RATIO = 1e-4  # points whose second spread is below this fraction of the first lie on a line
_HELD_STD = 1e-9  # [m] an offset whose stated sigma is below this was held (it moves 1e-6 as readily)
BASE_NAMES = ("base_tx", "base_ty", "base_tz", "base_rx", "base_ry", "base_rz")
PROBE_NAMES = ("probe_rx", "probe_ry", "probe_rz")


@dataclass(frozen=True, eq=False)
class Registration:
    """Where a session's tracker and probe were, registered with the calibration frozen.

    Attributes:
        pose_ids: The registering poses.
        rows: Their rows in the data, shape (K,).
        frame: The data's frame; ``base``: the transform is the identity, only offsets registered.
        transform_tracker_to_base: ``p_base = T p_tracker``, shape (4, 4).
        xyz_std, rpy_std: One-sigma of the transform's xyz [m] and URDF rpy [rad], shape (3,) each.
        target_offsets: Sphere offsets in the flange frame [m], shape (S, 3).
        target_offsets_std: Their one-sigma [m], shape (S, 3).
        covariance: Of (xyz, rpy, offsets row by row, and the probe's rpy with rotations) [SI^2],
            shape (P, P), P = 6 + 3S (+ 3); zero along held directions.
        registered: The parameters fitted (``base_tx``.., ``target1_x``.., ``probe_rx``..).
        held: The parameters of the directions the poses cannot see, kept at their previous value.
        notes: One line per held group: what, why, which value it keeps.
        frozen: The calibration's groups held, ``group: count``.
        fit: Residuals of the registering poses (what the registration left).
        variance_factor: chi2 / dof of the fit (the stated uncertainty is widened by it when above 1).
        probe_rotation: A 6-DoF probe's rotation in the flange frame, shape (3, 3); None without rotations.
        probe_rpy_std: Its one-sigma as URDF rpy [rad], shape (3,); None without rotations.
        rotation_rmse: ``sqrt(mean |r|^2)`` of the registering poses' rotation residuals [rad]; None without.
    """

    pose_ids: tuple[str, ...]
    rows: npt.NDArray[np.int64]
    frame: str
    transform_tracker_to_base: Array
    xyz_std: Array
    rpy_std: Array
    target_offsets: Array
    target_offsets_std: Array
    covariance: Array
    registered: tuple[str, ...]
    held: tuple[str, ...]
    notes: tuple[str, ...]
    frozen: tuple[str, ...]
    fit: Metrics
    variance_factor: float
    probe_rotation: Array | None = None
    probe_rpy_std: Array | None = None
    rotation_rmse: float | None = None

    def apply(self, calibration: Calibration) -> Calibration:
        """``calibration`` with this session's tracker transform, sphere offsets and probe rotation (its model
        unchanged)."""
        registration = calibration.registration
        if self.frame == "tracker":
            xyz, rpy = xyz_rpy_from_transform(self.transform_tracker_to_base)
            registration = TrackerRegistration(xyz, rpy, self.xyz_std, self.rpy_std)
        return replace(
            calibration,
            registration=registration,
            target_offsets=self.target_offsets,
            target_offsets_std=self.target_offsets_std,
            probe_rotation=calibration.probe_rotation if self.probe_rotation is None else self.probe_rotation,
        )

    def to_dict(self) -> dict:
        """The JSON form, in mm and deg: poses, transform, offsets, the probe's rotation (6-DoF), what was
        registered, held and frozen."""
        xyz, rpy = xyz_rpy_from_transform(self.transform_tracker_to_base)
        out = {
            "n_poses": len(self.pose_ids),
            "poses": list(self.pose_ids),
            "frame": self.frame,
            "tracker_to_base": {
                "xyz_mm": _listed(xyz * MM_PER_M),
                "rpy_deg": _listed(rpy * DEG_PER_RAD),
                "xyz_std_mm": _listed(self.xyz_std * MM_PER_M),
                "rpy_std_deg": _listed(self.rpy_std * DEG_PER_RAD),
            },
            "target_offsets_mm": [_listed(o * MM_PER_M) for o in self.target_offsets],
            "target_offsets_std_mm": [_listed(o * MM_PER_M) for o in self.target_offsets_std],
            "registered": list(self.registered),
            "held": list(self.held),
            "notes": list(self.notes),
            "frozen": list(self.frozen),
            "fit": self.fit.to_dict(),
            "variance_factor": self.variance_factor,
        }
        if self.probe_rotation is not None:
            out["probe_rpy_deg"] = _listed(matrix_to_rpy(self.probe_rotation) * DEG_PER_RAD)
            out["probe_rpy_std_deg"] = _listed(self.probe_rpy_std * DEG_PER_RAD)
            out["fit"]["orientation_rmse_deg"] = float(self.rotation_rmse * DEG_PER_RAD)
        return out

    def lines(self) -> list[str]:
        """What was registered, its uncertainty, what was held and why, in mm and deg (printed text)."""
        xyz, rpy = xyz_rpy_from_transform(self.transform_tracker_to_base)
        out = [f"registered on {len(self.pose_ids)} poses ({_ids(self.pose_ids)}), calibration frozen:"]
        if self.frame != "tracker":
            out.append("  base-frame points: no tracker transform to register")
        else:
            out.append(
                f"  tracker-to-base xyz_mm {_pm(xyz * MM_PER_M, self.xyz_std * MM_PER_M, 3)}; "
                f"rpy_deg {_pm(rpy * DEG_PER_RAD, self.rpy_std * DEG_PER_RAD, 4)}"
                + ("; given the held directions below" if any(n.startswith("base") for n in self.held) else "")
            )
        for s, (offset, std) in enumerate(zip(self.target_offsets, self.target_offsets_std, strict=True), 1):
            if np.all(std < _HELD_STD):
                shown = ", ".join(f"{v:.3f}" for v in offset * MM_PER_M) + " (held: see below)"
            else:
                shown = _pm(offset * MM_PER_M, std * MM_PER_M, 3)
            out.append(f"  target{s} offset_mm {shown}")
        fit = f"  fit: rmse {self.fit.total.rmse * MM_PER_M:.4f} mm on the registering poses"
        if self.probe_rotation is not None:
            rpy, std = matrix_to_rpy(self.probe_rotation) * DEG_PER_RAD, self.probe_rpy_std * DEG_PER_RAD
            held = np.all(self.probe_rpy_std < _HELD_STD)
            shown = ", ".join(f"{v:.4f}" for v in rpy) + " (held: see below)" if held else _pm(rpy, std, 4)
            out.append(f"  probe rotation in the flange rpy_deg {shown}")
            fit += f"; orientation rmse {self.rotation_rmse * DEG_PER_RAD:.4f} deg"
        out.append(fit)
        out.append(f"  held (the calibration): {', '.join(self.frozen)}")
        out += [f"  held: {note}" for note in self.notes]
        return out


def register(
    calibration: Calibration,
    data: MeasurementSet,
    poses: int | Sequence[str] | None = None,
) -> Registration:
    """Register a session (tracker transform, sphere offsets, a 6-DoF probe's rotation) with the calibration frozen.

    The probe's rotation is registered when the data have rotations (``orientations``) at the registering
    poses: their rows are weighted by ``orientation_sigma`` beside the points; it starts from the
    calibration's (or, for a calibration without one, from the rotations' mean seen from the flange).

    Args:
        calibration: The calibration; nothing of its model moves.
        data: The session's measurements.
        poses: ``K``: the K spread poses of :func:`spread_poses`; pose ids: those; None: every pose.

    Raises:
        InputError: data that do not fit the calibration (joints, spheres), unknown pose ids,
            too few poses (3 for tracker-frame data, 1 for base-frame data).
        ImpossibleData: residuals far above what the calibration and the stated sigma allow,
            or a gross registering pose: the points cannot be this arm's.
        IdentificationError: when the fit does not settle.
    """
    _check_fit(calibration, data)
    rows = _rows(calibration, data, poses)
    session = data.subset(np.isin(np.arange(len(data)), rows))
    flange = np.asarray(calibration.flange_pose(session.q, session.payload_kg))
    measured = np.asarray(session.points, dtype=float).reshape(len(session), -1, 3)
    visible = session.visible
    sigma = _point_sigma(session, measured.shape[1])
    start = _start(calibration, measured, visible, flange) if data.frame == "tracker" else np.eye(4)
    rotations = _rotations(calibration, session, flange, start)
    fit = fit_registration(
        measured,
        visible,
        sigma,
        flange,
        start,
        calibration.target_offsets,
        register_transform=data.frame == "tracker",
        rotations=rotations,
    )
    if rotations is not None:  # first: rotations far off pull the points off too
        refuse_rotations(calibration, session, fit, rotations)
    refuse_impossible(calibration, session, fit, sigma)
    return _registration(calibration, session, rows, fit, flange)


def spread_poses(calibration: Calibration, data: MeasurementSet, k: int) -> npt.NDArray[np.int64]:
    """``k`` rows of ``data`` spread over the workspace and the orientations: farthest-point sampling.

    Each pose is the frozen model's flange origin and the ends of its axes at 0.3 m (a 12-vector
    [m]); the first row is the farthest from the mean, each next one the farthest from those chosen
    (the lowest row on a tie). Deterministic: the same data give the same rows.

    Returns:
        The rows, sorted, shape (min(k, M),).
    """
    flange = np.asarray(calibration.flange_pose(data.q, data.payload_kg))
    ends = np.concatenate([np.zeros((1, 3)), FEATURE_ARM * np.eye(3)])
    features = (flange[:, None, :3, 3] + np.einsum("mij,aj->mai", flange[:, :3, :3], ends)).reshape(len(data), -1)
    usable = np.flatnonzero(data.visible.any(axis=1))
    features = features[usable]
    chosen = [int(np.argmax(np.linalg.norm(features - features.mean(axis=0), axis=1)))]
    nearest = np.linalg.norm(features - features[chosen[0]], axis=1)
    while len(chosen) < min(k, len(usable)):
        chosen.append(int(np.argmax(nearest)))
        nearest = np.minimum(nearest, np.linalg.norm(features - features[chosen[-1]], axis=1))
    return np.sort(usable[chosen])


def _check_fit(calibration: Calibration, data: MeasurementSet) -> None:
    n_joints, n_spheres = calibration.nominal_table.n_joints, len(calibration.target_offsets)
    if data.n_joints != n_joints or data.n_targets != n_spheres:
        raise InputError(
            f"the data have {data.n_joints} joints and {data.n_targets} spheres, the calibration "
            f"{n_joints} and {n_spheres}",
            path=data.source,
        )


def _rows(calibration: Calibration, data: MeasurementSet, poses: int | Sequence[str] | None) -> npt.NDArray[np.int64]:
    """The registering rows, sorted; refused when too few for the frame."""
    if poses is None:
        rows = np.arange(len(data))
    elif isinstance(poses, (int, np.integer)) and not isinstance(poses, bool):
        if poses < 1:
            raise OptionsError("register", f"expected a number of poses >= 1, got {poses}")
        rows = spread_poses(calibration, data, int(poses))
    else:
        poses = [poses] if isinstance(poses, str) else list(poses)
        index = {pid: k for k, pid in enumerate(data.pose_ids)}
        unknown = [p for p in poses if p not in index]
        if unknown:
            raise InputError(f"no pose {unknown[0]!r} in the data", path=data.source, field="pose_id")
        rows = np.array(sorted({index[p] for p in poses}), dtype=np.int64)
    needed = 3 if data.frame == "tracker" else 1
    if len(rows) < needed:
        reason = f"{len(rows)} registering poses; the {data.frame} frame needs at least {needed}"
        raise InputError(reason, path=data.source)
    return rows


def _point_sigma(data: MeasurementSet, n_spheres: int) -> Array:
    """Stated std per pose and sphere [m], shape (M, S); the default where none is stated or not seen."""
    if data.sigma is None:
        return np.full((len(data), n_spheres), DEFAULT_SIGMA)
    sigma = np.asarray(data.sigma, dtype=float)
    sigma = np.broadcast_to(sigma[:, None] if sigma.ndim == 1 else sigma, (len(data), n_spheres))
    return np.where(np.isfinite(sigma) & (sigma > 0), sigma, DEFAULT_SIGMA)


def _start(calibration: Calibration, measured: Array, visible: Array, flange: Array) -> Array:
    """The start of ``T``: the rigid fit of the points onto the model's (the calibration's own transform
    when the points lie on a line, which a rigid fit cannot turn about); the identity in the base frame."""
    from scipy.spatial.transform import Rotation

    model = flange[:, None, :3, 3] + np.einsum("mij,sj->msi", flange[:, :3, :3], calibration.target_offsets)
    source, target = measured[visible], model[visible]
    own = calibration.transform_tracker_to_base
    spread = np.linalg.svd(source - source.mean(axis=0), compute_uv=False) if len(source) >= 3 else np.zeros(2)
    if spread[1] <= _LINE_RATIO * max(spread[0], 1e-12):  # on a line (or a point)
        start = np.eye(4) if own is None else np.array(own)
        start[:3, 3] += target.mean(axis=0) - (source @ start[:3, :3].T + start[:3, 3]).mean(axis=0)
        return start
    rotation, _ = Rotation.align_vectors(target - target.mean(axis=0), source - source.mean(axis=0))
    start = np.eye(4)
    start[:3, :3] = rotation.as_matrix()
    start[:3, 3] = target.mean(axis=0) - start[:3, :3] @ source.mean(axis=0)
    return start


def _rotations(calibration: Calibration, session: MeasurementSet, flange: Array, start: Array) -> Rotations | None:
    """The session's probe rotations (sphere 1's), or None when no registering pose has one."""
    if session.orientations is None or not session.oriented.any():
        return None
    from scipy.spatial.transform import Rotation

    seen = session.oriented
    measured = np.where(seen[:, None, None], np.nan_to_num(np.asarray(session.orientations)), np.eye(3))
    sigma = np.where(seen, np.nan_to_num(np.asarray(session.orientation_sigma), nan=1.0), 1.0)
    probe = calibration.probe_rotation
    if probe is None:  # the chordal mean of R_flange^T R_T M over the poses
        in_flange = np.einsum("mji,jk,mkl->mil", flange[seen, :3, :3], start[:3, :3], measured[seen])
        probe = Rotation.from_matrix(in_flange).mean().as_matrix()
    return Rotations(measured, seen, sigma, np.asarray(probe, dtype=float))


def _registration(
    calibration: Calibration, session: MeasurementSet, rows: Array, fit: Fit, flange: Array
) -> Registration:
    n_spheres = len(calibration.target_offsets)
    covariance = _output_covariance(fit)
    std = np.sqrt(np.clip(np.diag(covariance), 0.0, None))
    names = BASE_NAMES + tuple(f"target{s}_{a}" for s in range(1, n_spheres + 1) for a in "xyz")
    names += PROBE_NAMES if fit.probe_rotation is not None else ()
    known = calibration.probe_rotation is not None
    notes, held = held_notes(fit, names, flange, session.visible, HELD_MOVE, probe_known=known)
    registered = tuple(n for n, used in zip(names, fit.columns, strict=True) if used)
    groups: dict[str, int] = {}
    for p in calibration.parameters:
        if p.group not in ("base", "target"):  # the calibration session's own set-up: replaced, not held
            groups[p.group] = groups.get(p.group, 0) + 1
    return Registration(
        pose_ids=tuple(session.pose_ids),
        rows=np.asarray(rows, dtype=np.int64),
        frame=session.frame,
        transform_tracker_to_base=fit.transform_tracker_to_base,
        xyz_std=std[:3],
        rpy_std=std[3:6],
        target_offsets=fit.target_offsets,
        target_offsets_std=std[6 : 6 + 3 * n_spheres].reshape(n_spheres, 3),
        covariance=covariance,
        registered=registered,
        held=held,
        notes=notes,
        frozen=tuple(f"{g}: {n}" for g, n in groups.items()),
        fit=compute_metrics(fit.residuals[session.visible]),
        variance_factor=fit.variance_factor,
        **_probe_fields(fit, std),
    )


def _probe_fields(fit: Fit, std: Array) -> dict:
    """The probe rotation's fields of a :class:`Registration`: {} without rotations."""
    if fit.probe_rotation is None:
        return {}
    seen = np.isfinite(fit.rotation_residuals[:, 0])
    rmse = float(np.sqrt(np.mean(np.sum(fit.rotation_residuals[seen] ** 2, axis=1))))
    return {"probe_rotation": fit.probe_rotation, "probe_rpy_std": std[-3:], "rotation_rmse": rmse}


def _output_covariance(fit: Fit) -> Array:
    """Covariance of (xyz [m], rpy [rad], offsets [m], probe rpy [rad]) from that of ``delta``: central
    differences of xyz, rpy (and of the probe's rpy)."""
    size = len(fit.columns)
    gradient = np.eye(size)
    base = fit.transform_tracker_to_base
    for k in range(6):
        step = np.zeros(6)
        step[k] = 1e-7
        plus = np.concatenate(xyz_rpy_from_transform(move(base, step, fit.centroid)))
        minus = np.concatenate(xyz_rpy_from_transform(move(base, -step, fit.centroid)))
        gradient[:6, k] = (plus - minus) / 2e-7
    if fit.probe_rotation is not None:
        for k in range(3):
            step = 1e-7 * np.eye(3)[k]
            plus, minus = (matrix_to_rpy(fit.probe_rotation @ exp_so3(v)) for v in (step, -step))
            gradient[-3:, size - 3 + k] = (plus - minus) / 2e-7
    return gradient @ fit.covariance @ gradient.T


def _listed(values: Array) -> list[float]:
    return [float(v) for v in values]


def _pm(values: Array, std: Array, digits: int) -> str:
    return ", ".join(f"{v:.{digits}f} +- {s:.{digits}f}" for v, s in zip(values, std, strict=True))


def _ids(ids: Sequence[str], shown: int = 6) -> str:
    return ", ".join(ids) if len(ids) <= shown else f"{', '.join(ids[:shown])}, ... {len(ids) - shown} more"
