"""A virtual cell and its data: the job of ``mdhcal simulate``.

::

    simulation = mdhcal.simulate(robot, 50, split=True, seed=1)
    simulation.save("data.csv")        # '# simulated by mdhcal', '# target_offset_mm:', the rows

Random streams are spawned from the seed in a fixed order (errors, poses,
noise, then the cell effects: missing cells, outliers), so the plain
simulation equals :func:`mdhcal.simulation.simulate_experiment` of the same
seed, and switching an effect on keeps the poses and the noise.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._file_kinds import SIMULATED
from .._output_file import write_output_file
from .._runs import run_comment
from ..exceptions import InputError, MdhcalError
from ..identification import ThermalModel
from ..identification.parameters import HARMONIC, ParameterSet, parameter_from_name
from ..measurements import MeasurementSet, concatenate
from ..model.gravity import with_mass_factors
from ..model.loading import RobotModel
from ..model.mdh import MdhTable
from ..model.robot import MdhRobot
from ..model.rotations import matrix_to_rpy
from ..simulation import corrupt, hide_cells, in_tracker_frame, sample_poses, simulate_measurements, true_table
from ..simulation import tracker_transform as _tracker_transform
from ..simulation import with_orientations as _with_orientations
from ..units import DEG_PER_RAD, MM, MM_PER_M
from ._counts import BYTES_PER_POSE, check_count
from ._inputs import as_table, check_payload_com, pose_count, with_overrides
from ._simulated_file import SIMULATED_MARK as SIMULATED_MARK  # re-exported: the file's mark
from ._simulated_file import format_offsets_mm as format_offsets_mm
from ._simulated_file import is_simulated as is_simulated
from ._simulated_file import simulated_csv
from ._thermal_truth import TRUTH_REFERENCE_C, check_thermal_options, row_temperatures, thermal_comment, thermal_truth
from .error_sensitivity import DEMO_TARGET_OFFSET_MM

Array = npt.NDArray[np.float64]

# Default sphere centres in the flange frame [mm] for several spheres without given offsets.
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
        table: The nominal table the data are for (its controller map writes the joint columns).
        description: The file's first line after ``# simulated by mdhcal:``.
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
    table: MdhTable | None = None
    description: str = ""

    def csv_text(self, description: str | None = None, run_id: str | None = None) -> str:
        """The measurement CSV of the data, with the simulator's marks and the truth as comments.

        Args:
            description: The first line's text; default :attr:`description`.
            run_id: The run the file belongs to (a file of a set).
        """
        offsets_mm = np.asarray(self.target_offsets) * MM_PER_M
        text = self.description if description is None else description
        return simulated_csv(self.data, offsets_mm, text, comments=self.comments, table=self.table, run_id=run_id)

    def save(self, path: str | Path, *, description: str | None = None, force: bool = False) -> Path:
        """Write :meth:`csv_text` atomically; an existing file only when mdhcal simulated it, or with ``force``.

        Raises:
            OutputError: when the file may not be replaced.
        """
        text = self.csv_text(description)
        return write_output_file(path, text, kind=SIMULATED, force=force)


@dataclass(frozen=True)
class SimulateOptions:
    """The virtual cell of :func:`simulate`.

    Attributes:
        errors: ``table5`` (the paper's), ``random``, or MD-H error name -> value in mm / deg
            (as an errors file holds them, :func:`mdhcal.simulation.load_errors`).
        noise: Tracker noise std per axis [m].
        seed: Seed of errors, poses, noise and cell effects.
        target_offsets: Sphere centres in the flange frame [m], shape (S, 3).
        split: ``n_poses`` identification then ``n_poses`` validation rows (two pose samples).
        transform_tracker_to_base: Write tracker-frame points through this transform (:func:`tracker_pose`).
        missing: Fraction of sphere observations left empty (every pose keeps one); needs S >= 2.
        n_outliers: Identification poses whose points get a gross error of 1-3 mm.
        payloads_kg: Payloads the poses are spread over, in turn (``payload_kg`` column) [kg].
        compliance: Joint -> c [rad/(N m)]: the arm bends under gravity and payload.
        payload_com: Payload centre of mass in the flange frame [m], shape (3,).
        mass_factors: The true link masses are the model's times these (one, or one per link).
        scale: Joint -> transmission error s [1]: the arm turns by (1 + s) q.
        temperature_range_c: Rows at temperatures uniform in (low, high) [deg C] (``temp_c`` column); None: none.
        validation_temperature_c: With ``split``: the validation rows all at this temperature [deg C].
        thermal_lengths: True thermal coefficients of the link lengths, each uniform in (low, high) [1/K].
        thermal_joints: True joint-offset drift rates, each uniform in +-this [rad/K].
        orientation_sigma: A 6-DoF probe: write each pose's rotation with this noise per axis [rad]
            (columns qw..qz, sigma_deg; a rigid arm only); None: points only.
        probe_rotation: The probe's rotation in the flange frame, shape (3, 3) (default the identity).
        harmonic: Harmonic joint errors, name (``h2_s2``) -> value [rad]
            (:mod:`mdhcal.identification.harmonic`): the arm turns by ``q_j + h sin 2q_j``.
    """

    errors: str | Mapping[str, float] = "table5"
    noise: float = DEMO_NOISE_MM * MM
    seed: int = 0
    target_offsets: npt.ArrayLike = (tuple(v * MM for v in DEMO_TARGET_OFFSET_MM),)
    split: bool = False
    transform_tracker_to_base: Array | None = None
    missing: float = 0.0
    n_outliers: int = 0
    payloads_kg: Sequence[float] = ()
    compliance: Mapping[int, float] | None = None
    payload_com: Sequence[float] = (0.0, 0.0, 0.0)
    mass_factors: float | Sequence[float] | None = None
    scale: Mapping[int, float] | None = None
    temperature_range_c: tuple[float, float] | None = None
    validation_temperature_c: float | None = None
    thermal_lengths: tuple[float, float] | None = None
    thermal_joints: float = 0.0
    orientation_sigma: float | None = None
    probe_rotation: npt.ArrayLike = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    harmonic: Mapping[str, float] | None = None


def simulate(robot: object, n_poses: int, *, options: SimulateOptions | None = None, **overrides: object) -> Simulation:
    """Simulated tracker data: ``n_poses`` rows, or ``n_poses`` identification + ``n_poses`` validation rows.

    Without ``split`` the rows have no set (ids ``P001``...); with it they are
    ``I001``... (identification) then ``V001``... (validation), two separate
    pose samples.

    Args:
        robot: The nominal model: a :class:`~mdhcal.model.loading.RobotModel` or an :class:`MdhTable`.
        n_poses: Number of poses (of each set with ``split``).
        options: The cell; default :class:`SimulateOptions`.
        **overrides: Fields of :class:`SimulateOptions` to replace.

    Raises:
        InputError: on effects that do not fit (outliers, missing cells; fields ``n_outliers``, ``missing``).
        MdhcalError: when the errors do not fit the model or the poses cannot be sampled.
    """
    o = with_overrides(SimulateOptions, options, overrides)
    table, n_poses = as_table(robot), pose_count(n_poses)
    check_count("n_poses", n_poses * (1 + o.split), BYTES_PER_POSE, "poses")
    check_payload_com(o.payload_com, table)
    source = robot.source if isinstance(robot, RobotModel) else table.name
    offsets = np.asarray(o.target_offsets, dtype=float).reshape(-1, 3)
    _check_effects(o, n_poses, len(offsets), table)
    rng_errors, rng_poses, rng_noise, rng_effects = np.random.default_rng(o.seed).spawn(4)
    rng_missing, rng_outliers = rng_effects.spawn(2)
    nominal = MdhRobot.from_table(table, offsets[0])
    true, parameters, values, q_sets = _truth_and_poses(table, nominal, n_poses, o, (rng_errors, rng_poses), source)
    true_robot = nominal.with_table(true)
    if o.mass_factors is not None:
        true_robot = MdhRobot.from_table(with_mass_factors(true, o.mass_factors), offsets[0])
    com = np.asarray(o.payload_com, dtype=float)
    joint_errors = (dict(o.scale or {}), dict(o.harmonic or {}))
    truth = _Truth(true_robot, offsets, tuple(o.payloads_kg), o.compliance or None, com, *joint_errors)
    truth, thermal_lines = _with_thermal(truth, table, o, [len(q) for q in q_sets])
    sets = _measure(truth, q_sets, rng_noise, o.noise / MM, o.split)
    sets = _oriented(sets, o, true_robot)
    if o.missing > 0.0:
        sets = [hide_cells(s, o.missing, rng_missing) for s in sets]
    corrupted = np.sort(rng_outliers.choice(n_poses, o.n_outliers, replace=False)) if o.n_outliers else np.zeros(0, int)
    sets[0] = corrupt(sets[0], corrupted, rng_outliers) if o.n_outliers else sets[0]
    if o.transform_tracker_to_base is not None:
        sets = [in_tracker_frame(s, o.transform_tracker_to_base) for s in sets]
    data = sets[0] if len(sets) == 1 else concatenate(*sets)
    outliers = tuple(sets[0].pose_ids[i] for i in corrupted)
    comments = _comments(outliers, o.transform_tracker_to_base, o.compliance, o.payloads_kg, com * MM_PER_M)
    comments += _joint_comments(o.mass_factors if o.compliance else None, o.scale, o.harmonic) + thermal_lines
    rows = f"{n_poses} identification + {n_poses} validation poses" if o.split else f"{n_poses} poses"
    errors = o.errors if isinstance(o.errors, str) else "given"
    description = f"errors {errors}, {rows}, noise {o.noise / MM:g} mm, seed {o.seed}, model {table.name}"
    return Simulation(
        data,
        parameters,
        values,
        offsets,
        outliers,
        o.transform_tracker_to_base,
        dict(o.compliance or {}),
        comments,
        dict(o.scale or {}),
        table,
        description,
    )


def _oriented(sets: list[MeasurementSet], o: SimulateOptions, true_robot: MdhRobot) -> list[MeasurementSet]:
    """The sets with a 6-DoF probe's rotations when ``o`` asks for them; their own random stream, so that the
    other draws stay those of a points-only run."""
    if o.orientation_sigma is None:
        return sets
    rng = np.random.default_rng([o.seed, 6])
    sigma_deg = o.orientation_sigma * DEG_PER_RAD
    return [_with_orientations(s, true_robot, o.probe_rotation, sigma_deg, rng) for s in sets]


def _check_effects(o: SimulateOptions, n_poses: int, n_spheres: int, table: MdhTable) -> None:
    """Refuse cell effects that do not fit the cell (fields ``missing``, ``n_outliers``, a harmonic term's name)."""
    for name in o.harmonic or {}:
        joint = parameter_from_name(name).index
        if parameter_from_name(name).group != HARMONIC or not 1 <= joint <= table.n_joints:
            raise InputError(f"{name} is no harmonic term of the model's joints 1..{table.n_joints}", field=name)
        if table.links[joint - 1].is_prismatic:
            raise InputError(f"joint {joint} is prismatic: harmonic errors are of an angle", field=name)
    if o.missing > 0.0 and n_spheres < 2:
        raise InputError("needs 2 spheres or more (every pose keeps at least one sphere)", field="missing")
    if o.orientation_sigma is not None and (o.compliance or o.scale or not o.orientation_sigma > 0.0):
        reason = "must be > 0, and the 6-DoF rotations are simulated for a rigid arm (no compliance, no scale)"
        raise InputError(reason, field="orientation_sigma")
    if o.n_outliers > n_poses:
        raise InputError(f"{o.n_outliers} outlier poses but only {n_poses} identification poses", field="n_outliers")
    check_thermal_options(o.temperature_range_c, o.validation_temperature_c, o.thermal_lengths, o.thermal_joints)


def _with_thermal(truth: _Truth, table: MdhTable, o: SimulateOptions, counts: list[int]) -> tuple[_Truth, tuple]:
    """The truth with the rows' temperatures and the thermal drift (:mod:`._thermal_truth`), and its comment."""
    if o.temperature_range_c is None:
        return truth, ()
    model = thermal_truth(table, o.seed, o.thermal_lengths, o.thermal_joints, TRUTH_REFERENCE_C)
    temperatures = row_temperatures(o.seed, counts, o.temperature_range_c, o.validation_temperature_c)
    return replace(truth, thermal=model, temperatures=tuple(temperatures)), thermal_comment(model)


def _truth_and_poses(table: MdhTable, nominal: MdhRobot, n_poses: int, o: SimulateOptions, rngs, source) -> tuple:
    """(true table, its parameters, their values, the pose sets), from the errors and pose streams."""
    rng_errors, rng_poses = rngs
    try:
        true, parameters, values = true_table(table, o.errors, rng=rng_errors)
        q_sets = [sample_poses(table, n_poses, rng_poses, robot=nominal)]
        if o.split:
            q_sets.append(sample_poses(table, n_poses, rng_poses, robot=nominal))
    except InputError as err:
        raise MdhcalError(f"{source}: the errors do not fit the model: {err}") from err
    except ValueError as err:  # the pose sampler cannot meet its constraints
        raise MdhcalError(f"{source}: cannot simulate: {err}") from err
    return true, parameters, values, q_sets


@dataclass(frozen=True, eq=False)
class _Truth:
    robot: MdhRobot
    offsets: Array
    payloads_kg: tuple[float, ...]
    compliance: Mapping[int, float] | None
    payload_com: Array
    scale: Mapping[int, float] = field(default_factory=dict)
    harmonic: Mapping[str, float] = field(default_factory=dict)
    thermal: ThermalModel | None = None
    temperatures: tuple[Array | None, ...] = (None, None)


def _measure(
    truth: _Truth, q_sets: list[Array], rng: np.random.Generator, noise_mm: float, split: bool
) -> list[MeasurementSet]:
    """Tracker data of the true robot at each pose set: ids I/V with ``split``, else P."""
    labels = [("I", "identification"), ("V", "validation")] if split else [("P", None)]
    out = []
    for q, (prefix, name), temperature in zip(q_sets, labels, truth.temperatures, strict=False):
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
                thermal=truth.thermal,
                temperature_c=temperature,
                harmonic=truth.harmonic or None,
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


def _joint_comments(mass_factors, scale, harmonic=None) -> tuple[str, ...]:
    """The truth behind the joint effects a file's model cannot know: masses' factors, scale and harmonic errors."""
    lines = []
    if mass_factors is not None:
        factors = ", ".join(f"{v:g}" for v in np.atleast_1d(np.asarray(mass_factors, dtype=float)))
        lines.append(f"true link masses: the model's times {factors}")
    if scale:
        values = ", ".join(f"s{j} = {s * 1e6:g}" for j, s in sorted(scale.items()))
        lines.append(f"true joint scale errors: {values} ppm")
    if harmonic:
        values = ", ".join(f"{name} = {v * 1e6:g}" for name, v in sorted(harmonic.items()))
        lines.append(f"true harmonic joint errors: {values} urad")
    return tuple(lines)


def write_true_errors(path: Path, simulation: Simulation, run_id: str | None = None) -> Path:
    """The simulated robot's errors as an ``--errors`` file (mm / deg); with ``run_id``, its run comment."""
    values = simulation.true_values * simulation.parameters.display_factors()
    lines = ["# True MD-H errors of the simulated robot (mm / deg): mdhcal simulate --errors this-file"]
    lines += [run_comment(run_id)] if run_id is not None else []
    lines += [f"{p.name}: {float(v)!r}" for p, v in zip(simulation.parameters, values, strict=True)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
