"""The command line's jobs as plain functions: model, data, identify, validate, compensate.

Each function takes and returns package objects (SI units inside) and raises
:class:`~mdhcal.exceptions.MdhcalError` on bad input; :mod:`mdhcal.cli` only
parses arguments and prints. The demo and the command line run the same code:
``mdhcal demo`` is ``mdhcal simulate --split`` followed by ``mdhcal identify``.

Target offsets (the sphere centre in the flange frame) come, in this order,
from the command line, from a ``# target_offset_mm: X, Y, Z`` comment in the
data file (``mdhcal simulate`` writes one; several spheres are separated by
``;``), or are zero.
"""

from __future__ import annotations

import csv
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import numpy.typing as npt
import yourdfpy

from . import default_model_path
from ._yaml import line_of, read_yaml
from .compensate import CompensationResult
from .exceptions import IdentificationError, InputError, MdhcalError, ModelError
from .export import CALIBRATION_FORMAT, Calibration, export_calibration
from .identify import build_identification_problem
from .jacobian import predict_points
from .mdh import MdhTable, load_mdh_yaml
from .measurements import MeasurementSet, load_measurements, pose_id_problem, save_measurements
from .metrics import Metrics, compute_metrics
from .parameters import KINEMATIC, TARGET, Parameter, ParameterSet, group_parameters, parameter_from_name
from .result import IdentificationResult, identify
from .robot import MdhRobot
from .simulate import Experiment, simulate_experiment
from .urdf import POINT_JOINT, apply_table, joint_origins, load_urdf

Array = npt.NDArray[np.float64]
Progress = Callable[[str], None]

SIMULATED_MARK = "# simulated by mdhcal"
_OFFSET_RE = re.compile(r"#\s*target_offsets?_mm\s*:(.*)$", re.IGNORECASE)
_KINDS = ("theta", "d", "a", "alpha", "beta")


class OptionError(MdhcalError):
    """A command-line value that is wrong (the command line exits with 2).

    Attributes:
        option: The option, e.g. ``--params``.
    """

    def __init__(self, option: str, reason: str) -> None:
        self.option = option
        super().__init__(f"argument {option}: {reason}")


def _silent(_: str) -> None:
    pass


# --- model --------------------------------------------------------------------


@dataclass(frozen=True)
class Model:
    """The nominal model of a run.

    Attributes:
        table: The nominal MD-H table.
        source: The file it came from (the MD-H YAML, or the URDF).
        urdf: The user's URDF, the base of the corrected URDF; None to
            generate the URDF from the table.
        notes: Remarks for the user (printed on stderr).
    """

    table: MdhTable
    source: Path
    urdf: yourdfpy.URDF | None = None
    notes: tuple[str, ...] = ()


def load_model(path: str | Path | None) -> Model:
    """The nominal model from an MD-H YAML, or a URDF with ``<name>.mdh.yaml`` beside it.

    Args:
        path: ``robot.mdh.yaml`` (any ``.yaml``/``.yml``), ``robot.urdf``
            (its table is ``robot.mdh.yaml`` in the same folder), or None for
            the arm shipped with mdhcal.

    Raises:
        InputError: on a missing or bad file, or a URDF without its table or
            without the table's joints.
    """
    if path is None:
        return Model(load_mdh_yaml(default_model_path()), default_model_path())
    path = Path(path)
    if not path.is_file():
        raise InputError("model file not found", path=path)
    suffix = path.suffix.lower()
    if suffix in (".yaml", ".yml"):
        return Model(load_mdh_yaml(path), path)
    if suffix != ".urdf":
        raise InputError("unknown model file type: give an MD-H table (.mdh.yaml) or a URDF (.urdf)", path=path)
    yaml_path = path.with_name(path.name[: -len(".urdf")] + ".mdh.yaml")
    if not yaml_path.is_file():
        reason = f"a URDF model needs its MD-H table beside it, but {yaml_path} does not exist"
        raise InputError(reason, path=path)
    table = load_mdh_yaml(yaml_path)
    urdf = load_urdf(path)
    try:
        apply_table(urdf, table)
    except ModelError as err:
        raise InputError(f"does not match {yaml_path.name}: {err}", path=path) from err
    notes = []
    origins = {joint.name: joint.origin for joint in urdf.robot.joints}
    if any(not np.allclose(origins[n], o, atol=1e-9) for n, o in joint_origins(table).items()):
        notes.append(f"{path.name}: joint origins differ from {yaml_path.name}; the MD-H table is the nominal model")
    if POINT_JOINT not in origins:
        notes.append(f"{path.name} has no '{POINT_JOINT}': corrected.urdf is generated from the MD-H table")
        urdf = None
    return Model(table, path, urdf, tuple(notes))


