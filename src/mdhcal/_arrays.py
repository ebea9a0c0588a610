"""Small array helpers shared by the result types."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt


def read_only(array: npt.ArrayLike, dtype: type = float) -> np.ndarray:
    """A copy of ``array`` that callers cannot change (as pink's ``Configuration``)."""
    out = np.array(array, dtype=dtype)
    out.setflags(write=False)
    return out
