"""Whether an identification can be trusted: findings that make a result an error, and softer warnings
(:mod:`._warnings`).

A result is not trustworthy (an error, not a warning under a green headline) when

- the rank is far below the model's: ``rank < RANK_FRACTION * generic rank`` (an update:
  ``UPDATE_RANK_FRACTION``, since it keeps what its poses cannot see), where the
  generic rank is the rank the same parameters reach on as many well-spread poses
  (random joint values within the limits; 23 of 25 for the shipped arm with one sphere).
  On the shipped arm one joint held still costs 4 of the 23 (rank 19, 0.83 of it) and,
  for joint 3, leaves the calibration about 50 % worse than the nominal model on general
  poses; joint 6 taking two values only costs 1 (rank 22) and is harmless. So 0.9: a
  rank of 20 or less is refused, 21 and 22 are a warning;
- the solver did not converge;
- the residuals are far above the measurement sigma: their RMS per axis after the fit
  (a median-based scale for a robust loss) above ``SIGMA_RATIO_LIMIT`` sigmas. Real arms
  calibrated with a geometric model leave a few sigmas of a 0.01 mm tracker; units,
  frame or rows gone wrong leave thousands;
- an identified MD-H error is far beyond what manufacturing or assembly can give
  (:mod:`mdhcal.identification._gross_errors`): a gross model error (a sphere offset, a
  joint zero, a sign) that the fit absorbed, however small the residuals.

Before any identification, :func:`check_points` finds measured points that cannot be
this arm's: another unit (the cloud of points ``UNIT_RATIO`` times wider or narrower
than the model puts it), another frame (base-frame points far from the arm that a rigid
transform maps onto it), or a bad row (a point farther than ``FAR_FRACTION`` of the
arm's reach from where it should be while the others fit); when the points fail so and the joint
values look like radians read as degrees, the joints are named (:mod:`._point_units`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Protocol

import numpy as np
import numpy.typing as npt

from .._text import brief
from ..model.mdh import MdhTable
from ..units import MM
from ._gross_errors import error_limits, gross_errors, gross_message
from ._point_units import JOINT_UNITS as JOINT_UNITS
from ._point_units import UNIT_RATIO as UNIT_RATIO
from ._point_units import UNITS as UNITS
from ._point_units import distances, from_median, radian_finding, unit_finding
from ._rank_advice import drop_text, parameters_to_drop
from .identifiability import analyse
from .jacobian import predict_points
from .orientation import rotation_note, spread_observations
from .parameters import ParameterSet
from .problem import rigid_fit
from .solvers import StopReason
from .thermal import spread_deltas

if TYPE_CHECKING:
    from .problem import IdentificationProblem

Array = npt.NDArray[np.float64]

RANK_FRACTION = 0.9  # a rank below this fraction of the generic rank is refused
# An update keeps what its poses cannot see at the previous value (a note), unless they see less than half
# of what well-spread poses see: then the poses are not a session (one pose repeated, the wrong file).
UPDATE_RANK_FRACTION = 0.5
SIGMA_RATIO_LIMIT = 100.0  # residual RMS per axis after the fit, in measurement sigmas, beyond which it is refused
# Residuals far above sigma come from one bad row when its pose misses by this many times the median of
# the others and this many times the next worst (a linear fit spreads a bad row over the others).
BAD_ROW_FACTOR, BAD_ROW_GAP = 5.0, 3.0
SPREAD_FRACTION = 0.05  # a joint whose values span less than this fraction of its range barely moves
FAR_FRACTION = 0.5  # a point farther than this fraction of the reach from where it should be is not of this arm
ILL_CONDITIONED = 1e3  # condition number of the scaled Jacobian beyond which the result is flagged
WEAK_STD_DISPLAY = 0.01  # [mm or deg] std below which a parameter is precise enough, significant or not
_LISTED = 3  # names listed in a message before "and N more"

RANK_DEFICIENT = "rank_deficient"
NOT_CONVERGED = "not_converged"
RESIDUALS_ABOVE_SIGMA = "residuals_above_sigma"
BAD_ROW = "bad_row"
FRAME = "frame"
NOT_THIS_ARM = "not_this_arm"
GROSS_MODEL_ERROR = "gross_model_error"


@dataclass(frozen=True)
class Finding:
    """One reason not to trust a result or a data set.

    Attributes:
        code: ``rank_deficient``, ``not_converged``, ``residuals_above_sigma``, ``bad_row``,
            ``units``, ``joint_units``, ``frame``, ``not_this_arm`` or ``gross_model_error``.
        message: What is wrong and what to do, in words (no file names).
        details: The numbers behind it (JSON-ready): ranks, names, joints, pose index, ratios.
    """

    code: str
    message: str
    details: dict = field(default_factory=dict, compare=False)

    def to_dict(self) -> dict:
        """The JSON form: code, message and the details."""
        return {"code": self.code, "message": self.message, **self.details}


class Judged(Protocol):
    """What the judgement needs of a result (:class:`~mdhcal.identification.result.IdentificationResult` has it)."""

    parameters: ParameterSet
    values: npt.NDArray[np.float64]
    std: npt.NDArray[np.float64]
    identified: tuple[str, ...]
    held: tuple[str, ...]
    rank: int
    generic_rank: int | None
    condition_number: float
    converged: bool
    stop_reason: StopReason
    variance_factor: float
    sigma_ratio: float
    loss: str
    nominal_table: MdhTable
    joint_spread: npt.NDArray[np.float64] | None
    unidentifiable: tuple
    residuals_after: npt.NDArray[np.float64]
    pose_ids: tuple[str, ...]
    target_offsets: npt.NDArray[np.float64]
    noise_scale: float


def generic_rank(problem: IdentificationProblem, seed: int = 0) -> int:
    """The rank the problem's parameters reach on as many well-spread poses (as many as poses with a
    measured point, at most one per parameter).

    The poses are uniform within the joint limits (revolute ones within +-180 deg),
    the points the nominal model's, in the problem's frame and with its target offsets.
    """
    table = problem.nominal.table
    seen = int(np.count_nonzero(problem.visible.any(axis=1)))  # poses with a measured point
    n = max(1, min(seen, len(problem.parameters)))
    q = np.random.default_rng(seed).uniform(*_sampling_box(table), size=(n, table.n_joints))
    points = predict_points(problem.nominal, q, problem.target_offsets)
    start = problem.transform_tracker_to_base_start  # points in the instrument frame: T0^-1 p
    measured = (points - start[:3, 3]) @ start[:3, :3]
    heaviest = 0.0 if problem.payload_kg is None or not len(problem.payload_kg) else float(np.max(problem.payload_kg))
    payload = np.where(np.arange(n) % 2, heaviest, 0.0)  # the payload columns need a varying payload
    spread = replace(
        problem,
        q=q,
        measured=measured,
        visible=np.ones(measured.shape[:2], dtype=bool),
        sigma=np.ones(measured.shape[:2]),
        pose_ids=tuple(str(k) for k in range(n)),
        torques=None,
        payload_kg=payload,
        temperature_delta=spread_deltas(problem.temperature_delta, n, seed),
        orientation=spread_observations(problem.orientation, n),
    )
    _, jac = spread.stacked(np.zeros(len(problem.parameters)), consistent=True)
    scale = np.linalg.norm(jac, axis=0)
    return analyse(jac / np.where(scale > 0, scale, 1.0), problem.parameters.names).rank


def joint_spread(q: npt.ArrayLike) -> Array:
    """Range of each joint's values in the data [rad or m], shape (n,)."""
    q = np.asarray(q, dtype=float)
    return np.ptp(q, axis=0) if len(q) else np.zeros(q.shape[1])


