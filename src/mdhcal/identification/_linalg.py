"""Small dense linear algebra on numpy's LAPACK: positive-definite solves and the R of a QR.

The solvers work on P x P normal matrices (P is some tens) and on the R factor
of a few-thousand-row block of the Jacobian. numpy's LAPACK does these as well
as ``scipy.linalg`` (the same Cholesky and Householder QR), and importing
``scipy.linalg`` takes about 0.3 s, longer than identifying 50 poses takes
(its array-API layer imports ``numpy.f2py`` and ``numpy.testing``). scipy stays
where it has the tool: least-squares solvers, pivoted QR, rotations.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]

QR_ROWS = 4096  # rows of a slice in :func:`tall_triangular_r`


def solve_positive(matrix: Array, rhs: Array) -> Array:
    """``matrix^-1 rhs`` for a symmetric positive-definite ``matrix`` (P, P), by its Cholesky factor.

    As ``scipy.linalg.solve(matrix, rhs, assume_a="pos")``: the factor ``L L^T`` and two
    solves by numpy's LAPACK with its triangles.

    Args:
        matrix: Symmetric positive definite, shape (P, P) (its lower triangle is read).
        rhs: Right-hand side, shape (P,) or (P, K).

    Returns:
        The solution, shaped like ``rhs``.

    Raises:
        numpy.linalg.LinAlgError: when ``matrix`` is not positive definite in floating point.
    """
    lower = np.linalg.cholesky(np.asarray(matrix, dtype=float))  # raises when not positive definite
    return np.linalg.solve(lower.T, np.linalg.solve(lower, np.asarray(rhs, dtype=float)))


def inverse_positive(matrix: Array) -> Array:
    """The inverse (P, P) of a symmetric positive-definite matrix, by its Cholesky factor.

    Raises:
        numpy.linalg.LinAlgError: when ``matrix`` is not positive definite in floating point.
    """
    return solve_positive(matrix, np.eye(len(matrix)))


def triangular_r(matrix: Array) -> Array:
    """The upper-triangular R (min(N, P), P) of the Householder QR ``matrix = Q R`` of an (N, P) matrix."""
    return np.linalg.qr(matrix, mode="r")


def tall_triangular_r(matrix: Array) -> Array:
    """:func:`triangular_r` of a tall matrix, by slices: the R of each slice of :data:`QR_ROWS` rows (one
    batched LAPACK call), then the R of those stacked (TSQR). The same R up to its rows' signs and round-off;
    for a few tens of columns LAPACK's QR is unblocked, and a slice that stays in the cache takes half the time
    (24,576 x 25: 17 ms at once, 8.6 ms in slices of 4,096)."""
    n, p = matrix.shape
    k = n // QR_ROWS
    if k < 2 or QR_ROWS < 2 * p:
        return triangular_r(matrix)
    parts = [np.linalg.qr(matrix[: k * QR_ROWS].reshape(k, QR_ROWS, p), mode="r").reshape(-1, p)]
    if n > k * QR_ROWS:
        parts.append(triangular_r(matrix[k * QR_ROWS :]))
    return triangular_r(np.vstack(parts))
