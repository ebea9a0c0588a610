"""What the data can determine: rank, condition number, null space, base set.

Everything here is found numerically from the column-scaled identification
Jacobian (SVD and QR with column pivoting), never from a list: which MD-H
errors a position-only data set cannot separate depends on the geometry and
on where the target sphere sits on the flange (see the paper notes, item 4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]

RANK_RTOL = 1e-7  # singular values below RANK_RTOL * s_max count as zero
_ZERO_COLUMN = 1e-12  # [m per unit] a column that moves no point at all


@dataclass(frozen=True)
class Identifiability:
    """Rank analysis of a scaled Jacobian.

    Attributes:
        names: Parameter names, one per column.
        singular_values: Of the scaled Jacobian, descending, shape (P,).
        rank: Numerical rank.
        condition_number: s_max / s_min over the first ``rank`` singular values.
        base: Indices of a maximal independent column set (QR pivots), ascending.
        held: Indices held at nominal (the complement of ``base``).
        null_space: Directions the data cannot see, in scaled coordinates, shape (P, P - rank).
        individually_identifiable: (P,) bool, True where the unit vector is
            orthogonal to the null space (the parameter alone is determined).
    """

    names: tuple[str, ...]
    singular_values: Array
    rank: int
    condition_number: float
    base: tuple[int, ...]
    held: tuple[int, ...]
    null_space: Array
    individually_identifiable: Array
    to_display: Array

    def combinations(self, threshold: float = 0.05) -> list[str]:
        """Each unidentifiable direction as a readable combination, e.g. ``'dd3 - dd2'``.

        Moving the parameters along such a direction (coefficients in mm and
        deg) changes no measured point. The null space is rotated so that each
        direction holds one held parameter with coefficient 1, followed by the
        base parameters that absorb it.
        """
        if self.null_space.shape[1] == 0:
            return []
        basis = _echelon(self.null_space, self.held) * self.to_display[:, None]
        out = []
        for held, vector in zip(self.held, basis.T):
            vector = vector / vector[held]
            order = [held] + [int(i) for i in np.argsort(-np.abs(vector)) if i != held]
            terms = [(self.names[i], vector[i]) for i in order if abs(vector[i]) > threshold]
            out.append(_format_combination(terms))
        return out


def analyse(
    jacobian_scaled: Array,
    names: list[str] | tuple[str, ...],
    rtol: float = RANK_RTOL,
    to_display: Array | None = None,
    priority: tuple[int, ...] = (),
) -> Identifiability:
    """Rank, null space and a base parameter set of a column-scaled Jacobian.

    Args:
        jacobian_scaled: Shape (K, P), columns of comparable size (unit norm,
            or zero for a parameter that moves nothing).
        names: Parameter names, length P.
        rtol: Relative singular-value threshold of the numerical rank.
        to_display: Factor from scaled coordinates to display units (mm, deg)
            per column, for :meth:`Identifiability.combinations`.
        priority: Columns to keep in the base set before any other (e.g. the
            tracker-to-base transform, so that dtheta1 and dd1 are held instead).
    """
    _, singular, vt = np.linalg.svd(jacobian_scaled, full_matrices=False)
    p = jacobian_scaled.shape[1]
    s_full = np.zeros(p)
    s_full[: len(singular)] = singular
    s_max = s_full[0] if p else 0.0
    rank = int(np.count_nonzero(s_full > rtol * s_max)) if s_max > _ZERO_COLUMN else 0
    null_space = vt[rank:].T
    base = tuple(sorted(_base_columns(jacobian_scaled, rank, rtol * s_max, priority)))
    held = tuple(sorted(set(range(p)) - set(base)))
    leak = np.linalg.norm(null_space, axis=1) if null_space.size else np.zeros(p)
    condition = float(s_full[0] / s_full[rank - 1]) if rank else float("inf")
    return Identifiability(
        names=tuple(names),
        singular_values=s_full,
        rank=rank,
        condition_number=condition,
        base=base,
        held=held,
        null_space=null_space,
        individually_identifiable=leak < 1e-6,
        to_display=np.ones(p) if to_display is None else np.asarray(to_display, dtype=float),
    )


def _base_columns(jac: Array, rank: int, tol: float, priority: tuple[int, ...]) -> list[int]:
    """A maximal independent column set: ``priority`` columns first, then QR pivots."""
    import scipy.linalg

    chosen: list[int] = []
    basis = np.zeros((jac.shape[0], 0))
    for i in priority:  # Gram-Schmidt over the preferred columns
        residual = jac[:, i] - basis @ (basis.T @ jac[:, i])
        norm = np.linalg.norm(residual)
        if norm > tol:
            chosen.append(int(i))
            basis = np.column_stack([basis, residual / norm])
    rest = [i for i in range(jac.shape[1]) if i not in chosen]
    projected = jac[:, rest] - basis @ (basis.T @ jac[:, rest])
    _, _, pivots = scipy.linalg.qr(projected, mode="economic", pivoting=True)
    chosen += [rest[int(k)] for k in pivots[: rank - len(chosen)]]
    return chosen


def _echelon(null_space: Array, held: tuple[int, ...]) -> Array:
    """Null-space basis B with B[held] = I (each direction owns one held parameter)."""
    block = null_space[list(held)]  # (P - rank, P - rank), invertible for a QR base set
    try:
        return null_space @ np.linalg.inv(block)
    except np.linalg.LinAlgError:
        return null_space


def _format_combination(terms: list[tuple[str, float]]) -> str:
    if len(terms) == 1:
        return f"{terms[0][0]} (no effect on the measured points)"
    text = ""
    for k, (name, coef) in enumerate(terms):
        sign = "-" if coef < 0 else "+"
        magnitude = abs(coef)
        piece = name if abs(magnitude - 1.0) < 1e-3 else f"{magnitude:.3g} {name}"
        text += (f"-{piece}" if sign == "-" else piece) if k == 0 else f" {sign} {piece}"
    return text
