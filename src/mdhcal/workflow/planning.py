"""The measurement poses that identify the errors best: the job of ``mdhcal plan-poses``.

::

    plan = mdhcal.plan_poses(robot, 50, tracker_position=(-3.759, 1.368, 0.5))
    plan.save("poses.csv")     # a joint-target file: compensate reads it, add x_mm.. and identify does

The planned columns are those identification will estimate from the measured
file: the kinematic errors, in the tracker frame the tracker-to-base transform,
and the sphere offsets when they are identified (tracker frame or several spheres).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._arrays import read_only
from .._file_kinds import PLAN, read_head
from .._file_kinds import PLANNED_MARK as PLANNED_MARK  # re-exported: the file's mark
from .._output_file import write_output_file
from .._text import brief
from ..analysis.planning import PosePlan
from ..exceptions import InputError, MdhcalError, OptionsError, PoolTooSmall
from ..identification.parameters import ParameterSet, base_parameters, target_parameters
from ..identification.problem import DEFAULT_PRIOR, DEFAULT_SIGMA
from ..measurements.targets import targets_csv
from ..model.mdh import MdhTable
from ..model.robot import MdhRobot
from ..report.summary import plan_scores_text
from ..units import DEG_PER_RAD, MM_PER_M, target_offset_problem
from ._counts import BYTES_PER_CANDIDATE, check_count
from ._inputs import as_table, pose_count, real_array, with_overrides
from .error_sensitivity import DEFAULT_TARGET_OFFSET, sample_workspace

Array = npt.NDArray[np.float64]
CRITERIA = ("d", "o1", "rmse")


@dataclass(frozen=True)
class PlanOptions:
    """How :func:`plan_poses` draws its pool and chooses.

    Attributes:
        pool_size: Number of candidate poses drawn.
        criterion: ``d`` (D-optimal), ``o1`` or ``rmse`` (the predicted validation RMSE at the
            working poses); None: ``rmse`` with ``working``, else ``d``.
        seed: Seed of the pool, the exchange order, the random comparison set and the working sample.
        tracker_position: Tracker head in the base frame [m], shape (3,); None: no facing or
            line-of-sight check.
        acceptance: Half-angle of the sphere's acceptance cone [rad].
        target_offsets: Sphere centres in the flange frame [m], shape (S, 3); the facing check uses the first.
        frame: ``base`` or ``tracker`` (the tracker-to-base transform is planned for too);
            None: ``tracker`` with a ``tracker_position``, else ``base``.
        working: The working joint values [rad or m], shape (M_W, N); None: ``n_working`` poses
            drawn from the workspace.
        working_source: The file ``working`` came from, named in the plan's comments.
        n_working: Size of that workspace sample.
        sigma: Tracker noise per axis of the predicted RMSE [m].
    """

    pool_size: int = 5000
    criterion: str | None = None
    seed: int = 0
    tracker_position: Sequence[float] | None = None
    acceptance: float = 30.0 / DEG_PER_RAD
    target_offsets: npt.ArrayLike = (DEFAULT_TARGET_OFFSET,)
    frame: str | None = None
    working: npt.ArrayLike | None = None
    working_source: str | Path | None = None
    n_working: int = 200
    sigma: float = DEFAULT_SIGMA

    def __post_init__(self) -> None:
        if problem := target_offset_problem(self.target_offsets):
            raise OptionsError("target_offsets", problem)
        if self.tracker_position is not None:  # text was 'cannot plan 5 poses: could not convert string to float'
            real_array("tracker_position", self.tracker_position, "a position [m] of shape (3,)", 3)
        if not 0.0 < self.sigma <= 1.0:  # [m] a tracker's noise; 1e300 overflowed the predicted RMSE
            raise OptionsError("sigma", f"must be within 0 and 1000 mm, got {self.sigma * MM_PER_M:g} mm")


@dataclass(frozen=True, eq=False)
class PlannedPoses:
    """What :func:`plan_poses` chose.

    Attributes:
        plan: The chosen poses, their indices and scores (:class:`mdhcal.analysis.planning.PosePlan`).
        table: The nominal table the poses are for.
        options: The options of the plan, ``criterion`` and ``frame`` resolved.
        pool_size: Number of candidate poses that passed the constraints.
        random_scores: ``log_det``, ``o1``, ``condition_number``, ``predicted_rmse`` [m] and
            ``dexterity`` of a random subset of the same size from the same pool.
        pose_ids: One per planned pose (``M001``...).
        n_working: Number of working poses the predicted RMSE is taken at.
        random_q: The random subset ``random_scores`` scores [rad or m], read-only, shape (n, N):
            the set to measure against the plan to see what planning gains.
    """

    plan: PosePlan
    table: MdhTable
    options: PlanOptions
    pool_size: int
    random_scores: dict[str, float]
    pose_ids: tuple[str, ...]
    n_working: int = 0
    random_q: Array | None = None

    def working_text(self) -> str:
        """``the 40 working poses of cell.csv`` or ``200 workspace poses (seed 0)``."""
        if self.options.working is not None:
            return f"the {self.n_working} working poses of {self.options.working_source}"
        return f"{self.n_working} workspace poses (seed {self.options.seed})"

    def comments(self) -> list[str]:
        """The plan's record, the comment lines of the file."""
        options, plan = self.options, self.plan
        offsets_mm = np.asarray(options.target_offsets, dtype=float).reshape(-1, 3) * MM_PER_M
        spheres = "; ".join("(" + ", ".join(f"{v:g}" for v in row) + ")" for row in offsets_mm)
        tracker = options.tracker_position
        where = "no tracker check"
        if tracker is not None:
            where = f"tracker at ({', '.join(f'{v * MM_PER_M:g}' for v in tracker)}) mm"
        sigma_mm = options.sigma * MM_PER_M
        return [
            f"{PLANNED_MARK}: {len(self.pose_ids)} of {self.pool_size} candidate poses, criterion "
            f"{options.criterion}, seed {options.seed}, model {self.table.name}, {options.frame} frame, {where}",
            f"planned for sphere(s) at {spheres} mm in the flange frame",
            f"D = {plan.log_det:.6g}, O1 = {plan.o1:.6g}, condition number {plan.condition_number:.6g}; predicted "
            f"validation RMSE {plan.predicted_rmse * MM_PER_M:.6g} mm per axis at {self.working_text()} "
            f"(sigma {sigma_mm:g} mm); least flange dexterity {plan.dexterity:.3g}",
        ]

    def summary(self) -> str:
        """The text ``mdhcal plan-poses`` prints after the file's name: what was chosen from what, the
        parameters scored, the plan's scores against a random set, where the RMSE is predicted."""
        plan, options = self.plan, self.options
        held = f"; not separable by the pool, left out: {', '.join(plan.held)}" if plan.held else ""
        return "\n".join(
            [
                f"{len(self.pose_ids)} poses chosen from {self.pool_size} candidates (criterion {options.criterion}, "
                f"seed {options.seed}, {options.frame} frame)",
                f"scored {len(plan.parameters)} identifiable parameters{held}",
                plan_scores_text(plan, self.random_scores),
                f"predicted at {self.working_text()}, tracker sigma {options.sigma * MM_PER_M:g} mm; the "
                "comprehensive RMSE (identify's validation RMSE) is sqrt(3) times the per-axis one",
            ]
        )

    def csv_text(self) -> str:
        """The joint-target file :meth:`save` writes: the comments, ``pose,q1_deg..``, one row per pose."""
        return targets_csv(self.table, self.plan.q, self.pose_ids, self.comments())

    def save(self, path: str | Path, *, force: bool = False) -> Path:
        """Write :meth:`csv_text` atomically; an existing file only when mdhcal planned it, or with ``force``.

        Raises:
            OutputError: when the file may not be replaced.
        """
        return write_output_file(path, self.csv_text(), kind=PLAN, force=force)


