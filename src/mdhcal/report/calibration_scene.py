"""The meshcat scene of a calibration, for ``view``, ``identify`` and ``demo``: the URDF files, pose by pose.

The scene draws two URDF files with their own visuals: the nominal one (the
user's URDF, or the URDF mdhcal generates from the MD-H table, written to a
temporary file) and the exported ``corrected.urdf``. Their visuals are placed
at every evaluated pose by :mod:`mdhcal.model.visuals`; ``package://`` URIs are
resolved by :func:`mdhcal.model.packages.find_package_dirs`.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from .._file_kinds import SCENE_MARK
from .._runs import mark_markup
from ..calibration.calibration import Calibration
from ..calibration.evaluation import Evaluation
from ..exceptions import InputError, OptionsError
from ..measurements import MeasurementSet
from ..model.loading import RobotModel
from ..model.urdf_layout import table_urdf_text
from ._scene_sample import sampled_note, scene_pose_cap, spread_sample

if TYPE_CHECKING:
    from .scene import Scene

Array = npt.NDArray[np.float64]

MAGNIFIED_SHIFT = 0.15  # [m] the largest displacement of a visual between the two arms, drawn by default
MAGNIFIED_LIMIT = 100.0  # [m] the largest displacement --magnify may draw (beyond, the scene is meaningless)


@dataclass(frozen=True)
class SceneSource:
    """The URDF files a scene draws.

    Attributes:
        nominal_urdf: The nominal URDF file, or None to generate it from the calibration's nominal table.
        corrected_urdf: The exported corrected URDF, or None to generate it from the corrected table.
        base_frame: The URDF link the MD-H base is expressed in; None: each file's root link
            (``base_link`` for a URDF mdhcal generates).
        package_dirs: Extra folders that hold ROS packages (``--package-dir``), searched first.
        mesh_dir: Where the corrected URDF's relative mesh paths start (the nominal URDF's
            folder, when the corrected one was written elsewhere); None: its own folder.
    """

    nominal_urdf: Path | None = None
    corrected_urdf: Path | None = None
    base_frame: str | None = None
    package_dirs: tuple[Path, ...] = ()
    mesh_dir: Path | None = None


def write_scene(
    path: Path,
    calibration: Calibration,
    source: SceneSource,
    data: MeasurementSet | None,
    evaluation: Evaluation | None,
    *,
    start_row: int | None = None,
    magnify: float | None = None,
    run_id: str | None = None,
) -> Path:
    """The scene of every evaluated pose of ``data`` as one self-contained HTML file.

    Args:
        path: The file to write.
        calibration: The calibration drawn.
        source: The URDF files.
        data: The poses (the rows ``evaluation`` refers to), or None for the home pose alone.
        evaluation: The points and errors of ``data``, or None.
        start_row: The data row shown first; default the one with the median error before.
        magnify: Draw the corrected arm's difference from the nominal this many times larger; default
            a round factor that draws the largest displacement of a visual at most
            :data:`MAGNIFIED_SHIFT` long (1 if it is longer already).
        run_id: The run the file belongs to, written as ``<!-- mdhcal run: ID -->``.
    """
    with tempfile.TemporaryDirectory(prefix="mdhcal-scene-") as tmp:
        scene = make_scene(calibration, source, data, evaluation, Path(tmp), start_row=start_row, magnify=magnify)
        return write_scene_html(path, scene, run_id)


def write_scene_html(path: str | Path, scene: Scene, run_id: str | None = None) -> Path:
    """A scene as one self-contained HTML file, marked ``<!-- mdhcal run: ID -->`` with ``run_id``; the path.

    The run comment is followed by the scene's mark (:data:`mdhcal._file_kinds.SCENE_MARK`): ``mdhcal view
    --html`` replaces a file that carries both, and no other.
    """
    from .scene import write_static_html

    path = write_static_html(path, scene)
    if run_id is not None:
        path.write_text(mark_markup(path.read_text(encoding="utf-8"), run_id, SCENE_MARK), encoding="utf-8")
    return path


def make_scene(
    calibration: Calibration,
    source: SceneSource,
    data: MeasurementSet | None,
    evaluation: Evaluation | None,
    work: Path,
    *,
    start_row: int | None = None,
    magnify: float | None = None,
) -> Scene:
    """The :class:`mdhcal.report.scene.Scene` of :func:`write_scene`; generated URDFs go into ``work``."""
    from ..calibration.evaluation import representative_row
    from ._scene_arms import full_model_placements, magnified_layer
    from .scene import Scene, SceneArm

    rows, qs, ids = _poses(calibration, data, evaluation)
    if start_row is None:
        start_row = representative_row(evaluation) if evaluation is not None else int(rows[0])
    loaded, notes, bodies = _arms(calibration, source, work)
    rows, qs, ids, sampled = _drawn(rows, qs, ids, sum(len(visuals) for _, visuals in loaded), start_row)
    notes += sampled
    start = int(np.flatnonzero(rows == start_row)[0]) if start_row in rows else 0
    (nominal, nominal_at), (corrected, corrected_at) = (
        (visuals, model.placements(qs).reshape(len(qs), len(visuals), 4, 4)) for model, visuals in loaded
    )
    rigid = None
    if calibration.moves_joints:  # the corrected arm is the full model; corrected.urdf becomes a layer
        payload = np.zeros(len(qs)) if data is None else data.payload_kg[rows]
        rigid, corrected = (corrected, corrected_at), nominal
        corrected_at = full_model_placements(calibration, bodies, nominal_at, qs, payload)
        notes += (
            ("no poses given: the full model is drawn at 0 kg",)
            if data is None and calibration.payload_parameters
            else ()
        )
    magnify, corrected_at = _magnified(nominal_at, corrected_at, magnify, source)
    rigid = None if rigid is None else SceneArm(rigid[0], magnified_layer(nominal_at, rigid[1], magnify))
    if len(nominal) != len(corrected):
        notes += (
            f"the nominal and the corrected URDF have different visuals ({len(nominal)} and {len(corrected)}): "
            "both drawn true to scale; give the robot's own nominal URDF, the one the corrected URDF was made from",
        )
    points, point_pose = _points(evaluation, rows)
    return Scene(
        title=calibration.nominal_table.name,
        nominal=SceneArm(nominal, nominal_at),
        corrected=SceneArm(corrected, corrected_at),
        pose_ids=ids,
        point_pose=point_pose,
        start=start,
        magnify=magnify,
        notes=notes,
        rigid=rigid,
        untrusted=calibration.untrusted,
        **points,
    )


def _points(evaluation: Evaluation | None, rows: npt.NDArray[np.int64]) -> tuple[dict[str, Array], np.ndarray]:
    """The points of the poses drawn (measured, predicted before and after, (K, 3) each) and their pose."""
    if evaluation is None:
        return {}, np.zeros(0, dtype=np.int64)
    kept = np.isin(evaluation.rows, rows)
    points = {
        "measured": evaluation.measured[kept],
        "predicted_before": evaluation.predicted_before[kept],
        "predicted_after": evaluation.predicted_after[kept],
    }
    return points, np.searchsorted(rows, evaluation.rows[kept])


def _drawn(
    rows: npt.NDArray[np.int64], qs: Array, ids: tuple[str, ...], n_visuals: int, start_row: int
) -> tuple[npt.NDArray[np.int64], Array, tuple[str, ...], tuple[str, ...]]:
    """The rows, joints and ids of the poses drawn (a spread above the cap, the start row kept) and the note."""
    drawn = spread_sample(len(rows), scene_pose_cap(n_visuals), rows == start_row)
    if len(drawn) == len(rows):
        return rows, qs, ids, ()
    return rows[drawn], qs[drawn], tuple(ids[k] for k in drawn), (sampled_note(len(drawn), len(rows)),)


def _arms(
    calibration: Calibration, source: SceneSource, work: Path
) -> tuple[list[tuple[object, tuple]], tuple[str, ...], tuple[int, ...]]:
    """The nominal and the corrected URDF's (visuals model, drawn visuals), the notes, and the chain
    body (0: base) of each nominal visual; placed at the poses by the caller."""
    from ..model.packages import find_package_dirs
    from ..model.visuals import load_visuals
    from ._scene_arms import drawable

    table, offset = calibration.nominal_table, calibration.target_offsets[0]
    nominal_file = source.nominal_urdf or _generated(work / "nominal.urdf", table_urdf_text(table, offset))
    corrected_file = source.corrected_urdf or _generated(
        work / "corrected.urdf", table_urdf_text(calibration.corrected_table, offset, nominal=table)
    )
    named = any("package://" in f.read_text(encoding="utf-8") for f in (nominal_file, corrected_file))
    wanted = named or source.package_dirs  # the search (and the check of --package-dir) only where it matters
    packages = find_package_dirs(list(source.package_dirs), os.environ) if wanted else ()
    arms: list[tuple[object, tuple]] = []
    notes: list[str] = []
    bodies: tuple[int, ...] = ()
    for file, mesh_dir in ((nominal_file, None), (corrected_file, source.mesh_dir)):
        visuals = load_visuals(file, table.joint_names, source.base_frame, packages, mesh_dir=mesh_dir)
        bodies = bodies if arms else visuals.chain_bodies()
        drawn, remarks = drawable(visuals.visuals)
        arms.append((visuals, drawn))
        notes += [n for n in (*visuals.notes, *remarks) if n not in notes]
    return arms, tuple(notes), bodies


def _magnified(
    nominal: Array, corrected: Array, magnify: float | None, source: SceneSource | None = None
) -> tuple[float, Array]:
    """The factor (default: a round one that draws the largest displacement about :data:`MAGNIFIED_SHIFT`)
    and the corrected placements (P, V, 4, 4) with their difference from the nominal ones magnified by it.

    Two URDFs with different visuals are drawn as they are (factor 1).

    Raises:
        InputError: arms that lie beyond :data:`MAGNIFIED_LIMIT` apart true to scale (two URDFs of different
            arms or units), else a ``magnify`` that draws a link beyond it (field ``magnify``).
    """
    from ..model.visuals import magnified_placements
    from .scene import error_scale

    if nominal.shape != corrected.shape:
        return 1.0, corrected
    shifts = (corrected - nominal)[..., :3, 3].reshape(-1, 3)
    apart = float(np.max(np.linalg.norm(shifts, axis=1), initial=0.0))  # [m] true to scale
    if not apart <= MAGNIFIED_LIMIT:  # true to scale already: the arms differ, whatever the factor
        raise InputError(_apart_text(apart, source))
    if magnify is None:
        magnify = max(error_scale(shifts, MAGNIFIED_SHIFT), 1.0)
    if not magnify > 0:  # -1 drew the error mirrored, 0 no error, as the command line refuses
        raise OptionsError("magnify", f"expected a factor > 0, got {magnify:g}")
    largest = magnify * apart  # [m] drawn
    if not largest <= MAGNIFIED_LIMIT:
        bound = magnify * MAGNIFIED_LIMIT / largest
        raise OptionsError(
            "magnify",
            f"{magnify:g} draws the largest displacement of a link {largest:.3g} m "
            f"long; at most {MAGNIFIED_LIMIT:g} m (K <= {bound:.3g})",
        )
    return magnify, corrected if magnify == 1.0 else magnified_placements(nominal, corrected, magnify)


def _apart_text(apart: float, source: SceneSource | None) -> str:
    """Why a scene cannot draw a corrected arm ``apart`` metres from the nominal one, true to scale."""
    files = [p.name for p in (source.nominal_urdf, source.corrected_urdf) if p is not None] if source else []
    which = f" ({', '.join(files)})" if files else ""
    return (
        f"the corrected arm lies {apart:.3g} m from the nominal one true to scale: the nominal and the corrected "
        f"URDF are not of one arm, or one is in another unit (mm read as m){which}"
    )


def scene_source(
    nominal_urdf: str | Path | None,
    corrected_urdf: str | Path | None,
    base_frame: str | None,
    package_dirs: Sequence[str | Path] | None,
) -> SceneSource:
    """A :class:`SceneSource` from what a command knows (None: generated / the root link / none)."""
    return SceneSource(
        nominal_urdf=None if nominal_urdf is None else Path(nominal_urdf),
        corrected_urdf=None if corrected_urdf is None else Path(corrected_urdf),
        base_frame=base_frame,
        package_dirs=tuple(Path(p) for p in package_dirs or ()),
    )


def run_scene_source(model: RobotModel, folder: Path, package_dirs: Sequence[str | Path] = ()) -> SceneSource:
    """The files of an identification run's scene: the model's URDF (or generated), ``folder/corrected.urdf``.

    Args:
        model: The run's nominal model.
        folder: The run's output folder, which holds ``corrected.urdf``.
        package_dirs: ``--package-dir``.
    """
    own = model.extraction is not None or model.urdf is not None
    base = model.extraction.base_frame if model.extraction is not None else None
    source = scene_source(model.source if own else None, folder / "corrected.urdf", base, package_dirs)
    return replace(source, mesh_dir=Path(model.source).parent if own else None)


def write_run_scene(
    folder: Path,
    model: RobotModel,
    calibration: Calibration,
    fit: MeasurementSet,
    held_out: tuple[MeasurementSet, Evaluation] | None,
    run_id: str,
    package_dirs: Sequence[str | Path] = (),
) -> Path:
    """``folder/scene.html`` of an identification run: the held-out (data, evaluation) if given, else the fit."""
    from ..calibration.evaluation import evaluate

    data, evaluation = held_out if held_out is not None else (fit, evaluate(fit, calibration))
    source = run_scene_source(model, folder, package_dirs)
    return write_scene(folder / "scene.html", calibration, source, data, evaluation, run_id=run_id)


def _poses(
    calibration: Calibration, data: MeasurementSet | None, evaluation: Evaluation | None
) -> tuple[npt.NDArray[np.int64], Array, tuple[str, ...]]:
    """The rows drawn (sorted), their joint values (P, n) [rad or m] and pose ids; the home pose without data."""
    table = calibration.nominal_table
    if data is None:
        home = np.clip(np.zeros(table.n_joints), table.lower_limits, table.upper_limits)
        return np.zeros(1, dtype=np.int64), home[None], ("home",)
    rows = np.unique(evaluation.rows) if evaluation is not None else np.arange(len(data))
    return rows, data.q[rows], tuple(data.pose_ids[r] for r in rows)


def _generated(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path
