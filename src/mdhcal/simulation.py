"""A virtual robot and laser tracker: true tables, pose sampling, measurements.

The paper's experiment in simulation: a "true" robot is the nominal MD-H table
plus known parameter errors (by default the paper's Table 5); the controller
reports joint values; the tracker measures the target-sphere centre with
Gaussian noise of 0.01 mm per axis (notes on the paper, item 6).

Table 5's errors alone give about 2-3 mm mean error before calibration over
the workspace, not the paper's 5.78 mm (notes, item 3): the measured errors of
the paper also held non-geometric sources. The simulator does not inflate them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import numpy.typing as npt

from ._text import brief
from ._yaml import is_finite_number, line_of, read_yaml
from .analysis.sampling import pose_constraints, sample_poses
from .calibration.files import CALIBRATION_FORMAT
from .exceptions import InputError
from .identification import ThermalModel, harmonic_deflection, reach
from .identification.parameters import KINEMATIC, PAPER_TABLE5_MM_DEG, ParameterSet, apply_errors
from .measurements import MeasurementSet
from .model.mdh import MdhTable
from .model.robot import MdhRobot
from .model.rotations import exp_so3
from .units import DEG, MM

Array = npt.NDArray[np.float64]


def true_table(
    nominal: MdhTable,
    errors: str | Mapping[str, float] = "table5",
    *,
    rng: np.random.Generator | None = None,
    scale_mm: float = 0.5,
    scale_deg: float = 0.05,
    parameters: ParameterSet | None = None,
) -> tuple[MdhTable, ParameterSet, Array]:
    """The "true" robot's table: nominal plus known kinematic errors.

    Args:
        nominal: The nominal table.
        errors: ``"table5"`` (the paper's Table 5), ``"random"`` (normal errors
            with std ``scale_mm`` on lengths and ``scale_deg`` on angles, drawn
            from ``rng``), or name -> error in mm / deg (others are 0).
        rng: Random generator, needed for ``"random"``.
        scale_mm: Std of random length errors [mm].
        scale_deg: Std of random angle errors [deg].
        parameters: The error layout; default ``ParameterSet.kinematic(nominal)``.
            Kinematic parameters only.

    Returns:
        (true table, parameters, error values [m, rad], read-only, shape (len(parameters),)).

    Raises:
        ValueError: on an unknown ``errors`` keyword, a missing ``rng`` or
            non-kinematic parameters.
        InputError: on an error name that ``parameters`` does not hold.
    """
    parameters = ParameterSet.kinematic(nominal) if parameters is None else parameters
    other = [p.name for p in parameters if p.group != KINEMATIC]
    if other:
        raise ValueError(f"true_table makes kinematic errors only; got {other}")
    if isinstance(errors, str):
        if errors == "table5":
            values = parameters.from_dict(PAPER_TABLE5_MM_DEG, display_units=True)
        elif errors == "random":
            if rng is None:
                raise ValueError("errors='random' needs rng")
            scales = np.array([scale_mm * MM if p.unit == "m" else scale_deg * DEG for p in parameters])
            values = rng.normal(0.0, 1.0, size=len(parameters)) * scales
        else:
            raise ValueError(f"errors must be 'table5', 'random' or a mapping, got {errors!r}")
    else:
        values = parameters.from_dict(errors, display_units=True)
    values = np.array(values, dtype=float)
    values.setflags(write=False)
    return apply_errors(nominal, parameters, values), parameters, values


def simulate_measurements(
    true_robot: MdhRobot,
    q: npt.ArrayLike,
    rng: np.random.Generator,
    *,
    noise_mm: float = 0.01,
    target_offsets: npt.ArrayLike | None = None,
    pose_prefix: str = "P",
    sets: str | Sequence[str] | None = None,
    payload_kg: float | npt.ArrayLike | None = None,
    compliance: Mapping[int, float] | None = None,
    payload_com: npt.ArrayLike = (0.0, 0.0, 0.0),
    scale: Mapping[int, float] | None = None,
    thermal: ThermalModel | None = None,
    temperature_c: npt.ArrayLike | None = None,
    harmonic: Mapping[str, float] | None = None,
) -> MeasurementSet:
    """What the laser tracker measures on the true robot, in the base frame.

    Measured point = true FK of the sphere centre + N(0, noise^2) per axis.
    The model is purely geometric: ``payload_kg`` is recorded, not simulated.

    Args:
        true_robot: The true robot.
        q: Joint values the controller reports [rad], shape (M, N).
        rng: Random generator for the noise.
        noise_mm: Tracker noise std per axis [mm]; 0 for exact data.
        target_offsets: Sphere centres in the flange frame [m], shape (S, 3);
            None for the robot's own ``target_offset``.
        pose_prefix: Pose ids are ``P001``, ``P002``, ... for prefix ``P``.
        sets: Set of every row, or one per row; None for ''.
        payload_kg: Payload [kg], scalar or shape (M,); None for 0.
        compliance: 1-based joint -> compliance [rad/(N m)]; the arm then sits at
            q + c tau(q, payload) (see :mod:`mdhcal.model.compliance`). None: rigid.
        payload_com: Payload centre of mass in the flange frame [m].
        scale: 1-based joint -> transmission error s [1]: the arm turns by (1 + s) q. None: exact.
            The compliance torques are those of ``true_robot``'s inertias (see
            :func:`mdhcal.model.gravity.with_mass_factors` for masses other than the model's).
        thermal: The true thermal drift (:class:`~mdhcal.identification.thermal.ThermalModel`), or None.
        temperature_c: Temperature per row [deg C], shape (M,) or (M, N): recorded, and driving ``thermal``.
        harmonic: Harmonic joint errors, name (``h2_s2``) -> value [rad]: the arm turns by
            ``q_j + h sin 2q_j`` (:mod:`mdhcal.identification.harmonic`). None: none.

    Returns:
        The set; ``sigma`` is ``noise_mm`` for every row (None when it is 0).
    """
    q, offsets = _checked_inputs(true_robot, q, noise_mm, target_offsets)
    m = len(q)
    payload = np.zeros(m) if payload_kg is None else np.broadcast_to(np.asarray(payload_kg, dtype=float), (m,))
    points = _true_points(
        true_robot, q, offsets, payload, compliance, payload_com, scale, (thermal, temperature_c), harmonic
    )
    points = points + rng.normal(0.0, noise_mm * MM, size=points.shape)
    width = max(3, len(str(m)))
    set_names = ("",) * m if sets is None else (sets,) * m if isinstance(sets, str) else tuple(sets)
    return MeasurementSet(
        q=q,
        points=points,
        pose_ids=tuple(f"{pose_prefix}{i + 1:0{width}d}" for i in range(m)),
        sets=set_names,
        payload_kg=payload,
        sigma=np.full(m, noise_mm * MM) if noise_mm > 0.0 else None,
        frame="base",
        temperature_c=temperature_c,
    )


def _checked_inputs(
    true_robot: MdhRobot, q: npt.ArrayLike, noise_mm: float, target_offsets: npt.ArrayLike | None
) -> tuple[Array, Array]:
    """The joint values (M, N) [rad] and sphere offsets (S, 3) [m] of :func:`simulate_measurements`, checked.

    Raises:
        ValueError: for a negative noise or a wrong shape.
    """
    if noise_mm < 0.0:
        raise ValueError(f"noise_mm must be >= 0, got {noise_mm}")
    q = np.array(q, dtype=float)
    if q.ndim != 2 or q.shape[1] != true_robot.nq:
        raise ValueError(f"expected q of shape (M, {true_robot.nq}), got {q.shape}")
    offsets = true_robot.target_offset[None, :] if target_offsets is None else np.asarray(target_offsets, float)
    if offsets.ndim != 2 or offsets.shape[1] != 3 or len(offsets) == 0:
        raise ValueError(f"expected target_offsets of shape (S, 3), got {offsets.shape}")
    return q, offsets


def _true_points(
    robot: MdhRobot,
    q: Array,
    offsets: Array,
    payload: Array,
    compliance: Mapping[int, float] | None,
    payload_com: npt.ArrayLike,
    scale: Mapping[int, float] | None = None,
    thermal: tuple[ThermalModel | None, npt.ArrayLike | None] = (None, None),
    harmonic: Mapping[str, float] | None = None,
) -> Array:
    """Sphere centres [m], shape (M, S, 3), of ``robot`` at ``q`` (M, N), deflected by its compliance if any.

    Args:
        robot: The true robot.
        q: Joint values the controller reports [rad], shape (M, N).
        offsets: Sphere centres in the flange frame [m], shape (S, 3).
        payload: Payload per pose [kg], shape (M,).
        compliance, payload_com, scale, harmonic: As in :func:`simulate_measurements`.
        thermal: Its ``thermal`` and ``temperature_c``.
    """
    m = len(q)
    q_arm = q
    if compliance and m:
        from .model.compliance import deflection

        q_arm = q + deflection(robot, q, compliance, payload, payload_com)
    if scale and m:
        q_arm = q_arm.copy()
        for joint, s in scale.items():
            q_arm[:, joint - 1] += s * q[:, joint - 1]
    if harmonic and m:
        q_arm = q_arm + harmonic_deflection(harmonic, q)
    drift, temperature = thermal
    if drift is not None and m:
        flange = drift.flange_poses(robot, q_arm, temperature)
    else:
        flange = robot.flange_poses(q_arm) if m else np.zeros((0, 4, 4))
    return np.einsum("mij,sj->msi", flange[:, :3, :3], offsets) + flange[:, None, :3, 3]


@dataclass(frozen=True, eq=False)
class Experiment:
    """The paper's experiment, simulated.

    Attributes:
        nominal: The nominal table (what the controller believes).
        true: The true table (nominal + ``true_values``).
        parameters: Layout of ``true_values``.
        true_values: The true errors [m, rad], read-only, shape (len(parameters),).
        identification: Measurements at the identification poses (ids ``I001``...).
        validation: Measurements at other poses (ids ``V001``...).
        target_offset: Sphere centre in the flange frame [m], read-only, shape (3,).
        noise_mm: Tracker noise std per axis [mm].
        seed: The seed everything was drawn from.
    """

    nominal: MdhTable
    true: MdhTable
    parameters: ParameterSet
    true_values: Array
    identification: MeasurementSet
    validation: MeasurementSet
    target_offset: Array
    noise_mm: float
    seed: int

    def nominal_robot(self) -> MdhRobot:
        """The nominal robot with the experiment's target offset."""
        return MdhRobot.from_table(self.nominal, self.target_offset)

    def true_robot(self) -> MdhRobot:
        """The true robot with the experiment's target offset."""
        return MdhRobot.from_table(self.true, self.target_offset)


