"""Build the identification problem, then solve it (Eqs. 6-9, Table 3).

``build_identification_problem`` gathers the model, the data and the parameter
columns; ``identify`` solves the nonlinear least-squares problem by
re-linearising at every iteration (paper notes, item 5):

- ``damped`` (default): Eq. (9) with adaptive lambda (Table 3): lambda shrinks
  after a step that lowers the residual and grows after one that raises it.
  The kinematic errors also carry a weak Gaussian prior (default 5 mm and
  5 mrad) so that directions the data hardly see stay finite; directions the
  data cannot see at all are found by the rank analysis and held at nominal.
- ``ls``: direct least squares, Eq. (7), the baseline.
- ``gd``: gradient descent with a backtracking line search (Table 9).

Rows are whitened by the measurement sigma (default 0.01 mm, the tracker of
the paper), columns are scaled to unit norm so mm and rad are comparable.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
import scipy.linalg

from .exceptions import IdentificationError
from .identifiability import Identifiability, analyse
from .jacobian import identification_jacobian
from .parameters import KINEMATIC, TARGET, ParameterSet, apply_errors
from .robot import MdhRobot

Array = npt.NDArray[np.float64]

DEFAULT_SIGMA = 1e-5  # [m] laser tracker, +-0.01 mm
DEFAULT_PRIOR = {"m": 5e-3, "rad": 5e-3}  # [m], [rad] one-sigma size of MD-H errors
METHODS = ("damped", "ls", "gd")
# Stop when a step changes the fit by less than this many sigmas (whitened, scaled units).
STEP_TOLERANCE = 1e-4


@dataclass(frozen=True)
class IdentificationProblem:
    """The data and the columns of one identification.

    Attributes:
        nominal: The nominal model (its table is the start, x = 0).
        parameters: All candidate parameters (columns).
        q: Joint values [rad], shape (M, n).
        measured: Measured sphere centres [m], shape (M, S, 3); NaN where not seen.
        visible: shape (M, S) bool.
        sigma: Measurement std per pose [m], shape (M,).
        target_offsets: Start (or known) sphere positions in the flange [m], shape (S, 3).
        pose_ids: One id per pose.
        prior_sigma: Prior std per parameter [SI], inf for none, shape (P,).
    """

    nominal: MdhRobot
    parameters: ParameterSet
    q: Array
    measured: Array
    visible: Array
    sigma: Array
    target_offsets: Array
    pose_ids: tuple[str, ...]
    prior_sigma: Array
    _work: MdhRobot = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_work", self.nominal.with_table(self.nominal.table))

    @property
    def n_equations(self) -> int:
        return 3 * int(self.visible.sum())

    @property
    def row_sigma(self) -> Array:
        """Measurement std of each stacked residual row [m], shape (K,)."""
        per_sphere = np.broadcast_to(self.sigma[:, None], self.visible.shape)[self.visible]
        return np.repeat(per_sphere, 3)

    def model(self, x: Array, *, copy: bool = True) -> tuple[MdhRobot, Array]:
        """The robot and target offsets at parameter values ``x`` (SI, shape (P,)).

        With ``copy=False`` the problem's private working robot is reused
        (valid until the next call); solvers use that in their inner loop.
        """
        table = apply_errors(self.nominal.table, self.parameters, x)
        if copy:
            robot = self.nominal.with_table(table)
        else:
            robot = self._work
            robot.assign_table(table)
        offsets = self.target_offsets.copy()
        for k in self.parameters.group_indices(TARGET):
            p = self.parameters.parameters[k]
            offsets[p.index - 1, "xyz".index(p.kind)] += x[k]
        return robot, offsets

    def evaluate(self, x: Array) -> tuple[Array, Array]:
        """Residuals (measured - model) [m], shape (M, S, 3), and dp/dx, shape (M, S, 3, P)."""
        robot, offsets = self.model(x, copy=False)
        points, jac = identification_jacobian(robot, self.q, self.parameters, offsets)
        return self.measured - points, jac

    def stacked(self, x: Array) -> tuple[Array, Array]:
        """Whitened residual (K,) and Jacobian (K, P) over the visible spheres."""
        residual, jac = self.evaluate(x)
        weight = (1.0 / self.sigma)[:, None, None] * np.ones(residual.shape)
        rows = self.visible
        return (residual * weight)[rows].reshape(-1), (jac * weight[..., None])[rows].reshape(-1, len(self.parameters))


def build_identification_problem(
    nominal: MdhRobot,
    measurements,
    parameters: ParameterSet | None = None,
    *,
    target_offsets: npt.ArrayLike | None = None,
    prior: dict[str, float] | None = None,
    default_sigma: float = DEFAULT_SIGMA,
) -> IdentificationProblem:
    """Gather everything an identification needs.

    Args:
        nominal: Nominal model; ``nominal.target_offset`` is the default sphere offset.
        measurements: A :class:`mdhcal.measurements.MeasurementSet` in the base frame.
        parameters: Columns; default the full Eq. (4) vector of the table.
        target_offsets: Known (or starting) sphere offsets [m], shape (S, 3).
        prior: Prior std of kinematic errors per SI unit (``{"m": .., "rad": ..}``);
            ``{}`` switches the prior off.
        default_sigma: Measurement std [m] where the data give none.
    """
    parameters = parameters or ParameterSet.kinematic(nominal.table)
    measured = np.asarray(measurements.points, dtype=float)
    if measured.ndim == 2:
        measured = measured[:, None, :]
    n_targets = measured.shape[1]
    if target_offsets is None:
        target_offsets = np.tile(nominal.target_offset, (n_targets, 1))
    offsets = np.asarray(target_offsets, dtype=float).reshape(n_targets, 3)
    sigma = getattr(measurements, "sigma", None)
    sigma = np.full(len(measured), default_sigma) if sigma is None else np.asarray(sigma, dtype=float)
    prior = DEFAULT_PRIOR if prior is None else prior
    prior_sigma = np.array([prior.get(p.unit, np.inf) if p.group == KINEMATIC else np.inf for p in parameters])
    return IdentificationProblem(
        nominal=nominal,
        parameters=parameters,
        q=np.asarray(measurements.q, dtype=float),
        measured=measured,
        visible=np.all(np.isfinite(measured), axis=2),
        sigma=sigma,
        target_offsets=offsets,
        pose_ids=tuple(measurements.pose_ids),
        prior_sigma=prior_sigma,
    )


@dataclass(frozen=True)
class Iteration:
    """One solver iteration: residual RMS per coordinate [m], lambda, scaled step norm."""

    iteration: int
    residual_rms: float
    damping: float
    step_norm: float
    accepted: bool


@dataclass(frozen=True)
class Solution:
    """The raw output of a solver, before it becomes an IdentificationResult."""

    values: Array
    history: tuple[Iteration, ...]
    converged: bool
    identifiability: Identifiability
    covariance: Array
    variance_factor: float
    free: Array = field(repr=False)


def solve(
    problem: IdentificationProblem,
    *,
    method: str = "damped",
    max_iterations: int | None = None,
    tolerance: float = 1e-10,
    initial_damping: float = 1e-3,
) -> Solution:
    """Solve the identification problem.

    Args:
        problem: From :func:`build_identification_problem`.
        method: ``damped``, ``ls`` or ``gd``.
        max_iterations: Iteration cap (default 100, or 2000 for ``gd``).
        tolerance: Stop when the relative decrease of the cost is below this.
        initial_damping: Starting lambda of the damped method (scaled units).

    Raises:
        IdentificationError: too few equations, non-finite data, a singular
            normal matrix (``ls``), or no improvement possible.
    """
    if method not in METHODS:
        raise IdentificationError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    _check_problem(problem)
    x = np.zeros(len(problem.parameters))
    r, jac = problem.stacked(x)
    scale = np.linalg.norm(jac, axis=0)
    usable = scale > 1e-12 * max(scale.max(), 1e-300)
    safe_scale = np.where(usable, scale, 1.0)
    to_display = problem.parameters.display_factors() / safe_scale
    analysis = analyse(jac / safe_scale, problem.parameters.names, to_display=to_display)
    free = np.array(analysis.base, dtype=int)
    if len(free) == 0:
        raise IdentificationError("no parameter moves the measured points", parameters=len(x))
    solver = {"damped": _damped, "ls": _least_squares, "gd": _gradient_descent}[method]
    cap = max_iterations or (2000 if method == "gd" else 100)
    x, history, converged = solver(problem, free, scale[free], cap, tolerance, initial_damping)
    covariance, factor = _covariance(problem, x, free)
    return Solution(x, tuple(history), converged, analysis, covariance, factor, free)


def _check_problem(problem: IdentificationProblem) -> None:
    if not np.all(np.isfinite(problem.q)):
        raise IdentificationError("joint values are not finite")
    if not np.all(np.isfinite(problem.sigma)) or np.any(problem.sigma <= 0):
        raise IdentificationError("measurement sigma must be positive and finite")
    if problem.n_equations < len(problem.parameters):
        raise IdentificationError(
            "fewer equations than parameters",
            equations=problem.n_equations,
            parameters=len(problem.parameters),
        )


def _prior_weights(problem: IdentificationProblem, free: Array) -> Array:
    """Diagonal of the prior term in whitened units, 1 / sigma_j^2, shape (F,)."""
    return 1.0 / problem.prior_sigma[free] ** 2


def _cost(r: Array, x: Array, prior: Array, free: Array) -> float:
    return float(r @ r + np.sum(prior * x[free] ** 2))


def _rms(problem: IdentificationProblem, r: Array) -> float:
    """Residual RMS per coordinate in metres (whitening undone row by row)."""
    return float(np.sqrt(np.mean((r * problem.row_sigma) ** 2)))


def _damped(problem, free, scale, cap, tolerance, damping):
    """Levenberg-Marquardt on Eq. (8)-(9) in column-scaled coordinates."""
    x = np.zeros(len(problem.parameters))
    prior = _prior_weights(problem, free)
    r, jac = problem.stacked(x)
    cost = _cost(r, x, prior, free)
    history = [Iteration(0, _rms(problem, r), damping, 0.0, True)]
    for k in range(1, cap + 1):
        js = jac[:, free] / scale
        normal = js.T @ js + np.diag(prior / scale**2)
        gradient = js.T @ r - (prior / scale) * x[free]
        step = scipy.linalg.solve(normal + damping * np.eye(len(free)), gradient, assume_a="pos")
        trial = x.copy()
        trial[free] += step / scale
        r_new, jac_new = problem.stacked(trial)
        cost_new = _cost(r_new, trial, prior, free)
        accepted = bool(np.isfinite(cost_new) and cost_new < cost)
        history.append(Iteration(k, _rms(problem, r_new if accepted else r), damping, float(np.linalg.norm(step)), accepted))
        if accepted:
            decrease = (cost - cost_new) / max(cost, 1e-300)
            x, r, jac, cost = trial, r_new, jac_new, cost_new
            damping = max(damping / 10.0, 1e-12)
            if decrease < tolerance or np.linalg.norm(step) < STEP_TOLERANCE:
                return x, history, True
        else:
            damping *= 10.0
            if damping > 1e12:
                return x, history, True  # no further decrease possible: at the minimum
    return x, history, False


def _least_squares(problem, free, scale, cap, tolerance, _damping):
    """Gauss-Newton with the direct normal-equation solve of Eq. (7)."""
    x = np.zeros(len(problem.parameters))
    r, jac = problem.stacked(x)
    cost = float(r @ r)
    history = [Iteration(0, _rms(problem, r), 0.0, 0.0, True)]
    for k in range(1, cap + 1):
        js = jac[:, free] / scale
        try:
            step = scipy.linalg.solve(js.T @ js, js.T @ r, assume_a="pos")
        except (np.linalg.LinAlgError, scipy.linalg.LinAlgError) as err:
            s = np.linalg.svd(js, compute_uv=False)
            raise IdentificationError(
                "direct least squares: the normal matrix J^T J is singular",
                rank=int(np.sum(s > 1e-12 * s[0])),
                condition_number=f"{s[0] / s[-1]:.3g}",
            ) from err
        x = x.copy()
        x[free] += step / scale
        r, jac = problem.stacked(x)
        cost_new = float(r @ r)
        if not np.isfinite(cost_new):
            raise IdentificationError("direct least squares diverged", iteration=k)
        history.append(Iteration(k, _rms(problem, r), 0.0, float(np.linalg.norm(step)), True))
        if abs(cost - cost_new) <= tolerance * max(cost, 1e-300) or np.linalg.norm(step) < STEP_TOLERANCE:
            return x, history, True
        cost = cost_new
    return x, history, False


def _gradient_descent(problem, free, scale, cap, tolerance, _damping):
    """Steepest descent in scaled coordinates with an Armijo backtracking line search."""
    x = np.zeros(len(problem.parameters))
    r, jac = problem.stacked(x)
    cost = float(r @ r)
    step_size = 1.0
    history = [Iteration(0, _rms(problem, r), step_size, 0.0, True)]
    for k in range(1, cap + 1):
        js = jac[:, free] / scale
        gradient = js.T @ r
        while True:
            trial = x.copy()
            trial[free] += step_size * gradient / scale
            r_new, jac_new = problem.stacked(trial)
            cost_new = float(r_new @ r_new)
            if cost_new <= cost - 1e-4 * step_size * float(gradient @ gradient) or step_size < 1e-20:
                break
            step_size /= 2.0
        history.append(Iteration(k, _rms(problem, r_new), step_size, float(step_size * np.linalg.norm(gradient)), True))
        decrease = (cost - cost_new) / max(cost, 1e-300)
        x, r, jac, cost = trial, r_new, jac_new, cost_new
        step_size *= 2.0
        if decrease < tolerance:
            return x, history, True
    return x, history, False


def _covariance(problem: IdentificationProblem, x: Array, free: Array) -> tuple[Array, float]:
    """Posterior covariance of the free parameters [SI^2], and the variance factor.

    ``(J^T W J + P)^-1`` scaled by the a-posteriori variance factor
    ``|r_w|^2 / (K - F)``, so that a noise larger than the stated sigma widens
    the standard deviations instead of hiding.
    """
    r, jac = problem.stacked(x)
    jf = jac[:, free]
    normal = jf.T @ jf + np.diag(_prior_weights(problem, free))
    dof = max(len(r) - len(free), 1)
    factor = float(r @ r) / dof
    try:
        covariance = scipy.linalg.inv(normal) * factor
    except scipy.linalg.LinAlgError as err:
        raise IdentificationError("normal matrix is singular at the solution", parameters=len(free)) from err
    return covariance, factor
