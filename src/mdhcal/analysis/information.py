"""What a pool of candidate poses tells about the parameters: Jacobian blocks, scale, scores.

:func:`pool_information` linearises the pool once: each candidate's block of
the identification Jacobian over the identifiable parameters, its columns
divided by a fixed scale. :class:`PoolInformation` scores any subset of the
pool by the D index (log det of the information matrix) and O1 (Borm & Menq),
as :func:`mdhcal.analysis.planning.plan_poses` reports them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .._arrays import read_only
from ..identification.identifiability import analyse
from ..identification.jacobian import identification_jacobian
from ..identification.parameters import BASE, TARGET, ParameterSet
from ..model.robot import MdhRobot

Array = npt.NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class PoolInformation:
    """The pool's scaled Jacobian blocks over the identifiable parameters.

    Attributes:
        parameters: The identifiable parameters (the columns), F of them.
        held: Names the pool cannot separate (held at nominal, not scored).
        scale: Fixed column scale: RMS over the pool poses of each column's
            3S-row block [m per SI unit], shape (F,). A scaled column then has a
            mean squared norm of 1 per pose, whatever the pool size.
        blocks: Scaled Jacobian of each candidate, read-only, shape (K, 3S, F).
    """

    parameters: ParameterSet
    held: tuple[str, ...]
    scale: Array
    blocks: Array

    def scores(self, indices: npt.ArrayLike) -> dict[str, float]:
        """``log_det``, ``o1`` and ``condition_number`` of the poses ``indices``.

        See :func:`mdhcal.analysis.planning.plan_poses` for the indices.
        """
        indices = np.asarray(indices, dtype=int)
        rows = self.blocks[indices].reshape(-1, self.blocks.shape[2])
        singular = np.linalg.svd(rows, compute_uv=False)
        f = self.blocks.shape[2]
        if len(singular) < f or singular[-1] <= 0.0:
            return {"log_det": -np.inf, "o1": 0.0, "condition_number": np.inf}
        log_det = float(2.0 * np.sum(np.log(singular)))
        return {
            "log_det": log_det,
            "o1": o1_index(log_det, f, len(indices)),
            "condition_number": float(singular[0] / singular[-1]),
        }


def o1_index(log_det: float, n_parameters: int, n_poses: int) -> float:
    """O1 (Borm & Menq 1991) from the D index: exp(log det / (2 F)) / sqrt(n), F parameters, n poses."""
    return float(np.exp(log_det / (2.0 * n_parameters)) / np.sqrt(n_poses))


def pool_information(
    robot: MdhRobot,
    pool: npt.ArrayLike,
    *,
    parameters: ParameterSet | None = None,
    target_offsets: npt.ArrayLike | None = None,
) -> PoolInformation:
    """Linearise the pool once: Jacobian blocks, fixed scale, identifiable set.

    The rank analysis (:func:`mdhcal.identification.identifiability.analyse`, base and target
    groups kept first, as the solver does) runs on the whole pool's
    column-scaled Jacobian; the held parameters are dropped.

    Args:
        robot: The nominal robot.
        pool: Candidate joint values [rad], shape (K, N).
        parameters: Columns; default ``ParameterSet.kinematic(robot.table)``.
            Kinematic, target and base groups are supported.
        target_offsets: Sphere centres in the flange [m], shape (S, 3); default
            ``robot.target_offset``.
    """
    parameters = ParameterSet.kinematic(robot.table) if parameters is None else parameters
    offsets = (
        robot.target_offset[None, :] if target_offsets is None else np.asarray(target_offsets, float).reshape(-1, 3)
    )
    pool = np.asarray(pool, dtype=float)
    jac = _pool_jacobian(robot, pool, parameters, offsets)  # (K, 3S, P)
    scale = np.sqrt(np.mean(np.sum(jac**2, axis=1), axis=0))
    safe = np.where(scale > 1e-12 * max(scale.max(initial=0.0), 1e-300), scale, 1.0)
    priority = tuple(int(i) for g in (BASE, TARGET) for i in parameters.group_indices(g))
    analysis = analyse(jac.reshape(-1, len(parameters)) / safe, parameters.names, priority=priority)
    base = list(analysis.base)
    return PoolInformation(
        parameters=ParameterSet(tuple(parameters.parameters[i] for i in base)),
        held=tuple(parameters.names[i] for i in analysis.held),
        scale=read_only(safe[base]),
        blocks=read_only(jac[:, :, base] / safe[base]),
    )


def _pool_jacobian(robot: MdhRobot, pool: Array, parameters: ParameterSet, offsets: Array) -> Array:
    """d(points)/dx for every candidate, shape (K, 3S, P); base columns act on the model points."""
    others = ParameterSet(tuple(p for p in parameters if p.group != BASE))
    points, jac_others = identification_jacobian(robot, pool, others, offsets)  # (K, S, 3, P')
    jac = np.zeros(points.shape + (len(parameters),))
    jac[..., [p.group != BASE for p in parameters]] = jac_others
    for k in parameters.group_indices(BASE):
        kind = parameters.parameters[k].kind
        axis = np.eye(3)["xyz".index(kind[1])]
        jac[..., k] = axis if kind[0] == "t" else np.cross(axis, points)
    return jac.reshape(len(pool), -1, len(parameters))