def simulate_experiment(
    nominal: MdhTable,
    *,
    errors: str | Mapping[str, float] = "table5",
    n_identification: int = 50,
    n_validation: int = 50,
    noise_mm: float = 0.01,
    target_offset: Sequence[float] = (0.0, 0.0, 0.0),
    seed: int = 0,
) -> Experiment:
    """The paper's experiment in one call: true robot, poses, tracker data.

    Identification and validation poses are two separate samples of
    :func:`sample_poses` (checked on the nominal model, as a planner would).
    Errors, poses and noise use independent streams spawned from ``seed``, so
    changing ``errors`` or ``noise_mm`` keeps the poses.

    Args:
        nominal: The nominal table.
        errors: As in :func:`true_table`.
        n_identification, n_validation: Number of poses of each set.
        noise_mm: Tracker noise std per axis [mm].
        target_offset: Sphere centre in the flange frame [m], shape (3,).
        seed: Seed of everything random.
    """
    rng_errors, rng_poses, rng_noise = np.random.default_rng(seed).spawn(3)
    true, parameters, values = true_table(nominal, errors, rng=rng_errors)
    offset = np.array(target_offset, dtype=float).reshape(3)
    offset.setflags(write=False)
    nominal_robot = MdhRobot.from_table(nominal, offset)
    true_robot = nominal_robot.with_table(true)
    q_id = sample_poses(nominal, n_identification, rng_poses, robot=nominal_robot)
    q_val = sample_poses(nominal, n_validation, rng_poses, robot=nominal_robot)
    identification = simulate_measurements(
        true_robot, q_id, rng_noise, noise_mm=noise_mm, pose_prefix="I", sets="identification"
    )
    validation = simulate_measurements(
        true_robot, q_val, rng_noise, noise_mm=noise_mm, pose_prefix="V", sets="validation"
    )
    return Experiment(
        nominal=nominal,
        true=true,
        parameters=parameters,
        true_values=values,
        identification=identification,
        validation=validation,
        target_offset=offset,
        noise_mm=float(noise_mm),
        seed=seed,
    )


