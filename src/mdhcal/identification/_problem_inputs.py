"""The inputs of an identification problem from a measurement set: frame, spheres, columns, sigma, prior, payload.

Private to :mod:`mdhcal.identification.problem`.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..exceptions import IdentificationError, OptionsError
from ..model.compliance import gravity_torques
from ..model.mdh import MdhTable
from ..model.robot import MdhRobot
from ..units import target_offset_problem
from .harmonic import harmonic_columns
from .options import IdentificationOptions
from .parameters import (
    COMPLIANCE,
    GRAVITY,
    KINEMATIC,
    ParameterSet,
    base_parameters,
    compliance_parameters,
    gravity_parameters,
    scale_parameters,
    target_parameters,
)

Array = npt.NDArray[np.float64]


def measured_in_frame(measurements, frame: str | None) -> tuple[Array, str]:
    """The measured points [m], shape (M, S, 3), and their frame (``base`` or ``tracker``)."""
    measured = np.asarray(measurements.points, dtype=float)
    if measured.ndim == 2:
        measured = measured[:, None, :]
    frame = frame or getattr(measurements, "frame", "base") or "base"
    if frame not in ("base", "tracker"):
        raise IdentificationError(f"unknown frame {frame!r}; use 'base' or 'tracker'")
    return measured, frame


def sphere_offsets(
    nominal: MdhRobot,
    target_offsets: npt.ArrayLike | None,
    identify_targets: bool | None,
    n_targets: int,
    frame: str,
) -> tuple[Array, bool]:
    """The start sphere offsets [m], shape (S, 3), and whether to identify them.

    Without offsets, every sphere starts at ``nominal.target_offset``; the
    offsets are identified by default when none are given and there are
    several spheres or the data are in the tracker frame.
    """
    if identify_targets is None:
        identify_targets = target_offsets is None and (n_targets > 1 or frame == "tracker")
    if target_offsets is None:
        target_offsets = np.tile(nominal.target_offset, (n_targets, 1))
    elif problem := target_offset_problem(target_offsets):
        raise OptionsError("target_offsets", problem)
    return np.asarray(target_offsets, dtype=float).reshape(n_targets, 3), identify_targets


def default_parameters(
    table: MdhTable, frame: str, identify_targets: bool, n_targets: int, compliance: tuple[int, ...]
) -> ParameterSet:
    """Eq. (4)'s vector, plus the base group in the tracker frame, the targets and the compliances asked for."""
    parameters = ParameterSet.kinematic(table)
    if frame == "tracker":
        parameters = parameters + base_parameters()
    if identify_targets:
        parameters = parameters + target_parameters(n_targets)
    if compliance:
        parameters = parameters + compliance_parameters(compliance)
    return parameters


def default_columns(
    nominal: MdhRobot,
    frame: str,
    identify_targets: bool,
    n_targets: int,
    payload: Array,
    options: IdentificationOptions,
) -> ParameterSet:
    """The columns when none are given: :func:`default_parameters`, then the gravity and scale columns asked for.

    Args:
        nominal: The nominal model (its masses give the gravity base).
        frame, identify_targets, n_targets: As :func:`default_parameters`.
        payload: Payload per pose [kg], shape (M,): payload columns when it varies.
        options: Its ``compliance``, ``gravity``, ``identify_payload_com``, ``scale`` and ``harmonic``
            (:class:`mdhcal.identification.options.IdentificationOptions`).

    Raises:
        OptionsError: when a ``gravity`` joint has no gravity column (its axis stays along gravity).
    """
    parameters = default_parameters(nominal.table, frame, identify_targets, n_targets, options.compliance)
    gravity = options.gravity
    if gravity:
        varies = len(np.unique(payload)) > 1
        kind = ("identified" if options.identify_payload_com else "known") if varies else "none"
        columns = gravity_parameters(nominal, gravity, payload=kind)
        idle = [j for j in gravity if j not in {p.index for p in columns}]
        if idle:
            raise OptionsError(
                "gravity",
                f"joint {idle[0]} carries no gravity torque in any pose (its axis is along gravity): leave it out",
            )
        parameters = parameters + columns
    if options.scale:
        parameters = parameters + scale_parameters(options.scale)
    if options.harmonic:  # the terms the offsets and gravity columns do not hold (:mod:`.harmonic`)
        parameters = parameters + harmonic_columns(nominal, options.harmonic, parameters.group(GRAVITY))
    return parameters


def payload_per_pose(measurements, n_poses: int) -> Array:
    """Payload per pose [kg], shape (M,): the data's ``payload_kg`` (a read-only view, no copy), zeros without."""
    payload = getattr(measurements, "payload_kg", None)
    if payload is None or np.size(payload) == 0:
        return np.zeros(n_poses)
    return np.broadcast_to(np.asarray(payload, dtype=float), (n_poses,))


def point_sigma(sigma: npt.ArrayLike | None, n_poses: int, n_targets: int, default_sigma: float) -> Array:
    """Measurement std per pose and sphere [m], shape (M, S), from one per row, one per row and sphere, or none:
    a read-only view of the set's (no copy of a million rows')."""
    sigma = np.full(n_poses, default_sigma) if sigma is None else np.asarray(sigma, dtype=float)
    if sigma.ndim == 1:  # one sigma per row, or one per row and sphere
        sigma = sigma[:, None]
    return np.broadcast_to(sigma, (n_poses, n_targets))


def prior_precision(parameters: ParameterSet, prior: dict[str, float]) -> Array:
    """Diagonal prior information [1/SI^2], shape (P, P): kinematic parameters by unit, zero for the others."""
    prior_sigma = np.array([prior.get(p.unit, np.inf) if p.group == KINEMATIC else np.inf for p in parameters])
    return np.diag(1.0 / prior_sigma**2)


def pose_torques(
    nominal: MdhRobot,
    measurements,
    q: Array,
    n_poses: int,
    parameters: ParameterSet,
    torques: npt.ArrayLike | None,
    payload_com: npt.ArrayLike,
) -> Array | None:
    """Gravity torques per pose [N m], shape (M, n): given, from the model when compliance is identified, or None."""
    if torques is not None:
        return np.asarray(torques, dtype=float).reshape(n_poses, nominal.nq)
    if len(parameters.group_indices(COMPLIANCE)):
        payload = np.asarray(
            getattr(measurements, "payload_kg", None) if getattr(measurements, "payload_kg", None) is not None else 0.0
        )
        return gravity_torques(nominal, q, payload, payload_com)
    return None
