"""The numerics of a registration: tracker-to-base transform, sphere offsets and probe rotation on a frozen model.

The model's flange poses are fixed (the calibration is frozen), so the
measurement model of sphere ``s`` at pose ``i`` is::

    r_is = T p_is - (R_i o_s + t_i)                       [m]
    r_i  = Log((R_i R_p)^T R_T M_i)                       [rad], a 6-DoF probe's rotation

with ``T = [R_T | t_T]`` the tracker-to-base transform, ``o_s`` the sphere offset in the
flange frame, ``M_i`` the probe's measured rotation in the tracker frame and ``R_p`` its
rotation in the flange (the rotation rows are those of
:mod:`mdhcal.identification.orientation`, each whitened by its ``sigma_deg``). Gauss-Newton
on the perturbation ``delta = (t, w, do, phi)``: ``T <- [Exp(w) | c + t - Exp(w) c] T`` turns
by ``w`` about the centroid ``c`` of the points (so that turns and shifts are not mixed by a
far tracker), ``o <- o + do``, ``R_p <- R_p Exp(phi)``. The columns are scaled to metres
(turns times the points' spread ``L``) and whitened by the stated sigma.

Directions the poses do not see (a ``HELD_MOVE`` along them moves the points
by less than one sigma RMS: the singular values of the scaled Jacobian) are
kept at their start value: among all least-squares steps the one that leaves
the probe (offsets and rotation, weight ``OFFSET_WEIGHT``) nearest its start, then
moves the transform least.
So an offset that merges with the base translation keeps its previous value,
and a turn about a line of points keeps the start's (or, with a 6-DoF probe, the
turn the rotations give with the probe's rotation kept).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..exceptions import IdentificationError
from ..identification import orientation_residuals
from ..model.rotations import exp_so3, log_so3, log_so3_jacobian
from ..units import MM

Array = npt.NDArray[np.float64]

HELD_MOVE = 1.0 * MM  # [m] a direction is held when a move of this size along it moves the points < 1 sigma RMS
OFFSET_WEIGHT = 1e6  # held directions move the offsets this much less readily than the transform
_MAX_ITERATIONS = 50
_LEVER_FLOOR = 1.0 * MM  # [m] the points' spread, at least (a single point)
_STEP_TOLERANCE = 1e-12  # [m] scaled step at which Gauss-Newton has settled


@dataclass(frozen=True, eq=False)
class Rotations:
    """A 6-DoF probe's measured rotations at the registering poses.

    Attributes:
        measured: ``M_i``, the probe's rotation in the instrument frame, shape (M, 3, 3); identity where not seen.
        seen: Poses with a measured rotation, shape (M,).
        sigma: Std of each rotation-vector component [rad], shape (M,); 1 where not seen.
        probe_start: Start (previous) ``R_p``, the probe's rotation in the flange frame, shape (3, 3).
    """

    measured: Array
    seen: npt.NDArray[np.bool_]
    sigma: Array
    probe_start: Array


@dataclass(frozen=True, eq=False)
class Fit:
    """A converged registration fit.

    Attributes:
        transform_tracker_to_base: ``p_base = T p_tracker``, shape (4, 4).
        target_offsets: Sphere offsets in the flange frame [m], shape (S, 3).
        covariance: Of ``delta = (t [m], w [rad], do [m], phi [rad])`` at the solution, shape (P, P) with
            P = 6 + 3S (+ 3 with rotations), stated sigma times the variance factor when that is above 1;
            zero along held directions.
        held: Unit vectors of the held directions in scaled coordinates, shape (P, H).
        centroid: The centre ``c`` of the turns [m], shape (3,).
        lever: ``L`` [m], the scale of the turn columns.
        points_in_base: The measured points through ``T`` [m], shape (M, S, 3); NaN where not seen.
        residuals: measured - model in the base frame [m], shape (M, S, 3); NaN where not seen.
        chi2: Sum of the whitened squared residuals.
        dof: Equations minus the seen directions.
        iterations: Gauss-Newton steps.
        columns: Which of the P columns were candidates (base-frame data: no transform).
        probe_rotation: ``R_p`` at the solution, shape (3, 3); None without rotations.
        rotation_residuals: ``r_i`` [rad], shape (M, 3), NaN where not seen; None without rotations.
    """

    transform_tracker_to_base: Array
    target_offsets: Array
    covariance: Array
    held: Array
    centroid: Array
    lever: float
    points_in_base: Array
    residuals: Array
    chi2: float
    dof: int
    iterations: int
    columns: npt.NDArray[np.bool_]
    probe_rotation: Array | None = None
    rotation_residuals: Array | None = None

    @property
    def variance_factor(self) -> float:
        """chi2 / dof (1 without redundancy)."""
        return self.chi2 / self.dof if self.dof > 0 else 1.0


def move(transform: Array, delta: Array, centroid: Array) -> Array:
    """``[Exp(w) | c + t - Exp(w) c] T`` for ``delta = (t [m], w [rad])``, shape (4, 4)."""
    turn = exp_so3(delta[3:6])
    step = np.eye(4)
    step[:3, :3] = turn
    step[:3, 3] = centroid + delta[:3] - turn @ centroid
    return step @ transform


def fit_registration(
    measured: Array,
    visible: Array,
    sigma: Array,
    flange_poses: Array,
    transform_start: Array,
    offsets_start: Array,
    *,
    register_transform: bool = True,
    rotations: Rotations | None = None,
) -> Fit:
    """Gauss-Newton for ``T``, the offsets and ``R_p``, with the unseen directions held at the start.

    Args:
        measured: Points in the instrument frame [m], shape (M, S, 3).
        visible: Seen spheres, shape (M, S).
        sigma: Stated std per point and axis [m], shape (M, S).
        flange_poses: The frozen model's ``transform_flange_to_base``, shape (M, 4, 4).
        transform_start: Start of ``T``, shape (4, 4) (the identity for base-frame points).
        offsets_start: Start (previous) offsets [m], shape (S, 3).
        register_transform: False: ``T`` is held (base-frame points), only the probe is fitted.
        rotations: A 6-DoF probe's rotations (the probe's position is sphere 1), or None (points only).

    Raises:
        IdentificationError: when Gauss-Newton does not settle.
    """
    n_spheres = measured.shape[1]
    columns = np.ones(6 + 3 * n_spheres + (0 if rotations is None else 3), dtype=bool)
    columns[:6] = register_transform
    probe = None if rotations is None else np.array(rotations.probe_start, dtype=float)
    state = (np.array(transform_start, dtype=float), np.array(offsets_start, dtype=float), probe)
    weight = 1.0 / sigma[visible]
    iterations, settled = 0, False
    while not settled:
        if iterations == _MAX_ITERATIONS:
            raise IdentificationError(f"the registration did not settle in {_MAX_ITERATIONS} steps")
        state, step, last = _step(state, measured, visible, weight, flange_poses, columns, rotations, offsets_start)
        iterations, settled = iterations + 1, bool(np.linalg.norm(step) < _STEP_TOLERANCE)
    return _settled(state, last, measured, visible, weight, flange_poses, columns, rotations, iterations)


def _settled(
    state: tuple[Array, Array, Array | None],
    last: tuple,
    measured: Array,
    visible: Array,
    weight: Array,
    flange_poses: Array,
    columns: npt.NDArray[np.bool_],
    rotations: Rotations | None,
    iterations: int,
) -> Fit:
    """The :class:`Fit` of a settled state: residuals, chi2 over points and rotations, the covariance."""
    (transform, offsets, probe), (gain, held, rank, centroid, lever) = state, last
    in_base = measured @ transform[:3, :3].T + transform[:3, 3]
    residuals = in_base - _model_points(flange_poses, offsets)
    chi2 = float(np.sum((residuals[visible] * weight[:, None]) ** 2))
    equations = 3 * int(visible.sum())
    turned = None
    if rotations is not None:
        turned = _rotation_residuals(transform, probe, flange_poses, rotations)
        chi2 += float(np.sum((turned[rotations.seen] / rotations.sigma[rotations.seen, None]) ** 2))
        equations += 3 * int(rotations.seen.sum())
    dof = equations - rank
    factor = max(1.0, chi2 / dof if dof > 0 else 1.0)
    covariance = _covariance(gain, columns, lever, factor, rotations is not None)
    held_full = np.zeros((len(columns), held.shape[1]))
    held_full[columns] = held
    return Fit(
        transform_tracker_to_base=transform,
        target_offsets=offsets,
        covariance=covariance,
        held=held_full,
        centroid=centroid,
        lever=lever,
        points_in_base=in_base,
        residuals=residuals,
        chi2=chi2,
        dof=dof,
        iterations=iterations,
        columns=columns,
        probe_rotation=probe,
        rotation_residuals=turned,
    )


def _step(
    state: tuple[Array, Array, Array | None],
    measured: Array,
    visible: Array,
    weight: Array,
    flange_poses: Array,
    columns: npt.NDArray[np.bool_],
    rotations: Rotations | None,
    offsets_start: Array,
) -> tuple[tuple[Array, Array, Array | None], Array, tuple]:
    """One Gauss-Newton step from ``state = (T, offsets, R_p)``: the new state, the scaled step, and
    (gain, held directions, rank, centroid, lever) of the linearisation it was taken on."""
    transform, offsets, probe = state
    n_spheres = offsets.shape[0]
    in_base = measured @ transform[:3, :3].T + transform[:3, 3]
    centroid = np.mean(in_base[visible], axis=0)
    lever = max(float(np.sqrt(np.mean(np.sum((in_base[visible] - centroid) ** 2, axis=1)))), _LEVER_FLOOR)
    residual, jac = _linearised(in_base, visible, flange_poses, offsets, centroid, lever, len(columns))
    residual, jac = (residual * weight[:, None]).reshape(-1), (jac * weight[:, None, None]).reshape(-1, len(columns))
    if rotations is not None:
        turned, turned_jac = _rotation_rows(transform, probe, flange_poses, rotations, lever, n_spheres)
        residual, jac = np.concatenate([residual, turned]), np.concatenate([jac, turned_jac])
    deviation = np.zeros(len(columns))  # of the probe from its start, scaled: the held directions keep it
    deviation[6 : 6 + 3 * n_spheres] = (offsets - offsets_start).ravel()
    if rotations is not None:
        deviation[6 + 3 * n_spheres :] = log_so3(rotations.probe_start.T @ probe) * lever
    step, gain, held, rank = _held_step(jac[:, columns], residual, bool(columns[0]), deviation[columns])
    full = np.zeros(len(columns))
    full[columns] = step
    full[3:6] /= lever
    if columns[0]:
        transform = move(transform, full[:6], centroid)
    offsets = offsets + full[6 : 6 + 3 * n_spheres].reshape(n_spheres, 3)
    if rotations is not None:
        probe = probe @ exp_so3(full[6 + 3 * n_spheres :] / lever)
    return (transform, offsets, probe), step, (gain, held, rank, centroid, lever)


def _model_points(flange_poses: Array, offsets: Array) -> Array:
    """``R_i o_s + t_i`` [m], shape (M, S, 3)."""
    return flange_poses[:, None, :3, 3] + np.einsum("mij,sj->msi", flange_poses[:, :3, :3], offsets)


def _linearised(
    in_base: Array, visible: Array, flange_poses: Array, offsets: Array, centroid: Array, lever: float, size: int
) -> tuple[Array, Array]:
    """Residuals (K, 3) [m] and their Jacobian (K, 3, size) in scaled columns, over the seen spheres."""
    n_spheres = offsets.shape[0]
    residual = (in_base - _model_points(flange_poses, offsets))[visible]
    arm = (in_base - centroid)[visible]
    jac = np.zeros((len(arm), 3, size))
    jac[:, :, :3] = np.eye(3)
    for k in range(3):  # d(w x a)/dw_k = e_k x a, per metre of lever
        jac[:, :, 3 + k] = np.cross(np.eye(3)[k], arm) / lever
    rotations = np.broadcast_to(flange_poses[:, None, :3, :3], (*visible.shape, 3, 3))[visible]
    sphere = np.broadcast_to(np.arange(n_spheres), visible.shape)[visible]
    for s in range(n_spheres):
        rows = sphere == s
        jac[rows, :, 6 + 3 * s : 9 + 3 * s] = -rotations[rows]
    return residual, jac


def _rotation_residuals(transform: Array, probe: Array, flange_poses: Array, rotations: Rotations) -> Array:
    """``Log((R_i R_p)^T R_T M_i)`` [rad], shape (M, 3); NaN where not seen."""
    out = np.full((len(flange_poses), 3), np.nan)
    seen = rotations.seen
    model = flange_poses[seen, :3, :3] @ probe
    out[seen] = orientation_residuals(model, transform[:3, :3] @ rotations.measured[seen])
    return out


def _rotation_rows(
    transform: Array, probe: Array, flange_poses: Array, rotations: Rotations, lever: float, n_spheres: int
) -> tuple[Array, Array]:
    """Whitened rotation residuals (3R,) and their Jacobian (3R, 6 + 3S + 3) in scaled columns.

    With ``E = (R_i R_p)^T R_bm``, ``R_bm = R_T M_i``: a turn ``w`` of ``T`` gives ``E Exp(R_bm^T w)``, so
    ``d r = Jlog(E) R_bm^T w``; ``R_p Exp(phi)`` gives ``Exp(-phi) E = E Exp(-E^T phi)``, so
    ``d r = -Jlog(E) E^T phi``. Both per metre of lever, as the turn columns of the points.
    """
    seen = rotations.seen
    model = flange_poses[seen, :3, :3] @ probe
    in_base = transform[:3, :3] @ rotations.measured[seen]
    relative = np.einsum("mji,mjk->mik", model, in_base)
    residual = orientation_residuals(model, in_base)
    jlog = np.array([log_so3_jacobian(r) for r in relative]).reshape(-1, 3, 3)
    jac = np.zeros((len(relative), 3, 6 + 3 * n_spheres + 3))
    jac[:, :, 3:6] = jlog @ np.swapaxes(in_base, 1, 2) / lever
    jac[:, :, -3:] = -jlog @ np.swapaxes(relative, 1, 2) / lever
    weight = 1.0 / rotations.sigma[seen]
    return (residual * weight[:, None]).reshape(-1), (jac * weight[:, None, None]).reshape(-1, jac.shape[2])


def _held_step(
    jac: Array, residual: Array, register_transform: bool, deviation: Array
) -> tuple[Array, Array, Array, int]:
    """The Gauss-Newton step (scaled), its gain, the held directions, the rank.

    ``J`` is the residual's own Jacobian, so the step solves ``J step = -residual``. A direction is held
    when a ``HELD_MOVE`` along it moves the observations (points and rotations) less than one sigma RMS.
    Along the held directions the step brings the probe back to its start: ``deviation + step`` (the
    probe's scaled move from its start) is the least in the metric. The gain is that of the residual
    (``step = -gain @ residual`` when the probe is at its start), for the covariance.
    """
    u, singular, vt = np.linalg.svd(jac, full_matrices=False)
    seen = singular * HELD_MOVE / np.sqrt(jac.shape[0] / 3) >= 1.0
    v_seen, v_held = vt[seen].T, vt[~seen].T
    gain = v_seen @ ((u[:, seen] / singular[seen]).T)  # min-norm: (P, K)
    if v_held.shape[1]:
        metric = np.ones(jac.shape[1])
        metric[6 if register_transform else 0 :] = OFFSET_WEIGHT  # the probe: offsets and rotation
        # among steps gain r + N z, the one of least metric norm: z = -(N^T W N)^-1 N^T W (gain r)
        normal = v_held.T @ (metric[:, None] * v_held)
        gain = gain - v_held @ np.linalg.solve(normal, v_held.T @ (metric[:, None] * gain))
        back = v_held @ np.linalg.solve(normal, v_held.T @ (metric * deviation))
        return -gain @ residual - back, gain, v_held, int(seen.sum())
    return -gain @ residual, gain, v_held, int(seen.sum())


def _covariance(gain: Array, columns: npt.NDArray[np.bool_], lever: float, factor: float, rotated: bool) -> Array:
    """Covariance of the unscaled ``delta`` (t [m], w [rad], do [m], phi [rad] when ``rotated``), shape (P, P)."""
    scale = np.ones(len(columns))
    scale[3:6] = 1.0 / lever
    if rotated:
        scale[-3:] = 1.0 / lever
    out = np.zeros((len(columns), len(columns)))
    out[np.ix_(columns, columns)] = factor * gain @ gain.T
    return out * np.outer(scale, scale)
