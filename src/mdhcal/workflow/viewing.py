"""The 3-D scene of a calibration: the job of ``mdhcal view`` (the live server stays with the command line).

::

    scene = mdhcal.view(calibration, held_out, html="calib/scene.html")

draws the nominal arm (ghost) and the corrected one with their own meshes at
every pose of the data, the measured points coloured by their residual, and
writes the scene as one self-contained HTML file.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, replace
from numbers import Integral
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from .._file_kinds import SCENE
from .._output_file import check_output_file, staged_output_file
from .._runs import new_run_id
from .._text import as_path, brief
from ..calibration import Calibration, Registration
from ..calibration import register as register_session
from ..calibration.evaluation import evaluate, nominal_calibration
from ..exceptions import OptionsError
from ..measurements import MeasurementSet
from ..model.loading import RobotModel
from ..model.mdh import MdhTable
from ..report.calibration_scene import SceneSource, make_scene, scene_source, write_scene_html
from ._inputs import as_calibration, as_measurements, with_overrides
from .saved_calibration import SavedCalibration

if TYPE_CHECKING:
    from ..report.scene import Scene

WRITER = SCENE.writer


@dataclass(frozen=True)
class ViewOptions:
    """What :func:`view` draws and how.

    Attributes:
        pose: The pose shown first: a pose id of the data, or a 1-based row number (text or an int);
            None: the pose with the median error before calibration (the home pose without data).
        magnify: Draw the corrected arm's difference from the nominal this many times larger;
            None: a round factor that draws the largest displacement of a link about 15 cm.
        nominal_urdf: The robot's own URDF, drawn as the nominal model; None: generated from the MD-H table.
        corrected_urdf: The corrected URDF (``corrected.urdf`` of the calibration's set); None:
            generated from the corrected table.
        base_frame: The URDF link the MD-H base is expressed in; None: each file's root link.
        package_dirs: Folders holding ROS packages, searched first for ``package://`` meshes.
        force: With ``html``: replace a file mdhcal did not write (never one of its own of another kind).
        register: A new set-up: register the data's tracker and sphere offsets on K spread poses
            (an int), on these pose ids, or as a given :class:`~mdhcal.calibration.Registration`,
            with the calibration frozen, and draw the points through it; None: the calibration's own.
        target_offsets: For a robot drawn alone: the sphere centres in the flange frame [m], shape (S, 3);
            None: the data's (``# target_offset_mm:``), else zero. A calibration holds its own.
    """

    pose: str | int | None = None
    magnify: float | None = None
    nominal_urdf: str | Path | None = None
    corrected_urdf: str | Path | None = None
    base_frame: str | None = None
    package_dirs: tuple[str | Path, ...] = ()
    force: bool = False
    register: int | tuple[str, ...] | Registration | None = None
    target_offsets: npt.ArrayLike | None = None


def view(
    calibration: object,
    data: MeasurementSet | None = None,
    *,
    html: str | Path | None = None,
    options: ViewOptions | None = None,
    **overrides: object,
) -> Scene:
    """The scene of a calibration at the poses of ``data``; with ``html``, also written as one HTML file.

    Args:
        calibration: A :class:`~mdhcal.calibration.Calibration` or the run :func:`mdhcal.calibrate` returns.
            A run whose table came from the user's URDF draws that URDF and that URDF corrected,
            as ``mdhcal identify`` does (unless ``nominal_urdf`` is given). A calibration read from its
            set (:func:`mdhcal.workflow.open_calibration`) draws the set's ``corrected.urdf``
            (:func:`set_urdfs`). A robot (:func:`mdhcal.load_robot`) is drawn alone, its own URDF
            when it was loaded from one (:func:`nominal_view`).
        data: The poses drawn, with their measured points; None: the home pose alone.
        html: The self-contained HTML file to write (atomically; an existing file only when it is a
            scene, or one mdhcal did not write with ``force``; never a link, an input or a file of a set).
        options: What to draw; default :class:`ViewOptions`.
        **overrides: Fields of :class:`ViewOptions` to replace.

    Returns:
        The scene (:class:`mdhcal.report.scene.Scene`), to serve with :func:`mdhcal.report.scene.open_viewer`.

    Raises:
        OptionsError: a pose without data or not in them (option ``pose``), a magnification that
            draws a link beyond 100 m (option ``magnify``), sphere offsets given with a calibration
            (option ``target_offsets``), see also :func:`nominal_view` and :func:`set_urdfs`.
        OutputError: when ``html`` may not be replaced.
    """
    data = None if data is None else as_measurements(data)
    options = with_overrides(ViewOptions, options, overrides)
    calibration, options = _drawn(calibration, data, options)
    model = _own_urdf_model(calibration)
    calibration = as_calibration(calibration)
    if options.pose is not None and data is None:
        raise OptionsError("pose", "needs {data}")
    inputs = () if data is None or data.source is None or not Path(data.source).is_file() else (data.source,)
    path = None
    if html is not None:
        rules = {"kind": SCENE, "force": options.force, "inputs": inputs}
        path = check_output_file(as_path(html, "html"), **rules)  # before the work
    if options.register is not None and data is not None:
        registration = options.register
        if not isinstance(registration, Registration):
            registration = register_session(calibration, data, registration)
        calibration = registration.apply(calibration)
    evaluation = evaluate(data, calibration) if data is not None else None
    row = None if options.pose is None or data is None else pose_row(options.pose, data)
    with tempfile.TemporaryDirectory(prefix="mdhcal-view-") as work:
        source = _source(options) if model is None else _run_source(model, calibration, options, Path(work))
        scene = make_scene(calibration, source, data, evaluation, Path(work), start_row=row, magnify=options.magnify)
    if path is not None:
        with staged_output_file(path) as tmp:
            write_scene_html(tmp, scene, run_id=new_run_id())
    return scene


def _drawn(subject: object, data: MeasurementSet | None, options: ViewOptions) -> tuple[object, ViewOptions]:
    """What :func:`view` draws, and its URDF files: a robot's own URDF, a set's ``corrected.urdf``."""
    if isinstance(subject, RobotModel):
        own = subject.source if subject.source.suffix.lower() == ".urdf" and subject.urdf is not None else None
        nominal = own if options.nominal_urdf is None else options.nominal_urdf
        corrected = nominal if options.corrected_urdf is None else options.corrected_urdf
        calibration = nominal_view(subject.table, data, options.target_offsets)
        return calibration, replace(options, nominal_urdf=nominal, corrected_urdf=corrected)
    if options.target_offsets is not None:
        raise OptionsError("target_offsets", "only for a robot drawn alone: a calibration holds its sphere offsets")
    if isinstance(subject, SavedCalibration) and options.corrected_urdf is None:
        nominal, corrected = set_urdfs(subject.path, options.nominal_urdf)
        return subject, replace(options, nominal_urdf=nominal, corrected_urdf=corrected)
    return subject, options


def _source(options: ViewOptions) -> SceneSource:
    """The URDF files drawn; a corrected URDF beside a nominal one keeps its mesh URIs relative to the nominal."""
    nominal, corrected = options.nominal_urdf, options.corrected_urdf
    source = scene_source(nominal, corrected, options.base_frame, options.package_dirs)
    if nominal is not None and corrected is not None and Path(corrected) != Path(nominal):
        return SceneSource(
            source.nominal_urdf, source.corrected_urdf, source.base_frame, source.package_dirs, Path(nominal).parent
        )
    return source


def _own_urdf_model(run: object) -> RobotModel | None:
    """The model of a calibration run (its ``robot`` or ``model``) when its table came from the user's URDF."""
    for name in ("robot", "model"):
        model = getattr(run, name, None)
        if isinstance(model, RobotModel) and model.extraction is not None:
            return model
    return None


def _run_source(model: RobotModel, calibration: Calibration, options: ViewOptions, work: Path) -> SceneSource:
    """The user's URDF and that URDF corrected (written into ``work``), as ``mdhcal identify`` draws them."""
    if options.nominal_urdf is not None:
        return _source(options)
    corrected = options.corrected_urdf
    if corrected is None:
        corrected = work / "corrected.urdf"
        corrected.write_text(model.corrected_urdf_text(calibration.corrected_table) or "", encoding="utf-8")
    base = model.extraction.base_frame if model.extraction is not None else None
    dirs = tuple(Path(p) for p in options.package_dirs)
    return SceneSource(Path(model.source), Path(corrected), base, dirs, Path(model.source).parent)


def nominal_view(
    table: MdhTable, data: MeasurementSet | None, target_offsets: npt.ArrayLike | None = None
) -> Calibration:
    """The calibration :func:`view` draws for the nominal model alone: it changes nothing.

    Args:
        table: The nominal model.
        data: The poses to draw, or None.
        target_offsets: The sphere centres in the flange frame [m], shape (S, 3); None: the data's
            (``# target_offset_mm:``), else zero.

    Raises:
        OptionsError: when ``target_offsets`` has another number of spheres than the data (option ``target_offsets``).
    """
    if target_offsets is not None:
        offsets = np.asarray(target_offsets, dtype=float).reshape(-1, 3)
        if data is not None and len(offsets) != data.n_targets:
            reason = f"the data have {data.n_targets} spheres but {len(offsets)} offsets were given"
            raise OptionsError("target_offsets", reason)
    elif data is not None and data.target_offsets is not None:
        offsets = np.asarray(data.target_offsets)
    else:
        offsets = np.zeros((data.n_targets if data else 1, 3))
    return nominal_calibration(table, offsets)


def set_urdfs(
    calibration_file: str | Path | None, nominal_urdf: str | Path | None = None
) -> tuple[Path | None, Path | None]:
    """The URDF files :func:`view` draws for a set: its options ``nominal_urdf`` and ``corrected_urdf``.

    Args:
        calibration_file: The ``calibration.yaml`` of a set: the corrected arm is its ``corrected.urdf``
            (generated when the set has none); None: the nominal model alone, drawn twice.
        nominal_urdf: The robot's own URDF; None: generated from the MD-H table.

    Raises:
        OptionsError: a ``nominal_urdf`` for a set without ``corrected.urdf`` (option ``nominal_urdf``).
    """
    nominal = None if nominal_urdf is None else Path(nominal_urdf)
    if calibration_file is None:
        return nominal, nominal
    beside = Path(calibration_file).with_name("corrected.urdf")
    if beside.is_file():
        return nominal, beside
    if nominal is not None:
        reason = f"needs the corrected URDF of the calibration, {beside}, which does not exist"
        raise OptionsError("nominal_urdf", reason)
    return None, None


def pose_row(pose: str | int, data: MeasurementSet) -> int:
    """The 0-based row of a pose id of ``data``, or of a 1-based row number (as text or an int).

    Raises:
        OptionsError: when ``data`` has no such pose (option ``pose``), or ``pose`` is neither text nor an int.
    """
    if isinstance(pose, Integral) and not isinstance(pose, bool):  # an int was an AttributeError (isdigit)
        pose = str(int(pose))
    if not isinstance(pose, str):
        raise OptionsError("pose", f"expected a pose id or a 1-based row number, got {brief(pose)}")
    if pose in data.pose_ids:
        return data.pose_ids.index(pose)
    if pose.isdigit() and 1 <= int(pose) <= len(data):
        return int(pose) - 1
    raise OptionsError(
        "pose", f"no pose {brief(pose)} in {data.source} (ids such as {brief(data.pose_ids[0])}, or 1..{len(data)})"
    )
