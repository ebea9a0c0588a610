"""What the jobs accept: a calibration loaded from its file, or the run that just made it."""

from __future__ import annotations

from ..calibration import Calibration
from ..exceptions import InputError


def as_calibration(calibration: object) -> Calibration:
    """The :class:`~mdhcal.calibration.Calibration` of a loaded calibration or of a calibration run.

    Args:
        calibration: A :class:`Calibration`, or any object with a ``calibration``
            attribute that is one (the run :func:`mdhcal.calibrate` returns).

    Raises:
        InputError: when it is neither.
    """
    if isinstance(calibration, Calibration):
        return calibration
    inner = getattr(calibration, "calibration", None)
    if isinstance(inner, Calibration):
        return inner
    raise InputError(f"expected a Calibration or a calibration run, got {type(calibration).__name__}")