def still_joints(table: MdhTable, spread: Array) -> tuple[int, ...]:
    """1-based joints whose values span less than ``SPREAD_FRACTION`` of their (sampling) range."""
    low, high = _sampling_box(table)
    return tuple(int(j) + 1 for j in np.flatnonzero(np.asarray(spread) < SPREAD_FRACTION * (high - low)))


def reach(table: MdhTable, target_offsets: npt.ArrayLike) -> float:
    """An upper bound of the distance of a measured point from the base origin [m]."""
    total = np.linalg.norm(table.transform_frame0_to_base[:3, 3]) + np.linalg.norm(
        table.transform_flange_to_frame_n[:3, 3]
    )
    total += float(np.max(np.linalg.norm(np.asarray(target_offsets, dtype=float).reshape(-1, 3), axis=1)))
    for link in table.links:
        stroke = max(abs(link.q_min), abs(link.q_max)) if link.is_prismatic else 0.0
        total += abs(link.a) + abs(link.d) + stroke
    return float(total)


def check_points(problem: IdentificationProblem) -> tuple[Finding, ...]:
    """Measured points that cannot be this arm's: another unit, another frame, or bad rows (empty when fine).

    Compares the measured points with the nominal model's at the same joint values:
    the spread of the two clouds (a unit), each point's distance from its cloud's
    median (a row; the same in any frame), and in the base frame the distances
    between the two with and without a rigid fit (a frame).
    """
    rows, spheres = np.nonzero(problem.visible)
    if len(rows) == 0:
        return ()
    predicted = problem.nominal_points()
    if len(rows) == problem.visible.size:  # every sphere seen: views, no copies (a million poses)
        measured, predicted = problem.measured.reshape(-1, 3), predicted.reshape(-1, 3)
    else:
        measured, predicted = problem.measured[rows, spheres], predicted[rows, spheres]
    size = reach(problem.nominal.table, problem.target_offsets)
    findings = _point_findings(problem, measured, predicted, size, rows)
    radians = radian_finding(problem, rows, spheres, size) if findings else None  # the joints, not the points
    return (Finding(*radians),) if radians is not None else findings


