"""What the data can determine: rank, condition number, null space, base set.

Everything here is found numerically from the column-scaled identification
Jacobian, or the R of its QR factorisation, which has the same singular
values, right singular vectors and column inner products at P x P (SVD and
QR with column pivoting), never from a list: which MD-H
errors a position-only data set cannot separate depends on the geometry and
on where the target sphere sits on the flange (see the paper notes, item 4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .._arrays import read_only

Array = npt.NDArray[np.float64]

RANK_RTOL = 1e-7  # singular values below RANK_RTOL * s_max count as zero
_ZERO_COLUMN = 1e-12  # [m per unit] a column that moves no point at all
# A parameter takes part in a direction when its scaled coefficient is above this
# fraction of the largest one (columns have unit norm, so what is left out moves
# the points by less than this, relatively).
_INVOLVED_RTOL = 1e-9
DISPLAY_THRESHOLD = 0.05  # [mm or deg per mm or deg] smaller coefficients are left out of the text
_UNIT_COEFFICIENT_RTOL = 1e-3  # a coefficient this close to 1 is written without it ("+ dd2", not "+ 1 dd2")
# Column norms this close count as equal in the pivoting of the base set, and the tie goes to the first in
# the parameter order: at the first step (every scaled column has unit norm), and between equal columns
# (dd2 and dd3 of parallel axes: dd2 joins the base, dd3 is held). A LAPACK pivoted QR decided such ties
# by round-off, which differs between J and its R.
_TIE_RTOL = 1e-10


@dataclass(frozen=True, eq=False)
class UnidentifiableDirection:
    """A direction in parameter space that changes no measured point.

    Moving the parameters by ``t * coefficients`` (any small ``t``) leaves every
    measured point where it was, to first order: ``J @ vector(names) = 0`` for
    the identification Jacobian ``J`` [m per SI unit]. The first name is the
    parameter held at nominal for this direction (coefficient 1); the others
    are the base parameters that absorb it, by decreasing size in mm and deg.

    Attributes:
        names: Parameters taking part, the held one first, length D.
        coefficients: Per name [SI per SI unit of the held parameter], read-only,
            shape (D,); ``coefficients[0] == 1``.
        to_display: SI -> display (mm, deg) factor per name, read-only, shape (D,).
    """

    names: tuple[str, ...]
    coefficients: Array
    to_display: Array

    def __post_init__(self) -> None:
        object.__setattr__(self, "names", tuple(self.names))
        object.__setattr__(self, "coefficients", read_only(self.coefficients))
        object.__setattr__(self, "to_display", read_only(self.to_display))
        if (
            not self.names
            or self.coefficients.shape != (len(self.names),)
            or self.to_display.shape != (len(self.names),)
        ):
            raise ValueError(
                f"a direction needs one coefficient and one display factor per name, got {len(self.names)} names, "
                f"coefficients of shape {self.coefficients.shape}, display factors of shape {self.to_display.shape}"
            )

    @property
    def held(self) -> str:
        """The parameter held at nominal for this direction."""
        return self.names[0]

    def vector(self, names: tuple[str, ...] | list[str]) -> Array:
        """The direction over a full parameter list [SI], zero for parameters not taking part, shape (P,)."""
        out = np.zeros(len(names))
        index = {name: k for k, name in enumerate(names)}
        for name, value in zip(self.names, self.coefficients):
            out[index[name]] = value
        return out

    def display_coefficients(self) -> Array:
        """Coefficients in display units (mm, deg) per mm or deg of the held parameter, shape (D,)."""
        return self.coefficients * self.to_display / self.to_display[0]

    def terms(self, threshold: float = DISPLAY_THRESHOLD) -> tuple[tuple[str, float], ...]:
        """(name, display coefficient) of the held parameter and of those above ``threshold`` (mm, deg)."""
        display = self.display_coefficients()
        return tuple(
            (name, float(c)) for k, (name, c) in enumerate(zip(self.names, display)) if k == 0 or abs(c) > threshold
        )

    def format(self, threshold: float = DISPLAY_THRESHOLD) -> str:
        """Readable text, e.g. ``'dd3 - dd2'`` or ``'dtheta6 + 0.698 da6 + 0.6 dalpha6 - 0.419 dd6'`` (mm, deg)."""
        return _format_combination(list(self.terms(threshold)))

    def __str__(self) -> str:
        return self.format()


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
        to_display: Factor from scaled coordinates to display units (mm, deg), shape (P,).
        scale: Column norms the Jacobian was divided by [m per SI unit], shape (P,):
            a value in scaled coordinates is ``scale`` times its SI value.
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
    scale: Array

    def directions(self) -> tuple[UnidentifiableDirection, ...]:
        """The unidentifiable directions, one per held parameter.

        The null space is rotated so that each direction holds one held
        parameter with coefficient 1, followed by the base parameters that
        absorb it. Moving the parameters along such a direction changes no
        measured point.
        """
        if self.null_space.shape[1] == 0:
            return ()
        basis = _echelon(self.null_space, self.held)  # scaled coordinates, shape (P, P - rank)
        out = []
        for held, vector in zip(self.held, basis.T):
            vector = vector / vector[held]
            involved = np.abs(vector) > _INVOLVED_RTOL * np.abs(vector).max()
            display = vector * self.to_display
            order = [held] + [int(i) for i in np.argsort(-np.abs(display)) if i != held and involved[i]]
            si = vector[order] / self.scale[order]
            out.append(
                UnidentifiableDirection(
                    names=tuple(self.names[i] for i in order),
                    coefficients=si / si[0],
                    to_display=self.to_display[order] * self.scale[order],
                )
            )
        return tuple(out)


def analyse(
    jacobian_scaled: Array,
    names: list[str] | tuple[str, ...],
    rtol: float = RANK_RTOL,
    to_display: Array | None = None,
    priority: tuple[int, ...] = (),
    scale: Array | None = None,
) -> Identifiability:
    """Rank, null space and a base parameter set of a column-scaled Jacobian.

    Args:
        jacobian_scaled: Shape (K, P), columns of comparable size (unit norm,
            or zero for a parameter that moves nothing).
        names: Parameter names, length P.
        rtol: Relative singular-value threshold of the numerical rank.
        to_display: Factor from scaled coordinates to display units (mm, deg)
            per column, for :meth:`Identifiability.directions` (default 1).
        priority: Columns to keep in the base set before any other (e.g. the
            tracker-to-base transform, so that dtheta1 and dd1 are held instead).
        scale: The positive factors the columns were divided by [m per SI unit],
            shape (P,), so that the directions are given in SI (default 1).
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
        scale=np.ones(p) if scale is None else np.asarray(scale, dtype=float),
    )


