"""The rigid equivalent: the rigid MD-H geometry that best reproduces a calibration's full model.

A calibration whose model holds joint deflection (compliance, gravity without
masses) or joint scale errors puts the arm at ``q + dq(q, payload)``; a URDF
holds none of that. Its rigid equivalent at one payload is the MD-H table
``nominal + x`` (the calibration's kinematic errors ``x``, those the sample
identifies) that minimises, over a dense sample ``q_k`` of a region of joint
space, the flange pose error against the full model::

    sum_k  mean_s |p_full,s(q_k) - p_rigid,s(q_k)|^2 + L^2 |log(R_full(q_k) R_rigid(q_k)^T)|^2

with ``p_s`` the measured points (the calibration's target offsets in the
flange) and ``L`` = :data:`~.rigid_record.ORIENTATION_LENGTH` turning radians
into metres. It is solved by Gauss-Newton on the package's analytic Jacobian
(:func:`mdhcal.identification.jacobian.identification_jacobian`), the
orientation columns taken from it at points one metre along the flange axes;
the columns the sample cannot separate (pivoted QR of the column-scaled
Jacobian) stay at the calibration's values. The target offsets and the
tracker registration stay the calibration's: a URDF-only tool uses them as
they are. For a purely geometric calibration the rigid equivalent is its own
table, exactly.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import numpy.typing as npt

from ..identification.jacobian import identification_jacobian
from ..identification.metrics import ErrorStats
from ..identification.parameters import KINEMATIC, ParameterSet, apply_errors
from ..identification.result import residuals_in_base
from ..model.mdh import MdhTable
from ..model.robot import MdhRobot
from ..model.rotations import rotation_vectors
from .calibration import Calibration
from .rigid_record import ORIENTATION_LENGTH, RIGID_EQUIVALENT, JointRegion, RigidEquivalent

Array = npt.NDArray[np.float64]

DEFAULT_SAMPLE = 2000  # configurations of the dense sample of a region
SAMPLE_SEED = 0  # the sample is seeded: the same calibration, payload and region give the same table
PAYLOAD_TOLERANCE_KG = 1e-6  # rows "at" a payload
_RANK_TOLERANCE = 1e-7  # of the column-scaled Jacobian's pivoted QR, relative to its largest diagonal
_MAX_ITERATIONS = 20
_STEP_TOLERANCE = 1e-12  # [m]: the largest scaled step at which Gauss-Newton stops


def most_common_payload(payload_kg: npt.ArrayLike) -> float:
    """The most common payload of rows [kg] (the smallest of a tie; 0 for no rows)."""
    payload = np.asarray(payload_kg, dtype=float).reshape(-1)
    if payload.size == 0:
        return 0.0
    values, counts = np.unique(payload, return_counts=True)
    return float(values[np.argmax(counts)])


def kinematic_parameters(calibration: Calibration) -> tuple[ParameterSet, Array]:
    """The calibration's kinematic parameters and values [m, rad]: the geometry a URDF can hold."""
    keep = [k for k, p in enumerate(calibration.parameters) if p.group == KINEMATIC]
    return (
        ParameterSet(tuple(calibration.parameters.parameters[k] for k in keep)),
        np.asarray(calibration.values)[keep],
    )


def full_model_poses(calibration: Calibration, q: npt.ArrayLike, payload_kg: float) -> Array:
    """Flange placements of the full model (deflection and scale applied) at commands ``q``, shape (M, 4, 4)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    dq = calibration.joint_deflection(q, payload_kg) if calibration.moves_joints else 0.0
    return calibration.corrected_robot().flange_poses(q + dq)


def fit_rigid_equivalent(
    calibration: Calibration,
    payload_kg: float,
    region: JointRegion,
    *,
    working: npt.ArrayLike | None = None,
    validation=None,
    n_sample: int = DEFAULT_SAMPLE,
) -> RigidEquivalent:
    """The rigid geometry that best reproduces ``calibration``'s full model at ``payload_kg``.

    Args:
        calibration: The calibration (any: a purely geometric one gives its own table back).
        payload_kg: The payload [kg].
        region: The joint box to sample (``n_sample`` configurations, seeded) when ``working`` is None.
        working: Joint configurations to fit on instead [rad, m], shape (M, n) (a working set).
        validation: A MeasurementSet of held-out rows: the result's ``validation_rmse`` is
            measured on its rows at ``payload_kg`` (None when it has none there).
        n_sample: Size of the region's sample.

    Returns:
        The rigid equivalent, with its RMSE against the full model over the sample [m].
    """
    q = region.sample(n_sample, SAMPLE_SEED) if working is None else np.atleast_2d(np.asarray(working, dtype=float))
    parameters, values = kinematic_parameters(calibration)
    if calibration.moves_joints:
        values = _fit(calibration, parameters, values, q, full_model_poses(calibration, q, payload_kg))
    fitted = RigidEquivalent(
        parameters, values, float(payload_kg), region, 0.0, model=RIGID_EQUIVALENT, n_sample=len(q)
    )
    return replace(
        fitted,
        rmse=rigid_rmse(calibration, fitted, q),
        validation_rmse=None if validation is None else measured_rmse(calibration, fitted, validation),
    )


def rigid_robot(calibration: Calibration, equivalent: RigidEquivalent) -> MdhRobot:
    """The rigid model a URDF-only tool sees: the equivalent's table, the calibration's first target offset."""
    return MdhRobot.from_table(equivalent.table(calibration.nominal_table), calibration.target_offsets[0])


def rigid_rmse(calibration: Calibration, equivalent: RigidEquivalent, q: npt.ArrayLike) -> float:
    """RMSE [m] of the rigid model against the full model at the measured points, configurations ``q`` (M, n)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    offsets = calibration.target_offsets
    full = _points(full_model_poses(calibration, q, equivalent.payload_kg), offsets)
    rigid = _points(rigid_robot(calibration, equivalent).flange_poses(q), offsets)
    return ErrorStats.of(np.linalg.norm(full - rigid, axis=-1).reshape(-1)).rmse


