"""Corrected joint commands for a controller that keeps its nominal model.

The controller turns joint values into poses with its nominal kinematics. To
make the real (calibrated) arm reach the flange pose that the nominal program
promises, each nominal joint target ``q_nom`` is replaced by the command
``q_cmd`` that solves, in position and orientation (6-D)::

    T_cal(q_cmd + dq(q_cmd)) = T_nom(q_nom)

where ``dq`` is the joint deflection. :func:`solve_joint_commands` takes the two
robots and a deflection function as given (none: a rigid arm); for a calibration,
:func:`mdhcal.calibration.payloads.corrected_joint_commands` passes its full model
(compliance, gravity and scale at the payload). The solver (:mod:`mdhcal.calibration._inverse_kinematics`)
is Levenberg-Marquardt on the calibrated model, seeded with ``q_nom`` and
batched over targets; its error is ``[p - p_d, log(R R_d^T)]`` in base axes
[m, rad].

Only rows whose status is ok may be sent to the robot. A row whose nominal
target already lies outside the joint limits, or whose command does not reach
the tolerances, leaves the joint limits or moves a joint further than
``max_correction`` (revolute, rad) or ``max_prismatic_correction`` (prismatic,
m) (a sign of a pose near a singularity) carries a status
(:class:`~mdhcal.calibration.status.RowStatus`: a code and the numbers in SI per
reason) that says which and by how much, in deg for revolute and mm for
prismatic joints.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from ..exceptions import CompensationError
from ..model.mdh import PRISMATIC
from ..model.robot import MdhRobot
from ..model.rotations import matrices_to_rpy
from ..units import DEG, DEG_PER_RAD, MM, MM_PER_M
from ._inverse_kinematics import Deflection, PoseSolution, solve
from .status import JointLimitExceeded, LargeCorrection, NotConverged, Reason, RowStatus, TargetOutsideLimits

Array = npt.NDArray[np.float64]

DEFAULT_POSITION_TOLERANCE = 1e-7  # [m]: 0.1 um, 100x below the tracker's 0.01 mm noise
DEFAULT_ORIENTATION_TOLERANCE = 1e-7  # [rad]: 0.27 um at 2.7 m reach
DEFAULT_MAX_ITERATIONS = 20
DEFAULT_MAX_CORRECTION = 5.0 * DEG  # [rad] per revolute joint
# [m] per prismatic joint: calibration moves a joint by about its length errors (mm); 50 mm is what
# the 5 deg bound allows at a 0.57 m lever arm, far beyond any calibration, so it flags a singular pose.
DEFAULT_MAX_PRISMATIC_CORRECTION = 50.0 * MM
_TARGET_LIMIT_TOLERANCE = 1e-9  # [rad or m]: a nominal target written at its limit is inside

_CARTESIAN_COLUMNS = ("x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg")


@dataclass(frozen=True, eq=False)
class CompensationResult:
    """Corrected joint commands, one row per nominal target.

    Arrays are read-only copies. ``eq=False``: compare arrays explicitly.

    Attributes:
        q_nominal: The nominal program's joint targets [rad], shape (N, n).
        q_commands: Corrected joint commands [rad], shape (N, n). Rows that are
            not ok hold the last iterate, for diagnosis only.
        cartesian_targets: Nominal-model flange pose at ``q_commands``, the
            Cartesian target to send to a controller that takes poses [m], shape (N, 4, 4).
        position_error: Calibrated flange position at the command minus the
            nominal promise, norm [m], shape (N,).
        orientation_error: Angle of the flange rotation error [rad], shape (N,).
        iterations: Levenberg-Marquardt steps taken (0 when ``q_nominal`` already fits), shape (N,).
        status: Per row, ok or the reasons the row must not be sent, length N.
        joint_names: Names of the joints, in the order of the columns of q.
        joint_types: ``revolute`` or ``prismatic`` per joint (the status text
            gives a joint's values in deg or mm).
    """

    q_nominal: Array
    q_commands: Array
    cartesian_targets: Array
    position_error: Array
    orientation_error: Array
    iterations: npt.NDArray[np.int64]
    status: tuple[RowStatus, ...]
    joint_names: tuple[str, ...]
    joint_types: tuple[str, ...]

    def __post_init__(self) -> None:
        n_rows, n_joints = np.shape(self.q_commands)
        shapes = {
            "q_nominal": (n_rows, n_joints),
            "cartesian_targets": (n_rows, 4, 4),
            "position_error": (n_rows,),
            "orientation_error": (n_rows,),
            "iterations": (n_rows,),
        }
        for name, shape in [("q_commands", (n_rows, n_joints)), *shapes.items()]:
            value = np.array(getattr(self, name), dtype=np.int64 if name == "iterations" else np.float64)
            if value.shape != shape:
                raise ValueError(f"{name} has shape {value.shape}, expected {shape}")
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "status", tuple(self.status))
        object.__setattr__(self, "joint_names", tuple(self.joint_names))
        object.__setattr__(self, "joint_types", tuple(self.joint_types))
        if len(self.status) != n_rows or len(self.joint_names) != n_joints or len(self.joint_types) != n_joints:
            raise ValueError(f"expected {n_rows} statuses, {n_joints} joint names and {n_joints} joint types")
        if not all(isinstance(s, RowStatus) for s in self.status):
            raise ValueError("every status must be a RowStatus")

    @property
    def ok(self) -> npt.NDArray[np.bool_]:
        """True for the rows that may be sent, shape (N,)."""
        return np.array([s.ok for s in self.status], dtype=bool)

    @property
    def status_text(self) -> tuple[str, ...]:
        """The CSV ``status`` text of each row: ``ok`` or its reasons (deg or mm per joint), length N."""
        return tuple(s.format(self.joint_types) for s in self.status)

    @property
    def n_ok(self) -> int:
        return int(np.count_nonzero(self.ok))

    def to_columns(self) -> dict[str, list[float | int | str]]:
        """The :meth:`to_rows` values column by column (Python floats, ints and str), each of length N.

        All rows at once: linear in N (no per-row objects but the status texts).
        """
        columns: dict[str, npt.NDArray] = {
            f"q{j + 1}_deg": self.q_commands[:, j] * DEG_PER_RAD for j in range(self.q_commands.shape[1])
        }
        columns.update(cartesian_target_columns(self.cartesian_targets))
        columns["position_error_mm"] = self.position_error * MM_PER_M
        columns["orientation_error_deg"] = self.orientation_error * DEG_PER_RAD
        columns["iterations"] = self.iterations
        out: dict[str, list[float | int | str]] = {key: value.tolist() for key, value in columns.items()}
        out["status"] = list(self.status_text)
        return out

    def to_rows(self) -> list[dict[str, float | int | str]]:
        """One dict per target, with the units in the keys (for CSV export).

        Keys: ``q1_deg``..``qn_deg`` (corrected commands), ``x_mm``..``yaw_deg``
        (:func:`cartesian_target_columns` of the Cartesian targets),
        ``position_error_mm``, ``orientation_error_deg``, ``iterations``, ``status``.
        """
        columns = self.to_columns()
        keys = tuple(columns)
        return [dict(zip(keys, values, strict=True)) for values in zip(*columns.values(), strict=True)]


def solve_joint_commands(
    nominal: MdhRobot,
    calibrated: MdhRobot,
    q_nominal: npt.ArrayLike,
    *,
    deflection: Deflection | None = None,
    position_tolerance: float = DEFAULT_POSITION_TOLERANCE,
    orientation_tolerance: float = DEFAULT_ORIENTATION_TOLERANCE,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    max_correction: float = DEFAULT_MAX_CORRECTION,
    max_prismatic_correction: float = DEFAULT_MAX_PRISMATIC_CORRECTION,
    thermal_rows: tuple[Array, Array] | None = None,
) -> CompensationResult:
    """Joint commands that make a given arm model reach the nominal program's poses.

    The solver under :func:`mdhcal.calibration.payloads.corrected_joint_commands`, which is
    the call for a :class:`~mdhcal.calibration.Calibration` (it applies the calibration's
    identified deflection): here the arm is ``calibrated`` (rigid) plus ``deflection``, as
    given, nothing more.

    Solves ``T_cal(q_cmd + deflection(q_cmd)) = T_nom(q_nom)`` for the flange, position and orientation, by
    damped Gauss-Newton seeded with ``q_nom``. Since the flange pose matches, so does every point fixed in the flange.

    Args:
        nominal: The model the controller runs (same joints as ``calibrated``).
        calibrated: The identified model of the real arm.
        q_nominal: Nominal joint targets [rad], shape (N, n) or (n,).
        deflection: Optional joint deflection ``q_cmd (M, n) -> dq (M, n)`` [rad]:
            the arm then sits at ``q_cmd + dq``. Its own Jacobian is neglected,
            so the iteration converges linearly at a rate of about
            ``|d(dq)/dq|`` (small for real compliance); the solution is exact.
        position_tolerance: Flange position error to reach [m].
        orientation_tolerance: Flange rotation error to reach [rad].
        max_iterations: Steps per target before it is reported as not converged. A
            target stops earlier, also not converged, once no step lowers its error
            (its damping passed a bound: a local minimum or an unreachable pose).
        max_correction: Largest allowed ``|q_cmd - q_nom|`` of a revolute joint [rad].
        max_prismatic_correction: Largest allowed ``|q_cmd - q_nom|`` of a prismatic joint [m].
        thermal_rows: The rows' thermal drift (joint offsets [rad], (N, n); flange shift [m], (N, 3)), or None.

    Returns:
        The commands, their Cartesian targets, errors and per-row status. The
        joint limits are those of the nominal table (what the controller
        enforces), narrowed to the calibrated table's if it states tighter ones;
        they apply to ``q_cmd``, not to the deflected ``q_cmd + dq``. A row whose
        ``q_nom`` lies outside them is not ok either (its command is still computed).

    Raises:
        CompensationError: on mismatched robots, bad targets or settings, or a
            deflection that returns the wrong shape or non-finite values.
    """
    q_nom = _check_inputs(nominal, calibrated, q_nominal, position_tolerance, orientation_tolerance, max_iterations)
    if len(q_nom) == 0:
        return _no_targets(nominal, q_nom)
    tolerances = (position_tolerance, orientation_tolerance, max_iterations)
    found = _solve_drifted(calibrated, nominal.flange_poses(q_nom), q_nom, deflection, thermal_rows, tolerances)
    bounds = np.where(_is_prismatic(nominal), max_prismatic_correction, max_correction)
    status = _statuses(q_nom, found, _joint_limits(nominal, calibrated), bounds, nominal.table.joint_names)
    return _result(nominal, q_nom, found, status)


def _solve_drifted(
    calibrated: MdhRobot,
    targets: Array,
    q_nom: Array,
    deflection: Deflection | None,
    thermal_rows: tuple[Array, Array] | None,
    tolerances: tuple[float, float, int],
) -> PoseSolution:
    """:func:`solve` for arms that also drift with the temperature (:mod:`mdhcal.identification.thermal`).

    The arm sits at ``q_cmd + drift (+ dq)`` and its flange is shifted by the length changes: the solve
    is for ``q_cmd + drift`` reaching the targets less the shift; ``q_cmd`` is that less the drift.
    """
    if thermal_rows is None:
        return solve(calibrated, targets, q_nom, deflection, *tolerances)
    drift, shift = (np.asarray(a, dtype=float) for a in thermal_rows)
    shifted = targets.copy()
    shifted[:, :3, 3] -= shift
    found = solve(calibrated, shifted, q_nom + drift, deflection, *tolerances)
    return replace(found, q=found.q - drift)


def cartesian_target_columns(poses: npt.ArrayLike) -> dict[str, Array]:
    """Poses as controller columns: position in mm, URDF roll-pitch-yaw in deg.

    The angles satisfy ``R = Rz(yaw) . Ry(pitch) . Rx(roll)`` (fixed axes, the
    URDF ``rpy``), with pitch in [-90, 90] deg.

    Args:
        poses: Homogeneous transforms [m], shape (N, 4, 4) or (4, 4).

    Returns:
        ``x_mm``, ``y_mm``, ``z_mm``, ``roll_deg``, ``pitch_deg``, ``yaw_deg``, each shape (N,).
    """
    poses = np.asarray(poses, dtype=float)
    if poses.ndim == 2:
        poses = poses[None]
    if poses.ndim != 3 or poses.shape[1:] != (4, 4):
        raise ValueError(f"expected poses of shape (N, 4, 4), got {poses.shape}")
    values = np.column_stack([poses[:, :3, 3] * MM_PER_M, matrices_to_rpy(poses[:, :3, :3]) * DEG_PER_RAD])
    return {name: values[:, i].copy() for i, name in enumerate(_CARTESIAN_COLUMNS)}


# --- checks and reports ---------------------------------------------------


def _check_inputs(
    nominal: MdhRobot,
    calibrated: MdhRobot,
    q_nominal: npt.ArrayLike,
    position_tolerance: float,
    orientation_tolerance: float,
    max_iterations: int,
) -> Array:
    """The nominal targets as a float array of shape (N, n), after checking the settings."""
    if nominal.table.joint_names != calibrated.table.joint_names:
        raise CompensationError(
            f"nominal joints {nominal.table.joint_names} differ from calibrated {calibrated.table.joint_names}"
        )
    n = nominal.table.n_joints
    q = np.array(q_nominal, dtype=float)
    if q.ndim == 1:
        q = q[None, :]
    if q.ndim != 2 or q.shape[1] != n:
        raise CompensationError(f"expected nominal joint targets of shape (N, {n}), got {np.shape(q_nominal)}")
    bad = np.flatnonzero(~np.all(np.isfinite(q), axis=1))
    if bad.size:
        raise CompensationError(f"nominal joint targets are not finite in row {bad[0]}")
    if not (position_tolerance > 0.0 and orientation_tolerance > 0.0):
        raise CompensationError("tolerances must be positive")
    if max_iterations < 0:
        raise CompensationError("max_iterations must be >= 0")
    return q


def _result(nominal: MdhRobot, q_nom: Array, found: PoseSolution, status: tuple[RowStatus, ...]) -> CompensationResult:
    """The solved rows with their Cartesian targets, the nominal model's flange poses at the commands."""
    return CompensationResult(
        q_nominal=q_nom,
        q_commands=found.q,
        cartesian_targets=nominal.flange_poses(found.q),
        position_error=found.position_error,
        orientation_error=found.orientation_error,
        iterations=found.iterations,
        status=status,
        joint_names=nominal.table.joint_names,
        joint_types=nominal.table.joint_types,
    )


def _no_targets(nominal: MdhRobot, q_nom: Array) -> CompensationResult:
    """The result for no targets: nothing is solved (the deflection model is not called)."""
    empty, names, types = np.empty(0), nominal.table.joint_names, nominal.table.joint_types
    return CompensationResult(q_nom, q_nom, np.empty((0, 4, 4)), empty, empty, np.empty(0, int), (), names, types)


def _is_prismatic(robot: MdhRobot) -> npt.NDArray[np.bool_]:
    """True for the prismatic joints, shape (n,)."""
    return np.array([t == PRISMATIC for t in robot.table.joint_types])


def _joint_limits(nominal: MdhRobot, calibrated: MdhRobot) -> tuple[Array, Array]:
    """The nominal table's limits (the controller's), narrowed to the calibrated table's [rad or m], (n,) each."""
    lower = np.maximum(nominal.table.lower_limits, calibrated.table.lower_limits)
    upper = np.minimum(nominal.table.upper_limits, calibrated.table.upper_limits)
    return lower, upper


def _statuses(
    q_nom: Array,
    found: PoseSolution,
    limits: tuple[Array, Array],
    max_correction: float | Array,
    joint_names: tuple[str, ...],
) -> tuple[RowStatus, ...]:
    """Per row: ok (no reasons), or every reason it must not be sent, values in SI.

    Args:
        q_nom: Nominal joint targets [rad or m], shape (N, n).
        found: The solver's commands and errors.
        limits: Lower and upper joint limits [rad or m], shape (n,) each.
        max_correction: Largest allowed ``|q_cmd - q_nom|`` [rad or m], one for all joints or shape (n,).
        joint_names: Names of the joints, length n.
    """
    q_cmd, converged = found.q, found.converged
    lower, upper = limits
    tol = _TARGET_LIMIT_TOLERANCE
    target_below, target_above = q_nom < lower - tol, q_nom > upper + tol
    below, above = q_cmd < lower, q_cmd > upper
    change = np.abs(q_cmd - q_nom)
    allowed = np.broadcast_to(np.asarray(max_correction, dtype=float), q_cmd.shape[1:])  # per joint
    too_far = change > allowed
    reasons: dict[int, list[Reason]] = {}  # per row that is not ok, in the order of the status text

    def add(mask: npt.NDArray[np.bool_], reason: Callable[[int, int], Reason]) -> None:
        for k, j in zip(*np.nonzero(mask), strict=True):  # row-major: by row, then by joint
            reasons.setdefault(int(k), []).append(reason(int(k), int(j)))

    add(target_below, lambda k, j: TargetOutsideLimits(j, joint_names[j], float(q_nom[k, j]), float(lower[j])))
    add(target_above, lambda k, j: TargetOutsideLimits(j, joint_names[j], float(q_nom[k, j]), float(upper[j])))
    for k in np.flatnonzero(~converged).tolist():
        reasons.setdefault(k, []).append(_not_converged(found, k))
    add(below, lambda k, j: JointLimitExceeded(j, joint_names[j], float(q_cmd[k, j]), float(lower[j])))
    add(above, lambda k, j: JointLimitExceeded(j, joint_names[j], float(q_cmd[k, j]), float(upper[j])))
    add(too_far, lambda k, j: LargeCorrection(j, joint_names[j], float(change[k, j]), float(allowed[j])))
    status = [RowStatus()] * len(q_cmd)
    for k, row in reasons.items():
        status[k] = RowStatus(tuple(row))
    return tuple(status)


def _not_converged(found: PoseSolution, k: int) -> NotConverged:
    """The reason of a row that did not reach the tolerances."""
    errors = float(found.position_error[k]), float(found.orientation_error[k])
    return NotConverged(*errors, int(found.iterations[k]), bool(found.stalled[k]))
