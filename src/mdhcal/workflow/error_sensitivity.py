"""How far each MD-H error moves the measured point (the paper's Table 8): the job of ``mdhcal sensitivity``.

::

    table8 = mdhcal.sensitivity(robot, n_poses=200, seed=1)       # the nominal model, sampled poses
    table8 = mdhcal.sensitivity(calibration, q=targets.q)         # the calibrated model, given poses
"""

from __future__ import annotations

import html
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from ..analysis.sensitivity import Sensitivity, check_paper_claim, compute_sensitivity, format_ranking, format_table8
from ..calibration import Calibration
from ..exceptions import InputError, MdhcalError, OptionsError
from ..identification.parameters import KINEMATIC, ParameterSet
from ..measurements import read_target_offsets_comment
from ..model.mdh import MdhTable
from ..model.robot import MdhRobot
from ..simulation import sample_poses
from ..units import MM, target_offset_problem
from ._counts import BYTES_PER_CANDIDATE, check_count
from ._inputs import as_calibration, as_table, with_overrides

Array = npt.NDArray[np.float64]

DEMO_TARGET_OFFSET_MM = (60.0, 40.0, 100.0)  # the paper's sphere in the flange frame [mm], the default sphere
DEFAULT_TARGET_OFFSET = tuple(v * MM for v in DEMO_TARGET_OFFSET_MM)  # [m]
DEFAULT_POSES = 50


@dataclass(frozen=True)
class SensitivityOptions:
    """Where :func:`sensitivity` looks.

    Attributes:
        n_poses: Without ``q``: number of poses sampled as the simulator samples them.
        seed: Seed of that sample.
        target_offsets: Sphere centres in the flange frame [m], shape (S, 3); None: the
            calibration's, else :data:`DEFAULT_TARGET_OFFSET`.
    """

    n_poses: int = DEFAULT_POSES
    seed: int = 0
    target_offsets: npt.ArrayLike | None = None

    def __post_init__(self) -> None:
        if self.target_offsets is not None and (problem := target_offset_problem(self.target_offsets)):
            raise OptionsError("target_offsets", problem)


def sensitivity(
    model: object,
    q: npt.ArrayLike | None = None,
    *,
    options: SensitivityOptions | None = None,
    **overrides: object,
) -> Sensitivity | None:
    """Table 8's numbers: the RMS and largest displacement of the measured point per unit error.

    Args:
        model: A calibration (or the run that made it): its calibrated model and kinematic
            parameters; or a robot (:class:`~mdhcal.model.loading.RobotModel`, :class:`MdhTable`):
            the nominal model and every kinematic parameter.
        q: The poses [rad or m], shape (M, N); None: ``n_poses`` sampled poses.
        options: Default :class:`SensitivityOptions`.
        **overrides: Fields of :class:`SensitivityOptions` to replace.

    Returns:
        The sensitivity, or None when the calibration holds no kinematic parameter.

    Raises:
        MdhcalError: when the poses cannot be sampled.
    """
    options = with_overrides(SensitivityOptions, options, overrides)
    if q is None:
        check_count("n_poses", options.n_poses, BYTES_PER_CANDIDATE, "poses")
    calibration = _calibration_or_none(model)
    if calibration is not None:
        table, robot = calibration.nominal_table, calibration.corrected_robot()
        parameters = ParameterSet(tuple(p for p in calibration.parameters if p.group == KINEMATIC))
        offsets = calibration.target_offsets if options.target_offsets is None else options.target_offsets
    else:
        table = as_table(model)
        robot, parameters = MdhRobot.from_table(table), ParameterSet.kinematic(table)
        offsets = (DEFAULT_TARGET_OFFSET,) if options.target_offsets is None else options.target_offsets
    poses = sample_workspace(table, options.n_poses, options.seed) if q is None else np.asarray(q, dtype=float)
    return workspace_sensitivity(robot, poses, parameters, offsets)


