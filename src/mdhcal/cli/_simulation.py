"""``mdhcal simulate`` and ``mdhcal demo`` as functions: a virtual cell, its data, the paper's experiment.

The demo and the command line run the same code: ``mdhcal demo`` is
``mdhcal simulate --split`` followed by ``mdhcal identify``.

Random streams are spawned from the seed in a fixed order (errors, poses,
noise, then the cell effects: missing cells, outliers), so the plain
simulation equals :func:`mdhcal.simulation.simulate_experiment` of the same
seed, and switching an effect on keeps the poses and the noise.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._atomic import StagedSet
from .._runs import run_comment
from ..exceptions import InputError, MdhcalError
from ..identification.parameters import ParameterSet
from ..measurements import MeasurementSet, load_measurements
from ..model.gravity import with_mass_factors
from ..model.loading import load_model
from ..model.robot import MdhRobot
from ..model.rotations import matrix_to_rpy
from ..report.calibration_scene import write_run_scene
from ..simulation import corrupt, hide_cells, in_tracker_frame, sample_poses, simulate_measurements, true_table
from ..simulation import tracker_transform as _tracker_transform
from ..units import DEG_PER_RAD, MM, MM_PER_M
from ._files import concatenate, simulated_csv
from ._identification import IdentifyOutcome, run_identification
from ._model import Model, OptionError
from ._outputs import prepare_set, replaced_notes

Array = npt.NDArray[np.float64]
Progress = Callable[[str], None]

DEMO_TARGET_OFFSET_MM = (60.0, 40.0, 100.0)
# Default sphere centres in the flange frame [mm] for --spheres N without --target-offset-mm.
DEFAULT_SPHERE_OFFSETS_MM = (
    DEMO_TARGET_OFFSET_MM,
    (-80.0, 50.0, 60.0),
    (30.0, -90.0, 80.0),
    (-60.0, -50.0, 120.0),
    (100.0, 0.0, 40.0),
    (0.0, 100.0, 140.0),
)
DEMO_POSES = 50
DEMO_NOISE_MM = 0.01
TRACKER_YAW_DEG, TRACKER_TILT_DEG = 130.0, 2.0


def _silent(_: str) -> None:
    pass


def tracker_pose(
    position_mm: Sequence[float] | None = None, yaw_deg: float = TRACKER_YAW_DEG, tilt_deg: float = TRACKER_TILT_DEG
) -> Array:
    """The simulated tracker-to-base transform (p_base = T p_tracker), shape (4, 4).

    The rotation is :func:`mdhcal.simulation.tracker_transform`'s (yaw about the
    base z axis, then tilt); the tracker head sits at ``position_mm`` in the
    base frame, by default 4 m from the base axis at azimuth yaw + 30 deg, 0.5 m high.
    """
    transform = _tracker_transform(yaw_deg=yaw_deg, tilt_deg=tilt_deg)
    if position_mm is not None:
        transform[:3, 3] = np.asarray(position_mm, dtype=float) * MM
    return transform


def transform_text(transform: Array) -> str:
    """``xyz_mm X, Y, Z; rpy_deg R, P, Y`` (URDF roll-pitch-yaw)."""
    xyz = ", ".join(f"{v * MM_PER_M:.6g}" for v in transform[:3, 3])
    rpy = ", ".join(f"{v * DEG_PER_RAD:.6g}" for v in matrix_to_rpy(np.asarray(transform[:3, :3])))
    return f"xyz_mm {xyz}; rpy_deg {rpy}"


@dataclass(frozen=True, eq=False)
class Simulation:
    """Simulated tracker data and the truth behind them.

    Attributes:
        data: The rows (identification then validation with ``split``).
        parameters, true_values: The true kinematic errors [SI], shape (P,).
        target_offsets: True sphere centres in the flange frame [m], shape (S, 3).
        outliers: Ids of the corrupted poses.
        transform_tracker_to_base: The true tracker transform, or None for base-frame data.
        compliance: The true joint compliances, joint -> c [rad/(N m)].
        scale: The true joint transmission errors, joint -> s [1].
        comments: Lines for the data file (truth a user can check the identification against).
    """

    data: MeasurementSet
    parameters: ParameterSet
    true_values: Array
    target_offsets: Array
    outliers: tuple[str, ...] = ()
    transform_tracker_to_base: Array | None = None
    compliance: Mapping[int, float] = field(default_factory=dict)
    comments: tuple[str, ...] = ()
    scale: Mapping[int, float] = field(default_factory=dict)


def simulate_data(
    model: Model,
    n_poses: int,
    *,
    errors: str | dict[str, float] = "table5",
    noise_mm: float = DEMO_NOISE_MM,
    seed: int = 0,
    target_offsets_mm: npt.ArrayLike = (DEMO_TARGET_OFFSET_MM,),
    split: bool = False,
    transform_tracker_to_base: Array | None = None,
    missing: float = 0.0,
    n_outliers: int = 0,
    payloads_kg: Sequence[float] = (),
    compliance: Mapping[int, float] | None = None,
    payload_com_mm: Sequence[float] = (0.0, 0.0, 0.0),
    mass_factors: float | Sequence[float] | None = None,
    scale: Mapping[int, float] | None = None,
) -> Simulation:
    """Simulated tracker data: ``n_poses`` rows, or ``n_poses`` identification + ``n_poses`` validation rows.

    Without ``split`` the rows have no set (ids ``P001``...); with it they are
    ``I001``... (identification) then ``V001``... (validation), two separate
    pose samples.

    Args:
        target_offsets_mm: Sphere centres in the flange frame [mm], shape (S, 3).
        transform_tracker_to_base: Write tracker-frame points through this transform (see :func:`tracker_pose`).
        missing: Fraction of sphere observations left empty (every pose keeps one); needs S >= 2.
        n_outliers: Identification poses whose points get a gross error of 1-3 mm.
        payloads_kg: Payloads the poses are spread over, in turn (``payload_kg`` column).
        compliance: Joint -> c [rad/(N m)]: the arm bends under gravity and payload.
        payload_com_mm: Payload centre of mass in the flange frame [mm].
        mass_factors: The true link masses are the model's times these (one, or one per link):
            the compliance torques then differ from what the model file's masses give.
        scale: Joint -> transmission error s [1]: the arm turns by (1 + s) q.

    Raises:
        OptionError: on effects that do not fit (outliers, missing cells).
        MdhcalError: when the errors do not fit the model or the poses cannot be sampled.
    """
    offsets = np.asarray(target_offsets_mm, dtype=float).reshape(-1, 3) * MM
    if missing > 0.0 and len(offsets) < 2:
        raise OptionError("--missing", "needs --spheres 2 or more (every pose keeps at least one sphere)")
    if n_outliers > n_poses:
        raise OptionError("--outliers", f"{n_outliers} outlier poses but only {n_poses} identification poses")
    rng_errors, rng_poses, rng_noise, rng_effects = np.random.default_rng(seed).spawn(4)
    rng_missing, rng_outliers = rng_effects.spawn(2)
    nominal = MdhRobot.from_table(model.table, offsets[0])
    try:
        true, parameters, values = true_table(model.table, errors, rng=rng_errors)
        q_sets = [sample_poses(model.table, n_poses, rng_poses, robot=nominal)]
        if split:
            q_sets.append(sample_poses(model.table, n_poses, rng_poses, robot=nominal))
    except InputError as err:
        raise MdhcalError(f"{model.source}: the errors do not fit the model: {err}") from err
    except ValueError as err:  # the pose sampler cannot meet its constraints
        raise MdhcalError(f"{model.source}: cannot simulate: {err}") from err
    true_robot = nominal.with_table(true)
    if mass_factors is not None:
        true_robot = MdhRobot.from_table(with_mass_factors(true, mass_factors), offsets[0])
    truth = _Truth(
        true_robot,
        offsets,
        tuple(payloads_kg),
        compliance or None,
        np.asarray(payload_com_mm, dtype=float) * MM,
        dict(scale or {}),
    )
    sets = _measure(truth, q_sets, rng_noise, noise_mm, split)
    if missing > 0.0:
        sets = [hide_cells(s, missing, rng_missing) for s in sets]
    corrupted = np.sort(rng_outliers.choice(n_poses, n_outliers, replace=False)) if n_outliers else np.zeros(0, int)
    sets[0] = corrupt(sets[0], corrupted, rng_outliers) if n_outliers else sets[0]
    if transform_tracker_to_base is not None:
        sets = [in_tracker_frame(s, transform_tracker_to_base) for s in sets]
    data = sets[0] if len(sets) == 1 else concatenate(*sets)
    outliers = tuple(sets[0].pose_ids[i] for i in corrupted)
    comments = _comments(outliers, transform_tracker_to_base, compliance, payloads_kg, payload_com_mm)
    comments += _joint_comments(mass_factors if compliance else None, scale)
    return Simulation(
        data,
        parameters,
        values,
        offsets,
        outliers,
        transform_tracker_to_base,
        dict(compliance or {}),
        comments,
        dict(scale or {}),
    )


@dataclass(frozen=True, eq=False)
class _Truth:
    robot: MdhRobot
    offsets: Array
    payloads_kg: tuple[float, ...]
    compliance: Mapping[int, float] | None
    payload_com: Array
    scale: Mapping[int, float] = field(default_factory=dict)


def _measure(
    truth: _Truth, q_sets: list[Array], rng: np.random.Generator, noise_mm: float, split: bool
) -> list[MeasurementSet]:
    """Tracker data of the true robot at each pose set: ids I/V with ``split``, else P."""
    labels = [("I", "identification"), ("V", "validation")] if split else [("P", None)]
    out = []
    for q, (prefix, name) in zip(q_sets, labels, strict=False):
        payload = None
        if truth.payloads_kg:
            payload = np.asarray(truth.payloads_kg, dtype=float)[np.arange(len(q)) % len(truth.payloads_kg)]
        out.append(
            simulate_measurements(
                truth.robot,
                q,
                rng,
                noise_mm=noise_mm,
                target_offsets=truth.offsets,
                pose_prefix=prefix,
                sets=name,
                payload_kg=payload,
                compliance=truth.compliance,
                payload_com=truth.payload_com,
                scale=truth.scale or None,
            )
        )
    return out


def _comments(outliers, transform_tracker_to_base, compliance, payloads_kg, payload_com_mm) -> tuple[str, ...]:
    lines = []
    if outliers:
        lines.append(f"outliers: {', '.join(outliers)}")
    if transform_tracker_to_base is not None:
        lines.append(f"true tracker transform (p_base = R p_tracker + t): {transform_text(transform_tracker_to_base)}")
    if compliance:
        values = ", ".join(f"c{j} = {c:g}" for j, c in sorted(compliance.items()))
        com = ", ".join(f"{v:g}" for v in payload_com_mm)
        lines.append(f"true compliance: {values} rad/(N m); payload centre of mass {com} mm in the flange frame")
    return tuple(lines)


def _joint_comments(mass_factors, scale) -> tuple[str, ...]:
    """The truth behind the joint effects a file's model cannot know: its masses' factors, the scale errors."""
    lines = []
    if mass_factors is not None:
        factors = ", ".join(f"{v:g}" for v in np.atleast_1d(np.asarray(mass_factors, dtype=float)))
        lines.append(f"true link masses: the model's times {factors}")
    if scale:
        values = ", ".join(f"s{j} = {s * 1e6:g}" for j, s in sorted(scale.items()))
        lines.append(f"true joint scale errors: {values} ppm")
    return tuple(lines)


def write_true_errors(path: Path, simulation: Simulation, run_id: str | None = None) -> Path:
    """The simulated robot's errors as an ``--errors`` file (mm / deg); with ``run_id``, its run comment."""
    values = simulation.true_values * simulation.parameters.display_factors()
    lines = ["# True MD-H errors of the simulated robot (mm / deg): mdhcal simulate --errors this-file"]
    lines += [run_comment(run_id)] if run_id is not None else []
    lines += [f"{p.name}: {float(v)!r}" for p, v in zip(simulation.parameters, values, strict=True)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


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
    simulation = simulate_data(model, DEMO_POSES, seed=seed, split=True)
    description = (
        f"Table 5 errors, {DEMO_POSES} identification + {DEMO_POSES} validation poses, "
        f"noise {DEMO_NOISE_MM} mm, seed {seed}"
    )
    with StagedSet(out) as staged:
        folder = staged.folder
        text = simulated_csv(
            simulation.data, [DEMO_TARGET_OFFSET_MM], description, table=model.table, run_id=staged.run_id
        )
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
