"""The identification result: values, uncertainty, identifiability, metrics, JSON.

:func:`identify` is the one call the command line makes: solve the problem,
then package the numbers as an :class:`IdentificationResult` whose
:meth:`~IdentificationResult.to_dict` is the JSON contract::

    parameters (name -> {value, std, unit}), identified, held, unidentifiable,
    rank, condition_number, iterations, method, converged, before, after, ...
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .identify import IdentificationProblem, Iteration, Solution, solve
from .mdh import MdhTable
from .metrics import Metrics, compute_metrics
from .parameters import ParameterSet
from .robot import MdhRobot

Array = npt.NDArray[np.float64]


def _readonly(array: npt.ArrayLike) -> Array:
    out = np.array(array, dtype=float)
    out.setflags(write=False)
    return out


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
        unidentifiable: The directions the data cannot see, as combinations.
        individually_identifiable: Names whose value alone the data determine.
        covariance: Of the identified parameters [SI^2], shape (F, F).
        correlation: shape (F, F).
        rank, condition_number, singular_values: Of the scaled Jacobian.
        history: One record per iteration.
        converged: Whether the solver met its tolerance.
        variance_factor: |r_w|^2 / (K - F); near 1 when sigma is right.
        nominal_table, corrected_table: Before and after.
        target_offsets: Sphere positions in the flange [m], shape (S, 3).
        residuals_before, residuals_after: measured - model [m], shape (M, S, 3).
        pose_ids: One per pose.
        before, after: Metrics on the identification poses.
    """

    method: str
    parameters: ParameterSet
    values: Array
    std: Array
    identified: tuple[str, ...]
    held: tuple[str, ...]
    unidentifiable: tuple[str, ...]
    individually_identifiable: tuple[str, ...]
    covariance: Array
    correlation: Array
    rank: int
    condition_number: float
    singular_values: Array
    history: tuple[Iteration, ...]
    converged: bool
    variance_factor: float
    nominal_table: MdhTable
    corrected_table: MdhTable
    target_offsets: Array
    residuals_before: Array
    residuals_after: Array
    pose_ids: tuple[str, ...]
    before: Metrics
    after: Metrics

    @property
    def iterations(self) -> int:
        return len(self.history) - 1

    def value(self, name: str) -> float:
        """Identified value of ``name`` [SI]."""
        return float(self.values[self.parameters.index(name)])

    def corrected_robot(self, nominal: MdhRobot) -> MdhRobot:
        """The calibrated model: ``nominal`` with the corrected table and target offset."""
        return nominal.with_table(self.corrected_table).with_target_offset(self.target_offsets[0])

    def to_dict(self) -> dict:
        """The JSON contract (mm and deg)."""
        params = {}
        for i, p in enumerate(self.parameters):
            if p.name in self.identified:
                f = p.to_display
                params[p.name] = {"value": float(self.values[i] * f), "std": float(self.std[i] * f), "unit": p.display_unit}
        return {
            "method": self.method,
            "parameters": params,
            "identified": list(self.identified),
            "held": list(self.held),
            "unidentifiable": list(self.unidentifiable),
            "individually_identifiable": list(self.individually_identifiable),
            "rank": self.rank,
            "n_parameters": len(self.parameters),
            "condition_number": float(self.condition_number),
            "iterations": self.iterations,
            "converged": self.converged,
            "variance_factor": self.variance_factor,
            "history": [
                {"iteration": h.iteration, "residual_rms_mm": h.residual_rms * 1e3, "lambda": h.damping,
                 "step_norm": h.step_norm, "accepted": h.accepted}
                for h in self.history
            ],  # fmt: skip
            "target_offsets_mm": [[float(v * 1e3) for v in row] for row in self.target_offsets],
            "n_poses": len(self.pose_ids),
            "before": self.before.to_dict(),
            "after": self.after.to_dict(),
        }


def pose_errors(residuals: Array) -> Array:
    """Visible sphere residuals stacked as rows [m], shape (K, 3)."""
    flat = residuals.reshape(-1, 3)
    return flat[np.all(np.isfinite(flat), axis=1)]


def identify(problem: IdentificationProblem, *, method: str = "damped", **options) -> IdentificationResult:
    """Identify the parameters of ``problem`` and package the result.

    Args:
        problem: From :func:`mdhcal.identify.build_identification_problem`.
        method: ``damped`` (default), ``ls`` or ``gd``.
        **options: Passed to :func:`mdhcal.identify.solve`.

    Raises:
        IdentificationError: when the identification cannot be done.
    """
    solution = solve(problem, method=method, **options)
    return _package(problem, solution, method)


def _package(problem: IdentificationProblem, solution: Solution, method: str) -> IdentificationResult:
    names = problem.parameters.names
    free = solution.free
    std = np.zeros(len(names))
    std[free] = np.sqrt(np.diag(solution.covariance))
    outer = np.outer(std[free], std[free])
    correlation = solution.covariance / np.where(outer > 0, outer, 1.0)
    robot, offsets = problem.model(solution.values)
    residual_before, _ = problem.evaluate(np.zeros(len(names)))
    residual_after, _ = problem.evaluate(solution.values)
    analysis = solution.identifiability
    return IdentificationResult(
        method=method,
        parameters=problem.parameters,
        values=_readonly(solution.values),
        std=_readonly(std),
        identified=tuple(names[i] for i in free),
        held=tuple(names[i] for i in analysis.held),
        unidentifiable=tuple(analysis.combinations()),
        individually_identifiable=tuple(n for n, ok in zip(names, analysis.individually_identifiable) if ok),
        covariance=_readonly(solution.covariance),
        correlation=_readonly(correlation),
        rank=analysis.rank,
        condition_number=analysis.condition_number,
        singular_values=_readonly(analysis.singular_values),
        history=solution.history,
        converged=solution.converged,
        variance_factor=solution.variance_factor,
        nominal_table=problem.nominal.table,
        corrected_table=robot.table,
        target_offsets=_readonly(offsets),
        residuals_before=_readonly(residual_before),
        residuals_after=_readonly(residual_after),
        pose_ids=problem.pose_ids,
        before=compute_metrics(pose_errors(residual_before)),
        after=compute_metrics(pose_errors(residual_after)),
    )
