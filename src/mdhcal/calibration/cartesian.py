"""Cartesian targets: the TCP pose to send to a nominal controller so that the calibrated arm lands on the program.

A program gives TCP poses ``P`` in a work-object frame ``W`` (base -> work) for
a tool ``T`` (flange -> TCP); the flange must reach ``F = W P T^-1``. For each
row this module solves, in position and orientation (6-D):

1. ``q_nom``: the nominal model's inverse kinematics of ``F``, seeded with the
   row's joint guess (the branch), else the previous row's solution, else a home
   configuration (what the controller would do with the raw program);
2. ``q*``: the calibrated arm's, ``T_cal(q* + dq(q*, payload)) = F`` (geometric
   errors plus the identified deflection and scale at the row's payload), seeded
   with ``q_nom`` (:func:`mdhcal.calibration._inverse_kinematics.solve`, batched);
3. the pose to send, ``W^-1 T_nom(q*) T``: a controller that keeps its nominal
   model solves it back to ``q*`` on the same branch, and the real arm lands on ``P``.

A row is refused (its :class:`~mdhcal.calibration.status.RowStatus` says why) when
the nominal model cannot reach it, the calibrated solve does not converge, a
joint leaves its limits, a joint moves more than ``max_correction`` between
``q_nom`` and ``q*`` or the wrist flips (:mod:`mdhcal.calibration.cartesian_status`),
or the wrist is nearer its singularity than ``wrist_bound``. With ``path=True``
the rows are one path (:mod:`mdhcal.calibration.paths`): each is solved from the
previous one, on the first point's wrist branch, and a correction that jumps
against its neighbours is refused too.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from .._arrays import read_only
from ..exceptions import CompensationError
from ..model.robot import MdhRobot
from ..units import DEG, MAX_DISTANCE, MM_PER_M
from ._inverse_kinematics import PoseSolution, solve, solve_chained
from .arm import CalibratedArm
from .calibration import Calibration
from .cartesian_status import CorrectionJump, Unreachable, WristFlip, WristSingularity
from .compensation import (
    DEFAULT_MAX_CORRECTION,
    DEFAULT_MAX_ITERATIONS,
    DEFAULT_MAX_PRISMATIC_CORRECTION,
    DEFAULT_ORIENTATION_TOLERANCE,
    DEFAULT_POSITION_TOLERANCE,
    _is_prismatic,
    _joint_limits,
    _statuses,
)
from .paths import DEFAULT_JUMP_FLOOR, correction_jumps, follow_path, wrist_distance, wrist_joint
from .status import RowStatus, with_payload_reasons

Array = npt.NDArray[np.float64]

DEFLECTION_ROUNDS = 8  # fixed-point steps of q* = u - dq(q*) at most (2-3 needed)
# [rad, m]: last fixed-point step. The error it leaves in q* is |d(dq)/dq| times it, about 3e-4 x 1e-6 =
# 3e-10 rad on the shipped arm at 210 kg (1 nm at 2.7 m reach); then two deflection evaluations suffice.
DEFLECTION_TOLERANCE = 1e-6
NOMINAL_MAX_ITERATIONS = 60  # from a guess some degrees away: LM needs 5-10 steps, from home up to ~40
DEFAULT_WRIST_BOUND = 1.0 * DEG  # [rad]: nearer, a wrist correction of e grows as e / sin q5 (57 e at 1 deg)
HOME_WRIST = 30.0 * DEG  # [rad]: the home's wrist is bent, so that its branch is defined


@dataclass(frozen=True, eq=False)
class CartesianResult:
    """Poses to send for Cartesian targets, one row per target, read-only arrays.

    Attributes:
        poses_to_send: TCP in the work frame by the nominal model at ``q`` [m], shape (N, 4, 4).
        q: Joints of the calibrated solution ``q*`` [rad, m], shape (N, n).
        q_nominal: The nominal model's solution of the programmed pose [rad, m], shape (N, n).
        position_error: Predicted TCP position residual of the calibrated arm at ``q`` [m], shape (N,).
        orientation_error: Predicted TCP rotation residual [rad], shape (N,).
        status: Per row, ok or the reasons it must not be sent, length N.
        joint_names, joint_types: Of the model's joints.
        singular_rows: 0-based rows nearer a wrist singularity than the bound.
        jump_rows: 0-based path rows whose correction jumps (empty without ``path``).
        wrist_joint: 0-based wrist joint that the branch and singularity checks watch, or None.
    """

    poses_to_send: Array
    q: Array
    q_nominal: Array
    position_error: Array
    orientation_error: Array
    status: tuple[RowStatus, ...]
    joint_names: tuple[str, ...]
    joint_types: tuple[str, ...]
    singular_rows: tuple[int, ...] = ()
    jump_rows: tuple[int, ...] = ()
    wrist_joint: int | None = None

    def __post_init__(self) -> None:
        for name in ("poses_to_send", "q", "q_nominal", "position_error", "orientation_error"):
            object.__setattr__(self, name, read_only(getattr(self, name)))
        object.__setattr__(self, "status", tuple(self.status))

    @property
    def ok(self) -> npt.NDArray[np.bool_]:
        """True for the rows that may be sent, shape (N,)."""
        return np.array([s.ok for s in self.status], dtype=bool)

    @property
    def status_text(self) -> tuple[str, ...]:
        """The CSV ``status`` text of each row."""
        return tuple(s.format(self.joint_types) for s in self.status)


@dataclass(frozen=True)
class CartesianOptions:
    """How to solve Cartesian targets (SI).

    Attributes:
        transform_base_to_work: Work-object frame in the base [m], shape (4, 4).
        transform_flange_to_tool: TCP in the flange frame [m], shape (4, 4).
        path: The rows are one path (see :mod:`mdhcal.calibration.paths`).
        q_home: Seed of a first row without a guess [rad, m], shape (n,); default zeros, wrist at 30 deg.
        max_correction: Largest ``|q* - q_nom|`` of a revolute joint [rad].
        max_prismatic_correction: Of a prismatic joint [m].
        wrist_bound: Least distance of the wrist joint to its singularity [rad].
        jump_floor: Least bound of a path's correction jump [rad].
        position_tolerance, orientation_tolerance: Of both solves [m, rad].
    """

    transform_base_to_work: Array | None = None
    transform_flange_to_tool: Array | None = None
    path: bool = False
    q_home: Array | None = None
    max_correction: float = DEFAULT_MAX_CORRECTION
    max_prismatic_correction: float = DEFAULT_MAX_PRISMATIC_CORRECTION
    wrist_bound: float = DEFAULT_WRIST_BOUND
    jump_floor: float = DEFAULT_JUMP_FLOOR
    position_tolerance: float = DEFAULT_POSITION_TOLERANCE
    orientation_tolerance: float = DEFAULT_ORIENTATION_TOLERANCE


def compensate_poses(
    calibration: Calibration | CalibratedArm,
    poses: npt.ArrayLike,
    *,
    payload_kg: npt.ArrayLike | None = None,
    q_guess: npt.ArrayLike | None = None,
    options: CartesianOptions | None = None,
    temperature_c: npt.ArrayLike | None = None,
) -> CartesianResult:
    """Poses to send to a nominal controller so that the calibrated arm reaches programmed TCP poses.

    Args:
        calibration: The calibration (its deflection and scale included, at ``payload_com``), or its
            :class:`CalibratedArm` (built once for many calls).
        poses: Programmed TCP poses in the work frame [m], shape (N, 4, 4).
        payload_kg: Per row [kg], shape (N,); default 0.
        q_guess: Joint guesses that select the branch [rad, m], shape (N, n), NaN rows for none;
            with ``path`` only the first row's is used.
        options: Frames, path mode, bounds and tolerances; default :class:`CartesianOptions`.
        temperature_c: With thermal parameters: [deg C], one, (N,) or (N, n); None: the reference.

    Raises:
        CompensationError: on bad shapes, frames or non-finite values.
    """
    options = CartesianOptions() if options is None else options
    arm = calibration if isinstance(calibration, CalibratedArm) else CalibratedArm.of(calibration)
    arm = arm.with_temperatures(temperature_c) if temperature_c is not None else arm
    nominal, calibrated = arm.nominal, arm.calibrated
    n = nominal.table.n_joints
    poses, payload, guess = _checked(poses, payload_kg, q_guess, n)
    work, tool = _frame(options.transform_base_to_work, "work"), _frame(options.transform_flange_to_tool, "tool")
    targets = work @ poses @ np.linalg.inv(tool)
    home = _home(nominal, options.q_home)
    tolerances = (options.position_tolerance, options.orientation_tolerance)
    if options.path:
        start = guess[0] if np.all(np.isfinite(guess[0])) else home
        first = follow_path(nominal, targets, start, *tolerances, NOMINAL_MAX_ITERATIONS)
        branch = np.broadcast_to(first.q[0] if first.converged[0] else start, (len(poses), n))
    else:
        first, branch = _nominal_rows(nominal, targets, guess, home, tolerances)
    found, reached = _calibrated(arm, targets, first.q, payload, tolerances)
    tcp = np.linalg.inv(work) @ reached @ tool
    result = _result(nominal, calibrated, (work, tool, poses, tcp), first, found, branch, options)
    return replace(result, status=with_payload_reasons(result.status, payload, arm.calibration.checked_payload_range))


def _checked(
    poses: npt.ArrayLike, payload_kg: npt.ArrayLike | None, q_guess: npt.ArrayLike | None, n: int
) -> tuple[Array, Array, Array]:
    """Poses (N, 4, 4), payloads (N,) and guesses (N, n) (NaN rows for none), checked."""
    poses = np.array(poses, dtype=float)
    if poses.ndim == 2:
        poses = poses[None]
    if poses.ndim != 3 or poses.shape[1:] != (4, 4) or not np.all(np.isfinite(poses)):
        raise CompensationError(f"expected finite TCP poses of shape (N, 4, 4), got {np.shape(poses)}")
    m = len(poses)
    payload = np.zeros(m) if payload_kg is None else np.broadcast_to(np.asarray(payload_kg, dtype=float), (m,))
    if not np.all(np.isfinite(payload)) or np.any(payload < 0.0):
        raise CompensationError("payloads must be finite and >= 0 kg")
    guess = np.full((m, n), np.nan) if q_guess is None else np.array(q_guess, dtype=float).reshape(m, n)
    if np.any(np.isnan(guess).any(axis=1) != np.isnan(guess).all(axis=1)) or np.any(np.isinf(guess)):
        raise CompensationError("a joint guess row must be finite for every joint, or NaN for every joint")
    return poses, payload, guess


def _frame(transform: Array | None, name: str) -> Array:
    """A 4x4 rigid transform, identity by default."""
    if transform is None:
        return np.eye(4)
    matrix = np.asarray(transform, dtype=float)
    rigid = matrix.shape == (4, 4) and np.allclose(matrix[:3, :3] @ matrix[:3, :3].T, np.eye(3), atol=1e-9)
    if not rigid or not np.allclose(matrix[3], [0.0, 0.0, 0.0, 1.0]):
        raise CompensationError(f"the {name} frame must be a 4x4 rigid transform")
    if not np.max(np.abs(matrix[:3, 3])) <= MAX_DISTANCE:  # 1e300 overflowed the transforms into NaN rows
        far = np.max(np.abs(matrix[:3, 3])) * MM_PER_M
        raise CompensationError(f"the {name} frame's origin is {far:g} mm away, more than {MAX_DISTANCE:g} m")
    return matrix


def _home(nominal: MdhRobot, q_home: Array | None) -> Array:
    """The seed of a first row without a guess: given, or zeros with the wrist bent by 30 deg."""
    n = nominal.table.n_joints
    if q_home is not None:
        home = np.asarray(q_home, dtype=float).reshape(n)
        return home
    home, wrist = np.zeros(n), wrist_joint(nominal.table)
    if wrist is not None:
        home[wrist] = HOME_WRIST
    return home


def _nominal_rows(
    nominal: MdhRobot, targets: Array, guess: Array, home: Array, tolerances
) -> tuple[PoseSolution, Array]:
    """Nominal IK of independent rows: each seeded with its guess, else with the solution of the last
    converged row before it (what a controller starts from), else with ``home`` (:func:`solve_chained`).

    Returns:
        The solution and the branch reference of each row (its guess, else its seed), shape (N, n).
    """
    return solve_chained(nominal, targets, guess, home, *tolerances, NOMINAL_MAX_ITERATIONS)


def _calibrated(
    arm: CalibratedArm, targets: Array, q_nom: Array, payload: Array, tolerances: tuple[float, float]
) -> tuple[PoseSolution, Array]:
    """The calibrated solve seeded with the nominal solution; the deflection as a fixed point.

    The arm's joints ``u = q* + dq(q*)`` solve the rigid calibrated model,
    ``T_cal(u) = F`` (one batched IK); then ``q* = u - dq(q*)`` is iterated from
    ``q_nom``, with ``dq`` evaluated first at ``q_nom`` (the seed of ``u``).
    ``|d(dq)/dq|`` is about 3e-4, so two deflection evaluations (every row's
    payload in each) bring the step below ``DEFLECTION_TOLERANCE``; a row still
    moving after ``DEFLECTION_ROUNDS`` is not converged.

    Returns:
        The solution (``q*``) and the calibrated arm's flange at it, deflection included [m], shape (N, 4, 4).
    """
    robot = arm.calibrated
    if not arm.moves_joints:
        found = solve(robot, targets, q_nom, None, *tolerances, DEFAULT_MAX_ITERATIONS)
        return found, robot.flange_poses(found.q)
    bend = arm.deflection(q_nom, payload)
    shift = arm.flange_shift(q_nom + bend)  # the thermal length changes: the rigid chain aims short of F by it
    aimed = targets.copy()
    aimed[:, :3, 3] -= shift
    found = solve(robot, aimed, q_nom + bend, None, *tolerances, DEFAULT_MAX_ITERATIONS)  # u
    q, step = found.q - bend, np.full(len(q_nom), np.inf)
    for _ in range(DEFLECTION_ROUNDS):
        bend = arm.deflection(q, payload)
        q_next = found.q - bend
        step = np.max(np.abs(q_next - q), axis=1)
        q = q_next
        if np.all(step < DEFLECTION_TOLERANCE):
            break
    converged = found.converged & (step < DEFLECTION_TOLERANCE)
    solution = PoseSolution(
        q, found.position_error, found.orientation_error, converged, found.iterations, found.stalled
    )
    reached = robot.flange_poses(q + bend)
    reached[:, :3, 3] += shift
    return solution, reached


Frames = tuple[Array, Array, Array, Array]
"""(base -> work, flange -> TCP, programmed TCP poses (N, 4, 4), reached TCP poses (N, 4, 4)) [m]."""


def _result(
    nominal: MdhRobot,
    calibrated: MdhRobot,
    frames: Frames,
    first: PoseSolution,
    found: PoseSolution,
    branch: Array,
    options: CartesianOptions,
) -> CartesianResult:
    """The poses to send, the predicted TCP residuals and every row's status.

    Args:
        nominal, calibrated: The models.
        frames: The work and tool frames, the programmed and the reached TCP poses (:data:`Frames`).
        first, found: The nominal and the calibrated solutions.
        branch: The joints whose wrist branch each row must keep [rad], shape (N, n).
        options: The bounds.
    """
    work, tool, poses, tcp = frames
    sent = np.linalg.inv(work) @ nominal.flange_poses(found.q) @ tool
    bounds = np.where(_is_prismatic(nominal), options.max_prismatic_correction, options.max_correction)
    names = nominal.table.joint_names
    base = _statuses(first.q, found, _joint_limits(nominal, calibrated), bounds, names)
    extra: list[list] = [[] for _ in base]
    for k in np.flatnonzero(~first.converged):
        position, angle, steps = first.position_error[k], first.orientation_error[k], first.iterations[k]
        extra[k].append(Unreachable(float(position), float(angle), int(steps)))
    wrist = wrist_joint(nominal.table)
    singular = () if wrist is None else _wrist_reasons(extra, (first.q, found.q), branch, wrist, names, options)
    solved = first.converged & found.converged
    jumps = _jump_reasons(extra, found.q - first.q, solved, options.jump_floor) if options.path else ()
    status = tuple(
        RowStatus((*s.reasons, *more) if reached else more[:1])  # unreachable: the other reasons mean nothing
        for s, more, reached in zip(base, extra, first.converged, strict=True)
    )
    position = np.linalg.norm(tcp[:, :3, 3] - poses[:, :3, 3], axis=1)
    angle = rotation_angles(tcp[:, :3, :3], poses[:, :3, :3])
    types = nominal.table.joint_types
    return CartesianResult(sent, found.q, first.q, position, angle, status, names, types, singular, jumps, wrist)


def _wrist_reasons(
    extra: list[list], solutions: tuple[Array, Array], branch: Array, wrist: int, names, options: CartesianOptions
) -> tuple[int, ...]:
    """Add the wrist flips (nominal or calibrated solution against the branch) and the near-singular rows.

    Returns:
        The 0-based rows nearer the wrist singularity than ``options.wrist_bound``.
    """
    side = np.sign(np.sin(branch[:, wrist]))
    for q in solutions:
        for k in np.flatnonzero(np.sign(np.sin(q[:, wrist])) * side < 0.0):
            if not any(isinstance(r, WristFlip) for r in extra[k]):
                extra[k].append(WristFlip(wrist, names[wrist], float(q[k, wrist]), float(branch[k, wrist])))
    distance = wrist_distance(solutions[1], wrist)
    singular = tuple(int(k) for k in np.flatnonzero(distance < options.wrist_bound))
    for k in singular:
        extra[k].append(WristSingularity(wrist, names[wrist], float(distance[k]), options.wrist_bound))
    return singular


def _jump_reasons(
    extra: list[list], corrections: Array, solved: npt.NDArray[np.bool_], floor: float
) -> tuple[int, ...]:
    """Add a jump reason to the path steps whose correction departs most from its neighbours'; their rows.

    Only the rows that both solves reached take part (an unsolved row's correction means nothing): a
    step is between consecutive solved rows.
    """
    rows = np.flatnonzero(solved)
    departure, bound = correction_jumps(corrections[rows], floor)
    left, right = np.r_[0.0, departure[:-1]], np.r_[departure[1:], 0.0]
    peaks = np.flatnonzero((departure > bound) & (departure >= left) & (departure >= right))
    jumps = tuple(int(rows[k]) for k in peaks)
    for row, k in zip(jumps, peaks, strict=True):
        extra[row].append(CorrectionJump(float(departure[k]), bound))
    return jumps


def rotation_angles(rotations: Array, references: Array) -> Array:
    """Angle of ``R_ref^T R`` [rad], shape (N,) from (N, 3, 3) each (accurate at small angles)."""
    relative = np.einsum("nji,njk->nik", references, rotations)
    sine = 0.5 * np.linalg.norm(
        np.stack(
            [
                relative[:, 2, 1] - relative[:, 1, 2],
                relative[:, 0, 2] - relative[:, 2, 0],
                relative[:, 1, 0] - relative[:, 0, 1],
            ],
            axis=1,
        ),
        axis=1,
    )
    cosine = 0.5 * (np.trace(relative, axis1=1, axis2=2) - 1.0)
    return np.arctan2(sine, cosine)
