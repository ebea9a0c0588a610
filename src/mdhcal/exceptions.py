"""Exceptions raised by mdhcal.

Every error derives from :class:`MdhcalError`. Errors about input files carry
the file, line and column (field) so that the command line can print one line
that points at the problem.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

ECHO_LIMIT = 60  # characters of a user's value (a name, a cell, an id) echoed in a message


def clipped(text: str, limit: int = ECHO_LIMIT) -> str:
    """``text`` when at most ``limit`` characters, else its start cut to ``limit`` with `` ...``: a value the
    user gave (a 60 KB column name, a pose id) echoed in a message keeps the message short
    (:func:`mdhcal._text.brief` for a value's repr)."""
    return text if len(text) <= limit else text[: limit - 4].rstrip() + " ..."


class MdhcalError(Exception):
    """Base class of every mdhcal error."""


class InputError(MdhcalError):
    """Bad input in a file: names the file, the line and the field.

    Attributes:
        path: The file that holds the bad input, or None for in-memory data.
        line: 1-based line number in that file, or None; named in the message only with the file
            (a reader raises it without one, and its caller adds the file).
        field: Column or key name, or None.
        reason: What is wrong, in words.
    """

    def __init__(
        self,
        reason: str,
        *,
        path: str | Path | None = None,
        line: int | None = None,
        field: str | None = None,
    ) -> None:
        self.path = None if path is None else Path(path)
        self.line = line
        self.field = field
        self.reason = reason
        super().__init__(self._message())

    def _message(self) -> str:
        where = []
        if self.path is not None:
            where.append(str(self.path))
            if self.line is not None:  # a line of no file (an option, an in-memory value) points nowhere
                where.append(f"line {self.line}")
        if self.field is not None:
            where.append(f"field '{clipped(self.field)}'")
        prefix = ", ".join(where)
        return f"{prefix}: {self.reason}" if prefix else self.reason


class ModelError(MdhcalError):
    """A kinematic model that cannot be built or used (bad URDF, bad table)."""


class IdentificationError(MdhcalError):
    """An identification that cannot be done (too few equations, no data).

    Attributes:
        details: Diagnostic numbers, e.g. rank and condition number.
    """

    def __init__(self, reason: str, **details: object) -> None:
        self.details = details
        extra = ", ".join(f"{k}={v}" for k, v in details.items())
        super().__init__(f"{reason} ({extra})" if extra else reason)


class OutputError(MdhcalError):
    """An output that cannot be written safely: a file mdhcal did not write, a symbolic link,
    a folder another run is writing.

    Attributes:
        path: The file or folder in the way.
    """

    def __init__(self, reason: str, *, path: str | Path) -> None:
        self.path = Path(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


class CompensationError(MdhcalError):
    """Corrected joint commands that cannot be computed."""


class PoolTooSmall(MdhcalError, ValueError):
    """Fewer candidate poses pass the constraints than were asked for.

    Attributes:
        found: How many passed.
        wanted: How many were asked for.
    """

    def __init__(self, reason: str, *, found: int, wanted: int) -> None:
        self.found, self.wanted = found, wanted
        super().__init__(reason)


class PayloadRequiredError(InputError):
    """A prediction of a calibration whose joint deflection depends on the payload, asked without one.

    Attributes:
        parameters: The parameters whose deflection needs the payload (``c2``, ``g3_pm``, ...).
    """

    def __init__(self, parameters: tuple[str, ...], *, path: str | Path | None = None) -> None:
        self.parameters = tuple(parameters)
        super().__init__(
            f"the calibration's joint deflection depends on the payload ({', '.join(self.parameters)}), "
            "but no payload_kg was given (give the payload in kg, 0 for none)",
            path=path,
            field="payload_kg",
        )


class MeasurementsError(InputError, ValueError):
    """A :class:`~mdhcal.measurements.MeasurementSet` built (or changed with ``dataclasses.replace``) in Python
    whose fields do not make a set: a shape, a NaN joint value, a sigma of 0. Names the field; a ValueError
    too, as the set raised before."""


class OptionsError(MdhcalError, ValueError):
    """An option of a job that is wrong for this robot or these data (a joint that does not exist,
    a gravity joint that is prismatic, a parameter name the model does not have).

    Attributes:
        option: The option's name in the job's options type, e.g. ``gravity``.
        template: What is wrong, in words; other options it names are written ``{name}``.
    """

    def __init__(self, option: str, template: str) -> None:
        self.option, self.template = option, template
        super().__init__(f"option {option!r}: {self.worded()}")

    @property
    def reason(self) -> str:
        """What is wrong, the options named as the library names them."""
        return self.worded()

    def worded(self, name: Callable[[str], str] = str) -> str:
        """The reason, with each option it names written ``name(option)`` (the command line: its flag)."""
        return re.sub(r"\{(\w+)\}", lambda match: name(match.group(1)), self.template)


class ImpossibleData(InputError):
    """Measured points that cannot be this arm's (another unit, another frame, a bad row): no override.

    Attributes:
        findings: The :class:`mdhcal.identification.trust.Finding` objects, worst first.
    """

    def __init__(self, reason: str, *, findings: tuple, path: str | Path | None = None) -> None:
        self.findings = tuple(findings)
        super().__init__(reason, path=path)


class UntrustedResult(IdentificationError):
    """An identification that is not trustworthy (rank far below the model's, no convergence,
    residuals far above sigma); ``accept_untrusted=True`` accepts it, marked in every output.

    Attributes:
        findings: The :class:`mdhcal.identification.trust.Finding` objects, worst first.
        result: The :class:`mdhcal.identification.IdentificationResult` that was refused.
        path: The data file, or None.
    """

    def __init__(self, reason: str, *, findings: tuple, result: object = None, path: str | Path | None = None) -> None:
        self.findings, self.result = tuple(findings), result
        self.path = None if path is None else Path(path)
        self.reason = reason
        super().__init__(reason)
