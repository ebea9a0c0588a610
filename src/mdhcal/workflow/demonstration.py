"""The demo job: the paper's experiment, simulated, end to end (``mdhcal demo``).

:func:`demo` is :func:`mdhcal.simulate` with a split (Table 5 errors, 50
identification and 50 validation poses) followed by :func:`mdhcal.calibrate`,
the set :meth:`~mdhcal.CalibrationRun.save` writes, and the 3-D scene; the
whole is one set.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from .._atomic import StagedSet
from .._set_manifest import MANIFEST_NAME
from .._text import as_path
from ..measurements import load_measurements
from ..model.loading import RobotModel, load_model
from ..report.calibration_scene import write_run_scene
from ..report.summary import held_explanation, identifiability_text, metric_tables_text, outlier_line
from .calibrating import calibrate
from .error_sensitivity import DEMO_TARGET_OFFSET_MM
from .run import CalibrationRun
from .sets import prepare_set, replaced_notes
from .simulating import DEMO_NOISE_MM, DEMO_POSES, Simulation, simulate, write_true_errors

# What each file of the set holds, as the summary lists them.
_CAPTIONS = {
    "data": "simulated tracker data (identification + validation rows, 'set' column)",
    "true_errors": "the simulated robot's true MD-H errors",
    "calibration": "identified errors, std, status, metrics",
    "table": "corrected MD-H table",
    "urdf": "corrected URDF",
    "report": "HTML report (open in a browser)",
    "scene": "3-D scene (meshcat, open in a browser)",
    "manifest": "SHA-256 of each file (a file edited by hand is refused)",
}

Progress = Callable[[str], None]


def _silent(_: str) -> None:
    pass


@dataclass(frozen=True, eq=False)
class DemoRun:
    """What :func:`demo` did.

    Attributes:
        simulation: The simulated experiment (truth, poses, measurements).
        calibration_run: The calibration from its identification rows, validated on the others.
        files: Kind (``data``, ``true_errors``, ``calibration``, ``mdh``, ``urdf``, ``report``, ``scene``) -> path.
        notes: Remarks for the user (leftovers of an interrupted run, an earlier set replaced).
        seed: The seed of the poses and the noise.
    """

    simulation: Simulation
    calibration_run: CalibrationRun
    files: dict[str, Path]
    notes: tuple[str, ...] = ()
    seed: int = 0

    def summary(self, out_name: str | Path) -> str:
        """The text ``mdhcal demo`` prints: the experiment, the identifiability, Tables 6 and 7, the files.

        Args:
            out_name: The set's folder as the user named it.
        """
        run = self.calibration_run
        result, validation, name = run.result, run.validation, run.model.table.name
        offset = ", ".join(f"{v:g}" for v in DEMO_TARGET_OFFSET_MM)
        lines = [
            f"mdhcal demo: the paper's experiment, simulated on {name} (seed {self.seed})",
            f"  true errors: the paper's Table 5; {run.n_identification} identification + {len(validation.labels)} "
            f"validation poses; tracker sigma 0.01 mm; target sphere at ({offset}) mm on the flange\n",
            identifiability_text(result),
            *(f"  {line}" for line in held_explanation(result, run.model.table.n_joints)),
            f"{outlier_line(result)}\n",
            metric_tables_text(validation.before, validation.after, f"the {len(validation.labels)} validation poses"),
            f"Wrote to {Path(out_name)}{'/' if not str(out_name).endswith('/') else ''}:",
        ]
        lines += [f"  {path.name:<20} {_CAPTIONS.get(kind, '')}" for kind, path in self.files.items()]
        return "\n".join(lines)


def demo(
    out: str | Path,
    *,
    seed: int = 0,
    robot: RobotModel | None = None,
    progress: Progress = _silent,
    package_dirs: Sequence[str | Path] = (),
) -> DemoRun:
    """The paper's experiment: simulate, identify, validate, export, report and scene, as one set in ``out``.

    Table 5 errors, 50 identification and 50 validation poses, tracker sigma
    0.01 mm, the sphere at :data:`mdhcal.workflow.simulating.DEMO_TARGET_OFFSET_MM`
    on the flange. ``data.csv``, ``true_errors.yaml``, the calibration's set
    and ``scene.html`` replace ``out`` when complete.

    Args:
        out: The set's folder.
        seed: Seed of the poses and the noise.
        robot: The nominal model (:func:`mdhcal.load_robot`); None: the shipped arm.
        progress: Called with a line before each step.
        package_dirs: Folders where the scene looks for ``package://`` meshes.

    Raises:
        OutputError: when ``out`` holds a file mdhcal did not write (nothing is written).
    """
    model = load_model(None) if robot is None else robot
    out = as_path(out, "out")
    notes = prepare_set(out, [model.source])
    progress(f"simulating {DEMO_POSES} + {DEMO_POSES} poses on {model.table.name} with Table 5 errors")
    simulation = simulate(model, DEMO_POSES, seed=seed, split=True)
    description = (
        f"Table 5 errors, {DEMO_POSES} identification + {DEMO_POSES} validation poses, "
        f"noise {DEMO_NOISE_MM} mm, seed {seed}"
    )
    with StagedSet(out) as staged:
        folder = staged.folder
        text = simulation.csv_text(description, run_id=staged.run_id)
        (folder / "data.csv").write_text(text, encoding="utf-8", newline="")
        write_true_errors(folder / "true_errors.yaml", simulation, staged.run_id)
        # the data as they will be in place: errors and the calibration's record name out/data.csv
        loaded = load_measurements(out / "data.csv", model.table, text=text)
        run = calibrate(model, loaded, progress=progress)
        files, _ = run.write(out, staged=staged, scene="scene.html", progress=progress)
        progress("writing the meshcat scene scene.html")
        fit, held_out = loaded.split()
        write_run_scene(folder, model, run.calibration, fit, (held_out, run.validation), staged.run_id, package_dirs)
        replaced = staged.commit()
    files = {"data": out / "data.csv", "true_errors": out / "true_errors.yaml", **files, "scene": out / "scene.html"}
    files["manifest"] = out / MANIFEST_NAME
    notes += [*run.notes, *replaced_notes(out, replaced), *staged.notes]
    return DemoRun(simulation, run, files, tuple(notes), seed)
