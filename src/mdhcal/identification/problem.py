"""The identification problem: model, data, columns, and the measurement model.

The measurement model maps what the instrument reports to the base frame::

    r = T_tracker_to_base . p_measured  -  p_model(q; kinematic errors, target offsets)

In the base frame (the paper's set-up) ``T`` is the identity. In the tracker
frame it is identified jointly: ``T = Exp(delta) . T0`` with ``T0`` from a
closed-form rigid fit (Kabsch) of the nominal points onto the measured ones
and ``delta`` = (base_tx, base_ty, base_tz, base_rx, base_ry, base_rz), a left
perturbation in base axes (:mod:`._registration`).

The compliance, gravity and scale groups move the joints: the model point is
``p_model(q + dq)`` with ``dq`` linear in them (:mod:`.deflection`). The thermal group
(:mod:`.thermal`) moves the joints by its joint-offset drifts and shifts the point by its
length changes, both linear in it, from each row's temperature (their inputs and
columns: :mod:`._group_columns`). A 6-DoF probe's rotations add rows of their own,
turned by the same ``T`` (:mod:`.orientation`).

A million poses are evaluated a block at a time (:meth:`IdentificationProblem.evaluate_poses`,
:mod:`._blocked`); the Jacobian is stored parameter-major (:func:`.jacobian.column_array`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import numpy.typing as npt

from ..model.compliance import DEFAULT_PAYLOAD_COM
from ..model.robot import MdhRobot
from . import orientation as _orientation
from ._group_columns import fixed_terms, geometric_columns, group_inputs, problem_columns
from ._problem_inputs import (
    default_columns,
    measured_in_frame,
    payload_per_pose,
    point_sigma,
    prior_precision,
    sphere_offsets,
)
from ._registration import base_perturbation, fill_base_columns, registration_start
from ._registration import rigid_fit as rigid_fit  # the tests' and callers' name here
from ._whitening import whitened_rows
from .deflection import spread_to_joints
from .jacobian import identification_jacobian, predict_points
from .options import DEFAULT_SIGMA as DEFAULT_SIGMA  # the default sigma is the options'
from .options import IdentificationOptions, as_options, check_joint_options
from .parameters import (
    BASE,
    TARGET,
    ParameterSet,
    apply_errors,
    probe_parameters,
)

Array = npt.NDArray[np.float64]

DEFAULT_PRIOR = {"m": 5e-3, "rad": 5e-3}  # [m], [rad] one-sigma size of MD-H errors
_ALL = slice(None)  # every pose
_POSITION_KINDS = ("x", "y", "z")


@dataclass(frozen=True)
class IdentificationProblem:
    """The data and the columns of one identification.

    Attributes:
        nominal: The nominal model (its table is the start, x = 0).
        parameters: All candidate parameters (columns).
        q: Joint values [rad], shape (M, n).
        measured: Measured sphere centres in the instrument frame [m], shape (M, S, 3); NaN where not seen.
        visible: shape (M, S) bool.
        sigma: Measurement std per pose and sphere [m], shape (M, S).
        target_offsets: Start (or known) sphere positions in the flange [m], shape (S, 3).
        pose_ids: One id per pose.
        prior_mean: Prior mean of the parameters [SI], shape (P,).
        prior_precision: Prior information (inverse covariance) [1/SI^2], shape (P, P);
            zero rows and columns for parameters without a prior.
        frame: ``base`` or ``tracker``.
        transform_tracker_to_base_start: T0, the start of the tracker-to-base transform
            (``p_base = T0 p_tracker``), shape (4, 4).
        orientation: A 6-DoF probe's measured rotations (:mod:`.orientation`), or None (points only):
            their rows follow the point rows in :meth:`stacked`.
    """

    nominal: MdhRobot
    parameters: ParameterSet
    q: Array
    measured: Array
    visible: Array
    sigma: Array
    target_offsets: Array
    pose_ids: tuple[str, ...]
    prior_mean: Array
    prior_precision: Array
    frame: str = "base"
    transform_tracker_to_base_start: Array = field(default_factory=lambda: np.eye(4))
    torques: Array | None = None
    informative_prior: bool = False
    payload_kg: Array | None = None
    payload_com: Array = field(default_factory=lambda: np.array(DEFAULT_PAYLOAD_COM))
    temperature_delta: Array | None = None
    reference_temperature_c: float | None = None
    orientation: _orientation.OrientationObservations | None = None
    _work: list = field(init=False, repr=False, compare=False)  # [working robot, the x whose table it holds]
    _cache: list = field(init=False, repr=False, compare=False)
    _residuals: dict = field(init=False, repr=False, compare=False)
    _joint_terms: Array | None = field(init=False, repr=False, compare=False)
    _length_scales: Array | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_work", [self.nominal.with_table(self.nominal.table), None])
        object.__setattr__(self, "_cache", [])  # the last evaluations: solvers ask twice for the same x
        object.__setattr__(self, "_residuals", {})  # the residuals of passes over every pose (remember_residuals)
        terms, scales = fixed_terms(
            self.nominal,
            self.parameters,
            self.q,
            self.payload_kg,
            self.payload_com,
            self.torques,
            self.temperature_delta,
        )
        object.__setattr__(self, "_joint_terms", terms)
        object.__setattr__(self, "_length_scales", scales)

    @property
    def joint_terms(self) -> Array | None:
        """``w_k(q)`` per pose and parameter [rad per SI unit], shape (M, P); None without deflection groups."""
        return self._joint_terms

    @property
    def n_equations(self) -> int:
        rows = 3 * int(self.visible.sum())
        return rows if self.orientation is None else rows + self.orientation.n_rows

    @property
    def row_sigma(self) -> Array:
        """Measurement std of each stacked residual row [m; rad for orientation rows], shape (K,)."""
        sigma = np.repeat(self.sigma[self.visible], 3)
        if self.orientation is None:
            return sigma
        return np.concatenate([sigma, np.repeat(self.orientation.sigma[self.orientation.seen], 3)])

    @property
    def row_poses(self) -> tuple[Array, Array]:
        """The pose of each stacked row of :meth:`stacked` (all poses), shape (K,), and where a row is a point's."""
        return _orientation.stacked_row_poses(self.visible, self.orientation)

    def orientation_residuals(self, x: Array) -> Array | None:
        """The probe's rotation residuals [rad], shape (M, 3), NaN where not measured; None without them."""
        return None if self.orientation is None else _orientation.residuals_at(self, x)

    def restarted(self, x: Array) -> IdentificationProblem:
        """The problem restarted at the registration of ``x``: sphere offsets, tracker transform, probe rotation."""
        _, offsets = self.model(x)
        orientation = None if self.orientation is None else self.orientation.restarted(self.parameters, x)
        start = self.transform_tracker_to_base(x)
        return replace(self, target_offsets=offsets, transform_tracker_to_base_start=start, orientation=orientation)

    def transform_tracker_to_base(self, x: Array) -> Array:
        """Tracker-to-base transform at ``x`` (``p_base = T p_tracker``), shape (4, 4); identity in the base frame."""
        return base_perturbation(self.base_delta(x)) @ self.transform_tracker_to_base_start

    def base_delta(self, x: Array) -> Array:
        """The registration group of ``x`` as (tx, ty, tz [m], rx, ry, rz [rad]), shape (6,); zeros if absent."""
        delta = np.zeros(6)
        for k in self.parameters.group_indices(BASE):
            delta["tx ty tz rx ry rz".split().index(self.parameters.parameters[k].kind)] = x[k]
        return delta

    def model(self, x: Array, *, copy: bool = True) -> tuple[MdhRobot, Array]:
        """The robot and target offsets at parameter values ``x`` (SI, shape (P,)).

        With ``copy=False`` the problem's private working robot is reused (valid until the next call).
        """
        if copy:
            robot = self.nominal.with_table(apply_errors(self.nominal.table, self.parameters, x))
        else:  # a pass asks once per block of poses: the table is made and assigned once per x
            robot, key = self._work[0], np.asarray(x, dtype=float).tobytes()
            if self._work[1] != key:
                self._work[1] = None  # not valid while assigning
                robot.assign_table(apply_errors(self.nominal.table, self.parameters, x))
                self._work[1] = key
        offsets = self.target_offsets.copy()
        for k in self.parameters.group_indices(TARGET):
            p = self.parameters.parameters[k]
            if p.kind in _POSITION_KINDS:  # not the probe's rotation (:mod:`.orientation`)
                offsets[p.index - 1, _POSITION_KINDS.index(p.kind)] += x[k]
        return robot, offsets

    def deflection(self, x: Array, poses: slice = _ALL) -> Array:
        """Joint deflection of the compliance, gravity and scale groups at ``x`` [rad, m] (:mod:`.deflection`),
        shape (M, n) (the rows of ``poses`` only)."""
        if self._joint_terms is None:
            return np.zeros_like(self.q[poses])
        terms = self._joint_terms[poses] * np.asarray(x, dtype=float)
        return spread_to_joints(self.parameters, terms, self.q.shape[1])

    def measured_in_base(self, x: Array, poses: slice = _ALL) -> Array:
        """Measured points mapped to the base frame [m], shape (M, S, 3) (the rows of ``poses`` only; a view of
        them, not to be written, where the transform is the identity: base-frame data without a base group)."""
        transform = self.transform_tracker_to_base(x)
        if np.array_equal(transform, np.eye(4)):  # the product would give the same numbers (1 ms a block)
            return self.measured[poses]
        return self.measured[poses] @ transform[:3, :3].T + transform[:3, 3]

    def nominal_points(self) -> Array:
        """The nominal model's sphere centres at the measured joint values [m], shape (M, S, 3): the model at
        x = 0, from the residuals there (:meth:`residuals` keeps them: the trust checks and the result share them)."""
        zero = np.zeros(len(self.parameters))
        return self.measured_in_base(zero) - self.residuals(zero)

    def residuals(self, x: Array) -> Array:
        """Residuals (measured - model, base frame) [m], shape (M, S, 3), without the Jacobian (read-only when
        a pass over every pose left them, :meth:`remember_residuals`)."""
        x = np.asarray(x, dtype=float)
        remembered = self._residuals.get(x.tobytes())
        if remembered is not None:
            return remembered
        if not x.any():  # the nominal model (every group 0), kept: the trust checks and the residuals before the fit
            residual = self.measured_in_base(x) - predict_points(self.nominal, self.q, self.target_offsets)
            self._residuals[x.tobytes()] = residual
            residual.setflags(write=False)
            return residual
        if self._length_scales is not None:  # the length changes need their axes: the Jacobian's columns
            return self._evaluate(x, False)[0]
        robot, offsets = self.model(x, copy=False)
        return self.measured_in_base(x) - predict_points(robot, self.q + self.deflection(x), offsets)

    def evaluate(self, x: Array, consistent: bool = False) -> tuple[Array, Array]:
        """Residuals (measured - model, base frame) [m], shape (M, S, 3), and d(model)/dx, shape (M, S, 3, P).

        With ``consistent=True`` the base-rotation columns use the model points
        instead of the measured ones: the Jacobian of noise-free data, whose
        exact dependencies (base_rz with dtheta1, base_tz with dd1) the rank
        analysis must see undisturbed by the residual.
        """
        key = (np.asarray(x, dtype=float).tobytes(), consistent)
        for cached_key, value in self._cache:
            if cached_key == key:
                return value
        value = self._evaluate(x, consistent)
        for array in value:
            array.setflags(write=False)
        self._cache[:] = [(key, value)] + self._cache[:1]
        return value

    def evaluate_poses(self, x: Array, poses: slice, consistent: bool = False) -> tuple[Array, Array]:
        """:meth:`evaluate` for a block of poses (evaluated afresh, not remembered), shapes (B, S, 3), (B, S, 3, P)."""
        return self._evaluate(x, consistent, poses)

    def forget_evaluations(self) -> None:
        """Drop the remembered evaluations: two Jacobians of shape (M, S, 3, P), 1.4 GB at a million poses."""
        self._cache.clear()
        self._residuals.clear()

    def forget_pass_residuals(self) -> None:
        """Drop the remembered residuals but the nominal's: a pass does before it allocates its own (M, S, 3)."""
        nominal = np.zeros(len(self.parameters)).tobytes()
        for key in [key for key in self._residuals if key != nominal]:
            del self._residuals[key]

    def remember_residuals(self, x: Array, residual: Array) -> None:
        """Keep for :meth:`residuals` (read-only) those [m] (M, S, 3) a pass found at ``x``: nominal and last."""
        residual.setflags(write=False)
        self.forget_pass_residuals()
        self._residuals[np.asarray(x, dtype=float).tobytes()] = residual

    def _evaluate(self, x: Array, consistent: bool, poses: slice = _ALL) -> tuple[Array, Array]:
        x = np.asarray(x, dtype=float)
        robot, offsets = self.model(x, copy=False)
        taken = geometric_columns(self.nominal, self.parameters)
        q = self.q[poses] + self.deflection(x, poses)
        points, jac = identification_jacobian(robot, q, taken, offsets)
        measured = self.measured_in_base(x, poses)
        if taken.names == self.parameters.names:  # geometric parameters only, in order: no copy
            return measured - points, jac
        terms = tuple(None if t is None else t[poses] for t in (self._joint_terms, self._length_scales))
        points, jac = problem_columns(self.nominal, self.parameters, taken, jac, points, terms, x)
        if len(self.parameters.group_indices(BASE)):
            fill_base_columns(
                jac, self.parameters, self.base_delta(x), points if consistent else np.nan_to_num(measured)
            )
        return measured - points, jac

    def stacked(
        self, x: Array, weights: Array | None = None, consistent: bool = False, poses: slice | None = None
    ) -> tuple[Array, Array]:
        """Whitened residual (K,) and Jacobian (K, P) over the visible spheres, then the measured rotations.

        The rows of a 6-DoF probe's rotations (3 per measured pose, :mod:`.orientation`) follow the point rows
        of the same poses.

        Args:
            x: Parameter values [SI], shape (P,).
            weights: Extra per-observation weights (robust loss), shape (M, S).
            consistent: See :meth:`evaluate`.
            poses: Only these poses (a block, evaluated afresh and not remembered); default all.
        """
        if poses is None:
            poses = _ALL
            residual, jac = self.evaluate(x, consistent)
        else:
            residual, jac = self.evaluate_poses(x, poses, consistent)
        return self.whitened(x, residual, jac, poses, weights, consistent)

    def whitened(
        self,
        x: Array,
        residual: Array,
        jac: Array,
        poses: slice,
        weights: Array | None = None,
        consistent: bool = False,
        overwrite: bool = False,
    ) -> tuple[Array, Array]:
        """:meth:`stacked` of an evaluation at ``x`` of ``poses`` (residual (B, S, 3), Jacobian (B, S, 3, P)).

        With ``overwrite`` the Jacobian (a fresh one, :meth:`evaluate_poses`) may be whitened in place.
        """
        weight = 1.0 / self.sigma[poses]
        if weights is not None:
            weight = weight * np.sqrt(weights[poses])
        stacked_residual, stacked_jac = whitened_rows(residual, jac, weight, self.visible[poses], overwrite)
        if self.orientation is None:
            return stacked_residual, stacked_jac
        turned_residual, turned_jac = _orientation.stacked_rows(self, x, poses, consistent, weights)
        return np.concatenate([stacked_residual, turned_residual]), np.vstack([stacked_jac, turned_jac])


