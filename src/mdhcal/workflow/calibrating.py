"""The calibration job: identify on the identification rows, judge, validate on the held-out rows.

:func:`calibrate` does what ``mdhcal identify`` does before it writes: it checks
the options against the robot, builds the problem (or lets cross-validation
choose its columns, ``select="cv"``), refuses data that cannot be the arm's,
solves, refuses a result that is not trustworthy (unless accepted), and
validates on the rows whose ``set`` is ``validation``. The returned
:class:`~.run.CalibrationRun` saves the set of files.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from .._text import brief
from ..calibration.calibration import Calibration
from ..calibration.evaluation import Evaluation, evaluate
from ..calibration.prediction import predicted_rmse
from ..calibration.records import ValidationRecord
from ..calibration.urdf_choice import choose_urdf_model, with_urdf_model
from ..exceptions import IdentificationError, InputError, OptionsError
from ..identification.cross_validation import ModelChoice
from ..identification.harmonic import independent_harmonics
from ..identification.options import IdentificationOptions
from ..identification.parameter_spec import select_parameters
from ..identification.parameters import COMPLIANCE, GRAVITY, ParameterSet
from ..identification.problem import IdentificationProblem, build_identification_problem
from ..identification.result import IdentificationResult, identify
from ..measurements import FRAMES, MeasurementSet
from ..model.loading import RobotModel
from ..model.mdh import MdhTable
from ..model.robot import MdhRobot
from ..units import target_offset_problem
from ._inputs import (
    as_measurements,
    as_robot,
    check_payload_com,
    check_poses,
    joint_numbers,
    real_array,
    with_overrides,
)
from .run import CalibrationRun
from .selection import DEFAULT_FOLDS, DEFAULT_SEED, choice_record, choose_parameters, extrapolation_text
from .trust import refuse_impossible_points, refuse_untrusted

Array = npt.NDArray[np.float64]
Progress = Callable[[str], None]
Params = str | Sequence[str] | ParameterSet | None
METHODS = ("damped", "ls", "gd")
LOSSES = ("linear", "huber", "cauchy")
SELECTIONS = ("cv",)


def _silent(_: str) -> None:
    pass


@dataclass(frozen=True, eq=False)
class CalibrationOptions:
    """How to calibrate (SI).

    Attributes:
        method: ``damped`` least squares, ``ls`` or ``gd`` (gradient descent).
        loss: ``linear``, or a robust ``huber`` or ``cauchy`` loss.
        params: The columns: a :class:`ParameterSet`, or names and groups (``"kinematic,-dbeta2"``,
            :func:`mdhcal.identification.parameter_spec.select_parameters`); None: the default ones.
        target_offsets: Sphere offsets in the flange [m], shape (S, 3); None: the data's
            (``# target_offset_mm:``), else unknown (identified, or zero).
        target_offsets_source: How the files name where the given ``target_offsets`` came from.
        identify_targets: Identify the sphere offsets (starting from the given ones); None: when
            none are known and the data have several spheres or the tracker frame.
        frame: ``base`` or ``tracker``; None: the data's (its ``# frame:`` comment).
        compliance: 1-based joints whose compliance to identify (uses ``payload_kg``).
        payload_com: Payload centre of mass in the flange frame [m], shape (3,); None: 0, 0, 0 and,
            with ``gravity`` and varying payloads, identified.
        gravity: 1-based joints whose gravity deflection to identify without masses; with ``params``,
            their gravity columns join the selection.
        select: ``cv``: choose the columns by cross-validation on the identification rows (then
            ``params`` and ``compliance`` must be empty; ``gravity`` names the gravity family's joints).
        folds: With ``select``: folds of whole poses; None: :data:`DEFAULT_FOLDS`.
        seed: With ``select``: seed of the folds; None: :data:`DEFAULT_SEED`.
        accept_untrusted: Keep a result that is not trustworthy (its problems go into every output).
    """

    method: str = "damped"
    loss: str = "linear"
    params: Params = None
    target_offsets: npt.ArrayLike | None = None
    target_offsets_source: str = "given"
    identify_targets: bool | None = None
    frame: str | None = None
    compliance: tuple[int, ...] = ()
    payload_com: npt.ArrayLike | None = None
    gravity: tuple[int, ...] = ()
    select: str | None = None
    folds: int | None = None
    seed: int | None = None
    accept_untrusted: bool = False

    def __post_init__(self) -> None:
        kinds = (("method", METHODS), ("loss", LOSSES), ("select", (None, *SELECTIONS)), ("frame", (None, *FRAMES)))
        for name, allowed in kinds:
            if getattr(self, name) not in allowed:
                raise OptionsError(name, f"{brief(getattr(self, name))} is none of {', '.join(map(str, allowed))}")
        object.__setattr__(self, "compliance", joint_numbers("compliance", self.compliance))
        object.__setattr__(self, "gravity", joint_numbers("gravity", self.gravity))
        if self.select is None:
            for name in ("folds", "seed"):
                if getattr(self, name) is not None:
                    raise OptionsError(name, "only with {select} cv (it is the cross-validation's)")
            return
        if self.params is not None:
            raise OptionsError("params", "{select} cv chooses the parameters itself; give one or the other")
        if self.compliance:
            raise OptionsError("compliance", "{select} cv compares gravity without masses ({gravity}), not compliances")


def calibrate(
    robot: RobotModel,
    data: MeasurementSet,
    *,
    options: CalibrationOptions | None = None,
    progress: Progress = _silent,
    **overrides: object,
) -> CalibrationRun:
    """Identify on the identification rows, validate on the validation rows (the ``set`` column).

    Args:
        robot: The nominal model (:func:`mdhcal.load_robot`).
        data: The measurements (:func:`mdhcal.load_measurements`); rows whose ``set`` is
            ``validation`` are held out, all others identify.
        options: How (:class:`CalibrationOptions`); default the defaults.
        progress: Called with a line before each step.
        **overrides: Fields of :class:`CalibrationOptions` (``select="cv", gravity=(2, 3)``).

    Returns:
        The run: its ``calibration``, ``result``, ``validation``, ``choice``; ``save(folder)``.

    Raises:
        OptionsError: options that do not fit the robot or the data.
        ImpossibleData: measured points that cannot be this arm's (units, frame, a bad row).
        UntrustedResult: a result that is not trustworthy, unless ``accept_untrusted``.
        MdhcalError: data that cannot be used, an identification that cannot be done.
    """
    robot = as_robot(robot)
    options = with_overrides(CalibrationOptions, options, overrides)
    data = _framed(check_poses(as_measurements(data), robot.table), options.frame)
    offsets, source = _target_offsets(options, data)
    ident, validation = _split(data)
    nominal = MdhRobot.from_table(robot.table, (0.0, 0.0, 0.0) if offsets is None else offsets[0])
    problem_options = _problem_options(options, offsets, ident.frame, robot.table)
    choice, warning, problem = _columns(nominal, ident, robot, problem_options, options, progress)
    notes = _payload_notes(problem, ident, options.payload_com is not None)
    refuse_impossible_points(problem, ident)
    records = _records(data, source, problem_options, choice, warning)
    result = _solve(problem, ident, options.method, options.loss, progress)
    untrusted = _trusted(result, ident, options.accept_untrusted)
    calibration, evaluation, predicted = _validated(result, nominal, validation, records, notes, progress)
    urdf_model = choose_urdf_model(calibration, ident, validation, problem_options.as_keywords())
    calibration = with_urdf_model(calibration, urdf_model)
    return CalibrationRun(
        model=robot,
        data=data,
        result=result,
        calibration=calibration,
        validation=evaluation,
        predicted_rmse=predicted,
        n_identification=len(ident),
        offsets_source=source,
        notes=tuple(notes),
        choice=choice,
        choice_warning=warning,
        untrusted=untrusted,
        nominal=nominal,
        identification=ident,
    )


def _framed(data: MeasurementSet, frame: str | None) -> MeasurementSet:
    """``data`` with its points taken in ``frame`` (``"base"``, ``"tracker"``); as it says for None."""
    return data if frame is None or frame == data.frame else replace(data, frame=frame)


def calibrate_steps(data: MeasurementSet, options: CalibrationOptions | None = None, *, report: bool = True) -> int:
    """How many lines :func:`calibrate` and :meth:`CalibrationRun.write` give ``progress``: the choice of the
    model (``select``), the identification, the validation (when there are validation rows), the export, the
    report (with ``report``)."""
    select = options is not None and options.select is not None
    return 2 + ("validation" in data.sets) + bool(report) + select


def _trusted(result: IdentificationResult, ident: MeasurementSet, accept: bool) -> tuple:
    """The result's trust findings; raises :class:`~mdhcal.exceptions.UntrustedResult` on any unless ``accept``."""
    untrusted = tuple(result.problems())
    if not accept:
        refuse_untrusted(untrusted, ident, result)
    return untrusted


def _split(data: MeasurementSet) -> tuple[MeasurementSet, MeasurementSet]:
    """(identification, validation) rows; at least one identification row."""
    ident, validation = data.split()
    if len(ident) == 0:
        raise InputError("no identification rows (every row is in the validation set)", path=data.source, field="set")
    return ident, validation


def _records(
    data: MeasurementSet, source: str, options: IdentificationOptions, choice: ModelChoice | None, warning: str
) -> dict[str, object]:
    """The keywords of :meth:`Calibration.from_result` that record how the calibration was made."""
    return {
        "data_path": data.source,
        "data_sha256": data.text_sha256,
        "payload_com": options.payload_com,
        "payload_range_kg": _payload_range(data),
        "target_offsets_source": source,
        "cross_validation": None if choice is None else choice_record(choice, warning),
    }


def _payload_range(data: MeasurementSet) -> tuple[float, float]:
    """The least and largest payload of the identification rows [kg] (all rows when none is marked)."""
    ident = np.asarray(data.sets) != "validation"
    payload = np.asarray(data.payload_kg, dtype=float)[ident if ident.any() else slice(None)]
    return float(payload.min()), float(payload.max())


def _problem_options(
    options: CalibrationOptions, offsets: Array | None, frame: str, table: MdhTable
) -> IdentificationOptions:
    """The identification problem's options of a calibration's (a payload centre of mass within the arm)."""
    check_payload_com(options.payload_com, table)
    com = np.zeros(3) if options.payload_com is None else np.asarray(options.payload_com, dtype=float).reshape(3)
    return IdentificationOptions(
        target_offsets=offsets,
        identify_targets=options.identify_targets,
        frame=frame,
        compliance=options.compliance,
        payload_com=com,
        gravity=options.gravity,
        identify_payload_com=options.payload_com is None,
    )


def _target_offsets(options: CalibrationOptions, data: MeasurementSet) -> tuple[Array | None, str]:
    """Sphere offsets [m], shape (S, 3), and where they came from; None when neither options nor data give them."""
    if options.target_offsets is None or np.size(options.target_offsets) == 0:
        if data.target_offsets is None:
            return None, "not given, start at zero"
        name = data.source.name if data.source is not None else "the data"
        return np.array(data.target_offsets), f"from the '# target_offset_mm' comment of {name}"
    offsets = real_array("target_offsets", options.target_offsets, "sphere offsets [m] of shape (S, 3)", 3)
    if len(offsets) != data.n_targets:
        reason = f"the data have {data.n_targets} spheres but {len(offsets)} offsets were given"
        raise OptionsError("target_offsets", reason)
    if problem := target_offset_problem(offsets):
        raise OptionsError("target_offsets", problem)
    return offsets, options.target_offsets_source


def _where(data: MeasurementSet) -> str:
    return f"{data.source}: " if data.source else ""


def _problem(
    nominal: MdhRobot, ident: MeasurementSet, params: Params, options: IdentificationOptions
) -> IdentificationProblem:
    """The problem with the columns ``params`` names (default: the package's), and the gravity columns kept.

    Harmonic terms that the joint offsets and gravity columns already hold are left out
    (:func:`mdhcal.identification.independent_harmonics`).
    """
    try:
        problem = build_identification_problem(nominal, ident, None, options)
        if params is None:
            return problem
        parameters = _parameters(params, nominal, problem.parameters, ident.n_targets)
        dropped = _dropped(params)  # a gravity column the list drops stays out (the refusals advise it)
        gravity = problem.parameters.group(GRAVITY)
        kept = ParameterSet(tuple(p for p in gravity if p.name not in parameters.names and p.name not in dropped))
        columns = independent_harmonics(nominal, parameters + kept)  # no term the offsets or gravity hold
        return build_identification_problem(nominal, ident, columns, options)
    except IdentificationError as err:
        raise IdentificationError(f"{_where(ident)}cannot identify from {len(ident)} poses: {err}") from err


def _dropped(params: Params) -> set[str]:
    """The names a list of names and groups drops (``-name``)."""
    if isinstance(params, ParameterSet):
        return set()
    tokens = params.split(",") if isinstance(params, str) else list(params)
    return {t.strip()[1:] for t in tokens if t.strip().startswith("-")}


def _parameters(params: Params, nominal: MdhRobot, default: ParameterSet, n_targets: int) -> ParameterSet:
    if isinstance(params, ParameterSet):
        return params
    spec = params if isinstance(params, str) else ",".join(params)
    return select_parameters(spec, nominal.table, default, n_targets)


def _columns(
    nominal: MdhRobot,
    ident: MeasurementSet,
    robot: RobotModel,
    problem_options: IdentificationOptions,
    options: CalibrationOptions,
    progress: Progress,
) -> tuple[ModelChoice | None, str, IdentificationProblem]:
    """The model choice (None without ``select``), its warning, and the problem on the identification rows."""
    if options.select is None:
        return None, "", _problem(nominal, ident, options.params, problem_options)
    return _chosen_problem(nominal, ident, robot, problem_options, options, progress)


def _chosen_problem(
    nominal: MdhRobot,
    ident: MeasurementSet,
    robot: RobotModel,
    problem_options: IdentificationOptions,
    options: CalibrationOptions,
    progress: Progress,
) -> tuple[ModelChoice, str, IdentificationProblem]:
    """``select="cv"``: the model cross-validation chooses, its warning, and its problem on all identification rows."""
    n_folds = DEFAULT_FOLDS if options.folds is None else options.folds
    seed = DEFAULT_SEED if options.seed is None else options.seed
    progress(f"choosing the model by {n_folds}-fold cross-validation on {len(ident)} poses (seed {seed})")
    try:
        choice = choose_parameters(nominal, ident, problem_options, gravity=options.gravity, n_folds=n_folds, seed=seed)
        problem = build_identification_problem(nominal, ident, choice.best.parameters, problem_options)
    except IdentificationError as err:
        raise IdentificationError(f"{_where(ident)}cannot choose a model from {len(ident)} poses: {err}") from err
    return choice, extrapolation_text(choice, robot.table, tuple(ident.pose_ids)), problem


def _solve(
    problem: IdentificationProblem, ident: MeasurementSet, method: str, loss: str, progress: Progress
) -> IdentificationResult:
    n = len(ident)
    progress(f"identifying {len(problem.parameters)} parameters from {n} poses ({method}, {loss} loss)")
    try:
        return identify(problem, method=method, loss=loss)
    except IdentificationError as err:
        raise IdentificationError(f"{_where(ident)}cannot identify from {n} poses: {err}") from err


def _payload_notes(problem: IdentificationProblem, ident: MeasurementSet, com_given: bool) -> list[str]:
    """A payload centre of mass only with compliances or gravity; notes when the payloads cannot separate them."""
    if not any(p.group in (COMPLIANCE, GRAVITY) for p in problem.parameters):
        if com_given:
            raise OptionsError("payload_com", "needs {compliance} or {gravity} (or their parameters in {params})")
        return []
    notes = []
    if any(p.group == COMPLIANCE for p in problem.parameters) and not np.any(ident.payload_kg > 0):
        notes.append("every identification row has payload_kg 0: the compliances are seen through the arm's own weight")
    if any(p.group == GRAVITY for p in problem.parameters) and len(np.unique(ident.payload_kg)) == 1:
        notes.append(
            f"every identification row has payload_kg {ident.payload_kg[0]:g}: the gravity model holds at "
            "that payload only (rows with other payloads identify the compliance and the payload's centre "
            "of mass)"
        )
    return notes


def _validated(
    result: IdentificationResult,
    nominal: MdhRobot,
    validation: MeasurementSet,
    records: dict,
    notes: list[str],
    progress: Progress,
) -> tuple[Calibration, Evaluation | None, float | None]:
    """The calibration of ``result`` (``records``: keywords of :meth:`Calibration.from_result`), validated."""
    calibration = Calibration.from_result(result, **records)
    if not len(validation):
        return calibration, None, None
    progress(f"validating on {len(validation)} held-out poses")
    evaluation = evaluate(validation, calibration)
    try:
        predicted = predicted_rmse(result, nominal, validation, payload_com=records["payload_com"])
    except IdentificationError as err:
        notes.append(f"no predicted validation RMSE: {err}")
        predicted = None
    record = ValidationRecord.of(
        len(validation), len(evaluation.labels), evaluation.before, evaluation.after, predicted_rmse=predicted
    )
    return Calibration.from_result(result, **records, validation=record), evaluation, predicted