def is_plan_file(path: Path) -> bool:
    """Whether a file's first line is a plan's record."""
    head = read_head(path)
    return head is not None and PLAN.recognise(head)


def plan_poses(
    robot: object,
    n_poses: int,
    *,
    options: PlanOptions | None = None,
    progress: Callable[[float], None] | None = None,
    **overrides: object,
) -> PlannedPoses:
    """Draw a pool of measurable poses and choose ``n_poses`` of them (:mod:`mdhcal.analysis.planning`).

    Args:
        robot: The nominal model: a :class:`~mdhcal.model.loading.RobotModel` or an :class:`MdhTable`.
        n_poses: Number of poses to plan.
        options: How; default :class:`PlanOptions`.
        progress: Called with the fraction done of the planning, 0..1.
        **overrides: Fields of :class:`PlanOptions` to replace.

    Raises:
        InputError: on options that do not fit (more poses than the pool, an unknown criterion).
        PoolTooSmall: when fewer candidates than ``n_poses`` pass the constraints.
        MdhcalError: when the poses cannot be planned.
    """
    table, n_poses = as_table(robot), pose_count(n_poses)
    options = _resolved(with_overrides(PlanOptions, options, overrides), n_poses)
    offsets = np.asarray(options.target_offsets, dtype=float).reshape(-1, 3)
    rng_pool, rng_plan, rng_random, rng_working = np.random.default_rng(options.seed).spawn(4)
    nominal = MdhRobot.from_table(table, offsets[0])
    parameters = _planned_parameters(table, options.frame, len(offsets))
    pool, working, plan = _choose(
        table, nominal, n_poses, options, parameters, progress, (rng_pool, rng_plan, rng_working)
    )
    rows = np.sort(rng_random.choice(len(pool), n_poses, replace=False))
    random_scores = _random_scores(nominal, pool, working, parameters, offsets, rows, options.sigma)
    width = max(3, len(str(n_poses)))
    ids = tuple(f"M{k + 1:0{width}d}" for k in range(n_poses))
    return PlannedPoses(plan, table, options, len(pool), random_scores, ids, len(working), read_only(pool[rows]))