# --- parameters ---------------------------------------------------------------


def parameter_groups(table: MdhTable, n_targets: int = 1) -> dict[str, list[str]]:
    """Group name -> parameter names: the package's groups, the MD-H kinds, ``link<k>``."""
    groups = {}
    for group in ("kinematic", "base", "target", "compliance"):
        try:
            groups[group] = group_parameters(group, table, n_targets).names
        except InputError:  # a group this version of the package does not have
            continue
    kinematic = ParameterSet.kinematic(table)
    for kind in _KINDS:
        groups[kind] = [p.name for p in kinematic if p.kind == kind]
    for k in range(1, table.n_joints + 1):
        groups[f"link{k}"] = [p.name for p in kinematic if p.index == k]
    return groups


def select_parameters(spec: str, table: MdhTable, default: ParameterSet, n_targets: int = 1) -> ParameterSet:
    """The parameters named by a comma-separated list of names and groups.

    ``-name`` drops a name or a group; a list of drops only starts from
    ``default``. Kinematic parameters keep the order of Eq. (4), the others
    follow in the order given. ``dbeta<k>`` gives link k a beta error even when
    the nominal table has none.

    Raises:
        OptionError: on an unknown name or an empty selection.
    """
    groups = parameter_groups(table, n_targets)
    tokens = [t.strip() for t in spec.split(",") if t.strip()]
    only_drops = all(t.startswith("-") for t in tokens)
    chosen: dict[str, Parameter] = {p.name: p for p in default} if only_drops else {}
    for token in tokens:
        name = token.lstrip("-")
        names = groups.get(name, [name])
        for parameter in (parameter_from_option(n, table, n_targets) for n in names):
            if token.startswith("-"):
                chosen.pop(parameter.name, None)
            else:
                chosen.setdefault(parameter.name, parameter)
    if not chosen:
        raise OptionError("--params", f"{spec!r} selects no parameter")
    beta_links = [p.index for p in chosen.values() if p.group == KINEMATIC and p.kind == "beta"]
    order = ParameterSet.kinematic(table, beta_links).names
    kinematic = [chosen[n] for n in order if n in chosen]
    return ParameterSet(tuple(kinematic + [p for p in chosen.values() if p.group != KINEMATIC]))


def parameter_from_option(name: str, table: MdhTable, n_targets: int) -> Parameter:
    """The parameter ``name`` stands for, checked against the model and the data."""
    try:
        parameter = parameter_from_name(name)
    except InputError:
        parameter = None
    if parameter is not None:
        limit = n_targets if parameter.group == TARGET else table.n_joints
        if 1 <= parameter.index <= limit or parameter.index == 0:
            return parameter
    groups = ", ".join(parameter_groups(table, n_targets))
    raise OptionError("--params", f"unknown parameter or group {name!r} (groups: {groups}; names like dd3)")


