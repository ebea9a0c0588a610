"""The calibration: identified errors on a nominal MD-H table, and their record, in SI units.

A :class:`Calibration` is what a calibration file holds, as numbers the
package computes with: errors [m, rad, rad/(N m)], target offsets [m], the
tracker registration [m, rad], covariance [SI^2], metrics [m]. The file
(:mod:`mdhcal.calibration.files`) writes them in mm and deg; reading it gives
the same calibration back, to the bit.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._arrays import floats, read_only
from .._text import brief
from ..exceptions import InputError, PayloadRequiredError
from ..identification.deflection import joint_deflection
from ..identification.parameters import COMPLIANCE, DEFLECTION_GROUPS, GRAVITY, ParameterSet, apply_errors
from ..identification.result import IdentificationResult, residuals_in_base
from ..identification.thermal import ThermalModel, has_thermal, thermal_model
from ..model.gravity import PAYLOAD_LABELS
from ..model.mdh import MdhTable
from ..model.robot import MdhRobot
from .file_format import round_trip
from .records import (
    CrossValidationRecord,
    DataRecord,
    IdentificationRecord,
    ParameterCovariance,
    ParentRecord,
    Provenance,
    TrackerRegistration,
    UpdateRecord,
    ValidationRecord,
)
from .rigid_record import RigidEquivalent

Array = npt.NDArray[np.float64]

STATUSES = ("identified", "held")
FRAMES = ("base", "tracker")


@dataclass(frozen=True, eq=False)
class Calibration:
    """A calibration: errors added to a nominal MD-H table, with what the calibration file records.

    Attributes:
        nominal_table: The table the errors apply to.
        parameters: All candidate parameters, in order.
        values: Errors [SI], shape (P,).
        std: One-sigma [SI], 0 for held parameters, shape (P,).
        status: ``identified`` or ``held`` per parameter.
        target_offsets: Sphere positions in the flange frame [m], shape (S, 3).
        frame: ``base`` or ``tracker``: the frame of the data the calibration came from.
        registration: The identified tracker placement (tracker-frame data), or None.
        covariance: Of the identified parameters, or None when not recorded.
        payload_com: Payload centre of mass in the flange frame that the joint
            compliances assume [m], shape (3,).
        target_offsets_std: One-sigma of ``target_offsets`` [m], shape (S, 3), or None.
        provenance: Date, version, data file, parent calibration.
        identification: Rank, conditioning, convergence and metrics of the identification, or None.
        validation: Accuracy on held-out poses, or None.
        urdf_model: For a calibration whose model moves the joints: the rigid geometry its URDF
            carries (:mod:`mdhcal.calibration.rigid_equivalent`), or None (the URDF is the model).
        reference_temperature_c: With thermal parameters: the temperature [deg C] the other errors
            hold at (:mod:`mdhcal.identification.thermal`); None without.
        probe_rotation: A 6-DoF probe's rotation in the flange frame, shape (3, 3) (its position is
            ``target_offsets[0]``; :mod:`mdhcal.calibration.orientation`), or None (points only).
        payload_range: The least and largest payload of the identification rows [kg], recorded when
            the model moves the joints (compliance, gravity); None when not recorded.
    """

    nominal_table: MdhTable
    parameters: ParameterSet
    values: Array
    std: Array
    status: tuple[str, ...]
    target_offsets: Array
    frame: str = "base"
    registration: TrackerRegistration | None = None
    covariance: ParameterCovariance | None = None
    payload_com: Array = field(default_factory=lambda: np.zeros(3))
    target_offsets_std: Array | None = None
    provenance: Provenance = field(default_factory=Provenance)
    identification: IdentificationRecord | None = None
    validation: ValidationRecord | None = None
    urdf_model: RigidEquivalent | None = None
    reference_temperature_c: float | None = None
    probe_rotation: Array | None = None
    payload_range: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        n = len(self.parameters)
        for name in ("values", "std"):
            array = read_only(getattr(self, name))
            if array.shape != (n,):
                raise ValueError(f"{name} must have shape ({n},) for {n} parameters, got {array.shape}")
            object.__setattr__(self, name, array)
        object.__setattr__(self, "status", tuple(self.status))
        if len(self.status) != n or not set(self.status) <= set(STATUSES):
            raise ValueError(f"status must be one of {STATUSES} for each of the {n} parameters")
        offsets = read_only(self.target_offsets).reshape(-1, 3)
        object.__setattr__(self, "target_offsets", offsets)
        object.__setattr__(self, "payload_com", read_only(self.payload_com).reshape(3))
        if self.target_offsets_std is not None:
            object.__setattr__(self, "target_offsets_std", read_only(self.target_offsets_std).reshape(offsets.shape))
        if self.probe_rotation is not None:
            rotation = read_only(self.probe_rotation).reshape(3, 3)
            if np.abs(rotation.T @ rotation - np.eye(3)).max() > 1e-9:
                raise ValueError("probe_rotation must be a rotation matrix")
            object.__setattr__(self, "probe_rotation", rotation)
        if self.frame not in FRAMES:
            raise ValueError(f"frame must be one of {FRAMES}, got {self.frame!r}")
        if self.frame == "tracker" and self.registration is None:
            raise ValueError("a tracker-frame calibration needs its tracker registration")
        if has_thermal(self.parameters) and self.reference_temperature_c is None:
            raise ValueError("a calibration with thermal parameters needs its reference temperature")

    @property
    def transform_tracker_to_base(self) -> Array | None:
        """The identified tracker placement, ``p_base = T p_tracker``, shape (4, 4); None without registration."""
        return None if self.registration is None else self.registration.transform_tracker_to_base

    @property
    def corrected_table(self) -> MdhTable:
        """The nominal table plus the errors."""
        return apply_errors(self.nominal_table, self.parameters, self.values)

    @property
    def urdf_table(self) -> MdhTable:
        """The table a URDF carries: the rigid one of ``urdf_model``, else the corrected table."""
        return self.corrected_table if self.urdf_model is None else self.urdf_model.table(self.nominal_table)

    def corrected_robot(self) -> MdhRobot:
        """The corrected chain, rigid (the physical geometry), measured point at the first target offset.

        For a calibration whose joints deflect (:attr:`moves_joints`) this is only part of the
        full model: the arm sits at ``q + dq`` (:meth:`joint_deflection`); :meth:`flange_pose`,
        :meth:`target_points`, :meth:`residuals` and
        :func:`~mdhcal.calibration.payloads.corrected_joint_commands` apply both.
        """
        return MdhRobot.from_table(self.corrected_table, self.target_offsets[0])

    def nominal_robot(self) -> MdhRobot:
        """The nominal model, measured point at the first target offset."""
        return MdhRobot.from_table(self.nominal_table, self.target_offsets[0])

    @property
    def compliance(self) -> dict[int, float]:
        """Identified joint compliances: 1-based joint -> c [rad/(N m)] (empty when none)."""
        return {p.index: float(v) for p, v in zip(self.parameters, self.values) if p.group == COMPLIANCE}

    @property
    def joint_parameters(self) -> tuple[ParameterSet, Array]:
        """The compliance, gravity and scale parameters and their values [SI]: what moves the joints."""
        keep = [k for k, p in enumerate(self.parameters) if p.group in DEFLECTION_GROUPS]
        return ParameterSet(tuple(self.parameters.parameters[k] for k in keep)), np.asarray(self.values)[keep]

    @property
    def thermal(self) -> ThermalModel | None:
        """The thermal drift about :attr:`reference_temperature_c`, or None without thermal parameters."""
        return thermal_model(self.parameters, self.values, self.reference_temperature_c, self.nominal_table)

    @property
    def untrusted(self) -> tuple[str, ...]:
        """Why this calibration is not trustworthy, when it was written anyway (``accept_untrusted``); () when it is.

        The mark is its file's ``identification.warnings``: every output built from the
        calibration (a scene, a validation, an update) carries it on.
        """
        return () if self.identification is None else tuple(self.identification.warnings)

    @property
    def moves_joints(self) -> bool:
        """Whether the calibration holds a joint deflection (compliance, gravity or scale)."""
        return any(p.group in DEFLECTION_GROUPS for p in self.parameters)

    @property
    def payload_parameters(self) -> tuple[str, ...]:
        """The non-zero parameters whose joint deflection depends on the payload: ``c<j>``, ``g<j>_pm*``."""
        return tuple(
            p.name
            for p, v in zip(self.parameters, self.values)
            if v != 0.0 and (p.group == COMPLIANCE or (p.group == GRAVITY and p.kind in PAYLOAD_LABELS))
        )

    @property
    def checked_payload_range(self) -> tuple[float, float] | None:
        """The identified payloads [kg] a compensated row must lie near (:func:`~.status.with_payload_reasons`).

        None, and so no row is marked for its payload, when the range was not recorded or when
        no identified term depends on the payload (no :attr:`payload_parameters`: scale, harmonic,
        the arm's own gravity, thermal): such a model predicts the same at any payload, so no
        payload is an extrapolation of it; what it does not model (the payload's sag) no
        calibration identified without a payload can say.
        """
        return self.payload_range if self.payload_parameters else None

    def joint_deflection(self, q: npt.ArrayLike, payload_kg: npt.ArrayLike | None = None) -> Array:
        """The joint deflection of the full model: the arm sits at ``q + dq`` when commanded ``q``.

        ``dq`` sums the identified compliance (``c<j>`` times the gravity torque), gravity
        (``g<j>_*`` times its regressor column) and scale (``s<j> q_j``) terms
        (:mod:`mdhcal.identification.deflection`), with the payload's centre of mass
        :attr:`payload_com`. Pinocchio users place the corrected model (the URDF of
        :attr:`corrected_table`, the physical geometry) at ``q + dq``.

        Args:
            q: Commanded joint values [rad or m], shape (n,) or (M, n).
            payload_kg: Payload [kg], scalar or shape (M,); may be omitted only when the
                deflection does not depend on it (no :attr:`payload_parameters`).

        Returns:
            ``dq`` [rad or m per joint], the shape of ``q``; zeros for a geometric calibration.

        Raises:
            PayloadRequiredError: when the deflection depends on the payload and none is given.
            InputError: on joint values or payloads of the wrong shape, not finite, or negative.
        """
        joints, payload = self.prediction_inputs(q, payload_kg)
        dq = joint_deflection(self.corrected_robot(), *self.joint_parameters, joints, payload, self.payload_com)
        return dq if np.ndim(q) == 2 else dq[0]

    def flange_pose(
        self, q: npt.ArrayLike, payload_kg: npt.ArrayLike | None = None, temperature_c: npt.ArrayLike | None = None
    ) -> Array:
        """The full model's flange pose: the corrected chain at the deflected joints ``q + dq(q, payload)``.

        With thermal parameters the joints drift and the lengths grow with ``temperature_c``
        (:mod:`mdhcal.identification.thermal`); without temperatures the model is at its reference.

        Args:
            q: Commanded joint values [rad or m], shape (n,) or (M, n).
            payload_kg: As in :meth:`joint_deflection`.
            temperature_c: [deg C]: one, one per pose (M,), or one per pose and joint (M, n); None: the reference.

        Returns:
            ``transform_flange_to_base`` [m], shape (4, 4), or (M, 4, 4) for a batch.

        Raises:
            PayloadRequiredError, InputError: as :meth:`joint_deflection`.
        """
        joints, payload = self.prediction_inputs(q, payload_kg)
        robot = self.corrected_robot()
        deflected = joints + joint_deflection(robot, *self.joint_parameters, joints, payload, self.payload_com)
        drift = self.thermal
        if drift is None:
            poses = robot.flange_poses(deflected)
            return poses if np.ndim(q) == 2 else poses[0]
        poses = drift.flange_poses(robot, deflected, None if temperature_c is None else np.atleast_1d(temperature_c))
        return poses if np.ndim(q) == 2 else poses[0]

    def target_points(
        self, q: npt.ArrayLike, payload_kg: npt.ArrayLike | None = None, temperature_c: npt.ArrayLike | None = None
    ) -> Array:
        """The full model's measured points: each target offset carried by :meth:`flange_pose`.

        Returns:
            Base-frame positions [m], shape (S, 3), or (M, S, 3) for a batch.
        """
        poses = np.asarray(self.flange_pose(np.atleast_2d(np.asarray(q, dtype=float)), payload_kg, temperature_c))
        points = poses[:, None, :3, 3] + np.einsum("mij,sj->msi", poses[:, :3, :3], self.target_offsets)
        return points if np.ndim(q) == 2 else points[0]

    def prediction_inputs(self, q: npt.ArrayLike, payload_kg: npt.ArrayLike | None) -> tuple[Array, Array]:
        """Joint values (M, n) [rad or m] and payloads (M,) [kg] of a prediction, checked.

        Raises:
            PayloadRequiredError: without ``payload_kg`` when :attr:`payload_parameters` need it
                (otherwise the payload does not count: 0 kg).
            InputError: on values of the wrong shape, not finite, or a negative payload.
        """
        n = self.nominal_table.n_joints
        joints = floats(q, "q")
        if joints.ndim not in (1, 2) or joints.shape[-1] != n or not np.all(np.isfinite(joints)):
            raise InputError(f"expected finite joint values of shape ({n},) or (M, {n}), got {joints.shape}", field="q")
        joints = np.atleast_2d(joints)
        if payload_kg is None:
            if self.payload_parameters:
                raise PayloadRequiredError(self.payload_parameters)
            return joints, np.zeros(len(joints))
        payload = floats(payload_kg, "payload_kg")
        if (
            payload.ndim > 1
            or payload.size not in (1, len(joints))
            or not np.all(np.isfinite(payload) & (payload >= 0))
        ):
            raise InputError(
                f"expected a payload >= 0 kg, one or one per pose ({len(joints)}), got {brief(payload_kg)}",
                field="payload_kg",
            )
        return joints, np.broadcast_to(payload.reshape(-1), (len(joints),)).copy()

    def orientation_residuals(
        self, measurements, *, calibrated: bool = True, transform_tracker_to_base: Array | None = None
    ) -> Array | None:
        """A 6-DoF probe's rotation residuals [rad], shape (M, 3), NaN where position-only; None without
        rotations or :attr:`probe_rotation` (:mod:`mdhcal.calibration.orientation`)."""
        from .orientation import calibration_orientation_residuals

        return calibration_orientation_residuals(
            self, measurements, calibrated=calibrated, transform_tracker_to_base=transform_tracker_to_base
        )

    def residuals(
        self, measurements, *, calibrated: bool = True, transform_tracker_to_base: Array | None = None
    ) -> Array:
        """measured - predicted in the base frame [m], shape (M, S, 3), for the calibrated or nominal model.

        The one place a calibration's residuals are computed. Tracker-frame data go through
        the identified tracker-to-base transform (for the nominal model too: registration is
        not part of the robot), or through ``transform_tracker_to_base`` (shape (4, 4)) when
        given (an update re-registers the tracker). The calibrated model is the full one, at
        each row's ``payload_kg`` (0 kg for data without that column, as for the identification).
        """
        robot = self.corrected_robot() if calibrated else self.nominal_robot()
        own = self.transform_tracker_to_base
        return residuals_in_base(
            robot,
            measurements,
            self.target_offsets,
            own if transform_tracker_to_base is None else transform_tracker_to_base,
            payload_com=self.payload_com,
            joint_parameters=self.joint_parameters if calibrated else None,
            thermal=self.thermal if calibrated else None,
        )

    @classmethod
    def from_result(
        cls,
        result: IdentificationResult,
        *,
        data_path: str | Path | None = None,
        data_sha256: str | None = None,
        payload_com: npt.ArrayLike = (0.0, 0.0, 0.0),
        payload_range_kg: tuple[float, float] | None = None,
        target_offsets_source: str | None = None,
        parent: ParentRecord | None = None,
        update: UpdateRecord | None = None,
        validation: ValidationRecord | None = None,
        warnings: tuple[str, ...] = (),
        cross_validation: CrossValidationRecord | None = None,
    ) -> Calibration:
        """The calibration of an identification result, holding exactly the numbers its file will hold.

        Args:
            result: The identification.
            data_path: The measurement file, recorded with its SHA-256.
            data_sha256: That SHA-256 (hex) when the file cannot be read at ``data_path``
                (data from standard input, a file not yet in its place); default: read it.
            payload_com: Payload centre of mass in the flange frame the compliances assume [m], shape (3,).
            payload_range_kg: Least and largest payload of the identification rows [kg] (kept when the
                model moves the joints).
            target_offsets_source: Where the start target offsets came from.
            parent, update: For an online update: the previous calibration and the drift.
            validation: Accuracy on held-out poses.
            warnings: Why it is not trustworthy besides the result's own problems (e.g. an update's drift).
            cross_validation: How cross-validation chose the parameters (``identify --select cv``).
        """
        transform = result.transform_tracker_to_base
        registration = (
            None if transform is None else TrackerRegistration.of(transform, result.transform_tracker_to_base_std())
        )
        data = DataRecord.of(data_path, len(result.pose_ids), data_sha256)
        provenance = Provenance.now(data, target_offsets_source, parent, update)
        raw = cls(
            nominal_table=result.nominal_table,
            parameters=result.parameters,
            values=result.values,
            std=result.std,
            status=tuple("identified" if n in result.identified else "held" for n in result.parameters.names),
            target_offsets=result.target_offsets,
            frame=result.frame,
            registration=registration,
            covariance=ParameterCovariance(tuple(result.identified), result.covariance),
            payload_com=payload_com,
            target_offsets_std=result.target_offsets_std(),
            provenance=provenance,
            identification=IdentificationRecord.of(result, tuple(warnings), cross_validation),
            validation=validation,
            reference_temperature_c=result.reference_temperature_c if has_thermal(result.parameters) else None,
            probe_rotation=result.probe_rotation,
            payload_range=payload_range_kg,
        )
        # Hold exactly the numbers the file will hold, so that the model made
        # now and the one read back from the file are the same to the bit.
        return cls(**round_trip(field_values(raw)))


def field_values(calibration: Calibration) -> dict[str, object]:
    """The calibration's fields by name (not copied)."""
    return {f.name: getattr(calibration, f.name) for f in fields(calibration)}


__all__ = ["Calibration", "field_values"]