def sphere_offsets(
    calibration: Calibration | None, data_path: str | Path | None = None, text: str | None = None
) -> tuple[Array, str]:
    """The sphere centres :func:`sensitivity` is judged at when none are given, and where they come from.

    Args:
        calibration: The calibration evaluated, or None (the nominal model).
        data_path: The file whose poses are used: its ``# target_offset_mm:`` comment comes first.
        text: That file's text, already read (standard input; ``data_path`` then only names it).

    Returns:
        (offsets in the flange frame [m], shape (S, 3); their source in words): the comment of
        ``data_path``, else the calibration's offsets, else ``the default`` (:data:`DEFAULT_TARGET_OFFSET`).
    """
    if data_path is not None:
        comment = read_target_offsets_comment(data_path, text)
        if comment is not None:
            return comment[0], f"from the '# target_offset_mm' comment of {data_path}"
    if calibration is not None:
        return np.asarray(calibration.target_offsets), "from the calibration"
    return np.array([DEFAULT_TARGET_OFFSET]), "the default"


def _calibration_or_none(model: object) -> Calibration | None:
    try:
        return as_calibration(model)
    except InputError:
        return None


def sample_workspace(table: MdhTable, n_poses: int, seed: int | np.random.Generator) -> Array:
    """``n_poses`` well-spread joint configurations [rad], shape (n, N), as the simulator samples them.

    Raises:
        MdhcalError: when the sampler cannot meet its constraints.
    """
    try:
        return sample_poses(table, n_poses, np.random.default_rng(seed))
    except ValueError as err:
        raise MdhcalError(f"cannot sample {n_poses} poses: {err}") from err


def workspace_sensitivity(
    robot: MdhRobot, q: npt.ArrayLike, parameters: ParameterSet, target_offsets: npt.ArrayLike
) -> Sensitivity | None:
    """Table 8's numbers over the poses ``q`` [rad], shape (M, n); None without kinematic parameters.

    Args:
        robot: The model to evaluate at (nominal or calibrated).
        q: The poses [rad or m], shape (M, N).
        parameters: Kinematic parameters (angles and lengths).
        target_offsets: Sphere centres in the flange frame [m], shape (S, 3).
    """
    if len(parameters) == 0:
        return None
    return compute_sensitivity(robot, q, parameters, np.asarray(target_offsets, dtype=float).reshape(-1, 3))


def paper_claim_sentence(sensitivity: Sensitivity) -> tuple[bool | None, str]:
    """The verdict on the paper's ranking claim and why; ``None`` when it cannot be checked."""
    try:
        holds, text = check_paper_claim(sensitivity)
    except InputError as err:
        return None, f"The paper's ranking claim cannot be checked here: {err.reason}."
    return holds, text


def sensitivity_text(sensitivity: Sensitivity) -> str:
    """What ``mdhcal sensitivity`` prints under its heading: Table 8, the ranking, the verdict on the paper's claim."""
    holds, sentence = paper_claim_sentence(sensitivity)
    verdict = {True: "holds", False: "does not hold", None: "cannot be checked"}[holds]
    return "\n".join(
        [
            "Table 8. Error sources and their effect on position",
            format_table8(sensitivity),
            "Ranking by RMS displacement per unit error",
            format_ranking(sensitivity),
            f"Verdict on the paper's claim: {verdict}. {sentence}",
        ]
    )


def sensitivity_report_html(sensitivity: Sensitivity | None) -> str | None:
    """The report's Table 8 section: the table with numbers, then the verdict sentence."""
    if sensitivity is None:
        return None
    holds, sentence = paper_claim_sentence(sensitivity)
    verdict = {True: "The paper's claim holds.", False: "The paper's claim does not hold.", None: ""}[holds]
    from ..report.html import table8_html

    return f"{table8_html(sensitivity)}\n<p><strong>{html.escape(verdict)}</strong> {html.escape(sentence)}</p>"
