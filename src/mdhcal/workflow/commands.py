"""Corrected joint commands for a nominal program: the job of ``mdhcal compensate``.

::

    robot = mdhcal.load_robot()
    commands = mdhcal.compensate(calibration, mdhcal.load_targets("program.csv", robot))
    commands.save("commands.csv")
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from .._file_kinds import COMMANDS, read_head
from .._output_file import write_output_file
from .._text import brief
from ..calibration import Calibration
from ..calibration.compensation import (
    DEFAULT_MAX_CORRECTION,
    DEFAULT_MAX_PRISMATIC_CORRECTION,
    CompensationResult,
)
from ..calibration.payloads import compensate as _compensate
from ..calibration.payloads import compensation_csv
from ..exceptions import CompensationError, OptionsError
from ..identification import temperature_note
from ..measurements.targets import Targets
from ..measurements.targets import load_targets as _load_targets
from ..report.summary import deflection_text
from ._inputs import as_calibration, as_table, as_targets, check_kinds, with_overrides

WRITER = COMMANDS.writer


@dataclass(frozen=True)
class CompensateOptions:
    """How :func:`compensate` bounds a correction.

    Attributes:
        max_correction: Largest allowed change of a revolute joint [rad]; a larger one means a near-singular pose.
        max_prismatic_correction: Largest allowed change of a prismatic joint [m].
    """

    max_correction: float = DEFAULT_MAX_CORRECTION
    max_prismatic_correction: float = DEFAULT_MAX_PRISMATIC_CORRECTION

    def __post_init__(self) -> None:
        check_kinds(self)
        for name in ("max_correction", "max_prismatic_correction"):
            if not getattr(self, name) > 0:  # 0 or less refused every row as a correction too large
                raise OptionsError(name, f"expected a bound > 0, got {brief(getattr(self, name))}")


@dataclass(frozen=True, eq=False)
class Commands:
    """Corrected joint commands of a target file, one row per target, in the file's order.

    Attributes:
        calibration: The calibration the commands are for.
        targets: The nominal joint targets.
        result: Commands, Cartesian flange targets, residual errors and status per row.
        payloads_kg: The payloads the joint deflection was compensated for (one solve each) [kg];
            () when the calibration does not move the joints.
        notes: What the user should know about the rows (a thermal calibration's rows without temperature).
    """

    calibration: Calibration
    targets: Targets
    result: CompensationResult
    payloads_kg: tuple[float, ...] = ()
    notes: tuple[str, ...] = ()

    @property
    def n_ok(self) -> int:
        """How many rows may be sent (status ``ok``)."""
        return self.result.n_ok

    def failed(self) -> list[str]:
        """The ids of the rows that have no command."""
        return [pid for pid, ok in zip(self.targets.pose_ids, self.result.ok, strict=True) if not ok]

    def summary(self, where: str | Path) -> str:
        """``wrote <where>: N rows, K ok``."""
        return f"wrote {where}: {len(self.result.status)} rows, {self.n_ok} ok"

    def refuse_unsendable(self, name: str | Path, written: str | Path) -> None:
        """Refuse commands of which no row may be sent: such a file is an error, not a result.

        Args:
            name: How the message names the targets file.
            written: The file written, whose status column says why.

        Raises:
            CompensationError: when no row is ok.
        """
        if len(self.failed()) == len(self.result.status):
            raise CompensationError(f"{name}: no target could be corrected (see the status column of {written})")

    def warning(self) -> str:
        """The warning for the rows that have no command (how many, the first ids), or ''."""
        return unsent_warning(self.failed(), len(self.result.status), "rows are not ok ({}); they have no commands,")

    def details(self) -> tuple[str, ...]:
        """The payloads the joint deflection was compensated at (none when the calibration moves no joint)."""
        if not self.payloads_kg:
            return ()
        payloads = ", ".join(f"{v:g}" for v in self.payloads_kg)
        without = "" if self.targets.payload_kg is not None else " (no payload_kg column: 0 kg)"
        moved = deflection_text(self.calibration)
        return (f"  joint deflection compensated ({moved}) at payloads {payloads} kg{without}",)

    def csv_text(self) -> str:
        """The CSV :meth:`save` writes: pose, [payload_kg], joint commands, flange target, errors, status."""
        return compensation_csv(self.calibration.nominal_table, self.targets, self.result)

    def save(self, path: str | Path, *, force: bool = False, inputs: tuple[str | Path, ...] = ()) -> Path:
        """Write :meth:`csv_text` to ``path``, atomically; the path.

        An existing file is replaced only when mdhcal compensate wrote it, or
        with ``force``; a symbolic link or one of ``inputs`` never is.

        Raises:
            OutputError: when the file may not be replaced.
        """
        return write_output_file(path, self.csv_text(), kind=COMMANDS, force=force, inputs=inputs)


def unsent_warning(failed: Sequence[str], n: int, rows: str) -> str:
    """``K of N <rows> see the status column`` with the first five of ``failed`` in ``rows``'s braces; '' for none."""
    if not failed:
        return ""
    listed = ", ".join(failed[:5]) + (", ..." if len(failed) > 5 else "")
    return f"{len(failed)} of {n} {rows.format(listed)} see the status column"


def is_commands_file(path: Path) -> bool:
    """Whether a file's header is that of corrected commands (``pose,...,position_error_mm,...,status``)."""
    head = read_head(path)
    return head is not None and COMMANDS.recognise(head)


def load_targets(path: str | Path, robot: object, *, check_limits: bool = False, text: str | None = None) -> Targets:
    """Nominal joint targets from a CSV file (``q1_deg``..., or the joints' names; ``pose``, ``payload_kg``).

    Args:
        path: The CSV file; with ``text``, only its name (errors name it), e.g. ``<stdin>``.
        robot: The nominal model: a :class:`~mdhcal.model.loading.RobotModel` (:func:`mdhcal.load_robot`)
            or an :class:`~mdhcal.model.mdh.MdhTable`.
        check_limits: Refuse the file when a target lies outside the joint limits; by default
            :func:`compensate` judges each row instead.
        text: The file's text, already read (standard input); default: read ``path``.

    Raises:
        InputError: naming the file, line and column of the first problem.
    """
    return _load_targets(path, as_table(robot), check_limits=check_limits, text=text)


def compensate(
    calibration: object, targets: Targets, *, options: CompensateOptions | None = None, **overrides: float
) -> Commands:
    """Joint commands that make the calibrated arm reach the flange poses the nominal program promises.

    When the calibration moves the joints (compliance, gravity, scale), each
    row's deflection at its ``payload_kg`` (0 kg without the column) is made up
    for too. A row that cannot be corrected (outside the joint limits, no
    convergence, a correction beyond the options' bounds) has no command and a
    status that says why; it is not an error.

    Args:
        calibration: A :class:`~mdhcal.calibration.Calibration` or the run :func:`mdhcal.calibrate` returns.
        targets: The nominal joint targets (:func:`load_targets`).
        options: The bounds; default :class:`CompensateOptions`.
        **overrides: Fields of :class:`CompensateOptions` to replace.
    """
    calibration, targets = as_calibration(calibration), as_targets(targets)
    options = with_overrides(CompensateOptions, options, overrides)
    done = _compensate(
        calibration,
        targets,
        max_correction=options.max_correction,
        max_prismatic_correction=options.max_prismatic_correction,
    )
    note = temperature_note(calibration.thermal, targets.temperature_c, "the targets")
    return Commands(calibration, targets, done.result, done.payloads_kg, tuple(n for n in [note] if n))
