"""Pose-set analysis for the command line: Table 8 (sensitivity) and measurement-pose planning.

Both look at the identification Jacobian over a set of joint values, before
any measurement: :func:`workspace_sensitivity` says how far each parameter
error moves the measured point, :func:`run_plan` chooses the poses that make
the identification best conditioned.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..exceptions import MdhcalError, PoolTooSmall
from ..identification.parameters import ParameterSet, base_parameters, target_parameters
from ..identification.problem import DEFAULT_PRIOR, DEFAULT_SIGMA
from ..model.mdh import MdhTable
from ..model.robot import MdhRobot
from ..simulation import sample_poses
from ..workflow.reports import paper_claim_sentence as paper_claim_sentence  # the library's
from ..workflow.reports import sensitivity_report_html as sensitivity_report_html
from ..workflow.reports import workspace_sensitivity as workspace_sensitivity

Array = npt.NDArray[np.float64]


# --- sensitivity (Table 8) ----------------------------------------------------


def sample_workspace(table: MdhTable, n_poses: int, seed: int | np.random.Generator) -> Array:
    """``n_poses`` well-spread joint configurations [rad], shape (n, N), as the simulator samples them.

    Raises:
        MdhcalError: when the sampler cannot meet its constraints.
    """
    try:
        return sample_poses(table, n_poses, np.random.default_rng(seed))
    except ValueError as err:
        raise MdhcalError(f"cannot sample {n_poses} poses: {err}") from err


# --- pose planning ------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PlanOutcome:
    """What :func:`run_plan` did.

    Attributes:
        plan: The chosen poses and their indices (:class:`mdhcal.analysis.planning.PosePlan`).
        pool_size: Number of candidate poses.
        random_scores: ``log_det``, ``o1``, ``condition_number``, ``predicted_rmse`` [m] and
            ``dexterity`` of a random subset of the same size from the same pool.
        pose_ids: One per planned pose (``M001``...).
        n_working: Number of working poses the predicted RMSE is taken at.
    """

    plan: object
    pool_size: int
    random_scores: dict[str, float]
    pose_ids: tuple[str, ...]
    n_working: int = 0


def run_plan(
    table: MdhTable,
    n_poses: int,
    *,
    pool_size: int = 5000,
    criterion: str = "d",
    seed: int = 0,
    tracker_position: Sequence[float] | None = None,
    acceptance_deg: float = 30.0,
    target_offsets: npt.ArrayLike = ((0.0, 0.0, 0.0),),
    frame: str = "base",
    progress: Callable[[float], None] | None = None,
    working: npt.ArrayLike | None = None,
    n_working: int = 200,
    sigma: float = DEFAULT_SIGMA,
) -> PlanOutcome:
    """Draw a pool of measurable poses and choose ``n_poses`` of them (:mod:`mdhcal.analysis.planning`).

    The planned columns are those identification will estimate from the measured file: the
    kinematic errors, in the tracker frame the tracker-to-base transform, and the sphere offsets
    when they are identified (tracker frame or several spheres).

    Args:
        table: The nominal table.
        n_poses: Number of poses to plan.
        pool_size: Number of candidates drawn.
        criterion: ``d``, ``o1`` or ``rmse``.
        seed: Seed of the pool, the exchange order, the random comparison set and the working sample.
        tracker_position: Tracker head in the base frame [m], shape (3,); None
            for no facing / line-of-sight check.
        acceptance_deg: Half-angle of the sphere's acceptance cone [deg].
        target_offsets: Sphere centres in the flange frame [m], shape (S, 3);
            the facing check uses the first.
        frame: ``tracker`` adds the tracker-to-base transform to the planned columns.
        progress: Called with the fraction done of the planning, 0..1.
        working: The working joint values [rad], shape (M_W, N); None for ``n_working`` poses
            drawn from the workspace (as ``mdhcal simulate`` draws them).
        n_working: Size of that workspace sample.
        sigma: Tracker noise per axis [m] of the predicted RMSE.

    Raises:
        MdhcalError: when the pool cannot be drawn or the poses cannot be planned.
    """
    from ..analysis.candidates import candidate_pool
    from ..analysis.information import pool_information
    from ..analysis.planning import plan_poses
    from ..analysis.sampling import flange_dexterity
    from ..analysis.working import working_criterion

    offsets = np.asarray(target_offsets, dtype=float).reshape(-1, 3)
    rng_pool, rng_plan, rng_random, rng_working = np.random.default_rng(seed).spawn(4)
    robot = MdhRobot.from_table(table, offsets[0])
    parameters = ParameterSet.kinematic(table) + (base_parameters() if frame == "tracker" else ParameterSet(()))
    if frame == "tracker" or len(offsets) > 1:
        parameters = parameters + target_parameters(len(offsets))
    try:
        pool = candidate_pool(
            table,
            pool_size,
            rng_pool,
            tracker_position=tracker_position,
            acceptance_deg=acceptance_deg,
            target_offset=tuple(offsets[0]),
            robot=robot,
        )
        working = sample_workspace(table, n_working, rng_working) if working is None else np.asarray(working, float)
        report = None if progress is None else (lambda done, total: progress(done / total))
        plan = plan_poses(
            robot,
            pool,
            n_poses,
            criterion=criterion,
            parameters=parameters,
            target_offsets=offsets,
            progress=report,
            rng=rng_plan,
            working=working,
            sigma=sigma,
        )
    except PoolTooSmall as err:
        raise MdhcalError(
            f"cannot plan {n_poses} poses: {err} (--tracker-mm, --acceptance-deg, or a smaller --pool)"
        ) from err
    except ValueError as err:
        raise MdhcalError(f"cannot plan {n_poses} poses: {err}") from err
    info = pool_information(robot, pool, parameters=parameters, target_offsets=offsets)
    rows = np.sort(rng_random.choice(len(pool), n_poses, replace=False))
    judge = working_criterion(robot, info, working, sigma=sigma, prior=DEFAULT_PRIOR, target_offsets=offsets)
    random_scores = info.scores(rows) | {
        "predicted_rmse": judge.rmse(np.einsum("nrf,nrg->fg", info.blocks[rows], info.blocks[rows])),
        "dexterity": float(flange_dexterity(robot, pool[rows]).min()),
    }
    width = max(3, len(str(n_poses)))
    ids = tuple(f"M{k + 1:0{width}d}" for k in range(n_poses))
    return PlanOutcome(plan, len(pool), random_scores, ids, len(working))
