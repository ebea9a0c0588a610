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
from numbers import Integral, Real
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._file_kinds import SIMULATED
from .._output_file import write_output_file
from .._runs import run_comment
from ..exceptions import InputError, MdhcalError, OptionsError
from ..identification import ThermalModel
from ..identification.parameters import HARMONIC, ParameterSet, parameter_from_name
from ..measurements import MeasurementSet, concatenate
from ..model.gravity import with_mass_factors
from ..model.loading import RobotModel
from ..model.mdh import MdhTable
from ..model.robot import MdhRobot
from ..model.rotations import matrix_to_rpy
from ..simulation import (
    corrupt,
    hide_cells,
    in_tracker_frame,
    load_errors,
    sample_poses,
    simulate_measurements,
    true_table,
)
from ..simulation import tracker_transform as _tracker_transform
from ..simulation import with_orientations as _with_orientations
from ..units import DEG_PER_RAD, MM, MM_PER_M
from ._counts import BYTES_PER_POSE, check_count
from ._inputs import as_table, check_payload_com, pose_count, with_overrides
from ._simulated_file import SIMULATED_MARK as SIMULATED_MARK  # re-exported: the file's mark
from ._simulated_file import format_offsets_mm as format_offsets_mm
from ._simulated_file import is_simulated as is_simulated
from ._simulated_file import simulated_csv
from ._thermal_truth import TRUTH_REFERENCE_C, row_temperatures, thermal_comment, thermal_truth
from .error_sensitivity import DEMO_TARGET_OFFSET_MM as DEMO_TARGET_OFFSET_MM  # re-exported: the paper's sphere
from .simulate_options import DEFAULT_SPHERE_OFFSETS_MM as DEFAULT_SPHERE_OFFSETS_MM  # re-exported
from .simulate_options import DEMO_NOISE_MM as DEMO_NOISE_MM
from .simulate_options import DEMO_POSES as DEMO_POSES
from .simulate_options import ERROR_KEYWORDS, SimulateOptions, compliance_text

Array = npt.NDArray[np.float64]

TRACKER_YAW_DEG, TRACKER_TILT_DEG = 130.0, 2.0


