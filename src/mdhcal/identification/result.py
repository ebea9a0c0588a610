"""The identification result: values, uncertainty, identifiability, metrics, in SI.

:func:`identify` solves the problem, then packages the numbers as an
:class:`IdentificationResult`. Its mm/deg JSON form belongs to the command
line (``identify --json``); the accuracy it predicts on other poses to the
calibration stage (:func:`mdhcal.calibration.prediction.predicted_rmse`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .._arrays import read_only
from ..model.mdh import MdhTable
from ..model.robot import MdhRobot
from ..model.rotations import matrix_to_rpy
from ._noise import sigma_ratio, with_estimated_noise
from ._outlier_poses import flagged_poses
from ._warnings import result_warnings
from .deflection import has_deflection, joint_deflection
from .identifiability import UnidentifiableDirection
from .jacobian import predict_points
from .metrics import Metrics, compute_metrics
from .parameters import BASE, COMPLIANCE, TARGET, ParameterSet
from .robust import FLAG_ALPHA
from .solvers import IdentificationProblem, Iteration, Solution, StopReason, refine_start, solve
from .thermal import ThermalModel
from .trust import Finding, generic_rank, joint_spread, result_problems

Array = npt.NDArray[np.float64]

TRACKER_TO_BASE = "tracker coordinates to base coordinates: p_base = R p_tracker + t"


@dataclass(frozen=True)
class IdentificationResult:
    """What an identification found.

    Attributes:
        method: ``damped``, ``ls`` or ``gd``.
        parameters: All candidate parameters.
        values: Identified errors [SI], 0 for held ones, shape (P,).
        std: One-sigma uncertainty [SI], 0 for held ones, shape (P,).
        identified: Names estimated from the data.
        held: Names held at nominal (the data cannot separate them).
        unidentifiable: The directions the data cannot see, one per held parameter.
        individually_identifiable: Names whose value alone the data determine.
        covariance: Of the identified parameters [SI^2], shape (F, F).
        correlation: shape (F, F).
        rank, condition_number, singular_values: Of the scaled Jacobian.
        history: One record per iteration.
        converged: Whether the solver met its tolerance.
        stop_reason: Why the solver stopped (``StopReason.CONVERGED`` exactly when ``converged``).
        variance_factor: ``|r_w|^2 / (K - F)``; near 1 when sigma is right.
        nominal_table, corrected_table: Before and after.
        target_offsets: Sphere positions in the flange [m], shape (S, 3).
        residuals_before, residuals_after: measured - model [m], shape (M, S, 3).
        pose_ids: One per pose.
        before, after: Metrics on the identification poses.
        loss: ``linear``, ``huber`` or ``cauchy``.
        frame: ``base`` or ``tracker``: the frame of the measured points.
        transform_tracker_to_base: The identified placement of the tracker in the base
            (``p_base = T p_tracker``), shape (4, 4); None for base-frame data.
        weights: Robust weight per pose and sphere.
        outliers: Flagged poses as (pose id, largest sphere residual [m]), at the family-wise
            false-alarm rate ``outlier_level`` over all poses.
        outlier_level: P(any pose flagged) when no pose is an outlier (:data:`mdhcal.identification.robust.FLAG_ALPHA`).
        free: Indices of the identified parameters.
        generic_rank: The rank the same parameters reach on as many well-spread poses, or None.
        joint_spread: Range of each joint's values in the data [rad or m], shape (n,), or None.
        sigma_ratio: Residual RMS per axis after the fit in stated measurement sigmas,
            ``sqrt(|r_w|^2 / (K - F))`` (a median-based scale for a robust loss); NaN when not computed.
        noise_scale: The sigma the fit used over the stated one: 1, or the residuals' estimate
            when the stated sigma was far too large (:mod:`mdhcal.identification._noise`).
        prior_holds_unseen: An update (an informative prior): what the poses cannot see keeps its
            previous value, so a rank below the model's is a note, not a problem.
        reference_temperature_c: The thermal group's reference temperature [deg C] (:mod:`.thermal`), or None.
        probe_rotation: A 6-DoF probe's identified rotation in the flange frame, shape (3, 3) (its
            position is ``target_offsets[0]``); None without orientation data.
        orientation_residuals_before, orientation_residuals_after: The probe's rotation residuals
            ``Log(R_model^T R_measured)`` at nominal and after [rad], shape (M, 3), NaN where a pose is
            position-only; None without orientation data.
        rotation_sigma_ratio: The rotation rows' RMS per axis after the fit in their stated sigmas; None
            without orientation data.
        start_stride: 1, or k: the iterations (``history``) started at the fit of every k-th pose, a large
            problem's start (:mod:`mdhcal.identification._warm_start`).
    """

    method: str
    parameters: ParameterSet
    values: Array
    std: Array
    identified: tuple[str, ...]
    held: tuple[str, ...]
    unidentifiable: tuple[UnidentifiableDirection, ...]
    individually_identifiable: tuple[str, ...]
    covariance: Array
    correlation: Array
    rank: int
    condition_number: float
    singular_values: Array
    history: tuple[Iteration, ...]
    converged: bool
    stop_reason: StopReason
    variance_factor: float
    nominal_table: MdhTable
    corrected_table: MdhTable
    target_offsets: Array
    residuals_before: Array
    residuals_after: Array
    pose_ids: tuple[str, ...]
    before: Metrics
    after: Metrics
    loss: str = "linear"
    frame: str = "base"
    transform_tracker_to_base: Array | None = None
    weights: Array | None = None
    outliers: tuple[tuple[str, float], ...] = ()
    outlier_level: float = FLAG_ALPHA
    free: tuple[int, ...] = ()
    generic_rank: int | None = None
    joint_spread: Array | None = None
    sigma_ratio: float = float("nan")
    noise_scale: float = 1.0
    prior_holds_unseen: bool = False
    reference_temperature_c: float | None = None
    probe_rotation: Array | None = None
    orientation_residuals_before: Array | None = None
    orientation_residuals_after: Array | None = None
    rotation_sigma_ratio: float | None = None
    start_stride: int = 1

    @property
    def iterations(self) -> int:
        return len(self.history) - 1

    def value(self, name: str) -> float:
        """Identified value of ``name`` [SI]."""
        return float(self.values[self.parameters.index(name)])

    def corrected_robot(self, nominal: MdhRobot) -> MdhRobot:
        """The calibrated model: ``nominal`` with the corrected table and target offset."""
        return nominal.with_table(self.corrected_table).with_target_offset(self.target_offsets[0])

    def problems(self) -> tuple[Finding, ...]:
        """Why the result is not trustworthy (empty when it is): see :mod:`mdhcal.identification.trust`."""
        return result_problems(self)

    @property
    def warnings(self) -> tuple[str, ...]:
        """What a user must know before trusting the result, its problems first (empty when all is well)."""
        return result_warnings(self, self.problems())

    @property
    def compliance(self) -> dict[int, float]:
        """Identified joint compliances: 1-based joint -> c [rad/(N m)]."""
        return {p.index: float(self.values[k]) for k, p in enumerate(self.parameters) if p.group == COMPLIANCE}

    def target_offsets_std(self) -> Array:
        """One-sigma of the sphere offsets [m], 0 where known, shape (S, 3)."""
        out = np.zeros_like(np.asarray(self.target_offsets))
        for k in self.parameters.group_indices(TARGET):
            p = self.parameters.parameters[k]
            if p.kind in ("x", "y", "z"):  # not the probe's rotation
                out[p.index - 1, "xyz".index(p.kind)] = self.std[k]
        return out

    def transform_tracker_to_base_std(self) -> Array | None:
        """One-sigma of the tracker-to-base transform's xyz [m] and URDF rpy [rad], shape (6,); None for base frame."""
        if self.transform_tracker_to_base is None:
            return None
        indices = self.parameters.group_indices(BASE)
        free = [k for k in indices if k in self.free]
        position = {k: i for i, k in enumerate(self.free)}
        cov_delta = np.zeros((6, 6))
        order = "tx ty tz rx ry rz".split()
        slots = [order.index(self.parameters.parameters[k].kind) for k in free]
        sub = self.covariance[np.ix_([position[k] for k in free], [position[k] for k in free])]
        cov_delta[np.ix_(slots, slots)] = sub
        gradient = _pose_gradient(self.transform_tracker_to_base)
        cov = gradient @ cov_delta @ gradient.T
        return np.sqrt(np.clip(np.diag(cov), 0.0, None))