def build_identification_problem(
    nominal: MdhRobot,
    measurements,
    parameters: ParameterSet | None = None,
    options: IdentificationOptions | None = None,
    **keywords: object,
) -> IdentificationProblem:
    """Gather everything an identification needs.

    Args:
        nominal: Nominal model; ``nominal.target_offset`` is the default sphere offset.
        measurements: A :class:`mdhcal.measurements.MeasurementSet`.
        parameters: Columns; default: Eq. (4)'s vector, plus the base group in the
            tracker frame, plus the target group when the offsets are identified, plus
            the compliance, gravity and scale columns the options name.
        options: How to build it (:class:`~.options.IdentificationOptions`); default the defaults.
        **keywords: Fields of :class:`~.options.IdentificationOptions` that override ``options``
            (``target_offsets=..., gravity=(2, 3)``).

    Raises:
        OptionsError: on joint options that do not fit the model (a joint that does not exist,
            gravity on a prismatic joint, or with default columns a ``gravity`` joint whose axis
            stays along gravity, so that it has no gravity column).
        IdentificationError: on data that cannot make a problem.
    """
    options = as_options(options, keywords)
    check_joint_options(options, nominal.table)
    measured, frame = measured_in_frame(measurements, options.frame)  # (M, S, 3) [m]
    n_targets = measured.shape[1]
    offsets, identify_targets = sphere_offsets(
        nominal, options.target_offsets, options.identify_targets, n_targets, frame
    )
    payload = payload_per_pose(measurements, len(measured))
    q = np.asarray(measurements.q, dtype=float)
    visible = np.all(np.isfinite(measured), axis=2)
    start = registration_start(nominal, q, measured, visible, offsets, frame)
    orientation = _orientation.orientation_observations(measurements, nominal, start)
    if parameters is None:
        parameters = default_columns(nominal, frame, identify_targets, n_targets, payload, options)
        if orientation is not None:
            parameters = parameters + probe_parameters()
    prior = DEFAULT_PRIOR if options.prior is None else options.prior
    return IdentificationProblem(
        nominal=nominal,
        parameters=parameters,
        q=q,
        measured=measured,
        visible=visible,
        sigma=point_sigma(getattr(measurements, "sigma", None), len(measured), n_targets, options.default_sigma),
        target_offsets=offsets,
        pose_ids=tuple(measurements.pose_ids),
        prior_mean=np.zeros(len(parameters)),
        prior_precision=prior_precision(parameters, prior),
        frame=frame,
        transform_tracker_to_base_start=start,
        orientation=orientation,
        **group_inputs(nominal, measurements, q, parameters, options, payload),
    )