def _point_findings(
    problem: IdentificationProblem, measured: Array, predicted: Array, size: float, rows: npt.NDArray[np.intp]
) -> tuple[Finding, ...]:
    """The findings of :func:`check_points` on the measured points and the model's at the joint values read."""
    units = unit_finding(measured, predicted, size, problem.frame)
    if units is not None:
        return (Finding(*units),)
    off = np.abs(from_median(measured) - from_median(predicted))
    far = off > FAR_FRACTION * size
    if np.count_nonzero(far) > max(1, len(off) // 10):
        return (_mismatch(np.count_nonzero(far), len(off), size),)
    if np.any(far):
        worst = int(np.argmax(off))
        index = int(rows[worst])
        message = (
            f"pose {brief(problem.pose_ids[index])} is {off[worst]:.4g} m off where the arm puts it, beyond its "
            f"reach of {size:.3g} m, while the other points fit: a bad row (a typo, or another unit in that "
            "row)"
        )
        return (
            Finding(
                BAD_ROW,
                message,
                {
                    "pose": problem.pose_ids[index],
                    "index": index,
                    "off_m": float(off[worst]),
                    "rows": int(np.count_nonzero(far)),
                },
            ),
        )
    if problem.frame == "base":
        return _frame_findings(measured, predicted, size)
    return ()


def _frame_findings(measured: Array, predicted: Array, size: float) -> tuple[Finding, ...]:
    """Base-frame points far from the arm: another frame when a rigid transform fits them, else another arm."""
    off = distances(measured, predicted)
    if np.median(off) <= FAR_FRACTION * size:
        return ()
    if len(measured) >= 3:
        transform = rigid_fit(measured, predicted)
        fitted = np.linalg.norm(measured @ transform[:3, :3].T + transform[:3, 3] - predicted, axis=1)
        rms = float(np.sqrt(np.mean(fitted**2)))
        if rms < 0.1 * FAR_FRACTION * size:
            message = (
                f"the measured points lie {np.median(off):.3g} m (median) from where the model puts them in "
                f"the base frame, but a rigid transform maps them within {rms / MM:.3g} mm: they are "
                "likely in the tracker's frame, not the base frame"
            )
            return (Finding(FRAME, message, {"median_off_m": float(np.median(off)), "rigid_rms_m": rms}),)
    return (_mismatch(int(np.count_nonzero(off > FAR_FRACTION * size)), len(off), size),)


def _mismatch(n_far: int, n: int, size: float) -> Finding:
    message = (
        f"{n_far} of {n} measured points lie farther than half the arm's reach ({size:.3g} m) from where "
        "the nominal model puts them: the data are not of this arm or model (or the joint columns are wrong)"
    )
    return Finding(NOT_THIS_ARM, message, {"far": n_far, "points": n, "reach_m": size})


def _sampling_box(table: MdhTable) -> tuple[Array, Array]:
    """Joint limits [rad or m], revolute ones within +-pi."""
    low, high = np.array(table.lower_limits, dtype=float), np.array(table.upper_limits, dtype=float)
    revolute = np.array([not link.is_prismatic for link in table.links])
    low[revolute], high[revolute] = np.maximum(low[revolute], -np.pi), np.minimum(high[revolute], np.pi)
    return low, high


def result_problems(result: Judged) -> tuple[Finding, ...]:
    """Why ``result`` is not trustworthy: rank far below the model's, no convergence, residuals far above sigma,
    an identified error no manufacturing allows."""
    out = []
    if result.generic_rank is not None and result.rank < _rank_limit(result) * result.generic_rank:
        out.append(_rank_finding(result))
    if not result.converged:
        out.append(
            Finding(
                NOT_CONVERGED,
                f"not converged ({result.stop_reason.value}): {result.stop_reason.explanation}",
                {"stop_reason": result.stop_reason.value},
            )
        )
    if np.isfinite(result.sigma_ratio) and result.sigma_ratio > SIGMA_RATIO_LIMIT:
        out.append(_residual_finding(result))
    gross = gross_model_error(result)
    return (*out, gross) if gross is not None else tuple(out)


def gross_model_error(result: Judged) -> Finding | None:
    """The identified MD-H errors far beyond what manufacturing can give, or None (see :mod:`._gross_errors`)."""
    table = result.nominal_table
    limits = error_limits(table, reach(table, result.target_offsets))
    found = gross_errors(table, result.parameters.parameters, result.values, result.std, result.target_offsets, limits)
    return Finding(GROSS_MODEL_ERROR, *gross_message(found)) if found else None


def _rank_finding(result: Judged) -> Finding:
    """Rank far below the model's: what the poses must do for this model, and what these data support."""
    drop = parameters_to_drop(result)
    joints = still_joints(result.nominal_table, result.joint_spread) if result.joint_spread is not None else ()
    move = (
        f"the poses must move joint{'s' if len(joints) > 1 else ''} {', '.join(map(str, joints))} (barely "
        "varied in the data)"
        if joints
        else "spread the poses"
    )
    unseen = drop_text(result, drop or result.held)
    # with joints that barely move, moving them is the way (dropping what they hide leaves little of the model)
    supported = ", or fit without them or a cross-validated subset" if drop and not joints else ""
    move += "" if supported or joints else " over the workspace"
    message = f"{rank_text(result)}: the data cannot see {len(drop or result.held)} parameters ({unseen}); {move}"
    message += supported
    details = {
        "rank": result.rank,
        "generic_rank": result.generic_rank,
        "n_parameters": len(result.parameters),
        "unseen": list(result.held),
        "drop": list(drop) if supported else [],
        "still_joints": list(joints),
    }
    return Finding(RANK_DEFICIENT, message, details)


def _rank_limit(result: Judged) -> float:
    """The fraction of the generic rank below which ``result`` is refused (an update's is lower)."""
    return UPDATE_RANK_FRACTION if getattr(result, "prior_holds_unseen", False) else RANK_FRACTION


def rank_text(result: Judged) -> str:
    return f"rank {result.rank} of {len(result.parameters)} (well-spread poses reach {result.generic_rank})"


def _residual_finding(result: Judged) -> Finding:
    """Residuals far above sigma; a bad row when one pose misses by orders more than the others."""
    miss = np.nanmax(np.linalg.norm(np.asarray(result.residuals_after), axis=2), axis=1)
    ratio = f"{result.sigma_ratio:.4g}"
    if len(miss) > 2:
        order = np.argsort(-np.nan_to_num(miss, nan=-1.0))
        worst, rest, second = int(order[0]), float(np.nanmedian(miss[order[1:]])), float(miss[order[1]])
        if miss[worst] > max(BAD_ROW_FACTOR * rest, BAD_ROW_GAP * second):
            pose = result.pose_ids[worst]
            message = (
                f"after the fit, pose {brief(pose)} misses by {miss[worst] / MM:.4g} mm, {miss[worst] / rest:.3g} "
                f"times the median of the other poses (residuals {ratio} times sigma): a bad row (a robust "
                "loss would down-weight it)"
            )
            return Finding(
                BAD_ROW,
                message,
                {"pose": pose, "index": worst, "miss_m": float(miss[worst]), "sigma_ratio": float(result.sigma_ratio)},
            )
    message = (
        f"the residuals after the fit are {ratio} times the measurement sigma (above {SIGMA_RATIO_LIMIT:g}): "
        "the model does not fit these data (units, frame, target offset, another arm, or the sigma is wrong)"
    ) + rotation_note(result)
    return Finding(RESIDUALS_ABOVE_SIGMA, message, {"sigma_ratio": float(result.sigma_ratio)})