def load_errors(path: str | Path, table: MdhTable) -> dict[str, float]:
    """True kinematic errors for the simulator: name -> value in mm / deg.

    The file is YAML or JSON: a mapping ``name: value`` (``dd2: 0.208``), or an
    mdhcal calibration file (its parameter values; target offsets are ignored).

    Raises:
        InputError: naming the file, line and key of a bad entry.
    """
    path = Path(path)
    data = read_yaml(path)
    if isinstance(data, dict) and data.get("format") == CALIBRATION_FORMAT:
        entries = data.get("parameters") or {}
        data = {
            k: v.get("value") if isinstance(v, dict) else v for k, v in entries.items() if not k.startswith("target")
        }
        lines = entries
    else:
        lines = data
    if not isinstance(data, dict) or not data:
        raise InputError("expected a mapping of MD-H error names to values in mm / deg", path=path, line=1)
    known = set(ParameterSet.kinematic(table).names)
    out = {}
    for name, value in data.items():
        where = {"path": path, "line": line_of(lines, str(name)), "field": str(name)}
        if name not in known:
            raise InputError(f"unknown MD-H error (known: {', '.join(sorted(known))})", **where)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
            raise InputError(f"expected a finite number (mm or deg), got {value!r}", **where)
        out[str(name)] = float(value)
    return out


# --- data ---------------------------------------------------------------------


def read_target_offsets_comment(path: str | Path) -> Array | None:
    """The ``# target_offset_mm: X, Y, Z[; X, Y, Z]`` comment of a data file [m], shape (S, 3), or None."""
    path = Path(path)
    with path.open(encoding="utf-8-sig") as stream:
        for number, line in enumerate(stream, start=1):
            match = _OFFSET_RE.match(line.strip())
            if not match:
                continue
            try:
                rows = [[float(v) for v in part.split(",")] for part in match.group(1).split(";")]
                offsets = np.array(rows, dtype=float)
            except ValueError:
                offsets = np.zeros((0, 0))
            if offsets.ndim != 2 or offsets.shape[1:] != (3,) or not np.all(np.isfinite(offsets)):
                raise InputError(
                    "expected X, Y, Z in mm (';' between spheres)", path=path, line=number, field="target_offset_mm"
                )
            return offsets * 1e-3
    return None


def resolve_target_offsets(
    option_mm: Sequence[Sequence[float]] | None, data: MeasurementSet
) -> tuple[Array | None, str]:
    """Sphere offsets [m], shape (S, 3), and where they came from; None when neither option nor comment gives them."""
    n = data.n_targets
    if option_mm:
        offsets, source = np.array(option_mm, dtype=float) * 1e-3, "from --target-offset-mm"
    else:
        offsets = read_target_offsets_comment(data.source) if data.source is not None else None
        if offsets is None:
            return None, "not given, start at zero"
        source = f"from the '# target_offset_mm' comment of {data.source.name}"
    if len(offsets) != n:
        raise OptionError("--target-offset-mm", f"the data have {n} spheres but {len(offsets)} offsets were given")
    return offsets, source


def select_rows(data: MeasurementSet, which: str = "auto") -> tuple[MeasurementSet, str]:
    """Rows to evaluate: ``auto`` (validation rows if any, else all), ``all``, ``validation``, ``identification``.

    Raises:
        InputError: when the selection is empty.
    """
    validation = np.array([s == "validation" for s in data.sets], dtype=bool)
    if which == "auto":
        which = "validation" if validation.any() else "all"
    mask = {"all": np.ones(len(data), bool), "validation": validation, "identification": ~validation}[which]
    if not mask.any():
        raise InputError(f"no {which} rows (see the 'set' column)", path=data.source, field="set")
    return data.subset(mask), which


def concatenate(first: MeasurementSet, second: MeasurementSet) -> MeasurementSet:
    """The rows of both sets, in order (same joints and spheres)."""
    return MeasurementSet(
        q=np.vstack([first.q, second.q]),
        points=np.concatenate([first.points, second.points]),
        pose_ids=first.pose_ids + second.pose_ids,
        sets=first.sets + second.sets,
        payload_kg=np.concatenate([first.payload_kg, second.payload_kg]),
        sigma=None if first.sigma is None or second.sigma is None else np.concatenate([first.sigma, second.sigma]),
    )