__all__ = [
    "Experiment",
    "corrupt",
    "hide_cells",
    "in_tracker_frame",
    "pose_constraints",
    "sample_poses",
    "simulate_experiment",
    "simulate_measurements",
    "tracker_position",
    "tracker_transform",
    "true_table",
    "with_orientations",
]


# --- real-cell effects: tracker frame, missing cells, outliers ---------------


def tracker_transform(
    distance_m: float = 4.0, yaw_deg: float = 130.0, tilt_deg: float = 2.0, height_m: float = 0.5
) -> Array:
    """A tracker-to-base transform: tracker ``distance_m`` away, turned and tilted, shape (4, 4).

    p_base = T p_tracker; the tracker head is at :func:`tracker_position`.
    """
    from scipy.spatial.transform import Rotation

    transform = np.eye(4)
    transform[:3, :3] = Rotation.from_euler("zx", [yaw_deg * DEG, tilt_deg * DEG]).as_matrix()
    transform[:3, 3] = tracker_position(distance_m, yaw_deg, height_m)
    return transform


def tracker_position(distance_m: float = 4.0, yaw_deg: float = 130.0, height_m: float = 0.5) -> Array:
    """The head of :func:`tracker_transform` in the base frame [m], shape (3,).

    ``distance_m`` from the base z axis at azimuth ``yaw_deg + 30`` deg, ``height_m`` high.
    """
    azimuth = (yaw_deg + 30.0) * DEG
    return np.array([distance_m * np.cos(azimuth), distance_m * np.sin(azimuth), height_m])


