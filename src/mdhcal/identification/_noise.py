"""The stated measurement sigma against the residuals: a chi-square test in both directions.

Under the stated sigma the whitened residual ``|r_w|^2`` of a linear fit is chi-square with
``K - F`` degrees of freedom. Too large (upper tail), the model misses an effect or the
sigma is too small: a warning, and a refusal beyond 100 sigmas (:mod:`.trust`). Too small
(lower tail), the sigma is too large, and that is not harmless: the damped solver's weak
prior on the kinematic errors (5 mm, 5 mrad) then weighs as much as the data and pulls the
errors towards zero (a 5 mm sigma on 0.01 mm data leaves 13 times the residuals).

The sigma is then estimated from the residuals, not refused: the data hold the geometry,
only their stated accuracy is wrong. The fit is repeated with every sigma scaled by the
residuals' ratio until the ratio settles (a biased fit leaves larger residuals, so a few
rounds), and the result says so (:attr:`IdentificationResult.noise_scale`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ._blocked import normal_equations
from ._uncertainty import observation_norms
from .problem import IdentificationProblem
from .robust import robust_scale

CHI2_ALPHA = 1e-4  # a tail probability below this rejects the stated sigma
LOW_RATIO = 0.5  # and the residuals below this many sigmas: the sigma is too large by more than twice
_ROUNDS = 6  # re-fits at most, each with the sigma the last one's residuals show
NOISE_FLOOR = 1e-7  # [m] the smallest noise estimated (0.1 um, below any tracker): exact data stay as they are


def chi_square_tails(chi2: float, dof: int) -> tuple[float, float]:
    """P(X <= chi2) and P(X >= chi2) for X chi-square with ``dof`` degrees of freedom."""
    from scipy.stats import chi2 as distribution

    return float(distribution.cdf(chi2, dof)), float(distribution.sf(chi2, dof))


def sigma_too_large(ratio: float, dof: int) -> bool:
    """Whether residuals of ``ratio`` sigmas (per axis, dof-corrected) show a stated sigma far too large."""
    if not (np.isfinite(ratio) and dof > 0 and ratio < LOW_RATIO):
        return False
    return chi_square_tails(ratio**2 * dof, dof)[0] < CHI2_ALPHA


def with_estimated_noise(problem: IdentificationProblem, fit, ratio_of) -> tuple[IdentificationProblem, object, float]:
    """Re-fit with the sigma the residuals show while the stated one is far too large.

    Args:
        problem: The problem as stated.
        fit: ``problem -> solution``.
        ratio_of: ``(problem, solution) -> (ratio [sigmas], dof)``.

    Returns:
        The problem solved last, its solution and the noise scale (estimated / stated sigma, 1 when kept).
    """
    solution = fit(problem)
    ratio, dof = ratio_of(problem, solution)
    scale = 1.0
    for _ in range(_ROUNDS):
        if not sigma_too_large(ratio, dof) and not (scale < 1.0 and abs(ratio - 1.0) > 0.05):
            break
        step = max(ratio, NOISE_FLOOR / float(np.median(problem.sigma)))
        if step > 0.99:  # at the floor: the residuals are the data's rounding, nothing to estimate
            break
        scale *= step
        problem = replace(problem, sigma=problem.sigma * step)
        solution = fit(problem)
        ratio, dof = ratio_of(problem, solution)
    return problem, solution, scale


def noise_warning(ratio: float, scale: float) -> str:
    """The warning of a fit that used the residuals' noise instead of a far too large stated sigma."""
    return (
        f"the residuals are {ratio:.3g} times the stated measurement sigma (chi-square, P < {CHI2_ALPHA:g}): the "
        f"sigma is too large, so the fit used the noise the residuals show (the stated sigma times {scale:.3g}) to "
        "keep the prior from biasing it; state the tracker's sigma"
    )


def sigma_ratio(problem: IdentificationProblem, solution, loss: str) -> float:
    """Residual RMS per axis in sigmas, ``sqrt(|r_w|^2 / (K - F))`` (linear loss), or the median-based scale of a
    robust loss: the one figure the refusal, the warning and the JSON use."""
    if loss != "linear":
        return robust_scale(observation_norms(problem, solution.values)[problem.visible])
    equations = normal_equations(problem, solution.values)  # block by block: O(P^2) memory beyond the data
    rows = equations.rows
    return float(np.sqrt(equations.cost / max(rows - len(solution.free), 1))) if rows else float("nan")