def pose_errors(residuals: Array) -> Array:
    """Visible sphere residuals stacked as rows [m], shape (K, 3)."""
    flat = residuals.reshape(-1, 3)
    seen = np.all(np.isfinite(flat), axis=1)
    return flat if seen.all() else flat[seen]  # every sphere seen: the rows themselves, no copy


def _pose_gradient(transform: Array) -> Array:
    """d(xyz, rpy)/d(delta) of Exp(delta) . transform, by central differences, shape (6, 6)."""
    from .problem import base_perturbation

    def pose(delta: Array) -> Array:
        moved = base_perturbation(delta) @ transform
        return np.concatenate([moved[:3, 3], matrix_to_rpy(moved[:3, :3])])

    h = 1e-7
    return np.column_stack([(pose(h * e) - pose(-h * e)) / (2 * h) for e in np.eye(6)])


def identify(
    problem: IdentificationProblem, *, method: str = "damped", loss: str = "linear", **options
) -> IdentificationResult:
    """Identify the parameters of ``problem`` and package the result.

    Args:
        problem: From :func:`mdhcal.identification.solvers.build_identification_problem`.
        method: ``damped`` (default), ``ls`` or ``gd``.
        **options: Passed to :func:`mdhcal.identification.solvers.solve`.

    Raises:
        IdentificationError: when the identification cannot be done.
    """
    refined = refine_start(problem)

    def fit(candidate: IdentificationProblem) -> Solution:
        return solve(candidate, method=method, loss=loss, outlier_round=True, **options)

    def ratio(candidate: IdentificationProblem, solution: Solution) -> tuple[float, int]:
        return sigma_ratio(candidate, solution, loss), candidate.n_equations - len(solution.free)

    fitted, solution, noise_scale = with_estimated_noise(refined, fit, ratio)
    result = _package(fitted, solution, method, loss, noise_scale)
    for solved in (fitted, refined, problem):  # the result holds what it needs
        solved.forget_evaluations()
    return result


