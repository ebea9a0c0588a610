"""The uncertainty of a solution: the posterior covariance of the free parameters and the variance factor.

``(J^T W J + P)^-1`` at the solution, scaled by the a-posteriori variance
factor, by the robust scale of the residuals for a robust loss, or by 1 when
the stated sigma is trusted.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..exceptions import IdentificationError
from ._blocked import normal_equations
from ._linalg import inverse_positive
from .problem import IdentificationProblem
from .robust import robust_scale

Array = npt.NDArray[np.float64]


def posterior_covariance(
    problem: IdentificationProblem, x: Array, free: Array, weights: Array, robust: bool, known_sigma: bool
) -> tuple[Array, float]:
    """The covariance of the free parameters [SI^2], shape (F, F), and the variance factor.

    Args:
        problem: The identification problem.
        x: The solution [SI], shape (P,).
        free: Indices of the free parameters, shape (F,).
        weights: Observation weights of the fit, shape (M, S) (all 1 for a linear loss).
        robust: The fit used a robust loss: the noise level is the robust scale of the residuals.
        known_sigma: Trust the stated measurement sigma (variance factor 1).
    """
    covariance, factor = _covariance(problem, x, free, weights)
    if known_sigma:
        return covariance / factor, 1.0
    if robust:
        # The weighted residuals of down-weighted outliers still inflate |r_w|^2;
        # the noise level of a robust fit is the robust scale of the residuals.
        scale = robust_scale(observation_norms(problem, x)[problem.visible]) ** 2
        dof_correction = problem.n_equations / max(problem.n_equations - len(free), 1)
        return covariance * (scale * dof_correction / factor), scale * dof_correction
    return covariance, factor


def observation_norms(problem: IdentificationProblem, x: Array) -> Array:
    """Whitened residual norm per pose and sphere, shape (M, S); NaN where not seen."""
    return np.linalg.norm(problem.residuals(x), axis=2) / problem.sigma


def normal_inverse(normal: Array) -> Array:
    """Inverse of the normal matrix (F, F): by Cholesky where it is positive definite, the usual case.

    A 25 x 25 Cholesky solve takes a few tens of microseconds; an LU inverse
    (``scipy.linalg.inv``) took 50-150 ms now and then on a loaded machine (OpenBLAS
    threads), so it is left for a matrix that Cholesky rejects, where it decides
    whether the matrix is singular.

    Raises:
        IdentificationError: when the matrix is singular.
    """
    try:
        return inverse_positive(normal)
    except np.linalg.LinAlgError:  # not positive definite in floating point
        try:
            return np.linalg.inv(normal)
        except np.linalg.LinAlgError as err:
            raise IdentificationError("normal matrix is singular at the solution", parameters=len(normal)) from err


def _covariance(problem: IdentificationProblem, x: Array, free: Array, weights: Array) -> tuple[Array, float]:
    """Posterior covariance of the free parameters [SI^2], and the variance factor.

    ``(J^T W J + P)^-1`` scaled by the a-posteriori variance factor
    ``|r_w|^2 / (K - F)``, so that a noise larger than the stated sigma widens
    the standard deviations instead of hiding.
    """
    equations = normal_equations(problem, x, weights)
    normal = equations.normal[np.ix_(free, free)] + problem.prior_precision[np.ix_(free, free)]
    dof = max(equations.rows - len(free), 1)
    factor = equations.cost / dof
    return normal_inverse(normal) * factor, factor
