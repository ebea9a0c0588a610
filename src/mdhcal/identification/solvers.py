"""Solving the identification problem: damped and direct least squares, gradient descent (Eqs. 6-9, Table 3).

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

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from enum import Enum
from functools import partial

import numpy as np
import numpy.typing as npt

from ..exceptions import IdentificationError
from ._blocked import NormalEquations, normal_equations, triangular_factor
from ._deletion import last_step_round, one_pass_round
from ._linalg import solve_positive
from ._uncertainty import observation_norms, posterior_covariance
from ._warm_start import subsample_start
from .identifiability import Identifiability, analyse
from .parameters import BASE, TARGET
from .problem import DEFAULT_PRIOR, DEFAULT_SIGMA, IdentificationProblem, build_identification_problem
from .robust import LOSSES, observation_weights

__all__ = [
    "DEFAULT_PRIOR",
    "DEFAULT_SIGMA",
    "IdentificationProblem",
    "StopReason",
    "build_identification_problem",
    "solve",
]

Array = npt.NDArray[np.float64]

METHODS = ("damped", "ls", "gd")
# Stop when a step changes the fit by less than this many sigmas (whitened, scaled units).
STEP_TOLERANCE = 1e-4
IRLS_ROUNDS = 20  # reweighting rounds of a robust loss
WEIGHT_TOLERANCE = 1e-3  # a robust fit has settled when no observation weight changes by more
MIN_DAMPING = 1e-12  # [scaled units] the smallest lambda of the damped method
MAX_DAMPING = 1e12  # [scaled units] lambda beyond which the damped method gives up
# Gradient descent: the line search gives up once the decrease it asks for is below
# this fraction of the cost (its round-off), where no comparison of costs means anything.
ROUND_OFF = 1e-14


class StopReason(str, Enum):
    """Why a solver stopped. Only ``CONVERGED`` means that it met its tolerance."""

    CONVERGED = "converged"
    """The cost or the step became smaller than the tolerance (or the weights of a robust loss settled)."""
    MAX_ITERATIONS = "max_iterations"
    """The iteration cap was reached first."""
    DAMPING_LIMIT = "damping_limit"
    """Damped method: every step raised the cost until lambda passed ``MAX_DAMPING``."""
    LINE_SEARCH_FAILED = "line_search_failed"
    """Gradient descent: no step size lowered the cost enough (Armijo) before the round-off of the cost."""
    REWEIGHTING_LIMIT = "reweighting_limit"
    """Robust loss: the observation weights still changed after ``IRLS_ROUNDS`` reweightings."""

    def __str__(self) -> str:
        return self.value

    @property
    def explanation(self) -> str:
        """What the reason means for the result, in words (empty for ``CONVERGED``)."""
        return {
            StopReason.CONVERGED: "",
            StopReason.MAX_ITERATIONS: "the solver did not converge within its iteration cap",
            StopReason.DAMPING_LIMIT: "the solver stopped before converging: no step lowered the cost, however damped",
            StopReason.LINE_SEARCH_FAILED: "the solver stopped before converging: the line search found no step "
            "that lowers the cost",
            StopReason.REWEIGHTING_LIMIT: f"the robust loss did not settle: the observation weights still changed "
            f"after {IRLS_ROUNDS} reweightings",
        }[self]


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
    """The raw output of a solver, before it becomes an IdentificationResult.

    ``converged`` is True exactly when ``stop_reason`` is ``StopReason.CONVERGED``.
    """

    values: Array
    history: tuple[Iteration, ...]
    converged: bool
    stop_reason: StopReason
    identifiability: Identifiability
    covariance: Array
    variance_factor: float
    free: Array = field(repr=False)
    weights: Array = field(repr=False, default=None)
    start_stride: int = 1  # k > 1: the passes started at the fit of every k-th pose (:mod:`._warm_start`)


SolverRun = tuple[Array, list[Iteration], StopReason]
"""What a solver returns: the values [SI] (P,), its iterations, why it stopped."""


def solve(
    problem: IdentificationProblem,
    *,
    method: str = "damped",
    loss: str = "linear",
    max_iterations: int | None = None,
    tolerance: float = 1e-10,
    initial_damping: float = 1e-3,
    start: Array | None = None,
    known_sigma: bool = False,
    outlier_round: bool = False,
) -> Solution:
    """Solve the identification problem.

    Args:
        problem: From :func:`build_identification_problem`.
        method: ``damped``, ``ls`` or ``gd``.
        loss: ``linear`` (least squares), ``huber`` or ``cauchy`` (IRLS around the solver).
        max_iterations: Iteration cap per solve (default 100, or 2000 for ``gd``).
        tolerance: Stop when the relative decrease of the cost is below this.
        initial_damping: Starting lambda of the damped method (scaled units).
        start: Starting parameter values [SI], shape (P,); default zeros (nominal).
        known_sigma: Trust the stated measurement sigma (variance factor 1)
            instead of estimating it from the residuals; for updates with few poses.
        outlier_round: Take the outlier test's first round in the last pass (:mod:`._deletion`; :func:`.identify`).

    A problem of more than some 130k poses starts at the (damped, least-squares) fit of a regular subsample
    of them (:mod:`._warm_start`): the passes over every pose decide the solution from there (the rank
    analysis is taken at ``start``, as without the subsample).

    Raises:
        IdentificationError: too few equations, non-finite data, a singular
            normal matrix (``ls``), or no improvement possible.
    """
    _check_problem(problem, method, loss)
    x = np.zeros(len(problem.parameters)) if start is None else np.array(start, dtype=float)
    # the rank analysis at the start asked, subsample or not: away from it, which of two exactly dependent
    # columns is held is round-off's choice (a subsample fit's start held dd2 where the nominal held dd3)
    analysis, scale = _identifiability(problem, x)
    free = np.array(analysis.base, dtype=int)
    if len(free) == 0:
        raise IdentificationError("no parameter moves the measured points", parameters=len(x))
    fit_subsample = partial(  # the iteration cap too: max_iterations=1 is not a whole subsample fit and one step
        solve,
        max_iterations=max_iterations,
        tolerance=tolerance,
        initial_damping=initial_damping,
        known_sigma=known_sigma,
    )
    asked = x
    x, stride, initial_damping = subsample_start(problem, asked, fit_subsample, initial_damping)  # near the solution
    held = np.setdiff1d(np.arange(len(x)), free)
    if stride > 1 and not np.array_equal(x[held], asked[held]):  # what every pose cannot see stays as asked
        x = x.copy()
        x[held] = asked[held]
    solver = {"damped": _damped, "ls": _least_squares, "gd": _gradient_descent}[method]
    cap = max_iterations or (2000 if method == "gd" else 100)
    run = partial(solver, problem, free, scale[free], cap, tolerance, initial_damping)
    if method == "damped" and loss == "linear" and outlier_round and one_pass_round(problem):
        run = partial(run, outlier_round=True)
    x, history, reason, weights = _reweighted(problem, run, loss, x)
    covariance, factor = posterior_covariance(problem, x, free, weights, loss != "linear", known_sigma)
    return Solution(
        values=x,
        history=tuple(history),
        converged=reason == StopReason.CONVERGED,
        stop_reason=reason,
        identifiability=analysis,
        covariance=covariance,
        variance_factor=factor,
        free=free,
        weights=weights,
        start_stride=stride,
    )


def _identifiability(problem: IdentificationProblem, x: Array) -> tuple[Identifiability, Array]:
    """The rank analysis at ``x`` in column-scaled units, and the column norms of the Jacobian, shape (P,).

    A column that moves no point keeps a scale of 1 for the analysis (which
    then holds it at nominal). With a base group the analysis sees the
    consistent Jacobian (:meth:`IdentificationProblem.evaluate`), so that the
    residual does not blur the exact dependencies between base and kinematic columns.
    """
    factor = triangular_factor(problem, x)  # J = Q R: R has J's column norms and singular values
    scale = np.linalg.norm(factor, axis=0)
    usable = scale > 1e-12 * max(scale.max(), 1e-300)
    safe_scale = np.where(usable, scale, 1.0)
    to_display = problem.parameters.display_factors() / safe_scale
    has_base = len(problem.parameters.group_indices(BASE)) > 0
    structural = (triangular_factor(problem, x, consistent=True) if has_base else factor) / safe_scale
    # Registration first: where a kinematic error and the tracker transform or a
    # sphere offset have the same effect, the kinematic one is held at nominal.
    priority = tuple(int(i) for g in (BASE, TARGET) for i in problem.parameters.group_indices(g))
    analysis = analyse(structural, problem.parameters.names, to_display=to_display, priority=priority, scale=safe_scale)
    return analysis, scale


def _reweighted(
    problem: IdentificationProblem, run: Callable[[Array, Array], SolverRun], loss: str, x: Array
) -> tuple[Array, list[Iteration], StopReason, Array]:
    """Solve once (linear loss) or in IRLS rounds (robust loss) from ``x``.

    Args:
        run: The solver with its settings bound: ``run(weights, x0)``, weights
            of shape (M, S), start [SI] of shape (P,).

    Returns:
        The values [SI] (P,), the history of all rounds, the stop reason and the
        observation weights, shape (M, S) (all 1 for a linear loss: a read-only view).
    """
    weights = np.ones(problem.visible.shape)
    history: list[Iteration] = []
    for _ in range(1 if loss == "linear" else IRLS_ROUNDS):
        x, rounds, reason = run(weights, x)
        history += [replace(h, iteration=len(history) + i) for i, h in enumerate(rounds)]
        if loss == "linear":
            break
        new_weights = observation_weights(loss, observation_norms(problem, x)[problem.visible])
        change = np.abs(new_weights - weights[problem.visible]).max()
        weights = np.ones(problem.visible.shape)
        weights[problem.visible] = new_weights
        if change < WEIGHT_TOLERANCE:
            break
    else:  # the weights never settled (a linear loss always breaks out)
        if reason == StopReason.CONVERGED:
            reason = StopReason.REWEIGHTING_LIMIT
    if loss == "linear":  # all 1: a read-only view, not an (M, S) array
        weights = np.broadcast_to(1.0, problem.visible.shape)
    return x, history, reason, weights


def _check_problem(problem: IdentificationProblem, method: str, loss: str) -> None:
    """Raise on an unknown method or loss, non-finite data or too few equations."""
    if method not in METHODS:
        raise IdentificationError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    if loss not in LOSSES:
        raise IdentificationError(f"unknown loss {loss!r}; choose one of {', '.join(LOSSES)}")
    if not np.all(np.isfinite(problem.q)):
        raise IdentificationError("joint values are not finite")
    if not np.all(np.isfinite(problem.sigma)) or np.any(problem.sigma <= 0):
        raise IdentificationError("measurement sigma must be positive and finite")
    if problem.n_equations < len(problem.parameters) and not problem.informative_prior:
        raise IdentificationError(
            "fewer equations than parameters",
            equations=problem.n_equations,
            parameters=len(problem.parameters),
        )


def _cost(equations: NormalEquations, x: Array, prior: Array, free: Array, mean: Array) -> float:
    offset = x[free] - mean[free]
    return float(equations.cost + offset @ prior @ offset)


def _scaled(equations: NormalEquations, free: Array, scale: Array) -> tuple[Array, Array]:
    """``J^T J`` (F, F) and ``J^T r`` (F,) of the free columns, in column-scaled units."""
    normal = equations.normal[np.ix_(free, free)] / np.outer(scale, scale)
    return normal, equations.gradient[free] / scale


def _damped(problem, free, scale, cap, tolerance, damping, weights, x0, outlier_round=False):
    """Levenberg-Marquardt on Eq. (8)-(9) in column-scaled coordinates (``outlier_round``: :func:`solve`)."""
    x = x0.copy()
    prior = problem.prior_precision[np.ix_(free, free)]  # in whitened units, shape (F, F)
    equations = normal_equations(problem, x, weights)
    mean = problem.prior_mean
    cost = _cost(equations, x, prior, free, mean)
    history = [Iteration(0, equations.rms, damping, 0.0, True)]
    for k in range(1, cap + 1):
        normal, gradient = _scaled(equations, free, scale)
        normal = normal + prior / np.outer(scale, scale)
        gradient = gradient - (prior @ (x[free] - mean[free])) / scale
        step = solve_positive(normal + damping * np.eye(len(free)), gradient)
        trial = x.copy()
        trial[free] += step / scale
        step_model = (normal, gradient, step)  # the linear model's step, whose decrease it predicts
        last = outlier_round and last_step_round(problem, free, equations, trial - x, step_model, tolerance * cost)
        trial_equations = normal_equations(problem, trial, weights, visit=last or None)
        cost_new = _cost(trial_equations, trial, prior, free, mean)
        accepted = bool(np.isfinite(cost_new) and cost_new < cost)
        rms = (trial_equations if accepted else equations).rms
        history.append(Iteration(k, rms, damping, float(np.linalg.norm(step)), accepted))
        if accepted:
            decrease = (cost - cost_new) / max(cost, 1e-300)
            x, equations, cost = trial, trial_equations, cost_new
            damping = max(damping / 10.0, MIN_DAMPING)
            if decrease < tolerance or np.linalg.norm(step) < STEP_TOLERANCE:
                if last:  # the outlier test's first round was taken at x
                    last.keep(problem, x)
                return x, history, StopReason.CONVERGED
        else:
            # Rejected at the minimum itself (round-off): the undamped Gauss-Newton step
            # is negligible, or so is the decrease g^T N^-1 g that it promises.
            undamped = solve_positive(normal + MIN_DAMPING * np.eye(len(free)), gradient)
            if np.linalg.norm(undamped) < STEP_TOLERANCE or undamped @ gradient < tolerance * cost:
                return x, history, StopReason.CONVERGED
            damping *= 10.0
            if damping > MAX_DAMPING:
                return x, history, StopReason.DAMPING_LIMIT
    return x, history, StopReason.MAX_ITERATIONS


def _least_squares(problem, free, scale, cap, tolerance, _damping, weights, x0):
    """Gauss-Newton with the direct normal-equation solve of Eq. (7)."""
    x = x0.copy()
    equations = normal_equations(problem, x, weights)
    cost = equations.cost
    history = [Iteration(0, equations.rms, 0.0, 0.0, True)]
    for k in range(1, cap + 1):
        normal, gradient = _scaled(equations, free, scale)
        try:
            step = solve_positive(normal, gradient)
        except np.linalg.LinAlgError as err:
            s = np.sqrt(np.clip(np.linalg.eigvalsh(normal)[::-1], 0.0, None))  # the singular values of J
            raise IdentificationError(
                "direct least squares: the normal matrix J^T J is singular",
                rank=int(np.sum(s > 1e-12 * s[0])),
                condition_number=f"{s[0] / s[-1]:.3g}",
            ) from err
        x = x.copy()
        x[free] += step / scale
        equations = normal_equations(problem, x, weights)
        cost_new = equations.cost
        if not np.isfinite(cost_new):
            raise IdentificationError("direct least squares diverged", iteration=k)
        history.append(Iteration(k, equations.rms, 0.0, float(np.linalg.norm(step)), True))
        if abs(cost - cost_new) <= tolerance * max(cost, 1e-300) or np.linalg.norm(step) < STEP_TOLERANCE:
            return x, history, StopReason.CONVERGED
        cost = cost_new
    return x, history, StopReason.MAX_ITERATIONS


def _gradient_descent(problem, free, scale, cap, tolerance, _damping, weights, x0):
    """Steepest descent in scaled coordinates with an Armijo backtracking line search."""
    x = x0.copy()
    equations = normal_equations(problem, x, weights)
    cost = equations.cost
    step_size = 1.0
    history = [Iteration(0, equations.rms, step_size, 0.0, True)]
    for k in range(1, cap + 1):
        normal, gradient = _scaled(equations, free, scale)
        slope = float(gradient @ gradient)
        while True:
            trial = x.copy()
            trial[free] += step_size * gradient / scale
            trial_equations = normal_equations(problem, trial, weights)
            cost_new = trial_equations.cost
            if cost_new < cost - 1e-4 * step_size * slope:  # Armijo
                break
            step_size /= 2.0
            if 1e-4 * step_size * slope <= ROUND_OFF * cost:  # no step lowers the cost: keep the last point
                history.append(Iteration(k, equations.rms, step_size, 0.0, False))
                # At the minimum itself the best decrease along the gradient, |g|^4 / |J g|^2, is negligible.
                promised = slope**2 / max(float(gradient @ normal @ gradient), 1e-300)
                at_minimum = promised <= tolerance * cost
                return x, history, StopReason.CONVERGED if at_minimum else StopReason.LINE_SEARCH_FAILED
        step_norm = float(step_size * np.linalg.norm(gradient))
        history.append(Iteration(k, trial_equations.rms, step_size, step_norm, True))
        decrease = (cost - cost_new) / max(cost, 1e-300)
        x, equations, cost = trial, trial_equations, cost_new
        step_size *= 2.0
        if decrease < tolerance:
            return x, history, StopReason.CONVERGED
    return x, history, StopReason.MAX_ITERATIONS


def refine_start(problem: IdentificationProblem) -> IdentificationProblem:
    """A better start for the tracker transform and unknown sphere offsets.

    With the kinematics at nominal, the base and target groups alone are fitted
    (a well-posed problem); the problem then restarts from that registration.
    The rank analysis of the full problem is done there, not at offsets of 0,
    where every sphere would sit at the flange origin.
    """
    groups = [p for p in problem.parameters if p.group in (BASE, TARGET)]
    if not groups:
        return problem
    from .parameters import ParameterSet

    reduced = replace(
        problem,
        parameters=ParameterSet(tuple(groups)),
        prior_mean=np.zeros(len(groups)),
        prior_precision=np.zeros((len(groups), len(groups))),
    )
    solution = solve(reduced, method="damped")
    restarted = reduced.restarted(solution.values)
    return replace(
        problem,
        target_offsets=restarted.target_offsets,
        transform_tracker_to_base_start=restarted.transform_tracker_to_base_start,
        orientation=restarted.orientation,
    )