def _package(
    problem: IdentificationProblem, solution: Solution, method: str, loss: str, noise_scale: float = 1.0
) -> IdentificationResult:
    names = problem.parameters.names
    free = solution.free
    std = np.zeros(len(names))
    std[free] = np.sqrt(np.diag(solution.covariance))
    outer = np.outer(std[free], std[free])
    correlation = solution.covariance / np.where(outer > 0, outer, 1.0)
    robot, offsets = problem.model(solution.values)
    residual_before = problem.residuals(np.zeros(len(names)))
    residual_after = problem.residuals(solution.values)
    analysis = solution.identifiability
    return IdentificationResult(
        method=method,
        parameters=problem.parameters,
        values=read_only(solution.values),
        std=read_only(std),
        identified=tuple(names[i] for i in free),
        held=tuple(names[i] for i in analysis.held),
        unidentifiable=analysis.directions(),
        individually_identifiable=tuple(n for n, ok in zip(names, analysis.individually_identifiable) if ok),
        covariance=read_only(solution.covariance),
        correlation=read_only(correlation),
        rank=analysis.rank,
        condition_number=analysis.condition_number,
        singular_values=read_only(analysis.singular_values),
        history=solution.history,
        converged=solution.converged,
        stop_reason=solution.stop_reason,
        variance_factor=solution.variance_factor,
        nominal_table=problem.nominal.table,
        corrected_table=robot.table,
        target_offsets=read_only(offsets),
        residuals_before=_frozen(residual_before),  # fresh arrays: no copy (24 MB each at a million poses)
        residuals_after=_frozen(residual_after),
        pose_ids=problem.pose_ids,
        before=compute_metrics(pose_errors(residual_before)),
        after=compute_metrics(pose_errors(residual_after)),
        loss=loss,
        frame=problem.frame,
        transform_tracker_to_base=(
            read_only(problem.transform_tracker_to_base(solution.values)) if problem.frame == "tracker" else None
        ),
        weights=_frozen(solution.weights),  # the solver's own array (M, S): no copy
        outliers=flagged_poses(problem, solution.values, free, residual_after),
        free=tuple(int(i) for i in free),
        generic_rank=generic_rank(problem),
        joint_spread=read_only(joint_spread(problem.q)),
        sigma_ratio=sigma_ratio(problem, solution, loss) * noise_scale,
        noise_scale=noise_scale,
        prior_holds_unseen=problem.informative_prior,
        reference_temperature_c=problem.reference_temperature_c,
        start_stride=solution.start_stride,
        **_orientation_fields(problem, solution.values),
    )