def measured_rmse(calibration: Calibration, equivalent: RigidEquivalent, measurements) -> float | None:
    """RMSE [m] of the rigid model on the rows of ``measurements`` at its payload; None when there are none."""
    at = np.abs(np.asarray(measurements.payload_kg) - equivalent.payload_kg) <= PAYLOAD_TOLERANCE_KG
    if not np.any(at):
        return None
    rows = measurements.subset(at)
    residuals = residuals_in_base(
        rigid_robot(calibration, equivalent), rows, calibration.target_offsets, calibration.transform_tracker_to_base
    )
    magnitudes = np.linalg.norm(residuals, axis=-1).reshape(-1)
    return ErrorStats.of(magnitudes[np.isfinite(magnitudes)]).rmse


def _points(flange: Array, offsets: Array) -> Array:
    """Points at ``offsets`` (S, 3) in the flange frames (M, 4, 4) [m], shape (M, S, 3)."""
    return flange[:, None, :3, 3] + np.einsum("mij,sj->msi", flange[:, :3, :3], offsets)


def _fit(calibration: Calibration, parameters: ParameterSet, start: Array, q: Array, target: Array) -> Array:
    """Gauss-Newton on the pose residual of the module docstring; the values [m, rad], shape (P,)."""
    nominal = MdhRobot.from_table(calibration.nominal_table)
    offsets = calibration.target_offsets
    values = np.array(start, dtype=float)
    free = None
    for _ in range(_MAX_ITERATIONS):
        robot = nominal.with_table(calibration_table(calibration, parameters, values))
        residual, jacobian = pose_residual(robot, q, parameters, offsets, target)
        scale = np.linalg.norm(jacobian, axis=0)
        scale[scale == 0.0] = 1.0
        if free is None:
            free = _identifiable(jacobian / scale)
        step, *_ = np.linalg.lstsq(jacobian[:, free] / scale[free], residual, rcond=None)
        values[free] += step / scale[free]
        if np.max(np.abs(step)) < _STEP_TOLERANCE * np.sqrt(len(residual)):
            break
    return values


def calibration_table(calibration: Calibration, parameters: ParameterSet, values: Array) -> MdhTable:
    """``calibration``'s nominal table plus kinematic errors ``values`` [m, rad] on ``parameters``."""
    return apply_errors(calibration.nominal_table, parameters, values)


def pose_residual(
    robot: MdhRobot, q: Array, parameters: ParameterSet, offsets: Array, target: Array
) -> tuple[Array, Array]:
    """The weighted pose residual against ``target`` flange placements and its Jacobian.

    Args:
        robot: The rigid model at the current values.
        q: Configurations [rad, m], shape (M, n).
        parameters: Kinematic columns.
        offsets: Measured points in the flange [m], shape (S, 3).
        target: Flange placements to reproduce, shape (M, 4, 4).

    Returns:
        ``(r, J)``: residual [m], shape (M (3 S + 3),), and its derivative per SI unit, shape (M (3 S + 3), P).
        Position rows are divided by sqrt(S), orientation rows multiplied by ``ORIENTATION_LENGTH``.
    """
    centre = offsets.mean(axis=0)
    probes = np.vstack([offsets, centre, centre + np.eye(3)])  # spheres, then a point and one metre along each axis
    points, jac = identification_jacobian(robot, q, parameters, probes)
    n_spheres = len(offsets)
    flange = robot.flange_poses(q)
    axes = flange[:, :3, :3]  # column k: the flange's k axis in the base
    # d(point at c + e_k) - d(point at c) = omega x e_k, and sum_k e_k x (omega x e_k) = 2 omega
    differences = jac[:, n_spheres + 1 :] - jac[:, n_spheres : n_spheres + 1]  # (M, 3, 3, P)
    omega = 0.5 * np.cross(np.moveaxis(axes, 2, 1)[..., None, :], np.moveaxis(differences, -1, -2), axis=-1).sum(1)
    rotation = rotation_vectors(target[:, :3, :3] @ np.transpose(axes, (0, 2, 1)))  # numpy: no scipy.spatial
    position = _points(target, offsets) - points[:, :n_spheres]
    weight = 1.0 / np.sqrt(n_spheres)
    residual = np.concatenate([weight * position.reshape(len(q), -1), ORIENTATION_LENGTH * rotation], axis=1).reshape(
        -1
    )
    jacobian = np.concatenate(
        [weight * jac[:, :n_spheres].reshape(len(q), 3 * n_spheres, -1), ORIENTATION_LENGTH * np.moveaxis(omega, 1, 2)],
        axis=1,
    ).reshape(len(residual), -1)
    return residual, jacobian


def _identifiable(scaled: Array) -> Array:
    """Indices of the columns a pivoted QR of the column-scaled Jacobian keeps (the rest stay)."""
    import scipy.linalg

    _, r, pivots = scipy.linalg.qr(scaled, mode="economic", pivoting=True)
    diagonal = np.abs(np.diag(r))
    rank = int(np.sum(diagonal > _RANK_TOLERANCE * diagonal[0]))
    return np.sort(pivots[:rank])


__all__ = [
    "DEFAULT_SAMPLE",
    "full_model_poses",
    "kinematic_parameters",
    "measured_rmse",
    "most_common_payload",
    "pose_residual",
    "fit_rigid_equivalent",
    "rigid_rmse",
    "rigid_robot",
]