def in_tracker_frame(measurements: MeasurementSet, transform_tracker_to_base: npt.ArrayLike) -> MeasurementSet:
    """The same measurements expressed in the tracker frame (``frame='tracker'``)."""
    transform = np.asarray(transform_tracker_to_base, dtype=float)
    inverse = np.linalg.inv(transform)
    points = measurements.points @ inverse[:3, :3].T + inverse[:3, 3]
    turned = None if measurements.orientations is None else inverse[:3, :3] @ measurements.orientations
    return replace(measurements, points=points, frame="tracker", orientations=turned)  # rotations turn too


def with_orientations(
    measurements: MeasurementSet, true_robot: MdhRobot, probe_rotation: npt.ArrayLike, sigma_deg: float, rng
) -> MeasurementSet:
    """A base-frame set with a rigid arm's 6-DoF probe rotations ``R_flange(q) R_probe Exp(n)``, n ~ N(0, sigma^2)."""
    rotations = true_robot.flange_poses(measurements.q)[:, :3, :3] @ np.asarray(probe_rotation, dtype=float)
    noise = rng.normal(0.0, sigma_deg * DEG, size=(len(measurements), 3))
    rotations = np.array([r @ exp_so3(n) for r, n in zip(rotations, noise)]).reshape(-1, 3, 3)
    return replace(measurements, orientations=rotations, orientation_sigma=np.full(len(measurements), sigma_deg * DEG))


def hide_cells(measurements: MeasurementSet, fraction: float, rng: np.random.Generator) -> MeasurementSet:
    """Blank a ``fraction`` of the sphere observations (NaN), keeping one sphere per pose."""
    points = np.array(measurements.points)
    m, s = points.shape[:2]
    hidden = rng.random((m, s)) < fraction
    hidden[np.arange(m), rng.integers(0, s, m)] = False  # every pose keeps a sphere
    points[hidden] = np.nan
    return replace(measurements, points=points)


def corrupt(
    measurements: MeasurementSet,
    indices: Sequence[int],
    rng: np.random.Generator,
    low_mm: float = 1.0,
    high_mm: float = 3.0,
) -> MeasurementSet:
    """Add gross errors (random direction, size in [low, high] mm) to the poses ``indices``."""
    points = np.array(measurements.points)
    for i in indices:
        direction = rng.normal(size=3)
        points[i] += direction / np.linalg.norm(direction) * rng.uniform(low_mm, high_mm) * MM
    return replace(measurements, points=points)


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
    parameters = {p.name: p for p in ParameterSet.kinematic(table)}
    size_mm = reach(table, np.zeros((1, 3))) / MM
    out = {}
    for name, value in data.items():
        where = {"path": path, "line": line_of(lines, str(name)), "field": str(name)}
        if name not in parameters:
            raise InputError(f"unknown MD-H error (known: {', '.join(sorted(parameters))})", **where)
        if not is_finite_number(value):
            raise InputError(f"expected a finite number (mm or deg), got {brief(value)}", **where)
        angle = parameters[str(name)].unit == "rad"
        bound, unit = (180.0, "deg") if angle else (size_mm, "mm")
        if abs(float(value)) > bound:  # an error larger than the arm (or a turn) is another robot, not an error
            what = "half a turn" if angle else "the arm's reach"
            raise InputError(
                f"{float(value):g} {unit} is not a plausible error: within +-{bound:.4g} {unit} ({what})", **where
            )
        out[str(name)] = float(value)
    return out