def _base_columns(jac: Array, rank: int, tol: float, priority: tuple[int, ...]) -> list[int]:
    """A maximal independent column set: ``priority`` columns first, then QR pivots (:func:`_pivots`).

    ``jac`` is the scaled Jacobian or its R factor: the same inner products, so the same columns.
    """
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
    chosen += [rest[int(k)] for k in _pivots(projected, rank - len(chosen))]
    return chosen


def _pivots(matrix: Array, count: int) -> list[int]:
    """The first ``count`` column pivots of a QR of ``matrix``: the largest residual norm first, ties
    (norms equal to ``_TIE_RTOL``) by the parameter order (see ``_TIE_RTOL``), so that the choice is the
    same whichever factorisation (J or its R) the matrix comes from."""
    residual = np.array(matrix, dtype=float)
    out: list[int] = []
    for _ in range(max(count, 0)):
        norms = np.linalg.norm(residual, axis=0)
        norms[out] = -1.0
        best = int(np.flatnonzero(norms >= norms.max() * (1.0 - _TIE_RTOL))[0])
        out.append(best)
        axis = residual[:, best] / norms[best]
        residual -= np.outer(axis, axis @ residual)
        residual -= np.outer(axis, axis @ residual)  # twice is enough (Gram-Schmidt re-orthogonalised)
    return out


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
        piece = name if abs(magnitude - 1.0) < _UNIT_COEFFICIENT_RTOL else f"{magnitude:.3g} {name}"
        text += (f"-{piece}" if sign == "-" else piece) if k == 0 else f" {sign} {piece}"
    return text
