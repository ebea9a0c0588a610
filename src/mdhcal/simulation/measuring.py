"""The virtual laser tracker: what it measures on the true robot, and the paper's experiment.

The controller reports joint values; the tracker measures the target-sphere
centre with Gaussian noise of 0.01 mm per axis (notes on the paper, item 6).
What moves the true arm away from the reported joints besides its geometry
(compliance, transmission scale, harmonic errors, thermal drift) is one value,
:class:`JointEffects`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..analysis.sampling import sample_poses
from ..identification import ThermalModel, harmonic_deflection
from ..identification.parameters import ParameterSet
from ..measurements import MeasurementSet
from ..model.mdh import MdhTable
from ..model.robot import MdhRobot
from ..units import MM
from .truth import true_table

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class JointEffects:
    """What moves the true arm away from the joints its controller reports, besides its geometry.

    Attributes:
        compliance: 1-based joint -> compliance [rad/(N m)]; the arm then sits at
            q + c tau(q, payload) (see :mod:`mdhcal.model.compliance`), with the torques of
            the true robot's inertias (see :func:`mdhcal.model.gravity.with_mass_factors`
            for masses other than the model's). None: rigid.
        payload_com: Payload centre of mass in the flange frame [m], shape (3,).
        scale: 1-based joint -> transmission error s [1]: the arm turns by (1 + s) q. None: exact.
        harmonic: Harmonic joint errors, name (``h2_s2``) -> value [rad]: the arm turns by
            ``q_j + h sin 2q_j`` (:mod:`mdhcal.identification.harmonic`). None: none.
        thermal: The true thermal drift (:class:`~mdhcal.identification.thermal.ThermalModel`), or None.
    """

    compliance: Mapping[int, float] | None = None
    payload_com: npt.ArrayLike = (0.0, 0.0, 0.0)
    scale: Mapping[int, float] | None = None
    harmonic: Mapping[str, float] | None = None
    thermal: ThermalModel | None = None

    def arm_joints(self, robot: MdhRobot, q: Array, payload: Array) -> Array:
        """Where the true arm's joints are [rad] when it reports ``q`` (M, N) with ``payload`` (M,) [kg]."""
        q_arm = q
        if self.compliance:
            from ..model.compliance import deflection

            q_arm = q + deflection(robot, q, self.compliance, payload, self.payload_com)
        if self.scale:
            q_arm = q_arm.copy()
            for joint, s in self.scale.items():
                q_arm[:, joint - 1] += s * q[:, joint - 1]
        if self.harmonic:
            q_arm = q_arm + harmonic_deflection(self.harmonic, q)
        return q_arm

    def flange_poses(self, robot: MdhRobot, q: Array, payload: Array, temperature_c: npt.ArrayLike | None) -> Array:
        """The true flange poses [m], shape (M, 4, 4), at reported ``q`` (M, N), ``payload`` (M,) [kg]
        and ``temperature_c`` (for :attr:`thermal`)."""
        if not len(q):
            return np.zeros((0, 4, 4))
        q_arm = self.arm_joints(robot, q, payload)
        if self.thermal is not None:
            return self.thermal.flange_poses(robot, q_arm, temperature_c)
        return robot.flange_poses(q_arm)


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
        compliance, payload_com, scale, thermal, harmonic: The true arm's
            :class:`JointEffects` (None: none of that effect).
        temperature_c: Temperature per row [deg C], shape (M,) or (M, N): recorded, and driving ``thermal``.

    Returns:
        The set; ``sigma`` is ``noise_mm`` for every row (None when it is 0).
    """
    q, offsets = _checked_inputs(true_robot, q, noise_mm, target_offsets)
    m = len(q)
    payload = np.zeros(m) if payload_kg is None else np.broadcast_to(np.asarray(payload_kg, dtype=float), (m,))
    effects = JointEffects(
        compliance=compliance, payload_com=payload_com, scale=scale, harmonic=harmonic, thermal=thermal
    )
    flange = effects.flange_poses(true_robot, q, payload, temperature_c)
    points = np.einsum("mij,sj->msi", flange[:, :3, :3], offsets) + flange[:, None, :3, 3]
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


__all__ = ["Experiment", "JointEffects", "simulate_experiment", "simulate_measurements"]
