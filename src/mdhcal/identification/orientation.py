"""The orientation part of the measurement model: a 6-DoF probe's rotation per pose.

The probe is fixed in the flange: its position is sphere 1's offset, its rotation
``R_probe = R0 . Exp(phi)``, with ``R0`` a closed-form start (the chordal mean of
``R_flange^T R_measured`` at the nominal model) and ``phi`` = (probe_rx, probe_ry,
probe_rz) [rad], in the target group. The measured rotation is in the frame of the
points, so the tracker-to-base rotation of the points turns it too (one registration
for both)::

    r_o = Log(R_model^T . R_tracker_to_base . R_measured)       [rad], shape (3,)

with ``R_model = R_flange(q) R_probe``: measured relative to model in the probe
frame, the rotation-vector form of "measured - model" (for the points it is the
difference of positions). Each row is weighted by 1 / sigma [rad] as the point rows
are by 1 / sigma [m].

The Jacobian of the model rotation (the "model" columns, as for the points): a
parameter that turns the flange by the world-frame angular velocity ``w`` (the
angular rows of the flange's frame Jacobian: Pinocchio's joint axes for dtheta_i,
``x'`` for dalpha_i, ``y_i`` for dbeta_i, 0 for the translations dd_i and da_i)
moves ``r_o`` by ``-Jlog(E) . R_bm^T . w`` (``E`` = the argument of Log,
``R_bm = R_tracker_to_base R_measured``; ``Jlog`` the right Jacobian inverse).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from ..exceptions import IdentificationError
from ..model.robot import MdhRobot
from ..model.rotations import exp_so3, log_so3, log_so3_jacobian, right_jacobian_so3
from ..units import DEG, DEG_PER_RAD
from .parameters import BASE, DEFLECTION_GROUPS, KINEMATIC, TARGET, ParameterSet

Array = npt.NDArray[np.float64]

PROBE_KINDS = ("rx", "ry", "rz")
SCATTER_LIMIT = 2.0 * DEG  # [rad] RMS turn of R_flange^T R_measured about its mean that a probe fixed in the
# flange can show at the nominal model (MD-H errors turn the flange by tenths of a degree)


@dataclass(frozen=True)
class OrientationObservations:
    """The measured probe rotations of one identification.

    Attributes:
        measured: The probe's rotation in the instrument frame, shape (M, 3, 3); identity where not measured.
        seen: True where a pose has a measured rotation, shape (M,).
        sigma: Std of each rotation-vector component [rad], shape (M,); 1 where not measured.
        probe_rotation_start: ``R0``, the probe's rotation in the flange frame at ``phi = 0``, shape (3, 3).
    """

    measured: Array
    seen: Array
    sigma: Array
    probe_rotation_start: Array

    @property
    def n_rows(self) -> int:
        """Stacked residual rows: 3 per measured rotation."""
        return 3 * int(self.seen.sum())

    def probe_rotation(self, parameters: ParameterSet, x: Array) -> Array:
        """``R_probe = R0 Exp(phi)`` at parameter values ``x`` [SI], shape (3, 3)."""
        return self.probe_rotation_start @ exp_so3(probe_delta(parameters, x))

    def restarted(self, parameters: ParameterSet, x: Array) -> OrientationObservations:
        """The same observations, with the probe's rotation at ``x`` as the new start."""
        return replace(self, probe_rotation_start=self.probe_rotation(parameters, x))


def stacked_row_poses(visible: Array, orientation: OrientationObservations | None) -> tuple[Array, Array]:
    """The pose of each row of the stacked problem, shape (K,), and where a row is a point's (not a rotation's)."""
    poses = np.repeat(np.nonzero(visible)[0], 3)
    if orientation is None:
        return poses, np.ones(len(poses), dtype=bool)
    turned = np.repeat(np.nonzero(orientation.seen)[0], 3)
    return np.concatenate([poses, turned]), np.arange(len(poses) + len(turned)) < len(poses)


