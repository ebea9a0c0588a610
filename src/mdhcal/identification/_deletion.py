"""The outlier test's deletion quadratics of a block of poses, and the first round of the test taken in a pass.

For pose i with whitened residual rows e_i (3 S of them, S the spheres) refitted by the step
``s = M^-1 J^T r`` and leverage block ``H_ii = J_i M^-1 J_i^T``, the test needs
``q_i = e_i^T (I -+ H_ii)^-1 e_i`` (:func:`mdhcal.identification.robust.flag_outliers`). Here that is
taken for a block of poses from its Jacobian rows, in a closed form for one sphere (3 x 3), by LAPACK
for more.

The first round of the test, with every pose in the clean set, needs one pass over the Jacobian at the
solution. The solver's last pass is at the solution, but it cannot know ``M`` there before it has
summed it: :class:`FinalPassDeletion` takes the quadratics in that pass with the ``M`` and the step of
the point before, where the solver's step had already converged (it is taken only for a step whose
predicted decrease is within a few times the solver's tolerance). ``M`` and the step then differ from
those at the solution by the last step, some 1e-2 sigma in the column-scaled units: the statistics
by a relative 1e-6 or less, and the flags (at a per-pose level of some 1e-8) not at all.
"""

from __future__ import annotations

import weakref

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]

_LAST: list = [(lambda: None, None, None)]  # (weak reference to the problem, key, FirstRound)
# The first round is taken in the pass after a step whose predicted decrease of the cost is within this
# many times the solver's tolerance: the last step (converging quadratically, the one before predicts ~1e-5).
ROUND_FACTOR = 100.0


def quadratics(refit: Array, jac: Array, inverse: Array, sign: Array | float) -> Array:
    """``e_i^T (I + sign_i H_ii)^-1 e_i`` of each pose of a block, shape (B,).

    Args:
        refit: The refitted whitened residual rows e_i, shape (B, W) (W = 3 S).
        jac: The whitened Jacobian rows of the free parameters, shape (B W, F), pose-major.
        inverse: ``M^-1``, shape (F, F).
        sign: -1 for a pose in the fit (I - H), +1 for one predicted (I + H); shape (B,) or a scalar.
    """
    b, width = refit.shape
    f = jac.shape[1]
    mapped = (jac @ inverse).reshape(b, width, f)
    leverage = np.matmul(mapped, jac.reshape(b, width, f).transpose(0, 2, 1))  # (B, W, W)
    leverage *= np.reshape(sign, (-1, 1, 1))
    leverage += np.eye(width)
    if width != 3:
        return np.einsum("mr,mr->m", refit, np.linalg.solve(leverage, refit[..., None])[..., 0])
    return _quadratic_3(leverage, refit)


def _quadratic_3(c: Array, e: Array) -> Array:
    """``e^T C^-1 e`` for symmetric 3 x 3 matrices C (B, 3, 3) and vectors e (B, 3), by the adjugate."""
    a, b, d = c[:, 0, 0], c[:, 0, 1], c[:, 0, 2]
    g, h, k = c[:, 1, 1], c[:, 1, 2], c[:, 2, 2]
    m00, m01, m02 = g * k - h * h, d * h - b * k, b * h - d * g
    m11, m12, m22 = a * k - d * d, b * d - a * h, a * g - b * b
    determinant = a * m00 + b * m01 + d * m02
    x, y, z = e[:, 0], e[:, 1], e[:, 2]
    form = m00 * x * x + m11 * y * y + m22 * z * z + 2.0 * (m01 * x * y + m02 * x * z + m12 * y * z)
    return form / determinant


class FirstRound:
    """The first round of the outlier test with every pose clean, taken block by block in a solver's pass.

    Args:
        n_poses: M.
        free: The free parameters, shape (F,).
        normal: ``J^T J + P`` of the free parameters at the point before [whitened], shape (F, F).
        rhs: The predicted ``J^T r`` of the free parameters at the pass's point, shape (F,).
    """

    def __init__(self, n_poses: int, free: Array, normal: Array, rhs: Array) -> None:
        self.free = np.array(free, dtype=int)
        self.inverse = cholesky_inverse(normal)
        self.step = self.inverse @ rhs
        self.quadratic = np.empty(n_poses)  # q_i of each pose: (I - H) as every pose is in the fit
        self._rss: dict[int, float] = {}  # each block's, by its first pose: the blocks may come from two threads

    @property
    def rss(self) -> float:
        """The refitted residuals' sum of squares over the blocks seen, summed in the blocks' order."""
        return float(sum(self._rss[start] for start in sorted(self._rss)))

    def __call__(self, poses: slice, residual: Array, jac: Array) -> None:
        """One block of the pass: whitened residual rows (3 S B,) and Jacobian rows (3 S B, P), pose-major."""
        n = len(self.quadratic[poses])
        jac = jac[:, self.free]  # one row-major copy of the free columns
        refit = residual.reshape(n, -1) - (jac @ self.step).reshape(n, -1)
        self.quadratic[poses] = quadratics(refit, jac, self.inverse, -1.0)
        self._rss[poses.start or 0] = float(np.einsum("mr,mr->", refit, refit))

    def keep(self, problem, x: Array) -> None:
        """Remember the round for :func:`first_round` of ``problem`` at ``x`` (the pass's point)."""
        _LAST[0] = (weakref.ref(problem), np.asarray(x, dtype=float).tobytes(), self)


def one_pass_round(problem) -> bool:
    """Whether the test's first round can be taken in a pass: every sphere seen, no rotation rows."""
    return problem.orientation is None and bool(np.all(problem.visible))


def last_step_round(problem, free: Array, equations, moved: Array, step_model: tuple, tolerance: float):
    """The first round for the pass after a step that should be the last, else None.

    Args:
        problem: The identification problem.
        free: The free parameters, shape (F,).
        equations: The normal equations at the point before the step (:class:`._blocked.NormalEquations`).
        moved: The step [SI], shape (P,).
        step_model: The solver's normal matrix (F, F), gradient (F,) and step (F,) in its scaled units: the
            step's decrease of the cost predicted by the linear model is ``2 s.g - s.N s``.
        tolerance: The decrease of the cost below which the solver stops: a step that should be the last
            predicts a decrease within :data:`ROUND_FACTOR` times it.
    """
    normal, gradient, step = step_model
    if 2.0 * float(step @ gradient) - float(step @ normal @ step) > ROUND_FACTOR * tolerance:
        return None
    jtj = equations.normal[np.ix_(free, free)]
    prior = problem.prior_precision[np.ix_(free, free)]
    # J^T r at the point after the step, predicted by the linear model: J^T r - J^T J dx
    return FirstRound(len(problem.q), free, jtj + prior, equations.gradient[free] - jtj @ moved[free])


def first_round(problem, x: Array, free: Array) -> tuple[Array, float] | None:
    """The quadratics q_i (M,) and the RSS of the first round taken in the pass at ``x``, or None (then forgotten)."""
    problem_ref, key, found = _LAST[0]
    _LAST[0] = (lambda: None, None, None)
    if problem_ref() is not problem or key != np.asarray(x, dtype=float).tobytes():
        return None
    if not np.array_equal(found.free, free):
        return None
    return found.quadratic, found.rss


def cholesky_inverse(normal: Array) -> Array:
    """Inverse of the (F, F) normal matrix by its Cholesky factor; the pseudo-inverse if it is not positive definite."""
    try:
        inverse_lower = np.linalg.inv(np.linalg.cholesky(normal))
    except np.linalg.LinAlgError:
        return np.linalg.pinv(normal)
    return inverse_lower.T @ inverse_lower
