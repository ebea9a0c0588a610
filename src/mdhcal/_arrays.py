"""Small array helpers shared by the result types."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt


def read_only(array: npt.ArrayLike, dtype: type = float) -> np.ndarray:
    """A copy of ``array`` that callers cannot change (as pink's ``Configuration``)."""
    out = np.array(array, dtype=dtype)
    out.setflags(write=False)
    return out


def floats(values: npt.ArrayLike, field: str) -> np.ndarray:
    """``values`` as an array of float, or an :class:`~mdhcal.exceptions.InputError` naming ``field``
    (numpy's 'could not convert string to float' named none)."""
    from ._text import brief
    from .exceptions import InputError

    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError) as err:
        raise InputError(f"expected numbers, got {brief(values)} ({err})", field=field) from None
