"""A forward step's subsets ``chosen + one column``, solved by bordering the chosen columns' factorisation.

Private to :mod:`mdhcal.identification._linearised_folds`. With ``A`` the column-scaled Gram matrix of
the chosen columns (one eigendecomposition per fold and step), ``b`` a candidate's scaled column of
the Gram matrix and ``d`` its diagonal (1), the bordered matrix ``B = [[A, b], [b^T, d]]`` is solved
through the Schur complement ``s = d - b^T A^-1 b``: O(k^2) per candidate instead of an O(k^3)
eigendecomposition. That is the least-norm solution of :func:`._linearised_folds._least_norm_solution`
exactly when ``B`` keeps all its singular values; a candidate is solved so only when a lower bound
on ``B``'s smallest eigenvalue,

    1 / lambda_min(B) <= 1 / lambda_min(A) + (1 + |A^-1 b|^2) / s,

clears the rank threshold by a wide margin (``lambda_max(B) <= lambda_max(A) + d`` bounds the other
end). The others (a column the chosen ones nearly hold) are left to the eigendecomposition.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .identifiability import RANK_RTOL

Array = npt.NDArray[np.float64]

_MARGIN = 1e4  # the bound must clear the rank threshold (on eigenvalues) by this factor


def bordered_solutions(gram: Array, rhs: Array, base: Array, candidates: Array) -> tuple[Array, Array, Array]:
    """Least-squares solutions of the sets ``base + [c]`` for each candidate column ``c``.

    Args:
        gram: ``J^T J`` of all columns, shape (P, P).
        rhs: ``J^T b``, shape (P,).
        base: The chosen columns, shape (k,) int.
        candidates: The candidate columns, shape (R,) int, none in ``base``.

    Returns:
        ``(y_base, y_candidate, exact)``: the base columns' values per candidate, shape (k, R), the
        candidate's own, shape (R,) (unscaled units of ``gram``), and where the bordering is exact
        (all singular values kept), shape (R,) bool; the values are 0 elsewhere.
    """
    diagonal = np.diag(gram)
    scale = np.sqrt(np.where(diagonal > 0.0, diagonal, 1.0))
    s_base, s_cand = scale[base], scale[candidates]
    a = gram[np.ix_(base, base)] / np.outer(s_base, s_base)
    border = gram[np.ix_(base, candidates)] / np.outer(s_base, s_cand)  # (k, R)
    corner = diagonal[candidates] / s_cand**2  # (R,): 1, or 0 for a column that moves nothing
    eigenvalues, vectors = np.linalg.eigh(a)
    smallest, largest = eigenvalues[0], eigenvalues[-1]
    if smallest <= 0.0:
        return np.zeros((len(base), len(candidates))), np.zeros(len(candidates)), np.zeros(len(candidates), bool)
    inverse = (vectors / eigenvalues) @ vectors.T
    solved = inverse @ border  # A^-1 b, (k, R)
    schur = corner - np.sum(border * solved, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = 1.0 / (1.0 / smallest + (1.0 + np.sum(solved**2, axis=0)) / schur)
    exact = (schur > 0.0) & (bound > _MARGIN * RANK_RTOL**2 * (largest + corner))
    r_base, r_cand = rhs[base] / s_base, rhs[candidates] / s_cand
    w = inverse @ r_base
    own = np.where(exact, (r_cand - border.T @ w) / np.where(exact, schur, 1.0), 0.0)
    others = np.where(exact[None, :], w[:, None] - solved * own[None, :], 0.0)
    return others / s_base[:, None], own / s_cand, exact
