"""Data files of a run: the simulated data mdhcal writes, and the target offsets of a command.

Target offsets (the sphere centres in the flange frame) come, in this order,
from the command line, from a ``# target_offset_mm: X, Y, Z`` comment in the
data file (:mod:`mdhcal.measurements.comments`), or are unknown (start at zero).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from ..measurements import MeasurementSet
from ..measurements import concatenate as concatenate  # the library's
from ..measurements.comments import read_outliers_comment as read_outliers_comment
from ..measurements.comments import read_target_offsets_comment as _offsets_comment
from ..units import MM
from ..workflow import select_rows as select_rows  # the library's
from ._model import OptionError

Array = npt.NDArray[np.float64]


def read_target_offsets_comment(path: str | Path, text: str | None = None) -> Array | None:
    """The ``# target_offset_mm:`` comment of a data file [m], shape (S, 3), or None."""
    found = _offsets_comment(path, text)
    return None if found is None else found[0]


def resolve_target_offsets(
    option_mm: Sequence[Sequence[float]] | None, data: MeasurementSet, text: str | None = None
) -> tuple[Array | None, str]:
    """Sphere offsets [m], shape (S, 3), and where they came from; None when neither option nor comment gives them.

    ``text``: the data file's text, when it is not to be read from ``data.source`` (standard input).
    """
    n = data.n_targets
    if option_mm:
        offsets, source = np.array(option_mm, dtype=float) * MM, "from --target-offset-mm"
    else:
        offsets = data.target_offsets
        if offsets is None and data.source is not None:
            offsets = read_target_offsets_comment(data.source, text)
        if offsets is None:
            return None, "not given, start at zero"
        source = f"from the '# target_offset_mm' comment of {data.source.name}"
    if len(offsets) != n:
        raise OptionError("--target-offset-mm", f"the data have {n} spheres but {len(offsets)} offsets were given")
    return offsets, source
