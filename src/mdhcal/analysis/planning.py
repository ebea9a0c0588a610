"""Measurement-pose planning: the ``n`` poses of a candidate pool that calibrate best.

:func:`plan_poses` picks ``n`` poses of a pool (e.g.
:func:`mdhcal.analysis.candidates.candidate_pool`) to maximise an
observability index of the identifiable parameters (``d``, ``o1``), or to
minimise the predicted validation RMSE at the working poses (``rmse``,
:mod:`mdhcal.analysis.working`): a greedy start, then an exchange over the
pool. Candidates are scored by rank-3S updates (determinant lemma, Woodbury)
on the Jacobian blocks of :func:`mdhcal.analysis.information.pool_information`,
computed once, so the pool is never re-linearised. Whatever the criterion,
poses nearer a singularity than ``min_dexterity``
(:func:`mdhcal.analysis.sampling.flange_dexterity`) are never chosen.

The criteria. With J the (3 S n, F) Jacobian of the chosen poses over the F
identifiable parameters, columns divided by the pool's fixed scale
(:class:`mdhcal.analysis.information.PoolInformation`), and s_1 >= ... >= s_F
its singular values:

- ``d`` (D-optimality): log det(J^T J) = 2 sum log s_i.
- ``o1`` (Borm & Menq 1991): O1 = (s_1 s_2 ... s_F)^(1/F) / sqrt(n)
  = exp(log det(J^T J) / (2 F)) / sqrt(n), n the number of poses.
- ``rmse`` (the test-pose criterion of Klimchik et al.): the expected
  validation RMSE at the ``working`` poses, sqrt(trace(J_W Sigma J_W^T) / (3 M_W)),
  minimised (:mod:`mdhcal.analysis.working`, which says which columns count).

For a fixed n, O1 is an increasing function of log det, so ``d`` and ``o1``
pick the same poses; they differ in the value reported.

The search. A greedy start adds, one pose at a time, the candidate with the
largest log det(I + A_k M^-1 A_k^T) (matrix determinant lemma; A_k the
candidate's 3S x F block, M the information so far plus a 1e-6 ridge that
keeps it invertible before it has full rank). Then a Fedorov/DETMAX-style
exchange visits each chosen pose in turn and swaps it for the pool
candidate that raises det M the most (the rank-3S addition and removal
scored together by two 3S x 3S determinants, see :func:`_exchange`),
until a pass makes no swap or ``max_passes`` is reached (``rmse``: its greedy
start is already within 1 %, so fewer passes). Each candidate's block is
computed once; no pose is re-linearised. Greedy steps and exchange visits
count one each in the progress.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from .._arrays import read_only
from ..exceptions import IdentificationError
from ..identification.parameters import ParameterSet
from ..identification.problem import DEFAULT_PRIOR, DEFAULT_SIGMA
from ..model.robot import MdhRobot
from . import working as _working
from .information import PoolInformation, o1_index, pool_information
from .sampling import MIN_DEXTERITY, flange_dexterity
from .working import exchange_passes, inverse_spd, swap

Array = npt.NDArray[np.float64]
Progress = Callable[[int, int], None]

CRITERIA = ("d", "o1", "rmse")
_GREEDY_RIDGE = 1e-6  # added to the scaled information matrix while it is still rank deficient
_EXCHANGE_TOL = 1e-9  # least log-det gain of an accepted exchange


@dataclass(frozen=True, eq=False)
class PosePlan:
    """The planned measurement poses.

    Attributes:
        q: Joint values [rad], read-only, shape (n, N).
        indices: Rows of the pool, read-only, shape (n,).
        criterion: ``d``, ``o1`` or ``rmse``.
        value: The criterion at ``q`` (``log_det``, ``o1`` or ``predicted_rmse``).
        log_det: D index, log det of the scaled information matrix.
        o1: O1 index (Borm & Menq).
        condition_number: s_max / s_min of the scaled Jacobian of ``q``.
        history: The criterion after the greedy start, then after every
            accepted exchange (non-decreasing; non-increasing for ``rmse``).
        parameters: The identifiable parameters scored (columns), F of them.
        held: Parameters the pool cannot separate, left out of the criterion.
        scale: The pool's fixed column scale [m per SI unit], shape (F,).
        predicted_rmse: Expected validation RMSE at the working poses [m]
            (:mod:`mdhcal.analysis.working`); NaN without working poses.
        dexterity: The least :func:`mdhcal.analysis.sampling.flange_dexterity` of the planned poses.
    """

    q: Array
    indices: npt.NDArray[np.int_]
    criterion: str
    value: float
    log_det: float
    o1: float
    condition_number: float
    history: tuple[float, ...]
    parameters: ParameterSet
    held: tuple[str, ...]
    scale: Array
    predicted_rmse: float = float("nan")
    dexterity: float = float("nan")


def plan_poses(
    robot: MdhRobot,
    pool: npt.ArrayLike,
    n: int,
    *,
    criterion: str = "d",
    parameters: ParameterSet | None = None,
    target_offsets: npt.ArrayLike | None = None,
    progress: Progress | None = None,
    rng: np.random.Generator | None = None,
    max_passes: int = 20,
    working: npt.ArrayLike | None = None,
    sigma: float = DEFAULT_SIGMA,
    prior: dict[str, float] | None = None,
    min_dexterity: float | None = MIN_DEXTERITY,
) -> PosePlan:
    """Choose ``n`` poses of ``pool`` that maximise an observability index or minimise the predicted error.

    The criteria and the search are those of the module docstring.

    Args:
        robot: The nominal robot (with the sphere offset, unless given).
        pool: Candidate joint values [rad], shape (K, N), e.g. :func:`mdhcal.analysis.candidates.candidate_pool`.
        n: Number of poses to plan.
        criterion: ``d``, ``o1`` or ``rmse``.
        parameters, target_offsets: See :func:`mdhcal.analysis.information.pool_information`.
        progress: Called as ``progress(done, total)``, ``total = n (1 + max_passes)``; the last
            call is ``(total, total)`` even when the exchange stops early.
        rng: Shuffles the order of the exchange visits; None for pool order.
        max_passes: Most exchange passes (``rmse``: at most :data:`mdhcal.analysis.working.EXCHANGE_PASSES`).
        working: Working joint values [rad], shape (M_W, N): needed for ``rmse``; with the other
            criteria they only give ``predicted_rmse``.
        sigma: Tracker noise per axis [m] of the prediction.
        prior: Prior std of the kinematic errors, as identification uses it (default
            :data:`mdhcal.identification.problem.DEFAULT_PRIOR`; ``{}`` for none).
        min_dexterity: Candidates with a smaller :func:`mdhcal.analysis.sampling.flange_dexterity`
            are never chosen; None for no bound.

    Raises:
        ValueError: bad ``criterion``, ``rmse`` without working poses, or ``n`` larger than
            the pool (its poses away from singularities) or too small for the identifiable parameters.
        IdentificationError: when the best ``n`` poses still leave the information matrix singular.
    """
    _check_criterion(criterion, working)
    pool = np.asarray(pool, dtype=float)
    info = pool_information(robot, pool, parameters=parameters, target_offsets=target_offsets)
    _check_plan_size(n, info.blocks.shape)
    dexterity = flange_dexterity(robot, pool)
    allowed = _away_from_singularities(dexterity, min_dexterity, n)
    judge = _working_judge(robot, info, working, sigma, target_offsets, prior)
    chosen, history = _search(
        info.blocks, n, max_passes, rng, progress, allowed, judge if criterion == "rmse" else None
    )
    plan = _pose_plan(info, pool, chosen, history, criterion, float(dexterity[chosen].min()))
    if judge is None:
        return plan
    rmse = judge.rmse(np.einsum("nrf,nrg->fg", info.blocks[chosen], info.blocks[chosen]))
    return replace(plan, predicted_rmse=rmse, value=rmse if criterion == "rmse" else plan.value)


def _working_judge(
    robot: MdhRobot,
    info: PoolInformation,
    working: npt.ArrayLike | None,
    sigma: float,
    target_offsets: npt.ArrayLike | None,
    prior: dict[str, float] | None,
) -> _working.WorkingCriterion | None:
    """The predicted validation RMSE at the ``working`` poses (:mod:`.working`), or None without them."""
    if working is None:
        return None
    prior = DEFAULT_PRIOR if prior is None else prior
    return _working.working_criterion(robot, info, working, sigma=sigma, target_offsets=target_offsets, prior=prior)


def _check_criterion(criterion: str, working: npt.ArrayLike | None) -> None:
    """``criterion`` must be one of :data:`CRITERIA`; ``rmse`` needs the working poses."""
    if criterion not in CRITERIA:
        raise ValueError(f"unknown criterion {criterion!r}; choose one of {', '.join(CRITERIA)}")
    if criterion == "rmse" and working is None:
        raise ValueError("the rmse criterion needs working poses")


def _away_from_singularities(dexterity: Array, min_dexterity: float | None, n: int) -> npt.NDArray[np.bool_]:
    """The candidates whose flange dexterity (K,) is at least ``min_dexterity``; at least ``n`` of them."""
    allowed = np.ones(len(dexterity), bool) if min_dexterity is None else dexterity >= min_dexterity
    if allowed.sum() < n:
        raise ValueError(
            f"only {int(allowed.sum())} of {len(dexterity)} candidates keep away from singularities "
            f"(flange dexterity >= {min_dexterity:g}); {n} poses wanted"
        )
    return allowed


def _check_plan_size(n: int, shape: tuple[int, int, int]) -> None:
    """``n`` poses must fit in the pool and give at least as many equations as parameters; shape (K, 3S, F)."""
    k, rows, f = shape
    if not 0 < n <= k:
        raise ValueError(f"cannot plan {n} poses from a pool of {k}")
    if n * rows < f:
        raise ValueError(f"{n} poses give {n * rows} equations, fewer than the {f} identifiable parameters")


def _search(
    blocks: Array,
    n: int,
    max_passes: int,
    rng: np.random.Generator | None,
    progress: Progress | None,
    allowed: npt.NDArray[np.bool_],
    judge: _working.WorkingCriterion | None,
) -> tuple[Array, list[float]]:
    """Greedy start, then exchange, over the ``allowed`` rows of ``blocks`` (K, 3S, F).

    Returns the chosen rows, shape (n,), and the history: log det, or the predicted RMSE with ``judge``.
    """
    if judge is not None:
        max_passes = min(max_passes, _working.EXCHANGE_PASSES)
    total = n * (1 + max_passes)
    report = progress if progress is not None else (lambda done, total: None)
    if judge is None:
        chosen = _greedy(blocks, n, allowed, lambda done: report(done, total))
        chosen, history = _exchange(blocks, chosen, allowed, max_passes, rng, lambda done: report(n + done, total))
    else:
        chosen = _working.greedy(blocks, judge, n, allowed, lambda done: report(done, total))
        chosen, history = _working.exchange(
            blocks, judge, chosen, allowed, max_passes, rng, lambda done: report(n + done, total)
        )
    report(total, total)
    return chosen, history


def _pose_plan(
    info: PoolInformation, pool: Array, chosen: Array, history: list[float], criterion: str, dexterity: float
) -> PosePlan:
    """The plan of the poses ``chosen`` of ``pool`` (K, N), scored by ``info``, ``history`` in the criterion.

    ``dexterity`` is the least flange dexterity of the chosen poses; the predicted RMSE is left NaN.
    """
    n, f = len(chosen), info.blocks.shape[2]
    scores = info.scores(chosen)
    to_criterion = (lambda v: v) if criterion in ("d", "rmse") else (lambda v: o1_index(v, f, n))
    return PosePlan(
        q=read_only(pool[chosen]),
        indices=read_only(chosen, dtype=int),
        criterion=criterion,
        value=scores["log_det"] if criterion == "d" else scores["o1"],
        log_det=scores["log_det"],
        o1=scores["o1"],
        condition_number=scores["condition_number"],
        history=tuple(float(to_criterion(v)) for v in history),
        parameters=info.parameters,
        held=info.held,
        scale=info.scale,
        dexterity=dexterity,
    )


def _quadratic(blocks: Array, inverse: Array) -> Array:
    """A_k M^-1 A_k^T for every candidate, shape (K, R, R)."""
    k, rows, f = blocks.shape
    weighted = (blocks.reshape(-1, f) @ inverse).reshape(k, rows, f)
    return weighted @ blocks.transpose(0, 2, 1)


def _log_det(matrices: Array) -> Array:
    """log det of a batch of small matrices, -inf where det <= 0, shape (...)."""
    if matrices.shape[-1] != 3:
        sign, log = np.linalg.slogdet(matrices)
        return np.where(sign > 0, log, -np.inf)
    m = matrices  # 3 x 3: closed form, several times faster than LAPACK on tiny blocks
    det = (
        m[..., 0, 0] * (m[..., 1, 1] * m[..., 2, 2] - m[..., 1, 2] * m[..., 2, 1])
        - m[..., 0, 1] * (m[..., 1, 0] * m[..., 2, 2] - m[..., 1, 2] * m[..., 2, 0])
        + m[..., 0, 2] * (m[..., 1, 0] * m[..., 2, 1] - m[..., 1, 1] * m[..., 2, 0])
    )
    with np.errstate(divide="ignore"):
        return np.log(np.maximum(det, 0.0))


def _greedy(blocks: Array, n: int, allowed: npt.NDArray[np.bool_], report: Callable[[int], None]) -> Array:
    """Add the best ``allowed`` candidate n times (determinant lemma on a ridge-regularised M)."""
    k, rows, f = blocks.shape
    information = _GREEDY_RIDGE * np.eye(f)
    free = allowed.copy()
    chosen = []
    for step in range(n):
        gain = _log_det(np.eye(rows) + _quadratic(blocks, inverse_spd(information)))
        j = int(np.argmax(np.where(free, gain, -np.inf)))
        chosen.append(j)
        free[j] = False
        information += blocks[j].T @ blocks[j]
        report(step + 1)
    return np.array(chosen, dtype=int)


def _exchange(
    blocks: Array,
    chosen: Array,
    allowed: npt.NDArray[np.bool_],
    max_passes: int,
    rng: np.random.Generator | None,
    report: Callable[[int], None],
) -> tuple[Array, list[float]]:
    """Swap chosen poses for pool candidates while det M rises; returns the poses and the log-det history.

    Replacing pose i by candidate j, with C_jj = A_j M^-1 A_j^T and X_j = A_j M^-1 A_i^T:
    det(M - A_i^T A_i + A_j^T A_j) / det M = det(I + C_jj) det(I - C_ii + X_j^T (I + C_jj)^-1 X_j)
    (add j by the determinant lemma, then remove i from the updated inverse).
    """
    k, rows, f = blocks.shape
    chosen = chosen.copy()
    information = np.einsum("nrf,nrg->fg", blocks[chosen], blocks[chosen])
    sign, log_det = np.linalg.slogdet(information)
    if sign <= 0 or np.linalg.cond(information) > 1e12:
        rank = int(np.linalg.matrix_rank(information))
        raise IdentificationError("the planned poses leave the information matrix singular", rank=rank, parameters=f)
    history = [float(log_det)]
    in_design = np.zeros(k, dtype=bool)
    in_design[chosen] = True
    flat, identity = blocks.reshape(-1, f), np.eye(rows)
    cache: dict[str, Array] = {}

    def visit(slot: int) -> bool:
        if not cache:  # M changed: refresh M^-1 and every candidate's C_jj
            cache["inverse"] = inverse_spd(information)
            cache["quadratic"] = _quadratic(blocks, cache["inverse"])
            added = identity + cache["quadratic"]
            cache["added_inverse"], cache["log_added"] = np.linalg.inv(added), _log_det(added)
        i = chosen[slot]
        cross = (flat @ (cache["inverse"] @ blocks[i].T)).reshape(k, rows, rows)  # X_j
        removal = identity - cache["quadratic"][i] + cross.transpose(0, 2, 1) @ (cache["added_inverse"] @ cross)
        gain = np.where(in_design | ~allowed, -np.inf, cache["log_added"] + _log_det(removal))
        j = int(np.argmax(gain))
        if gain[j] <= _EXCHANGE_TOL:
            return False
        swap(blocks, information, chosen, in_design, slot, j)
        history.append(float(np.linalg.slogdet(information)[1]))
        cache.clear()
        return True

    exchange_passes(len(chosen), max_passes, rng, report, visit)
    return chosen, history