def _resolved(options: PlanOptions, n_poses: int) -> PlanOptions:
    """The options with ``criterion`` and ``frame`` chosen, checked."""
    from dataclasses import replace

    check_count("pool_size", options.pool_size, BYTES_PER_CANDIDATE, "candidate poses")
    if options.working is None:
        check_count("n_working", options.n_working, BYTES_PER_CANDIDATE, "workspace poses")
    if n_poses > options.pool_size:
        raise InputError(f"cannot choose {n_poses} poses from a pool of {options.pool_size}", field="n_poses")
    criterion = options.criterion or ("rmse" if options.working is not None else "d")
    if criterion not in CRITERIA:
        raise InputError(f"unknown criterion {brief(criterion)} (one of {', '.join(CRITERIA)})", field="criterion")
    frame = options.frame or ("tracker" if options.tracker_position is not None else "base")
    return replace(options, criterion=criterion, frame=frame)


def _planned_parameters(table: MdhTable, frame: str, n_spheres: int) -> ParameterSet:
    """The columns identify will estimate: kinematic, [tracker transform], [sphere offsets]."""
    parameters = ParameterSet.kinematic(table) + (base_parameters() if frame == "tracker" else ParameterSet(()))
    if frame == "tracker" or n_spheres > 1:
        parameters = parameters + target_parameters(n_spheres)
    return parameters


def _choose(table, nominal, n_poses, options, parameters, progress, rngs) -> tuple[Array, Array, PosePlan]:
    """(pool, working poses, plan)."""
    from ..analysis.candidates import candidate_pool
    from ..analysis.planning import plan_poses as choose

    rng_pool, rng_plan, rng_working = rngs
    offsets = np.asarray(options.target_offsets, dtype=float).reshape(-1, 3)
    try:
        pool = candidate_pool(
            table,
            options.pool_size,
            rng_pool,
            tracker_position=options.tracker_position,
            acceptance_deg=options.acceptance * DEG_PER_RAD,
            target_offset=tuple(offsets[0]),
            robot=nominal,
        )
        working = options.working
        working = (
            sample_workspace(table, options.n_working, rng_working) if working is None else np.asarray(working, float)
        )
        report = None if progress is None else (lambda done, total: progress(done / total))
        plan = choose(
            nominal,
            pool,
            n_poses,
            criterion=options.criterion,
            parameters=parameters,
            target_offsets=offsets,
            progress=report,
            rng=rng_plan,
            working=working,
            sigma=options.sigma,
        )
    except PoolTooSmall:
        raise  # how many passed the constraints: the caller says what to relax
    except ValueError as err:
        raise MdhcalError(f"cannot plan {n_poses} poses: {err}") from err
    return pool, working, plan


def _random_scores(nominal, pool, working, parameters, offsets, rows, sigma) -> dict[str, float]:
    """The scores of the random subset ``rows`` of the pool, the same size as the plan."""
    from ..analysis.information import pool_information
    from ..analysis.sampling import flange_dexterity
    from ..analysis.working import working_criterion

    info = pool_information(nominal, pool, parameters=parameters, target_offsets=offsets)
    judge = working_criterion(nominal, info, working, sigma=sigma, prior=DEFAULT_PRIOR, target_offsets=offsets)
    return info.scores(rows) | {
        "predicted_rmse": judge.rmse(np.einsum("nrf,nrg->fg", info.blocks[rows], info.blocks[rows])),
        "dexterity": float(flange_dexterity(nominal, pool[rows]).min()),
    }