def spread_observations(orientation: OrientationObservations | None, n: int) -> OrientationObservations | None:
    """Rotations measured at ``n`` other poses, for a consistent Jacobian (which needs no measured value)."""
    if orientation is None:
        return None
    return replace(orientation, measured=np.tile(np.eye(3), (n, 1, 1)), seen=np.ones(n, bool), sigma=np.ones(n))


def rotation_note(result) -> str:
    """`` (the rotations alone: R times their sigma_deg)`` for a result with a 6-DoF probe's rotations, else ''."""
    ratio = getattr(result, "rotation_sigma_ratio", None)
    return "" if ratio is None else f" (the rotations alone: {ratio:.1f} times their sigma_deg)"


def probe_delta(parameters: ParameterSet, x: Array) -> Array:
    """``phi`` = (probe_rx, probe_ry, probe_rz) of ``x`` [rad], shape (3,); zeros for the absent ones."""
    phi = np.zeros(3)
    for k in parameters.group_indices(TARGET):
        kind = parameters.parameters[k].kind
        if kind in PROBE_KINDS:
            phi[PROBE_KINDS.index(kind)] = x[k]
    return phi


def orientation_observations(
    measurements, nominal: MdhRobot, transform_tracker_to_base_start: Array, probe_rotation: Array | None = None
) -> OrientationObservations | None:
    """The orientation rows of a measurement set, or None when it has none.

    Args:
        measurements: A :class:`~mdhcal.measurements.MeasurementSet` (``orientations``, ``orientation_sigma``).
        nominal: The nominal model: ``R0`` is fitted on it.
        transform_tracker_to_base_start: The registration start of the points, shape (4, 4).
        probe_rotation: A known start of the probe's rotation in the flange, shape (3, 3); default fitted.
    """
    rotations = getattr(measurements, "orientations", None)
    if rotations is None:
        return None
    rotations = np.asarray(rotations, dtype=float)
    seen = np.isfinite(rotations[:, 0, 0])
    if not seen.any():
        return None
    measured = np.where(seen[:, None, None], rotations, np.eye(3))
    sigma = np.where(seen, np.asarray(measurements.orientation_sigma, dtype=float), 1.0)
    if probe_rotation is None:
        in_base = transform_tracker_to_base_start[:3, :3] @ measured[seen]
        flange = nominal.flange_poses(np.asarray(measurements.q, dtype=float)[seen])[:, :3, :3]
        in_flange = np.einsum("mji,mjk->mik", flange, in_base)
        probe_rotation = chordal_mean(in_flange)
        check_scatter(in_flange, probe_rotation)
    for array in (measured, seen, sigma):
        array.setflags(write=False)
    return OrientationObservations(measured, seen, sigma, np.asarray(probe_rotation, dtype=float))


def chordal_mean(rotations: Array) -> Array:
    """The rotation nearest (Frobenius) to the mean of ``rotations`` (K, 3, 3), shape (3, 3).

    Raises:
        IdentificationError: when the rotations scatter so much that their mean has no direction.
    """
    u, singular, vt = np.linalg.svd(np.mean(rotations, axis=0))
    if singular[-1] < 1e-6:
        raise IdentificationError("the measured orientations scatter too much to fit the probe's rotation")
    return u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt


def check_scatter(in_flange: Array, mean: Array) -> None:
    """Refuse rotations that do not follow the flange: their turn from ``mean`` beyond :data:`SCATTER_LIMIT` RMS.

    Args:
        in_flange: ``R_flange^T R_measured`` of each pose at the nominal model, shape (K, 3, 3).
        mean: Their mean rotation, shape (3, 3).

    Raises:
        IdentificationError: naming the scatter [deg] and the likely causes.
    """
    turns = orientation_residuals(np.tile(mean, (len(in_flange), 1, 1)), in_flange)
    scatter = float(np.sqrt(np.mean(np.sum(turns**2, axis=1))))
    if scatter > SCATTER_LIMIT:
        raise IdentificationError(
            "the measured orientations do not follow the flange: seen from it they turn by "
            f"{scatter * DEG_PER_RAD:.3g} deg RMS between poses (a fixed probe: below "
            f"{SCATTER_LIMIT * DEG_PER_RAD:g} deg); check the quaternion order (qw first), the rpy convention "
            "(URDF) and their frame (the points')"
        )


