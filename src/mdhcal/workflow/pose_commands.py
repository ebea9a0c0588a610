"""Compensated Cartesian targets: the job of ``mdhcal compensate --poses``.

::

    poses = mdhcal.workflow.load_poses("program_tcp.csv", robot)
    commands = mdhcal.workflow.compensate_poses(calibration, poses, path=True)
    commands.save("sent.csv")          # the poses to send, their joints, predicted errors and status

Each programmed TCP pose (in a work-object frame, for a tool) becomes the pose
to send a controller that takes poses, and its joints, so that the calibrated
arm reaches the pose the nominal model promises.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .._file_kinds import COMMANDS
from .._output_file import write_output_file
from ..calibration import Calibration, cartesian_csv
from ..calibration.cartesian import CartesianOptions, CartesianResult
from ..calibration.cartesian import compensate_poses as _compensate_poses
from ..exceptions import CompensationError
from ..identification import temperature_note
from ..measurements import TcpPoses
from ..measurements import load_poses as _load_poses
from ._inputs import as_calibration, as_table, with_overrides
from .commands import unsent_warning


@dataclass(frozen=True, eq=False)
class PoseCommands:
    """The poses to send for a TCP pose file, one row per pose, in the file's order.

    Attributes:
        calibration: The calibration they are for.
        poses: The programmed poses.
        result: Poses to send, joints, predicted residuals, status, singular rows and path jumps.
        notes: What the user should know about the rows (a thermal calibration's rows without temperature).
    """

    calibration: Calibration
    poses: TcpPoses
    result: CartesianResult
    notes: tuple[str, ...] = ()

    @property
    def n_ok(self) -> int:
        """How many rows may be sent (status ``ok``)."""
        return int(self.result.ok.sum())

    def failed(self) -> list[str]:
        """The ids of the poses that must not be sent."""
        return [pid for pid, ok in zip(self.poses.pose_ids, self.result.ok, strict=True) if not ok]

    def summary(self, where: str | Path) -> str:
        """``wrote <where>: N poses, K ok``."""
        return f"wrote {where}: {len(self.result.status)} poses, {self.n_ok} ok"

    def refuse_unsendable(self, name: str | Path) -> None:
        """Refuse poses of which none may be sent: such a file is an error, not a result.

        Args:
            name: How the message names the poses file.

        Raises:
            CompensationError: when no pose is ok.
        """
        if len(self.failed()) == len(self.result.status):
            raise CompensationError(f"{name}: no pose could be compensated (see the status column)")

    def warning(self) -> str:
        """The warning for the poses that must not be sent (how many, the first ids), or ''."""
        return unsent_warning(self.failed(), len(self.result.status), "poses are not ok ({});")

    def details(self) -> tuple[str, ...]:
        """The rows near a wrist singularity and the path's jumps, one line each (none when there are none)."""
        ids, lines = self.poses.pose_ids, []
        if self.result.singular_rows:
            rows = self.result.singular_rows
            lines.append(f"  near a wrist singularity: {len(rows)} poses, {ids[rows[0]]} .. {ids[rows[-1]]}")
        if self.result.jump_rows:
            lines.append(f"  correction jumps at: {', '.join(ids[k] for k in self.result.jump_rows[:10])}")
        return tuple(lines)

    def csv_text(self) -> str:
        """The CSV :meth:`save` writes: pose, [payload_kg], the pose to send, joints, errors, status."""
        return cartesian_csv(self.calibration.nominal_table, self.poses, self.result)

    def save(self, path: str | Path, *, force: bool = False, inputs: tuple[str | Path, ...] = ()) -> Path:
        """Write :meth:`csv_text` to ``path``, atomically (the rules of :meth:`mdhcal.workflow.Commands.save`).

        Raises:
            OutputError: when the file may not be replaced.
        """
        return write_output_file(path, self.csv_text(), kind=COMMANDS, force=force, inputs=inputs)


def load_poses(path: str | Path, robot: object, *, text: str | None = None) -> TcpPoses:
    """TCP poses from a CSV file (:func:`mdhcal.measurements.load_poses`) for a robot or its table.

    Raises:
        InputError: naming the file, line and column of the first problem.
    """
    return _load_poses(path, as_table(robot), text=text)


def compensate_poses(
    calibration: object, poses: TcpPoses, *, options: CartesianOptions | None = None, **overrides: object
) -> PoseCommands:
    """The poses to send (and their joints) that make the calibrated arm reach the programmed TCP poses.

    Args:
        calibration: A :class:`~mdhcal.calibration.Calibration` or the run :func:`mdhcal.calibrate` returns.
        poses: The programmed poses (:func:`load_poses`).
        options: Work and tool frames, path mode, bounds (SI); default :class:`CartesianOptions`.
        **overrides: Fields of :class:`CartesianOptions` to replace.

    Raises:
        CompensationError: on a frame that is not rigid.
    """
    calibration = as_calibration(calibration)
    options = with_overrides(CartesianOptions, options, overrides)
    result = _compensate_poses(
        calibration,
        poses.poses,
        payload_kg=poses.payload_kg,
        q_guess=poses.q_guess,
        options=options,
        temperature_c=poses.temperature_c,
    )
    note = temperature_note(calibration.thermal, poses.temperature_c, "the poses")
    return PoseCommands(calibration, poses, result, tuple(n for n in [note] if n))