def write_simulated(
    data: MeasurementSet, path: Path, offsets_mm: Array, description: str, *, force: bool = False
) -> Path:
    """Write simulated data; never over a file that mdhcal did not simulate (unless ``force``).

    The file starts with a ``# simulated by mdhcal`` comment and the target
    offset comment that :func:`resolve_target_offsets` reads back.
    """
    path = Path(path)
    if path.exists() and not force:
        with path.open(encoding="utf-8", errors="replace") as stream:
            if not stream.readline().startswith(SIMULATED_MARK):
                raise MdhcalError(
                    f"{path}: exists and was not simulated by mdhcal; refusing to overwrite it "
                    "(choose another file, or --force)"
                )
    make_output_dir(path.parent)
    save_measurements(data, path)
    offsets = "; ".join(", ".join(f"{v:g}" for v in row) for row in offsets_mm)
    body = path.read_text(encoding="utf-8")
    path.write_text(f"{SIMULATED_MARK}: {description}\n# target_offset_mm: {offsets}\n{body}", encoding="utf-8")
    return path


def make_output_dir(path: str | Path) -> Path:
    """Create an output folder (and its parents); a clear error when that is impossible."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise MdhcalError(f"{path}: cannot create the output folder: {err.strerror or err}") from err
    return path


def guard_outputs(outputs: Sequence[Path], inputs: Sequence[Path | None]) -> None:
    """Refuse to write over an input file of the same run."""
    for out in outputs:
        for source in inputs:
            if source is not None and out.exists() and source.exists() and out.samefile(source):
                raise MdhcalError(f"{out}: is an input of this run; refusing to overwrite it (choose another output)")


# --- evaluation ---------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Evaluation:
    """Measured points against the nominal and the calibrated model, one row per seen sphere.

    Attributes:
        labels: Pose id of each row (``id/s`` for sphere s when there are several).
        rows: The data row of each row, shape (K,).
        measured, predicted_before, predicted_after: Points in the base frame [m], shape (K, 3).
        before, after: Metrics of measured - predicted.
    """

    labels: tuple[str, ...]
    rows: npt.NDArray[np.int64]
    measured: Array
    predicted_before: Array
    predicted_after: Array
    before: Metrics
    after: Metrics

    @property
    def residuals_before(self) -> Array:
        return self.measured - self.predicted_before

    @property
    def residuals_after(self) -> Array:
        return self.measured - self.predicted_after

    def to_dict(self) -> dict:
        from .metrics import improvement_percent

        try:
            eta = improvement_percent(self.before, self.after)
        except ValueError:
            eta = None
        return {
            "n_points": len(self.labels),
            "before": self.before.to_dict(),
            "after": self.after.to_dict(),
            "improvement_percent": eta,
        }


def evaluate(data: MeasurementSet, calibration: Calibration) -> Evaluation:
    """Accuracy of the nominal and the calibrated model of ``calibration`` on ``data``.

    Points are compared in the base frame; tracker-frame data go through the
    calibration's tracker transform (for the nominal model too).

    Raises:
        InputError: when the data's joints, spheres or frame do not fit the calibration.
    """
    n_joints, offsets = calibration.nominal_table.n_joints, calibration.target_offsets
    if data.n_joints != n_joints or data.n_targets != len(offsets):
        raise InputError(
            f"the data have {data.n_joints} joints and {data.n_targets} spheres, the calibration "
            f"{n_joints} and {len(offsets)}",
            path=data.source,
        )
    if data.frame == "tracker" and calibration.base_transform is None:
        raise InputError(
            "points in the tracker frame, but the calibration has no tracker transform (it was made "
            "from base-frame data)",
            path=data.source,
            field="frame",
        )
    after = calibration.residuals(data, calibrated=True)
    before = calibration.residuals(data, calibrated=False)
    seen = data.visible & np.all(np.isfinite(after), axis=2)
    predicted = predict_points(calibration.corrected_robot(), data.q, offsets)[seen]
    measured = predicted + after[seen]
    pose_ids = np.repeat(np.asarray(data.pose_ids, dtype=object)[:, None], data.n_targets, axis=1)
    spheres = np.broadcast_to(np.arange(1, data.n_targets + 1), seen.shape)
    labels = [
        pid if data.n_targets == 1 else f"{pid}/{k}" for pid, k in zip(pose_ids[seen], spheres[seen], strict=True)
    ]
    return Evaluation(
        labels=tuple(labels),
        rows=np.nonzero(seen)[0],
        measured=measured,
        predicted_before=measured - before[seen],
        predicted_after=predicted,
        before=compute_metrics(before[seen]),
        after=compute_metrics(after[seen]),
    )


# --- identification -----------------------------------------------------------


@dataclass(frozen=True, eq=False)
class IdentifyOutcome:
    """What :func:`run_identification` did.

    Attributes:
        result: The identification.
        calibration: As written to ``calibration.yaml``.
        validation: Accuracy on the validation rows, or None when there are none.
        n_identification: Number of identification rows.
        offsets_source: Where the target offsets came from.
        files: Kind -> written path.
    """

    result: IdentificationResult
    calibration: Calibration
    validation: Evaluation | None
    n_identification: int
    offsets_source: str
    files: dict[str, Path]


def run_identification(
    model: Model,
    data: MeasurementSet,
    out_dir: str | Path,
    *,
    method: str = "damped",
    loss: str = "linear",
    params: str | None = None,
    target_offsets_mm: Sequence[Sequence[float]] | None = None,
    report: bool = True,
    progress: Progress = _silent,
) -> IdentifyOutcome:
    """Identify on the identification rows, validate on the validation rows, write the files.

    Rows whose ``set`` is ``validation`` are held out; all others identify.
    Writes ``calibration.yaml``, ``corrected.mdh.yaml``, ``corrected.urdf`` and
    (with ``report``) ``report.html`` into ``out_dir``.

    Raises:
        MdhcalError: when the data cannot be used or the identification cannot be done.
    """
    out = Path(out_dir)
    names = ("calibration.yaml", "corrected.mdh.yaml", "corrected.urdf", "report.html")
    guard_outputs([out / n for n in names], [data.source, model.source])
    offsets, source = resolve_target_offsets(target_offsets_mm, data)
    ident, validation = data.split()
    if len(ident) == 0:
        raise InputError("no identification rows (every row is in the validation set)", path=data.source, field="set")
    nominal = MdhRobot.from_table(model.table, (0.0, 0.0, 0.0) if offsets is None else offsets[0])
    where = f"{data.source}: " if data.source else ""
    try:
        problem = build_identification_problem(nominal, ident, None, target_offsets=offsets)
        if params is not None:
            parameters = select_parameters(params, model.table, problem.parameters, data.n_targets)
            problem = build_identification_problem(nominal, ident, parameters, target_offsets=offsets)
        progress(f"identifying {len(problem.parameters)} parameters from {len(ident)} poses ({method}, {loss} loss)")
        result = identify(problem, method=method, loss=loss)
    except IdentificationError as err:
        raise IdentificationError(f"{where}cannot identify from {len(ident)} poses: {err}") from err
    extra = {"target_offsets_source": source}
    calibration = Calibration.from_result(result, data_path=data.source, extra=extra)
    evaluation = None
    if len(validation):
        progress(f"validating on {len(validation)} held-out poses")
        evaluation = evaluate(validation, calibration)
        extra["validation"] = {"n_poses": len(validation), **evaluation.to_dict()}
        calibration = Calibration.from_result(result, data_path=data.source, extra=extra)
    progress(f"exporting the calibration to {out}")
    make_output_dir(out)
    files = export_calibration(calibration, out, nominal_urdf=model.urdf)
    if report:
        progress("writing report.html")
        files["report"] = _write_report(out / "report.html", result, evaluation)
    return IdentifyOutcome(result, calibration, evaluation, len(ident), source, files)


def _write_report(path: Path, result: IdentificationResult, evaluation: Evaluation | None) -> Path:
    from .report import write_report

    outliers = list(result.outliers)
    if evaluation is None:
        return write_report(path, result, outliers=outliers)
    return write_report(
        path,
        result,
        validation_before=evaluation.before,
        validation_after=evaluation.after,
        validation_residuals_before=evaluation.residuals_before,
        validation_residuals_after=evaluation.residuals_after,
        validation_pose_ids=evaluation.labels,
        outliers=outliers,
    )


def representative_row(evaluation: Evaluation) -> int:
    """The data row (pose) whose error before calibration is the median one."""
    norms = np.linalg.norm(evaluation.residuals_before, axis=1)
    return int(evaluation.rows[np.argsort(norms)[len(norms) // 2]])


def nominal_calibration(table: MdhTable, target_offsets: Array) -> Calibration:
    """A calibration that changes nothing: to view or evaluate the nominal model alone."""
    parameters = ParameterSet.kinematic(table)
    zeros = np.zeros(len(parameters))
    return Calibration(table, parameters, zeros, zeros, ("held",) * len(parameters), np.asarray(target_offsets) * 1e3)


def scene_robots(calibration: Calibration) -> tuple[MdhRobot, MdhRobot]:
    """The nominal and the calibrated robot of a calibration, measured point at the first sphere."""
    return MdhRobot.from_table(calibration.nominal_table, calibration.target_offsets[0]), calibration.corrected_robot()


def scene_points(evaluation: Evaluation | None) -> dict[str, Array]:
    """The keyword arguments of :func:`mdhcal.viz.build_scene` for the points of ``evaluation``."""
    if evaluation is None:
        return {}
    return {
        "measured": evaluation.measured,
        "predicted_before": evaluation.predicted_before,
        "predicted_after": evaluation.predicted_after,
    }


def write_scene(path: Path, calibration: Calibration, q: Array, evaluation: Evaluation | None) -> Path:
    """The meshcat scene at ``q`` [rad], shape (n,), with the points of ``evaluation``, as one HTML file."""
    from .viz import write_static_html

    nominal, calibrated = scene_robots(calibration)
    return write_static_html(path, nominal, calibrated, q, **scene_points(evaluation))


# --- simulation and the demo --------------------------------------------------


DEMO_TARGET_OFFSET_MM = (60.0, 40.0, 100.0)
DEMO_POSES = 50
DEMO_NOISE_MM = 0.01


def simulate_data(
    model: Model,
    n_poses: int,
    *,
    errors: str | dict[str, float] = "table5",
    noise_mm: float = DEMO_NOISE_MM,
    seed: int = 0,
    target_offset_mm: Sequence[float] = DEMO_TARGET_OFFSET_MM,
    split: bool = False,
) -> tuple[MeasurementSet, Experiment]:
    """Simulated tracker data: ``n_poses`` rows, or ``n_poses`` identification + ``n_poses`` validation rows.

    Without ``split`` the rows have no set (ids ``P001``...); with it they are
    ``I001``... (identification) then ``V001``... (validation), two separate
    pose samples as in :func:`mdhcal.simulate.simulate_experiment`.

    Raises:
        MdhcalError: when the errors do not fit the model or the poses cannot be sampled.
    """
    try:
        experiment = simulate_experiment(
            model.table,
            errors=errors,
            n_identification=n_poses,
            n_validation=n_poses if split else 0,
            noise_mm=noise_mm,
            target_offset=np.asarray(target_offset_mm, dtype=float) * 1e-3,
            seed=seed,
        )
    except InputError as err:
        raise MdhcalError(f"{model.source}: the errors do not fit the model: {err}") from err
    except ValueError as err:  # the pose sampler cannot meet its constraints
        raise MdhcalError(f"{model.source}: cannot simulate: {err}") from err
    if split:
        return concatenate(experiment.identification, experiment.validation), experiment
    ident = experiment.identification
    width = max(3, len(str(len(ident))))
    ids = tuple(f"P{i + 1:0{width}d}" for i in range(len(ident)))
    return replace(ident, sets=("",) * len(ident), pose_ids=ids), experiment


@dataclass(frozen=True, eq=False)
class DemoOutcome:
    """What :func:`run_demo` did: the simulated experiment, the identification, the files."""

    experiment: Experiment
    identification: IdentifyOutcome
    files: dict[str, Path]


def run_demo(
    out_dir: str | Path, *, seed: int = 0, model: Model | None = None, progress: Progress = _silent
) -> DemoOutcome:
    """The paper's experiment on the shipped arm: simulate, identify, validate, export, report, scene.

    Table 5 errors, 50 identification and 50 validation poses, tracker sigma
    0.01 mm, the sphere at :data:`DEMO_TARGET_OFFSET_MM` on the flange.
    """
    model = load_model(None) if model is None else model
    out = make_output_dir(out_dir)
    progress(f"simulating {DEMO_POSES} + {DEMO_POSES} poses on {model.table.name} with Table 5 errors")
    data, experiment = simulate_data(model, DEMO_POSES, seed=seed, split=True)
    description = (
        f"Table 5 errors, {DEMO_POSES} identification + {DEMO_POSES} validation poses, "
        f"noise {DEMO_NOISE_MM} mm, seed {seed}"
    )
    offsets_mm = np.array([DEMO_TARGET_OFFSET_MM])
    files = {"data": write_simulated(data, out / "data.csv", offsets_mm, description)}
    files["true_errors"] = write_true_errors(out / "true_errors.yaml", experiment)
    loaded = load_measurements(files["data"], model.table)
    outcome = run_identification(model, loaded, out, progress=progress)
    files.update(outcome.files)
    progress("writing the meshcat scene scene.html")
    validation = outcome.validation
    q = loaded.split()[1].q[representative_row(validation)]
    files["scene"] = write_scene(out / "scene.html", outcome.calibration, q, validation)
    return DemoOutcome(experiment, outcome, files)


def write_true_errors(path: Path, experiment: Experiment) -> Path:
    """The simulated robot's errors as an ``--errors`` file (mm / deg)."""
    values = experiment.true_values * experiment.parameters.display_factors()
    lines = ["# True MD-H errors of the simulated robot (mm / deg): mdhcal simulate --errors this-file"]
    lines += [f"{p.name}: {float(v)!r}" for p, v in zip(experiment.parameters, values, strict=True)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


# --- compensation targets -----------------------------------------------------


@dataclass(frozen=True, eq=False)
class Targets:
    """Nominal joint targets read from a CSV file.

    Attributes:
        q: Joint targets [rad], shape (N, n).
        pose_ids: One per row (default "1", "2", ...).
        payload_kg: Per row, or None when the file has no payload column.
        lines: 1-based file line of each row.
    """

    q: Array
    pose_ids: tuple[str, ...]
    payload_kg: Array | None
    lines: tuple[int, ...]


CARTESIAN_COLUMNS = ("x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg")
_IGNORED_TARGET_COLUMNS = re.compile(r"[xyz][0-9]*_mm|set|sigma_mm|temperature_c")


def load_targets(path: str | Path, table: MdhTable) -> Targets:
    """Read nominal joint targets: ``q1_deg``..``qn_deg``, optional ``pose`` and ``payload_kg``.

    Comments (``#``) and blank lines are skipped; the measured-point columns of
    a measurement file are ignored, so a data file can serve as targets.

    Raises:
        InputError: naming the file, line and column of the first problem.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as err:
        raise InputError(f"cannot read file: {err.strerror}", path=path) from err
    lines = [
        (k, line)
        for k, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not lines:
        raise InputError("no header row", path=path)
    header_line, header = lines[0][0], [c.strip() for c in next(csv.reader([lines[0][1]]))]
    joints = [f"q{j + 1}_deg" for j in range(table.n_joints)]
    for name in header:
        if name not in (*joints, "pose", "payload_kg") and not _IGNORED_TARGET_COLUMNS.fullmatch(name):
            raise InputError(
                f"unknown column (known: pose, {joints[0]}..{joints[-1]}, payload_kg)",
                path=path,
                line=header_line,
                field=name,
            )
    for name in joints:
        if name not in header:
            raise InputError("missing required column", path=path, line=header_line, field=name)
    if len(lines) == 1:
        raise InputError("no data rows after the header", path=path, line=header_line)
    q, ids, payload, numbers = [], [], [], []
    for number, line in lines[1:]:
        cells = [c.strip() for c in next(csv.reader([line]))]
        if len(cells) != len(header):
            raise InputError(f"expected {len(header)} cells as in the header, got {len(cells)}", path=path, line=number)
        row = dict(zip(header, cells, strict=True))
        q.append([_joint_value(row[name], table.links[j], path, number, name) for j, name in enumerate(joints)])
        pose = row.get("pose", str(len(ids) + 1))
        problem = pose_id_problem(pose) or (f"duplicate pose id {pose!r}" if pose in ids else None)
        if problem:
            raise InputError(problem, path=path, line=number, field="pose")
        ids.append(pose)
        if "payload_kg" in row:
            payload.append(_cell_number(row["payload_kg"], path, number, "payload_kg", minimum=0.0))
        numbers.append(number)
    return Targets(np.array(q), tuple(ids), np.array(payload) if "payload_kg" in header else None, tuple(numbers))


def _cell_number(cell: str, path: Path, line: int, column: str, minimum: float | None = None) -> float:
    try:
        value = float(cell) if cell else float("nan")
    except ValueError:
        raise InputError(f"not a number: {cell!r}", path=path, line=line, field=column) from None
    if not np.isfinite(value):
        raise InputError(
            "empty cell" if not cell else f"value is not finite: {cell!r}", path=path, line=line, field=column
        )
    if minimum is not None and value < minimum:
        raise InputError(f"must be >= {minimum:g}, got {value:g}", path=path, line=line, field=column)
    return value


def _joint_value(cell: str, link, path: Path, line: int, column: str) -> float:
    value_deg = _cell_number(cell, path, line, column)
    low, high = np.rad2deg(link.q_min), np.rad2deg(link.q_max)
    if not low - 1e-7 <= value_deg <= high + 1e-7:
        reason = f"{value_deg:g} deg is outside the limits [{low:g}, {high:g}] deg of {link.joint_name}"
        raise InputError(reason, path=path, line=line, field=column)
    return float(np.deg2rad(value_deg))


def write_compensation(path: Path, targets: Targets, result: CompensationResult) -> Path:
    """One row per target: pose, [payload_kg], corrected q1_deg.., Cartesian flange target, errors, status.

    Rows whose status is not ``ok`` get empty command and target cells, so that
    they cannot be sent by mistake; the status says why.
    """
    rows = result.to_rows()
    n = result.q_commands.shape[1]
    values = [f"q{j + 1}_deg" for j in range(n)] + list(CARTESIAN_COLUMNS)
    header = ["pose"] + ["payload_kg"] * (targets.payload_kg is not None) + values
    header += ["position_error_mm", "orientation_error_deg", "status"]
    with path.open("w", encoding="utf-8", newline="") as stream:
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(header)
        for k, row in enumerate(rows):
            ok = row["status"] == "ok"
            cells = [targets.pose_ids[k]]
            cells += [repr(float(targets.payload_kg[k]))] if targets.payload_kg is not None else []
            cells += [repr(float(row[name])) if ok else "" for name in values]
            cells += [f"{row['position_error_mm']:.6g}", f"{row['orientation_error_deg']:.6g}", row["status"]]
            writer.writerow(cells)
    return path