def orientation_residuals(model_rotations: Array, measured_in_base: Array) -> Array:
    """``Log(R_model^T R_bm)`` per pose [rad], shape (M, 3), from rotations of shape (M, 3, 3) each."""
    relative = np.einsum("mji,mjk->mik", model_rotations, measured_in_base)
    return np.array([log_so3(r) for r in relative]).reshape(len(relative), 3)


def model_and_measured(problem, x: Array, poses: slice) -> tuple[Array, Array, Array]:
    """Link placements (B, n, 4, 4), ``R_model`` (B, 3, 3) and ``R_bm`` (B, 3, 3) of the poses ``poses`` at ``x``."""
    orientation = problem.orientation
    robot, _ = problem.model(x, copy=False)
    joints = robot.joint_placements(problem.q[poses] + problem.deflection(x, poses))
    flange = joints[:, -1] @ robot.table.transform_flange_to_link_n()
    model = flange[:, :3, :3] @ orientation.probe_rotation(problem.parameters, x)
    measured = problem.transform_tracker_to_base(x)[:3, :3] @ orientation.measured[poses]
    return joints, model, measured


def residuals_at(problem, x: Array) -> Array:
    """The orientation residuals ``Log(R_model^T R_bm)`` [rad], shape (M, 3); NaN where not measured."""
    _, model, measured = model_and_measured(problem, x, slice(None))
    out = orientation_residuals(model, measured)
    out[~problem.orientation.seen] = np.nan
    return out


def stacked_rows(
    problem, x: Array, poses: slice, consistent: bool = False, weights: Array | None = None
) -> tuple[Array, Array]:
    """Whitened orientation residual (K_o,) and model Jacobian (K_o, P) of the measured rotations in ``poses``.

    The rows are those of the poses in order, 3 each; whitened by 1 / sigma [rad], and weighted by the robust
    weight of the pose's point (``weights``, shape (M, S), sphere 1's), which the points alone set.
    """
    orientation = problem.orientation
    seen = orientation.seen[poses]
    p = len(problem.parameters)
    if not seen.any():
        return np.zeros(0), np.zeros((0, p))
    joints, model, measured = model_and_measured(problem, x, poses)
    joints, model, measured = joints[seen], model[seen], measured[seen]
    residual = orientation_residuals(model, measured)
    phi, base_w = probe_delta(problem.parameters, x), problem.base_delta(x)[3:]
    table = problem.model(x, copy=False)[0].table
    jac = orientation_jacobian(joints, table, model, measured, problem.parameters, phi, base_w, consistent)
    terms = problem.joint_terms
    if terms is not None:  # the deflection groups turn their joint: J_theta_j(q + dq) w_k(q)
        axes = flange_angular_columns(joints, table)["theta"]
        to_probe = _to_probe(model, measured, consistent)
        for k, parameter in enumerate(problem.parameters):
            if parameter.group in DEFLECTION_GROUPS and not table.links[parameter.index - 1].is_prismatic:
                own = np.einsum("mij,mj->mi", to_probe, axes[:, parameter.index - 1])
                jac[:, :, k] = own * terms[poses][seen, None, k]
    weight = 1.0 / orientation.sigma[poses][seen]
    if weights is not None:
        weight = weight * np.sqrt(weights[poses][seen, 0])
    return (residual * weight[:, None]).reshape(-1), (jac * weight[:, None, None]).reshape(-1, p)