def tracker_pose(
    position_mm: Sequence[float] | None = None,
    yaw_deg: float | None = TRACKER_YAW_DEG,
    tilt_deg: float | None = TRACKER_TILT_DEG,
) -> Array:
    """The simulated tracker-to-base transform (p_base = T p_tracker), shape (4, 4).

    The rotation is :func:`mdhcal.simulation.tracker_transform`'s (yaw about the
    base z axis, then tilt); the tracker head sits at ``position_mm`` in the
    base frame, by default 4 m from the base axis at azimuth yaw + 30 deg, 0.5 m high.
    A yaw or tilt of None is the default one (:data:`TRACKER_YAW_DEG`, :data:`TRACKER_TILT_DEG`).
    """
    yaw_deg = TRACKER_YAW_DEG if yaw_deg is None else yaw_deg
    tilt_deg = TRACKER_TILT_DEG if tilt_deg is None else tilt_deg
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
        options: The cell simulated.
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
    options: SimulateOptions = field(default_factory=SimulateOptions)

    def summary(self, where: str | Path) -> str:
        """What ``mdhcal simulate`` prints once the data are written to ``where``: rows, errors, noise, effects."""
        o = self.options
        rows = rows_text(len(self.data) // (1 + o.split), o.split)
        lines = [f"wrote {where}: {len(self.data)} rows ({rows}), errors {o.errors_name()}, noise {o.noise / MM:g} mm"]
        lines += [f"  {'; '.join(o.effects())}"] if o.effects() else []
        if self.outliers:
            lines.append(f"  outlier poses (see the '# outliers' comment): {', '.join(self.outliers)}")
        return "\n".join(lines)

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
        OptionsError: on options that do not fit the model or the poses (outliers, joints it lacks).
        InputError: on a bad errors file.
        MdhcalError: when the errors do not fit the model or the poses cannot be sampled.
    """
    o = with_overrides(SimulateOptions, options, overrides)
    table, n_poses = as_table(robot), pose_count(n_poses)
    check_count("n_poses", n_poses * (1 + o.split), BYTES_PER_POSE, "poses")
    check_payload_com(o.payload_com, table)
    _check_effects(o, n_poses, table)
    errors = o.errors if isinstance(o.errors, Mapping) or o.errors in ERROR_KEYWORDS else load_errors(o.errors, table)
    source = robot.source if isinstance(robot, RobotModel) else table.name
    rng_errors, rng_poses, rng_noise, rng_effects = np.random.default_rng(o.seed).spawn(4)
    offsets = np.asarray(o.target_offsets, dtype=float).reshape(-1, 3)
    nominal = MdhRobot.from_table(table, offsets[0])
    true, parameters, values = _true_errors(table, errors, rng_errors, source)
    q_sets = _pose_sets(table, nominal, n_poses, o.split, rng_poses, source)
    truth, thermal_lines = _truth(table, nominal.with_table(true), offsets, o, [len(q) for q in q_sets])
    sets = _measure(truth, q_sets, rng_noise, o.noise / MM, o.split)
    sets, outliers = _cell_effects(sets, o, truth.robot, rng_effects)
    rows = rows_text(n_poses, o.split)
    head = [f"errors {o.errors_name()}", rows, f"noise {o.noise / MM:g} mm", f"seed {o.seed}", f"model {table.name}"]
    return Simulation(
        sets[0] if len(sets) == 1 else concatenate(*sets),
        parameters,
        values,
        offsets,
        outliers,
        o.transform_tracker_to_base,
        dict(o.compliance or {}),
        _comments(outliers, o, truth.payload_com) + thermal_lines,
        o.moved_joints,
        table,
        ", ".join([*head, *o.effects()]),
        o,
    )


def rows_text(n_poses: int, split: bool) -> str:
    """``50 poses``, or ``50 identification + 50 validation poses`` with ``split``."""
    return f"{n_poses} identification + {n_poses} validation poses" if split else f"{n_poses} poses"


def _cell_effects(
    sets: list[MeasurementSet], o: SimulateOptions, true_robot: MdhRobot, rng: np.random.Generator
) -> tuple[list[MeasurementSet], tuple[str, ...]]:
    """The sets as the cell records them (probe rotations, empty cells, outliers, the tracker frame), and the
    ids of the corrupted poses."""
    rng_missing, rng_outliers = rng.spawn(2)
    sets = _oriented(sets, o, true_robot)
    if o.missing > 0.0:
        sets = [hide_cells(s, o.missing, rng_missing) for s in sets]
    corrupted = np.sort(rng_outliers.choice(len(sets[0]), o.n_outliers, replace=False)) if o.n_outliers else ()
    sets[0] = corrupt(sets[0], np.asarray(corrupted, dtype=int), rng_outliers) if o.n_outliers else sets[0]
    if o.transform_tracker_to_base is not None:
        sets = [in_tracker_frame(s, o.transform_tracker_to_base) for s in sets]
    return sets, tuple(sets[0].pose_ids[i] for i in corrupted)


def _oriented(sets: list[MeasurementSet], o: SimulateOptions, true_robot: MdhRobot) -> list[MeasurementSet]:
    """The sets with a 6-DoF probe's rotations when ``o`` asks for them; their own random stream, so that the
    other draws stay those of a points-only run."""
    if o.orientation_sigma is None:
        return sets
    rng = np.random.default_rng([o.seed, 6])
    sigma_deg = o.orientation_sigma * DEG_PER_RAD
    return [_with_orientations(s, true_robot, o.probe_rotation, sigma_deg, rng) for s in sets]


def _check_effects(o: SimulateOptions, n_poses: int, table: MdhTable) -> None:
    """Refuse cell effects that do not fit the model or the poses (options ``harmonic``, ``scale``,
    ``mass_factors``, ``n_outliers``)."""
    n = table.n_joints
    for name in o.harmonic or {}:
        term = parameter_from_name(name)
        if term.group != HARMONIC:
            raise OptionsError("harmonic", f"{name} is no harmonic term (h<joint>_s1, _c1, _s2 or _c2)")
        if not 1 <= term.index <= n:
            raise OptionsError("harmonic", f"{name} is for a joint the model ({n} joints) lacks")
        if table.links[term.index - 1].is_prismatic:
            raise OptionsError("harmonic", f"joint {term.index} is prismatic: harmonic errors are of an angle")
    if o.scale is not None and not isinstance(o.scale, Mapping) and len(o.scale) > n:
        raise OptionsError("scale", f"{len(o.scale)} values but the model has {n} joints")
    beyond = [j for j in o.scale_by_joint if not 1 <= j <= n]
    if beyond:
        raise OptionsError("scale", f"joint {beyond[0]} does not exist (the model has joints 1..{n})")
    if o.mass_factors is not None and np.size(o.mass_factors) not in (1, n):
        raise OptionsError("mass_factors", f"give one factor or {n} (one per link)")
    for joint, c in (o.compliance or {}).items():  # joint 9 was an IndexError, NaN simulated NaN points
        if not (isinstance(joint, Integral) and 1 <= joint <= n and isinstance(c, Real) and 0.0 <= c < np.inf):
            raise OptionsError("compliance", f"expected joints 1..{n} and compliances >= 0 rad/(N m), got {joint}: {c}")
    if o.n_outliers > n_poses:
        raise OptionsError("n_outliers", f"{o.n_outliers} outlier poses but only {n_poses} identification poses")


def _truth(
    table: MdhTable, robot: MdhRobot, offsets: Array, o: SimulateOptions, counts: list[int]
) -> tuple[_Truth, tuple]:
    """What the cell really is: the true robot (its masses scaled), the joint effects, the rows' temperatures
    and the thermal drift of the nominal ``table`` (:mod:`._thermal_truth`); and the thermal truth's comment."""
    if o.mass_factors is not None:
        robot = MdhRobot.from_table(with_mass_factors(robot.table, o.mass_factors), offsets[0])
    com = np.zeros(3) if o.payload_com is None else np.asarray(o.payload_com, dtype=float)
    truth = _Truth(
        robot, offsets, tuple(o.payloads_kg), o.compliance or None, com, o.moved_joints, dict(o.harmonic or {})
    )
    if o.temperature_range_c is None:
        return truth, ()
    model = thermal_truth(table, o.seed, o.thermal_lengths, o.thermal_joints, TRUTH_REFERENCE_C)
    temperatures = row_temperatures(o.seed, counts, o.temperature_range_c, o.validation_temperature_c)
    return replace(truth, thermal=model, temperatures=tuple(temperatures)), thermal_comment(model)


def _true_errors(table: MdhTable, errors: object, rng: np.random.Generator, source: object) -> tuple:
    """(true table, its parameters, their values) of the errors (:func:`mdhcal.simulation.true_table`)."""
    try:
        return true_table(table, errors, rng=rng)
    except InputError as err:
        raise MdhcalError(f"{source}: the errors do not fit the model: {err}") from err
    except ValueError as err:
        raise MdhcalError(f"{source}: cannot simulate: {err}") from err


def _pose_sets(
    table: MdhTable, nominal: MdhRobot, n_poses: int, split: bool, rng: np.random.Generator, source: object
) -> list[Array]:
    """One pose sample of ``n_poses``, two with ``split`` [rad or m], each shape (n_poses, N)."""
    try:
        return [sample_poses(table, n_poses, rng, robot=nominal) for _ in range(1 + split)]
    except ValueError as err:  # the pose sampler cannot meet its constraints
        raise MdhcalError(f"{source}: cannot simulate: {err}") from err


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


def _comments(outliers: tuple[str, ...], o: SimulateOptions, payload_com: Array) -> tuple[str, ...]:
    """The truth a user can check the identification against: outliers, tracker, compliance, joint effects."""
    lines = []
    if outliers:
        lines.append(f"outliers: {', '.join(outliers)}")
    if o.transform_tracker_to_base is not None:
        lines.append(
            f"true tracker transform (p_base = R p_tracker + t): {transform_text(o.transform_tracker_to_base)}"
        )
    if o.compliance:
        com = ", ".join(f"{v * MM_PER_M:g}" for v in payload_com)
        lines.append(
            f"true compliance: {compliance_text(o.compliance)} rad/(N m); payload centre of mass {com} mm in the "
            "flange frame"
        )
    return tuple(lines) + _joint_comments(o)


def _joint_comments(o: SimulateOptions) -> tuple[str, ...]:
    """The truth behind the joint effects a file's model cannot know: masses' factors, scale and harmonic errors."""
    lines = []
    if o.mass_factors is not None:
        factors = ", ".join(f"{v:g}" for v in np.atleast_1d(np.asarray(o.mass_factors, dtype=float)))
        lines.append(f"true link masses: the model's times {factors}")
    if o.moved_joints:
        values = ", ".join(f"s{j} = {s * 1e6:g}" for j, s in sorted(o.moved_joints.items()))
        lines.append(f"true joint scale errors: {values} ppm")
    if o.harmonic:
        values = ", ".join(f"{name} = {v * 1e6:g}" for name, v in sorted(o.harmonic.items()))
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
