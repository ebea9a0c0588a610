"""``mdhcal identify`` as a function: identify, validate on held-out rows, export, report."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._atomic import StagedSet
from ..calibration.calibration import Calibration
from ..calibration.evaluation import Evaluation, evaluate
from ..calibration.files import export_calibration
from ..calibration.prediction import predicted_rmse
from ..calibration.records import ValidationRecord
from ..calibration.urdf_choice import choose_urdf_model, with_urdf_model
from ..exceptions import IdentificationError, InputError
from ..identification.cross_validation import ModelChoice
from ..identification.parameters import COMPLIANCE, GRAVITY, KINEMATIC, ParameterSet
from ..identification.problem import build_identification_problem
from ..identification.result import IdentificationResult, identify
from ..measurements import MeasurementSet
from ..model.mdh import MdhTable
from ..model.robot import MdhRobot
from ..model.urdf_layout import table_urdf_text
from ..units import MM
from ._analysis import sensitivity_report_html, workspace_sensitivity
from ._files import resolve_target_offsets
from ._model import Model, OptionError, select_parameters
from ._outputs import prepare_set, text_sha256, write_set
from ._selection import DEFAULT_FOLDS, DEFAULT_SEED, choice_record, choose_parameters, extrapolation_text
from ._trust import refuse_impossible_points, refuse_untrusted
from ._urdf_only import urdf_only_section

Array = npt.NDArray[np.float64]
Progress = Callable[[str], None]

OUTPUT_NAMES = ("calibration.yaml", "corrected.mdh.yaml", "corrected.urdf", "report.html")


def _silent(_: str) -> None:
    pass


@dataclass(frozen=True, eq=False)
class IdentifyOutcome:
    """What :func:`run_identification` did.

    Attributes:
        result: The identification.
        calibration: As written to ``calibration.yaml``.
        validation: Accuracy on the validation rows, or None when there are none.
        predicted_rmse: The comprehensive RMSE the parameter covariance predicts on
            the validation rows [m], or None (no validation rows, or not computable).
        n_identification: Number of identification rows.
        offsets_source: Where the target offsets came from.
        files: Kind -> written path.
        notes: Remarks for the user.
        choice: How ``--select cv`` chose the model, or None when the parameters were given.
        choice_warning: The choice's extrapolation warning, or ''.
    """

    result: IdentificationResult
    calibration: Calibration
    validation: Evaluation | None
    predicted_rmse: float | None
    n_identification: int
    offsets_source: str
    files: dict[str, Path]
    notes: tuple[str, ...] = ()
    choice: ModelChoice | None = None
    choice_warning: str = ""


def check_joints(joints: Sequence[int], n_joints: int, option: str) -> tuple[int, ...]:
    """1-based joint numbers, each once and within the model.

    Raises:
        OptionError: naming ``option``.
    """
    joints = tuple(int(j) for j in joints)
    bad = [j for j in joints if not 1 <= j <= n_joints]
    if bad:
        raise OptionError(option, f"joint {bad[0]} does not exist (the model has joints 1..{n_joints})")
    if len(set(joints)) != len(joints):
        raise OptionError(option, "a joint is named twice")
    return joints


def run_identification(
    model: Model,
    data: MeasurementSet,
    out_dir: str | Path,
    *,
    method: str = "damped",
    loss: str = "linear",
    params: str | None = None,
    target_offsets_mm: Sequence[Sequence[float]] | None = None,
    identify_targets: bool | None = None,
    frame: str | None = None,
    compliance: Sequence[int] = (),
    payload_com_mm: Sequence[float] | None = None,
    gravity: Sequence[int] = (),
    select: str | None = None,
    seed: int = DEFAULT_SEED,
    n_folds: int = DEFAULT_FOLDS,
    report: bool = True,
    accept_untrusted: bool = False,
    progress: Progress = _silent,
    data_text: str | None = None,
    staged: StagedSet | None = None,
    scene: str | None = None,
) -> IdentifyOutcome:
    """Identify on the identification rows, validate on the validation rows, write the files.

    Rows whose ``set`` is ``validation`` are held out; all others identify.
    Writes ``calibration.yaml``, ``corrected.mdh.yaml``, ``corrected.urdf`` and
    (with ``report``) ``report.html``, one set that replaces ``out_dir`` when
    complete (:mod:`._outputs`).

    Args:
        data_text: The data file's text when it is not on disk at ``data.source``
            (standard input, the demo's data not yet in place): its comments and hash.
        staged: Write into this set (which holds more files) instead; its owner commits it.
        scene: File name of the 3-D scene the set holds beside the report (the report links it), or None.
        identify_targets: Identify the sphere offsets (starting from the given ones); default
            when they are not given and the data have several spheres or the tracker frame.
        frame: ``base`` or ``tracker``; default the data's (its ``# frame:`` comment).
        compliance: 1-based joints whose compliance to identify (uses ``payload_kg``).
        payload_com_mm: Payload centre of mass in the flange frame [mm]; default 0, 0, 0 (and, with
            ``gravity`` and varying payloads, identified).
        gravity: 1-based joints whose gravity deflection to identify without masses (``g<j>_*``).
        select: ``cv``: choose the parameters by ``n_folds``-fold cross-validation on the
            identification rows, folds seeded by ``seed`` (:mod:`._selection`); ``params`` and
            ``compliance`` must then be empty, ``gravity`` names the gravity family's joints.
        accept_untrusted: Write a result that is not trustworthy (its problems then go into every output).

    Raises:
        MdhcalError: when the data cannot be used or the identification cannot be done, when the
            measured points cannot be the arm's, or (without ``accept_untrusted``) when the result is
            not trustworthy; nothing is written then.
    """
    out = Path(out_dir)
    notes = [] if staged is not None else prepare_set(out, [data.source, model.source])
    compliance = check_joints(compliance, model.table.n_joints, "--compliance")
    gravity = check_joints(gravity, model.table.n_joints, "--gravity")
    both = sorted(set(gravity) & set(compliance))
    if both:
        raise OptionError("--gravity", f"joint {both[0]} is also in --compliance: give each joint's deflection once")
    if frame is not None and frame != data.frame:
        notes.append(f"--frame {frame}: the points are taken as {frame}-frame (the data file says {data.frame})")
        data = replace(data, frame=frame)
    offsets, source = resolve_target_offsets(target_offsets_mm, data, data_text)
    ident, validation = data.split()
    if len(ident) == 0:
        raise InputError("no identification rows (every row is in the validation set)", path=data.source, field="set")
    nominal = MdhRobot.from_table(model.table, (0.0, 0.0, 0.0) if offsets is None else offsets[0])
    com = np.zeros(3) if payload_com_mm is None else np.asarray(payload_com_mm, dtype=float) * MM
    options = {
        "target_offsets": offsets,
        "identify_targets": identify_targets,
        "frame": ident.frame,
        "compliance": compliance,
        "payload_com": com,
        "gravity": gravity,
        "identify_payload_com": payload_com_mm is None,
    }
    choice, warning = None, ""
    if select is None:
        problem = _problem(nominal, ident, model, params, options)
        _check_gravity_joints(problem, gravity)
    else:
        choice, warning, problem = _chosen_problem(
            nominal, ident, model, options, (params, compliance), (gravity, n_folds, seed), progress
        )
    _check_payload_com(problem, ident, payload_com_mm, notes)
    refuse_impossible_points(problem, ident)
    records = {
        "data_path": data.source,
        "data_sha256": text_sha256(data_text),
        "payload_com": com,
        "target_offsets_source": source,
        "cross_validation": None if choice is None else choice_record(choice, warning),
    }
    result = _solve(problem, ident, method, loss, progress)
    refuse_untrusted(result.problems(), ident, accept_untrusted, notes)
    calibration, evaluation, predicted = _calibrate(result, nominal, validation, records, notes, progress)
    calibration = with_urdf_model(calibration, choose_urdf_model(calibration, ident, validation, options))
    progress(f"exporting the calibration to {out}")

    def write(folder: Path, run_id: str) -> dict[str, Path]:
        urdf_text = corrected_urdf_text(model, calibration)
        files = export_calibration(calibration, folder, nominal_urdf=model.urdf, urdf_text=urdf_text, run_id=run_id)
        if report:
            progress("writing report.html")
            source = report_source(model.table.name, model.source, data, calibration)
            files["report"] = write_identification_report(
                folder / "report.html",
                result,
                nominal,
                ident.q,
                evaluation,
                [section for section in (urdf_only_section(calibration),) if section],
                run_id=run_id,
                source=source,
                scene=scene,
                model_choice=None if choice is None else (choice, warning),
            )
        return files

    files, written = write_set(out, write, staged)
    return IdentifyOutcome(
        result, calibration, evaluation, predicted, len(ident), source, files, (*notes, *written), choice, warning
    )


def corrected_urdf_text(model: Model | None, calibration: Calibration) -> Callable[[MdhTable], str] | None:
    """How ``corrected.urdf`` is written: corrected table -> URDF text, or None for ``export_calibration``'s own way.

    The user's URDF is corrected in place when the table came from it; the
    URDF generated from the table (``model`` None or without a URDF) is
    written by :func:`mdhcal.model.urdf_layout.table_urdf_text`, the text
    ``export_calibration`` would write, without importing yourdfpy.
    """
    if model is not None and model.extraction is not None:
        return model.corrected_urdf_text
    if model is not None and model.urdf is not None:
        return None
    offset, nominal = calibration.target_offsets[0], calibration.nominal_table
    return lambda corrected: table_urdf_text(corrected, offset, nominal=nominal)


def _problem(nominal: MdhRobot, ident: MeasurementSet, model: Model, params: str | None, options: dict):
    """The identification problem, with the columns ``--params`` names (default: the package's)."""
    try:
        problem = build_identification_problem(nominal, ident, None, **options)
        if params is not None:
            parameters = select_parameters(params, model.table, problem.parameters, ident.n_targets)
            problem = build_identification_problem(nominal, ident, parameters, **options)
    except IdentificationError as err:
        raise IdentificationError(f"{_where(ident)}cannot identify from {len(ident)} poses: {err}") from err
    return problem


def _chosen_problem(
    nominal: MdhRobot, ident: MeasurementSet, model: Model, options: dict, given: tuple, how: tuple, progress: Progress
) -> tuple[ModelChoice, str, object]:
    """``--select cv``: the model cross-validation chooses, its warning, and its problem on all identification rows.

    Args:
        given: (``--params``, ``--compliance``), which the choice replaces: both must be empty.
        how: (gravity joints, number of folds, seed).
    """
    params, compliance = given
    if params is not None:
        raise OptionError("--params", "--select cv chooses the parameters itself; give one or the other")
    if compliance:
        raise OptionError("--compliance", "--select cv compares gravity without masses (--gravity), not compliances")
    gravity, n_folds, seed = how
    progress(f"choosing the model by {n_folds}-fold cross-validation on {len(ident)} poses (seed {seed})")
    try:
        choice = choose_parameters(nominal, ident, options, gravity=tuple(gravity), n_folds=n_folds, seed=seed)
        problem = build_identification_problem(nominal, ident, choice.best.parameters, **options)
    except IdentificationError as err:
        raise IdentificationError(f"{_where(ident)}cannot choose a model from {len(ident)} poses: {err}") from err
    return choice, extrapolation_text(choice, model.table, tuple(ident.pose_ids)), problem


def _where(data: MeasurementSet) -> str:
    return f"{data.source}: " if data.source else ""


def _solve(problem, ident: MeasurementSet, method: str, loss: str, progress: Progress) -> IdentificationResult:
    n = len(ident)
    progress(f"identifying {len(problem.parameters)} parameters from {n} poses ({method}, {loss} loss)")
    try:
        return identify(problem, method=method, loss=loss)
    except IdentificationError as err:
        raise IdentificationError(f"{_where(ident)}cannot identify from {n} poses: {err}") from err


def _check_gravity_joints(problem, gravity: tuple[int, ...]) -> None:
    """Every ``--gravity`` joint is revolute and has a gravity column (a vertical axis carries no torque)."""
    table = problem.nominal.table
    prismatic = [j for j in gravity if table.links[j - 1].is_prismatic]
    if prismatic:
        j = prismatic[0]
        raise OptionError(
            "--gravity",
            f"joint {j} ({table.joint_names[j - 1]}) is prismatic: the gravity model is "
            "for revolute joints (an angle per torque): leave it out",
        )
    modelled = {p.index for p in problem.parameters if p.group == GRAVITY}
    idle = [j for j in gravity if j not in modelled]
    if idle:
        raise OptionError(
            "--gravity",
            f"joint {idle[0]} carries no gravity torque in any pose (its axis is along gravity): leave it out",
        )


def _check_payload_com(problem, ident: MeasurementSet, payload_com_mm, notes: list[str]) -> None:
    """``--payload-com-mm`` only with compliances or gravity; a note when no row carries a payload."""
    if not any(p.group in (COMPLIANCE, GRAVITY) for p in problem.parameters):
        if payload_com_mm is not None:
            raise OptionError("--payload-com-mm", "needs --compliance or --gravity (or their parameters in --params)")
        return
    if any(p.group == COMPLIANCE for p in problem.parameters) and not np.any(ident.payload_kg > 0):
        notes.append("every identification row has payload_kg 0: the compliances are seen through the arm's own weight")
    if any(p.group == GRAVITY for p in problem.parameters) and len(np.unique(ident.payload_kg)) == 1:
        notes.append(
            f"every identification row has payload_kg {ident.payload_kg[0]:g}: the gravity model holds at "
            "that payload only (rows with other payloads identify the compliance and the payload's centre "
            "of mass)"
        )


def _calibrate(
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
    predicted = _predicted_rmse(result, nominal, validation, notes, records)
    record = ValidationRecord.of(
        len(validation), len(evaluation.labels), evaluation.before, evaluation.after, predicted_rmse=predicted
    )
    return Calibration.from_result(result, **records, validation=record), evaluation, predicted


def _predicted_rmse(
    result: IdentificationResult, nominal: MdhRobot, validation: MeasurementSet, notes: list[str], records: dict
) -> float | None:
    try:
        return predicted_rmse(result, nominal, validation, payload_com=records["payload_com"])
    except IdentificationError as err:
        notes.append(f"no predicted validation RMSE: {err}")
        return None


def report_source(
    robot: str, model_file: str | Path, data: MeasurementSet, calibration: Calibration, kind: str = "Model file"
):
    """The report header's :class:`mdhcal.report.html.ReportSource`: the data's hash is the calibration's record."""
    from ..report.html import ReportSource

    record = calibration.provenance.data
    sha256 = None if record is None else record.sha256
    return ReportSource(robot, str(model_file), str(data.source or "-"), sha256, kind)


def write_identification_report(
    path: Path,
    result: IdentificationResult,
    nominal: MdhRobot,
    q: Array,
    evaluation: Evaluation | None,
    extra_sections: Sequence[tuple[str, str]] = (),
    title: str = "mdhcal calibration report",
    run_id: str | None = None,
    source=None,
    scene: str | None = None,
    model_choice: tuple[ModelChoice, str] | None = None,
) -> Path:
    """report.html: header, headline, flagged poses, Tables 6 and 7, figures, parameters, Table 8.

    ``source`` (a :class:`mdhcal.report.html.ReportSource`) fills the header; ``scene``
    names the 3-D scene beside the report, which it links.

    Table 8 (sensitivity) is computed over the identification poses ``q`` [rad],
    shape (M, n), at the nominal model with the result's sphere offsets.
    """
    from ..report.html import write_report

    kinematic = ParameterSet(tuple(p for p in result.parameters if p.group == KINEMATIC))
    sensitivity = workspace_sensitivity(nominal, q, kinematic, np.asarray(result.target_offsets))
    common = {
        "outliers": [(pose, residual / MM) for pose, residual in result.outliers],  # the report shows mm
        "sensitivity_table": sensitivity_report_html(sensitivity),
        "extra_sections": list(extra_sections) or None,
        "title": title,
        "run_id": run_id,
        "source": source,
        "scene": scene,
        "model_choice": model_choice,
    }
    if evaluation is None:
        return write_report(path, result, **common)
    return write_report(
        path,
        result,
        validation_before=evaluation.before,
        validation_after=evaluation.after,
        validation_residuals_before=evaluation.residuals_before,
        validation_residuals_after=evaluation.residuals_after,
        validation_pose_ids=evaluation.labels,
        **common,
    )
