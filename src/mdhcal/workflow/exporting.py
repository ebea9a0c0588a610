"""The URDF of a calibration for a payload, a region and a temperature: the job of ``mdhcal export-urdf``.

::

    exported = mdhcal.workflow.export_robot_urdf(calibration, "robot_210kg.urdf", robot=robot, payload_kg=210)
    print(exported.summary())          # what the URDF carries, and how accurate it is

The robot's own URDF (the one the calibration was identified with) is written
corrected; without it, the URDF generated from the MD-H table
(:func:`mdhcal.calibration.export_urdf` does the writing).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy.typing as npt

from ..calibration import Calibration, RigidEquivalent, export_urdf, rigid_description
from ..exceptions import OptionsError
from ..model.loading import RobotModel
from ..units import MM_PER_M
from ._inputs import as_calibration, as_robot
from .run import corrected_urdf_text
from .saved_calibration import SavedCalibration


@dataclass(frozen=True, eq=False)
class UrdfExport:
    """A URDF written for a calibration.

    Attributes:
        path: The file written.
        calibration: The calibration it is of.
        record: Its rigid geometry (payload, region, accuracy); None: a purely geometric calibration's table.
        temperature_c: The temperature it holds at [deg C]; None: the calibration's reference one.
    """

    path: Path
    calibration: Calibration
    record: RigidEquivalent | None
    temperature_c: float | None = None

    def summary(self) -> str:
        """What ``mdhcal export-urdf`` prints: what the URDF carries, and at which temperature."""
        drift = self.calibration.thermal
        if self.record is not None:
            lines = [f"wrote {self.path}: {rigid_description(self.record, self.calibration.parameters)}"]
        elif drift is not None:
            lines = [
                f"wrote {self.path}: the corrected geometry, rigid at one temperature (a URDF holds no thermal drift)"
            ]
        else:
            lines = [
                f"wrote {self.path}: the corrected geometry (a purely geometric calibration: the URDF is its model)"
                + _measured(self.calibration)
            ]
        if drift is not None and self.temperature_c is None:
            reference = drift.reference_c
            lines.append(f"  at the calibration's reference temperature {reference:.2f} deg C (--temp-c for another)")
        elif drift is not None:
            reference = f"{drift.reference_c:.2f} deg C"
            lines.append(
                f"  at {self.temperature_c:g} deg C: the thermal drift folded into the geometry (reference {reference})"
            )
        return "\n".join(lines)


def _measured(calibration: Calibration) -> str:
    """``, 0.017 mm RMSE on its 50 validation poses``: the accuracy its record holds, or that it has none."""
    record = calibration.validation
    if record is None:
        return "; no validation poses measured its accuracy"
    return f", {record.after.total.rmse * MM_PER_M:.3f} mm RMSE on its {record.n_poses} validation poses"


def export_robot_urdf(
    calibration: object,
    path: str | Path,
    *,
    robot: RobotModel | None = None,
    payload_kg: float | None = None,
    working: npt.ArrayLike | None = None,
    working_source: str = "working configurations",
    temperature_c: float | None = None,
    force: bool = False,
    inputs: Sequence[str | Path | None] = (),
    run_id: str | None = None,
) -> UrdfExport:
    """Write the URDF of ``calibration``: the rigid equivalent at ``payload_kg`` over ``working`` when its model
    moves the joints, else its corrected geometry (:func:`mdhcal.calibration.export_urdf`).

    Args:
        calibration: A :class:`~mdhcal.calibration.Calibration`, the run :func:`mdhcal.calibrate` returns, or
            the calibration read from its set (:func:`mdhcal.workflow.open_calibration`: its run id by default).
        path: The URDF file to write (an existing one only when mdhcal wrote it, or with ``force``).
        robot: The model the calibration was identified with (:func:`mdhcal.load_robot`): its own URDF
            is written corrected; None: the URDF generated from the MD-H table.
        payload_kg: The payload [kg]; None: the one the calibration records.
        working: Joint configurations [rad, m], shape (M, N): the region to fit over; None: the recorded one.
        working_source: How the calibration's record names that region.
        temperature_c: With thermal parameters: the URDF at this temperature [deg C]; None: the reference one.
        force: Replace a file mdhcal did not write.
        inputs: Files never to write over.
        run_id: The run comment of the file (that of the calibration's set, for its ``corrected.urdf`` again);
            None: a saved calibration's own.

    Raises:
        OptionsError: a ``robot`` with other joints than the calibration's, a ``temperature_c`` for a
            calibration without thermal parameters.
        OutputError: when ``path`` may not be written.
    """
    if run_id is None and isinstance(calibration, SavedCalibration):
        run_id = calibration.run_id
    calibration = as_calibration(calibration)
    robot = None if robot is None else as_robot(robot)
    if robot is not None and robot.table.joint_names != calibration.nominal_table.joint_names:
        raise OptionsError("robot", f"its joints {robot.table.joint_names} are not the calibration's")
    if temperature_c is not None and calibration.thermal is None:
        reason = "the calibration has no thermal parameters: its URDF holds at any temperature"
        raise OptionsError("temperature_c", reason)
    record = export_urdf(
        calibration,
        path,
        payload_kg=payload_kg,
        working=working,
        working_source=working_source,
        nominal_urdf=None if robot is None else robot.urdf,
        urdf_text=corrected_urdf_text(robot, calibration),
        run_id=run_id,
        force=force,
        inputs=inputs,
        temperature_c=temperature_c,
    )
    return UrdfExport(Path(path), calibration, record, temperature_c)