def _to_probe(model: Array, measured: Array, consistent: bool) -> Array:
    """``Jlog(E) R_bm^T`` per pose, shape (M, 3, 3): a world angular velocity's change of the residual."""
    if consistent:
        return np.swapaxes(model, 1, 2)
    relative = np.einsum("mji,mjk->mik", model, measured)
    jlog = np.array([log_so3_jacobian(r) for r in relative]).reshape(len(model), 3, 3)
    return jlog @ np.swapaxes(measured, 1, 2)


def orientation_jacobian(
    joints: Array,
    table,
    model_rotations: Array,
    measured_in_base: Array,
    parameters: ParameterSet,
    phi: Array,
    base_w: Array,
    consistent: bool = False,
) -> Array:
    """d(model rotation)/dx per pose as probe-frame rotation vectors, shape (M, 3, P) [rad per SI unit].

    Args:
        joints: Placements of the URDF link frames, shape (M, n, 4, 4) (Pinocchio's).
        table: The MD-H table at the current parameters.
        model_rotations: ``R_model``, shape (M, 3, 3).
        measured_in_base: ``R_bm``, shape (M, 3, 3).
        parameters: The kinematic, target and base columns (other groups are left 0 for the caller).
        phi: The probe's rotation parameters [rad], shape (3,).
        base_w: The rotation vector of the tracker-to-base perturbation [rad], shape (3,).
        consistent: Take the Jacobian of noise-free data (``E = I``): the rank analysis's.
    """
    m = len(model_rotations)
    if consistent:
        relative = np.tile(np.eye(3), (m, 1, 1))
        frame = model_rotations  # R_bm = R_model for noise-free data
    else:
        relative = np.einsum("mji,mjk->mik", model_rotations, measured_in_base)
        frame = measured_in_base
    jlog = np.array([log_so3_jacobian(r) for r in relative]).reshape(m, 3, 3)
    to_probe = jlog @ np.swapaxes(frame, 1, 2)  # Jlog(E) R_bm^T: world angular velocity -> residual change
    axes = flange_angular_columns(joints, table)
    jac = np.zeros((m, 3, len(parameters)))
    probe_columns = jlog @ np.swapaxes(relative, 1, 2) @ right_jacobian_so3(phi)
    base_columns = to_probe @ right_jacobian_so3(base_w).T
    for k, p in enumerate(parameters):
        if p.group == KINEMATIC:
            jac[:, :, k] = np.einsum("mij,mj->mi", to_probe, axes[p.kind][:, p.index - 1])
        elif p.group == TARGET and p.kind in PROBE_KINDS:
            jac[:, :, k] = probe_columns[:, :, PROBE_KINDS.index(p.kind)]
        elif p.group == BASE and p.kind[0] == "r":
            jac[:, :, k] = -base_columns[:, :, "xyz".index(p.kind[1])]
    return jac


def flange_angular_columns(joints: Array, table) -> dict[str, Array]:
    """World-frame angular velocity of the flange per unit of each MD-H error, per kind: shape (M, n, 3).

    ``theta``: the joint axis z (the angular rows of Pinocchio's frame Jacobian); ``alpha``: x'; ``beta``:
    frame i's y axis; ``d``, ``a``: 0 (translations turn nothing).
    """
    rotation = joints[:, :, :3, :3]
    theta = np.array([link.theta_offset for link in table.links])
    alpha = np.array([link.alpha for link in table.links])
    c, s, zeros = np.cos(theta), np.sin(theta), np.zeros_like(theta)
    x_local = np.stack([c, s, zeros], axis=1)
    y_local = np.stack([-s * np.cos(alpha), c * np.cos(alpha), np.sin(alpha)], axis=1)
    none = np.zeros(rotation.shape[:2] + (3,))
    return {
        "theta": rotation[..., 2],
        "d": none,
        "a": none,
        "alpha": np.einsum("mnij,nj->mni", rotation, x_local),
        "beta": np.einsum("mnij,nj->mni", rotation, y_local),
    }
