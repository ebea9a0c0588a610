"""The numerics of a registration: tracker-to-base transform and sphere offsets on a frozen model.

The model's flange poses are fixed (the calibration is frozen), so the
measurement model of sphere ``s`` at pose ``i`` is::

    r_is = T p_is - (R_i o_s + t_i)

with ``T`` the tracker-to-base transform and ``o_s`` the sphere offset in the
flange frame. Gauss-Newton on the perturbation ``delta = (t, w, do)``:
``T <- [Exp(w) | c + t - Exp(w) c] T`` turns by ``w`` about the centroid ``c``
of the points (so that turns and shifts are not mixed by a far tracker),
``o <- o + do``. The columns are scaled to metres (turns times the points'
spread ``L``) and whitened by the stated sigma.

Directions the poses do not see (a ``HELD_MOVE`` along them moves the points
by less than one sigma RMS: the singular values of the scaled Jacobian) are
kept at their start value: among all least-squares steps the one that moves
the sphere offsets least (weight ``OFFSET_WEIGHT``), then the transform least.
So an offset that merges with the base translation keeps its previous value,
and a turn about a line of points keeps the start's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..exceptions import IdentificationError
from ..model.rotations import exp_so3
from ..units import MM

Array = npt.NDArray[np.float64]

HELD_MOVE = 1.0 * MM  # [m] a direction is held when a move of this size along it moves the points < 1 sigma RMS
OFFSET_WEIGHT = 1e6  # held directions move the offsets this much less readily than the transform
_MAX_ITERATIONS = 50
_LEVER_FLOOR = 1.0 * MM  # [m] the points' spread, at least (a single point)
_STEP_TOLERANCE = 1e-12  # [m] scaled step at which Gauss-Newton has settled


@dataclass(frozen=True, eq=False)
class Fit:
    """A converged registration fit.

    Attributes:
        transform_tracker_to_base: ``p_base = T p_tracker``, shape (4, 4).
        target_offsets: Sphere offsets in the flange frame [m], shape (S, 3).
        covariance: Of ``delta = (t [m], w [rad], do [m])`` at the solution, shape (6 + 3S, 6 + 3S),
            stated sigma times the variance factor when that is above 1; zero along held directions.
        held: Unit vectors of the held directions in scaled coordinates, shape (6 + 3S, H).
        centroid: The centre ``c`` of the turns [m], shape (3,).
        lever: ``L`` [m], the scale of the turn columns.
        points_in_base: The measured points through ``T`` [m], shape (M, S, 3); NaN where not seen.
        residuals: measured - model in the base frame [m], shape (M, S, 3); NaN where not seen.
        chi2: Sum of the whitened squared residuals.
        dof: Equations minus the seen directions.
        iterations: Gauss-Newton steps.
        columns: Which of the 6 + 3S columns were candidates (base-frame data: offsets only).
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
) -> Fit:
    """Gauss-Newton for ``T`` and the offsets, with the unseen directions held at the start.

    Args:
        measured: Points in the instrument frame [m], shape (M, S, 3).
        visible: Seen spheres, shape (M, S).
        sigma: Stated std per point and axis [m], shape (M, S).
        flange_poses: The frozen model's ``transform_flange_to_base``, shape (M, 4, 4).
        transform_start: Start of ``T``, shape (4, 4) (the identity for base-frame points).
        offsets_start: Start (previous) offsets [m], shape (S, 3).
        register_transform: False: ``T`` is held (base-frame points), only offsets are fitted.

    Raises:
        IdentificationError: when Gauss-Newton does not settle.
    """
    n_spheres = measured.shape[1]
    columns = np.ones(6 + 3 * n_spheres, dtype=bool)
    columns[:6] = register_transform
    state = (np.array(transform_start, dtype=float), np.array(offsets_start, dtype=float))
    weight = 1.0 / sigma[visible]
    iterations, settled = 0, False
    while not settled:
        if iterations == _MAX_ITERATIONS:
            raise IdentificationError(f"the registration did not settle in {_MAX_ITERATIONS} steps")
        state, step, last = _step(state, measured, visible, weight, flange_poses, columns)
        iterations, settled = iterations + 1, bool(np.linalg.norm(step) < _STEP_TOLERANCE)
    (transform, offsets), (gain, held, rank, centroid, lever) = state, last
    in_base = measured @ transform[:3, :3].T + transform[:3, 3]
    residuals = in_base - _model_points(flange_poses, offsets)
    chi2 = float(np.sum((residuals[visible] * weight[:, None]) ** 2))
    dof = 3 * int(visible.sum()) - rank
    covariance = _covariance(gain, columns, lever, max(1.0, chi2 / dof if dof > 0 else 1.0))
    held_full = np.zeros((len(columns), held.shape[1]))
    held_full[columns] = held
    return Fit(
        transform, offsets, covariance, held_full, centroid, lever, in_base, residuals, chi2, dof, iterations, columns
    )


