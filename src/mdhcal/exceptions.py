"""Exceptions raised by mdhcal.

Every error derives from :class:`MdhcalError`. Errors about input files carry
the file, line and column (field) so that the command line can print one line
that points at the problem.
"""

from __future__ import annotations

from pathlib import Path


class MdhcalError(Exception):
    """Base class of every mdhcal error."""


class InputError(MdhcalError):
    """Bad input in a file: names the file, the line and the field.

    Attributes:
        path: The file that holds the bad input, or None for in-memory data.
        line: 1-based line number in that file, or None.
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
        if self.line is not None:
            where.append(f"line {self.line}")
        if self.field is not None:
            where.append(f"field '{self.field}'")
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