def _frozen(array: Array) -> Array:
    """A fresh array of this module's or the solver's made read-only in place (:func:`read_only` would copy it)."""
    array.setflags(write=False)
    return array


def _orientation_fields(problem: IdentificationProblem, x: Array) -> dict[str, Array]:
    """The probe's rotation and its residuals before and after (:mod:`.orientation`); {} without them."""
    if problem.orientation is None:
        return {}
    after = problem.orientation_residuals(x)
    seen = problem.orientation.seen
    ratio = float(np.sqrt(np.mean((after[seen] / problem.orientation.sigma[seen, None]) ** 2)))
    return {
        "rotation_sigma_ratio": ratio,
        "probe_rotation": read_only(problem.orientation.probe_rotation(problem.parameters, x)),
        "orientation_residuals_before": read_only(problem.orientation_residuals(np.zeros(len(x)))),
        "orientation_residuals_after": read_only(after),
    }


def residuals_in_base(
    robot: MdhRobot,
    measurements,
    target_offsets: Array,
    transform_tracker_to_base: Array | None = None,
    *,
    payload_com: npt.ArrayLike = (0.0, 0.0, 0.0),
    joint_parameters: tuple[ParameterSet, Array] | None = None,
    thermal: ThermalModel | None = None,
) -> Array:
    """measured - predicted in the base frame for a measurement set [m], shape (M, S, 3).

    Args:
        robot: The model to check (nominal or calibrated).
        measurements: A MeasurementSet (points in the base or the tracker frame).
        target_offsets: Sphere offsets in the flange [m], shape (S, 3).
        transform_tracker_to_base: ``p_base = T p_tracker`` for tracker-frame data, shape (4, 4).
        payload_com: Payload centre of mass in the flange frame [m].
        joint_parameters: Parameters and values [SI] of the compliance, gravity and scale groups
            (:mod:`mdhcal.identification.deflection`); the arm is predicted at q + dq.
        thermal: The thermal drift (:mod:`.thermal`), at each row's ``temperature_c`` (the reference
            temperature for data without one).
    """
    measured = np.asarray(measurements.points, dtype=float)
    if measured.ndim == 2:
        measured = measured[:, None, :]
    if getattr(measurements, "frame", "base") == "tracker":
        transform = transform_tracker_to_base
        if transform is None:
            raise ValueError("tracker-frame data need the identified tracker-to-base transform")
        measured = measured @ transform[:3, :3].T + transform[:3, 3]
    offsets = np.asarray(target_offsets, dtype=float).reshape(-1, 3)
    if offsets.shape[0] != measured.shape[1]:
        raise ValueError(f"{measured.shape[1]} spheres in the data, {offsets.shape[0]} target offsets")
    q = np.asarray(measurements.q, dtype=float)
    if joint_parameters is not None and has_deflection(joint_parameters[0]):
        payload = getattr(measurements, "payload_kg", None)
        q = q + joint_deflection(robot, *joint_parameters, q, 0.0 if payload is None else payload, payload_com)
    if thermal is None:
        return measured - predict_points(robot, q, offsets)
    delta = thermal.delta_k(getattr(measurements, "temperature_c", None), len(q))
    q = q + thermal.joint_drift(delta)
    return measured - predict_points(robot, q, offsets) - thermal.flange_shift(robot, q, delta)[:, None, :]


def result_from_solution(
    problem: IdentificationProblem, solution: Solution, method: str, loss: str
) -> IdentificationResult:
    """The :class:`IdentificationResult` of a solved problem: values, std, correlation, residuals, metrics.

    What :func:`identify` returns after its solve; a later stage that runs its own solve
    (:func:`mdhcal.calibration.update_calibration`) packages it here.

    Args:
        problem: The problem that was solved (its parameters, model and residuals).
        solution: The solver's answer for ``problem`` (SI values, covariance, free columns).
        method: The solver's name, recorded in the result.
        loss: The loss's name, recorded in the result.
    """
    return _package(problem, solution, method, loss)
