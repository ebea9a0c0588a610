"""The forward selection's screen: fold fits linearised at one fit on all poses, for any subset of columns."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np
import numpy.typing as npt

from ._bordered import bordered_solutions
from .folds import pooled_rmse
from .identifiability import RANK_RTOL
from .parameters import Parameter, ParameterSet
from .solvers import refine_start, solve

Array = npt.NDArray[np.float64]

SIGNIFICANT_GAIN = 2.0  # a forward step's gain in held-out squared error must exceed this many standard errors


def _least_norm_solution(gram: Array, rhs: Array) -> Array:
    """The least-norm least-squares solution (column-scaled units) from ``J^T J`` (F, F) and ``J^T b`` (F,).

    As ``numpy.linalg.lstsq(J / scale, b, rcond=RANK_RTOL)``: the singular values of the scaled ``J``
    are the square roots of the eigenvalues of its Gram matrix; those below ``RANK_RTOL`` times the
    largest are dropped (the round-off of the Gram matrix puts a null direction near 1e-8 of it).
    """
    diagonal = np.diag(gram)
    scale = np.sqrt(np.where(diagonal > 0.0, diagonal, 1.0))
    eigenvalues, vectors = np.linalg.eigh(gram / np.outer(scale, scale))
    singular = np.sqrt(np.clip(eigenvalues, 0.0, None))
    kept = singular > RANK_RTOL * singular.max(initial=0.0)
    projected = vectors[:, kept].T @ (rhs / scale)
    return (vectors[:, kept] @ (projected / eigenvalues[kept])) / scale


def _least_norm_solutions(gram: Array, rhs: Array) -> Array:
    """:func:`_least_norm_solution` of a stack: Gram matrices (R, F, F) and right-hand sides (R, F) -> (R, F).

    One batched eigendecomposition (the same LAPACK call per matrix as the single one), so a forward
    step ranks all its candidates at once.
    """
    diagonal = np.diagonal(gram, axis1=1, axis2=2)
    scale = np.sqrt(np.where(diagonal > 0.0, diagonal, 1.0))
    eigenvalues, vectors = np.linalg.eigh(gram / (scale[:, :, None] * scale[:, None, :]))
    singular = np.sqrt(np.clip(eigenvalues, 0.0, None))
    kept = singular > RANK_RTOL * singular.max(axis=1, initial=0.0)[:, None]
    projected = np.einsum("rki,rk->ri", vectors, rhs / scale)
    coefficients = np.where(kept, projected / np.where(kept, eigenvalues, 1.0), 0.0)
    return np.einsum("rki,ri->rk", vectors, coefficients) / scale


class LinearisedFolds:
    """Fold fits linearised at a fit on all poses: one least-squares problem per fold, for any subset of columns.

    With ``x`` the fit of some columns on all poses (:meth:`linearise`), ``J`` the
    Jacobian of all columns there and ``b = r(x) + J x``, a subset's fit on a
    training part is the least-squares solution of ``J_T[:, S] y = b_T`` (of
    least norm in column-scaled units: what the part cannot see stays at
    nominal, as in :func:`.solvers.solve`), and its held-out errors are
    ``b_H - J_H[:, S] y``. Exact when the
    model is linear in its parameters; used to rank the candidates of a forward
    selection step, linearised at the step's current model.
    """

    def __init__(self, problem, folds: Sequence[Array]) -> None:
        self._problem = refine_start(problem)
        self._names = self._problem.parameters.names
        pose_of_row, point_row = self._problem.row_poses  # a 6-DoF probe's rotation rows train, only points score
        self.folds = tuple(folds)
        self._held_out = [np.isin(pose_of_row, fold) for fold in folds]
        self._scored = [held & point_row for held in self._held_out]
        self._sigma = self._problem.row_sigma
        self._at: list[str] | None = None
        self._x: Array | None = None  # the last linearisation's fit [SI], shape (P,): the next one's start
        self._fits: dict[frozenset[str], Array] = {}  # the fit of each set of columns linearised at so far
        self._normals: dict[frozenset[str], list] = {}  # and the per-fold summaries there (some kB each)

    def linearise(self, at: ParameterSet) -> None:
        """Linearise at the fit of the columns ``at`` on all poses (the other columns at nominal).

        The fit starts from the last linearisation's (a forward step adds one column to it), which
        saves most of the solver's iterations; it converges to the same fit within the solver's tolerance.
        The fit of a set of columns is kept: the forward selections of several families, sharing one
        screen over all their columns, fit their common first steps once.
        """
        if self._at == at.names:
            return
        key = frozenset(at.names)
        self._at = at.names
        if key in self._normals:  # the families' selections come back to each other's points
            self._x, self._normal = self._fits[key], self._normals[key]
            return
        x = self._fits.get(key)
        if x is None:
            x = self._fit(at)
            self._fits[key] = x
        self._x = x
        residual, jac = self._problem.stacked(x)  # whitened by 1 / sigma
        self._problem.forget_evaluations()
        jac = np.array(jac)
        b = residual + jac @ x
        # Per fold, the training part's Gram matrix and right-hand side over all columns: a subset's fit is
        # then a small eigenproblem, not a least-squares solve of the training rows.
        self._normal = []
        for held, scored in zip(self._held_out, self._scored, strict=True):
            train = jac[~held]
            self._normal.append((train.T @ train, train.T @ b[~held], jac[scored], b[scored]))
        self._normals[key] = self._normal

    def _fit(self, at: ParameterSet) -> Array:
        """The fit [SI], shape (P,), of the columns ``at`` on all poses (the others at nominal)."""
        index = [self._names.index(name) for name in at.names]
        reduced = replace(
            self._problem,
            parameters=at,
            prior_mean=self._problem.prior_mean[index],
            prior_precision=self._problem.prior_precision[np.ix_(index, index)],
        )
        x = np.zeros(len(self._names))
        x[index] = solve(reduced, start=None if self._x is None else self._x[index]).values
        return x

    def errors(self, parameters: ParameterSet) -> Array:
        """Held-out sphere errors over all folds [m], shape (K, 3)."""
        if self._at is None:
            self.linearise(parameters)
        columns = [self._names.index(name) for name in parameters.names]
        out = []
        for scored, (gram, rhs, jac_held, b_held) in zip(self._scored, self._normal, strict=True):
            y = _least_norm_solution(gram[np.ix_(columns, columns)], rhs[columns])
            out.append(((b_held - jac_held[:, columns] @ y) * self._sigma[scored]).reshape(-1, 3))
        return np.vstack(out)

    def rmse(self, parameters: ParameterSet) -> float:
        """Comprehensive held-out RMSE [m] of ``parameters`` (:func:`.folds.pooled_rmse`, as the refits' CV RMSE)."""
        return pooled_rmse(self.errors(parameters))

    def screen(self, chosen: ParameterSet, remaining: Sequence[Parameter]) -> list[float]:
        """Linearised CV RMSE [m] of ``chosen`` plus each of ``remaining``, linearised at ``chosen``'s fit.

        All candidates at once, per fold: the chosen columns' factorisation bordered by each candidate
        (:func:`._bordered.bordered_solutions`), and one batched least-norm solve
        (:func:`_least_norm_solutions`) of the subsets the bordering cannot take exactly; the numbers
        of :meth:`rmse` of each, to round-off.
        """
        self.linearise(chosen)
        if not remaining:
            return []
        base = np.array([self._names.index(name) for name in chosen.names], dtype=int)
        columns = np.array([self._names.index(p.name) for p in remaining], dtype=int)
        squared, count = np.zeros(len(columns)), 0
        for held, (gram, rhs, jac_held, b_held) in zip(self._held_out, self._normal):
            y_base, y_own, exact = bordered_solutions(gram, rhs, base, columns)
            predicted = (jac_held[:, base] @ y_base).T + (jac_held[:, columns] * y_own).T  # (R, H)
            rest = np.flatnonzero(~exact)
            if len(rest):
                sets = np.column_stack([np.tile(base, (len(rest), 1)), columns[rest]])  # (r, k + 1)
                y = _least_norm_solutions(gram[sets[:, :, None], sets[:, None, :]], rhs[sets])
                predicted[rest] = np.einsum("hrk,rk->rh", jac_held[:, sets], y)
            squared += np.sum(((b_held[None, :] - predicted) * self._sigma[held]) ** 2, axis=1)
            count += int(held.sum()) // 3
        return [float(v) for v in np.sqrt(squared / max(count, 1))]

    def significant(self, chosen: ParameterSet, larger: ParameterSet, z: float = SIGNIFICANT_GAIN) -> bool:
        """Whether ``larger`` lowers the held-out squared errors more than ``z`` standard errors of the gain.

        A paired comparison, point by point: ``d_i = |e_i(chosen)|^2 - |e_i(larger)|^2``
        must have a mean above ``z`` times its standard error. A column that only fits
        noise lowers some held-out errors and raises others; picked as the best of many,
        its mean gain is rarely ``z = 2`` standard errors.
        """
        self.linearise(chosen)
        gain = np.sum(self.errors(chosen) ** 2, axis=1) - np.sum(self.errors(larger) ** 2, axis=1)
        if len(gain) < 2:
            return bool(np.mean(gain) > 0.0)
        return bool(np.mean(gain) > z * np.std(gain, ddof=1) / np.sqrt(len(gain)))