def _step(
    state: tuple[Array, Array],
    measured: Array,
    visible: Array,
    weight: Array,
    flange_poses: Array,
    columns: npt.NDArray[np.bool_],
) -> tuple[tuple[Array, Array], Array, tuple]:
    """One Gauss-Newton step from ``state = (T, offsets)``: the new state, the scaled step, and
    (gain, held directions, rank, centroid, lever) of the linearisation it was taken on."""
    transform, offsets = state
    n_spheres = offsets.shape[0]
    in_base = measured @ transform[:3, :3].T + transform[:3, 3]
    centroid = np.mean(in_base[visible], axis=0)
    lever = max(float(np.sqrt(np.mean(np.sum((in_base[visible] - centroid) ** 2, axis=1)))), _LEVER_FLOOR)
    residual, jac = _linearised(in_base, visible, flange_poses, offsets, centroid, lever)
    residual, jac = residual * weight[:, None], jac * weight[:, None, None]
    jac = jac.reshape(-1, len(columns))[:, columns]
    step, gain, held, rank = _held_step(jac, residual.reshape(-1), bool(columns[0]))
    full = np.zeros(len(columns))
    full[columns] = step
    full[3:6] /= lever
    if columns[0]:
        transform = move(transform, full[:6], centroid)
    offsets = offsets + full[6:].reshape(n_spheres, 3)
    return (transform, offsets), step, (gain, held, rank, centroid, lever)


def _model_points(flange_poses: Array, offsets: Array) -> Array:
    """``R_i o_s + t_i`` [m], shape (M, S, 3)."""
    return flange_poses[:, None, :3, 3] + np.einsum("mij,sj->msi", flange_poses[:, :3, :3], offsets)


def _linearised(
    in_base: Array, visible: Array, flange_poses: Array, offsets: Array, centroid: Array, lever: float
) -> tuple[Array, Array]:
    """Residuals (K, 3) [m] and their Jacobian (K, 3, 6 + 3S) in scaled columns, over the seen spheres."""
    n_spheres = offsets.shape[0]
    residual = (in_base - _model_points(flange_poses, offsets))[visible]
    arm = (in_base - centroid)[visible]
    jac = np.zeros((len(arm), 3, 6 + 3 * n_spheres))
    jac[:, :, :3] = np.eye(3)
    for k in range(3):  # d(w x a)/dw_k = e_k x a, per metre of lever
        jac[:, :, 3 + k] = np.cross(np.eye(3)[k], arm) / lever
    rotations = np.broadcast_to(flange_poses[:, None, :3, :3], (*visible.shape, 3, 3))[visible]
    sphere = np.broadcast_to(np.arange(n_spheres), visible.shape)[visible]
    for s in range(n_spheres):
        rows = sphere == s
        jac[rows, :, 6 + 3 * s : 9 + 3 * s] = -rotations[rows]
    return residual, jac


def _held_step(jac: Array, residual: Array, register_transform: bool) -> tuple[Array, Array, Array, int]:
    """The Gauss-Newton step (scaled), its gain (step = -gain @ residual), the held directions, the rank.

    ``J`` is the residual's own Jacobian, so the step solves ``J step = -residual``.
    """
    u, singular, vt = np.linalg.svd(jac, full_matrices=False)
    seen = singular * HELD_MOVE / np.sqrt(jac.shape[0] / 3) >= 1.0
    v_seen, v_held = vt[seen].T, vt[~seen].T
    gain = v_seen @ ((u[:, seen] / singular[seen]).T)  # min-norm: (P, K)
    if v_held.shape[1]:
        metric = np.ones(jac.shape[1])
        metric[6 if register_transform else 0 :] = OFFSET_WEIGHT
        # among steps gain r + N z, the one of least metric norm: z = -(N^T W N)^-1 N^T W (gain r)
        normal = v_held.T @ (metric[:, None] * v_held)
        gain = gain - v_held @ np.linalg.solve(normal, v_held.T @ (metric[:, None] * gain))
    return -gain @ residual, gain, v_held, int(seen.sum())


def _covariance(gain: Array, columns: npt.NDArray[np.bool_], lever: float, factor: float) -> Array:
    """Covariance of the unscaled ``delta`` (t [m], w [rad], do [m]), shape (6 + 3S, 6 + 3S)."""
    scale = np.ones(len(columns))
    scale[3:6] = 1.0 / lever
    out = np.zeros((len(columns), len(columns)))
    out[np.ix_(columns, columns)] = factor * gain @ gain.T
    return out * np.outer(scale, scale)
