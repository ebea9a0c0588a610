"""The predicted error at the working poses: the test-pose criterion (Klimchik et al.) and its greedy search.

After identifying on the poses X with tracker noise sigma, the parameter error has the covariance
Sigma(X) = sigma^2 (J_X^T J_X + sigma^2 P)^-1 (P the identification's prior information, Eq. (9)).
The calibrated model then misses a working pose by J_W dx, so the expected validation RMSE at the M_W
working poses is::

    rmse(X) = sqrt(trace(J_W Sigma(X) J_W^T) / (3 M_W)) = sigma sqrt(trace(G M^-1)),
    G = J_W^T J_W / (3 M_W),  M = J_X^T J_X + sigma^2 P.

J_X has every column the identification estimates (:func:`mdhcal.analysis.information.pool_information`:
kinematic, tracker registration, sphere offsets). J_W has the kinematic columns and those of the
first sphere's offset (the point the working poses are judged at, as validation judges them); the
registration columns are zero: they move the measurements, not the arm. So Sigma's registration
block is a nuisance, and its correlation with the kinematic errors still counts, through M^-1.

Adding a pose with the (R, F) block A changes M^-1 by the Woodbury identity (a rank-R update,
R = 3 spheres); with C = A M^-1 A^T and D = A M^-1 G M^-1 A^T its gain is
trace(G M^-1) - trace(G M'^-1) = trace((I + C)^-1 D), scored for the whole pool at once.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..exceptions import IdentificationError
from ..identification.jacobian import identification_jacobian
from ..identification.parameters import KINEMATIC, TARGET, ParameterSet
from ..model.robot import MdhRobot
from .information import PoolInformation

Array = npt.NDArray[np.float64]

GREEDY_RIDGE = 1e-6  # added to M (scaled units) of columns without a prior while it is rank deficient
_EXCHANGE_TOL = 1e-4  # least relative fall of trace(G M^-1) (the squared RMSE) of an accepted exchange
# Exchange passes of plan_poses: on 50 of 2000 poses the greedy start predicted 0.5 % more than 20 passes,
# 1 pass 0.2 %, 3 passes 0.05 %; each pass scores the pool once per planned pose.
EXCHANGE_PASSES = 3
_REFRESH = 25  # Woodbury updates between two fresh Cholesky inverses


@dataclass(frozen=True, eq=False)
class WorkingCriterion:
    """What the expected validation RMSE needs, in the pool's scaled columns.

    Attributes:
        gram: G = J_W^T J_W / (3 M_W), shape (F, F).
        ridge: sigma^2 P, the prior of each column in scaled units, shape (F,) (0 without a prior).
        sigma: Tracker noise per axis [m].
    """

    gram: Array
    ridge: Array
    sigma: float

    def rmse(self, information: Array) -> float:
        """sigma sqrt(trace(G M^-1)) [m] for the information J_X^T J_X (scaled), shape (F, F).

        Raises:
            IdentificationError: when M is singular (the poses cannot separate the parameters).
        """
        return self.sigma * float(np.sqrt(max(np.trace(self.gram @ inverse_spd(information + np.diag(self.ridge))), 0)))


def working_criterion(
    robot: MdhRobot,
    info: PoolInformation,
    working: npt.ArrayLike,
    *,
    sigma: float,
    prior: dict[str, float],
    target_offsets: npt.ArrayLike | None = None,
) -> WorkingCriterion:
    """G, the prior ridge and sigma for the working poses ``working``.

    Args:
        robot: The nominal robot.
        info: The pool's columns and scale (:func:`mdhcal.analysis.information.pool_information`).
        working: Working joint values [rad], shape (M_W, N).
        sigma: Tracker noise per axis [m].
        prior: Prior std of the kinematic errors per SI unit (``{"m": .., "rad": ..}``), as identification
            uses it (:data:`mdhcal.identification.problem.DEFAULT_PRIOR`); ``{}`` for none.
        target_offsets: Sphere centres in the flange [m], shape (S, 3); the first is the working point.
            Default ``robot.target_offset``.
    """
    working = np.atleast_2d(np.asarray(working, dtype=float))
    offsets = robot.target_offset[None] if target_offsets is None else np.asarray(target_offsets, float).reshape(-1, 3)
    judged = [k for k, p in enumerate(info.parameters) if p.group == KINEMATIC or (p.group == TARGET and p.index == 1)]
    columns = ParameterSet(tuple(info.parameters.parameters[k] for k in judged))
    jac = np.zeros((len(working), 3, len(info.parameters)))
    if judged:
        _, block = identification_jacobian(robot, working, columns, offsets[:1])  # (M_W, 1, 3, F')
        jac[..., judged] = block[:, 0] / info.scale[judged]
    flat = jac.reshape(-1, len(info.parameters))
    prior_std = np.array([prior.get(p.unit, np.inf) if p.group == KINEMATIC else np.inf for p in info.parameters])
    ridge = (sigma / (prior_std * info.scale)) ** 2
    return WorkingCriterion(gram=flat.T @ flat / len(flat), ridge=ridge, sigma=float(sigma))


def woodbury_add(inverse: Array, block: Array) -> Array:
    """(M + A^T A)^-1 from M^-1 (F, F) and A (R, F): M^-1 - M^-1 A^T (I + A M^-1 A^T)^-1 A M^-1."""
    side = block @ inverse  # (R, F)
    return inverse - side.T @ np.linalg.solve(np.eye(len(block)) + side @ block.T, side)


def woodbury_remove(inverse: Array, block: Array) -> Array:
    """(M - A^T A)^-1 from M^-1 (F, F) and A (R, F): M^-1 + M^-1 A^T (I - A M^-1 A^T)^-1 A M^-1."""
    side = block @ inverse
    return inverse + side.T @ np.linalg.solve(np.eye(len(block)) - side @ block.T, side)


def gains(blocks: Array, inverse: Array, gram: Array) -> Array:
    """trace(G M^-1) - trace(G (M + A_k^T A_k)^-1) for every candidate, shape (K,), blocks (K, R, F)."""
    k, rows, f = blocks.shape
    both = (blocks.reshape(-1, f) @ np.hstack([inverse, inverse @ gram @ inverse])).reshape(k, rows, 2 * f)
    c = np.eye(rows) + both[..., :f] @ blocks.transpose(0, 2, 1)  # I + A M^-1 A^T
    d = both[..., f:] @ blocks.transpose(0, 2, 1)  # A M^-1 G M^-1 A^T
    return np.einsum("krs,ksr->k", np.linalg.inv(c), d)


def greedy(blocks: Array, criterion: WorkingCriterion, n: int, allowed: Array, report: Callable[[int], None]) -> Array:
    """Add the candidate that lowers trace(G M^-1) the most, ``n`` times; the chosen rows, shape (n,).

    M starts at the prior, plus :data:`GREEDY_RIDGE` on the columns without one, and M^-1 follows by
    Woodbury updates (a fresh inverse every :data:`_REFRESH` poses against round-off).
    """
    f = blocks.shape[2]
    start = np.diag(criterion.ridge + np.where(criterion.ridge > 0, 0.0, GREEDY_RIDGE))
    inverse, information = inverse_spd(start), np.zeros((f, f))
    free, chosen = allowed.copy(), []
    for step in range(n):
        j = int(np.argmax(np.where(free, gains(blocks, inverse, criterion.gram), -np.inf)))
        chosen.append(j)
        free[j] = False
        information += blocks[j].T @ blocks[j]
        inverse = inverse_spd(start + information) if (step + 1) % _REFRESH == 0 else woodbury_add(inverse, blocks[j])
        report(step + 1)
    return np.array(chosen, dtype=int)


def exchange(
    blocks: Array,
    criterion: WorkingCriterion,
    chosen: Array,
    allowed: Array,
    max_passes: int,
    rng: np.random.Generator | None,
    report: Callable[[int], None],
) -> tuple[Array, list[float]]:
    """Swap chosen poses for pool candidates while the predicted RMSE falls; the poses and its history [m].

    For the pose in slot i: remove it from M^-1 (Woodbury), score every free candidate as an addition
    to that, and swap when the best gives a lower trace(G M^-1) than pose i itself.
    """
    chosen = chosen.copy()
    ridge = np.diag(criterion.ridge)
    information = np.einsum("nrf,nrg->fg", blocks[chosen], blocks[chosen])
    history = [criterion.rmse(information)]
    in_design = np.zeros(len(blocks), dtype=bool)
    in_design[chosen] = True

    def visit(slot: int) -> bool:
        i = chosen[slot]
        without = woodbury_remove(inverse_spd(information + ridge), blocks[i])
        gain = np.where(allowed & ~in_design, gains(blocks, without, criterion.gram), -np.inf)
        j = int(np.argmax(gain))
        own = float(gains(blocks[i : i + 1], without, criterion.gram)[0])
        current = float(np.trace(criterion.gram @ without)) - own  # trace(G M^-1) with pose i
        if gain[j] - own <= _EXCHANGE_TOL * current:
            return False
        swap(blocks, information, chosen, in_design, slot, j)
        history.append(criterion.rmse(information))
        return True

    exchange_passes(len(chosen), max_passes, rng, report, visit)
    return chosen, history


def exchange_passes(
    n: int,
    max_passes: int,
    rng: np.random.Generator | None,
    report: Callable[[int], None],
    visit: Callable[[int], bool],
) -> None:
    """Visit the ``n`` slots of a design in passes (in an order shuffled by ``rng``, or in order) until one
    makes no swap or ``max_passes`` are done; ``visit(slot)`` tries a swap and says whether it made one,
    ``report(visits)`` counts the visits."""
    visits = 0
    for _ in range(max_passes):
        swapped = False
        for slot in np.arange(n) if rng is None else rng.permutation(n):
            swapped |= visit(int(slot))
            visits += 1
            report(visits)
        if not swapped:
            return


def swap(blocks: Array, information: Array, chosen: Array, in_design: Array, slot: int, j: int) -> None:
    """Put candidate ``j`` in ``slot`` of ``chosen`` in place: M (F, F), the design mask (K,) follow."""
    i = chosen[slot]
    information += blocks[j].T @ blocks[j] - blocks[i].T @ blocks[i]
    chosen[slot], in_design[i], in_design[j] = j, False, True


def inverse_spd(matrix: Array) -> Array:
    """Inverse of a symmetric positive-definite matrix, shape (F, F), by its Cholesky factor L: L^-T L^-1.

    numpy's own LAPACK: for these small matrices SciPy's ``cho_solve`` took 20 ms instead of 0.1 ms on a
    loaded machine (OpenBLAS threads).

    Raises:
        IdentificationError: when the matrix is not positive definite (a singular design).
    """
    try:
        lower = np.linalg.cholesky(matrix)
    except np.linalg.LinAlgError as err:
        rank = int(np.linalg.matrix_rank(matrix))
        raise IdentificationError("the planned poses leave the information matrix singular", rank=rank) from err
    inverse_lower = np.linalg.inv(lower)
    return inverse_lower.T @ inverse_lower
