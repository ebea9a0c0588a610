"""``mdhcal demo`` as a function: the paper's experiment, simulated, end to end.

``mdhcal demo`` is ``mdhcal simulate --split`` (:func:`mdhcal.workflow.simulating.simulate`)
followed by ``mdhcal identify``; it moves into the library with the identification run.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from .._atomic import StagedSet
from ..measurements import load_measurements
from ..model.loading import load_model
from ..report.calibration_scene import write_run_scene
from ..workflow.simulating import (
    DEMO_NOISE_MM,
    DEMO_POSES,
    Simulation,
    simulate,
    write_true_errors,
)
from ._identification import IdentifyOutcome, run_identification
from ._model import Model
from ._outputs import prepare_set, replaced_notes

Progress = Callable[[str], None]


def _silent(_: str) -> None:
    pass


@dataclass(frozen=True, eq=False)
class DemoOutcome:
    """What :func:`run_demo` did: the simulation, the identification, the files, remarks for the user."""

    simulation: Simulation
    identification: IdentifyOutcome
    files: dict[str, Path]
    notes: tuple[str, ...] = ()


def run_demo(
    out_dir: str | Path,
    *,
    seed: int = 0,
    model: Model | None = None,
    progress: Progress = _silent,
    package_dirs: Sequence[str] = (),
) -> DemoOutcome:
    """The paper's experiment on the shipped arm: simulate, identify, validate, export, report, scene.

    Table 5 errors, 50 identification and 50 validation poses, tracker sigma
    0.01 mm, the sphere at :data:`DEMO_TARGET_OFFSET_MM` on the flange. All
    files (data.csv, true_errors.yaml, the identification's, scene.html) are
    one set that replaces ``out_dir`` when complete (:mod:`._outputs`).
    """
    model = load_model(None) if model is None else model
    out = Path(out_dir)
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
        outcome = run_identification(
            model, loaded, out, progress=progress, data_text=text, staged=staged, scene="scene.html"
        )
        progress("writing the meshcat scene scene.html")
        fit, held_out = loaded.split()
        write_run_scene(
            folder, model, outcome.calibration, fit, (held_out, outcome.validation), staged.run_id, package_dirs
        )
        replaced = staged.commit()
    files = {
        "data": out / "data.csv",
        "true_errors": out / "true_errors.yaml",
        **outcome.files,
        "scene": out / "scene.html",
    }
    notes += [*outcome.notes, *replaced_notes(out, replaced), *staged.notes]
    return DemoOutcome(simulation, outcome, files, tuple(notes))
