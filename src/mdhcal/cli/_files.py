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

from .._runs import run_comment
from ..measurements import MeasurementSet
from ..measurements import concatenate as concatenate  # the library's
from ..measurements.comments import read_outliers_comment as read_outliers_comment
from ..measurements.comments import read_target_offsets_comment as _offsets_comment
from ..measurements.writer import measurements_csv
from ..model.mdh import MdhTable
from ..units import MM
from ..workflow import select_rows as select_rows  # the library's
from ._model import OptionError
from ._outputs import first_line, write_output

Array = npt.NDArray[np.float64]

SIMULATED_MARK = "# simulated by mdhcal"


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


def format_offsets_mm(offsets_mm: npt.ArrayLike) -> str:
    """``X, Y, Z; X, Y, Z`` as the target-offset comment writes them."""
    return "; ".join(", ".join(f"{v:.10g}" for v in row) for row in np.atleast_2d(offsets_mm))


def simulated_csv(
    data: MeasurementSet,
    offsets_mm: npt.ArrayLike,
    description: str,
    *,
    comments: Sequence[str] = (),
    table: MdhTable | None = None,
    run_id: str | None = None,
) -> str:
    """The text of a simulated data file.

    It starts with a ``# simulated by mdhcal`` comment, the target-offset
    comment that :func:`resolve_target_offsets` reads back, the run comment
    (with ``run_id``, for a file of a set), and ``comments`` (each written
    as ``# text``); a tracker-frame set then has its ``# frame: tracker``
    comment. With ``table`` the joint columns are the controller's values (its
    controller map) in deg or mm (prismatic joints).
    """
    head = [f"{SIMULATED_MARK}: {description}", f"# target_offset_mm: {format_offsets_mm(offsets_mm)}"]
    head += ([run_comment(run_id)] if run_id is not None else []) + [f"# {line}" for line in comments]
    return "\n".join(head) + "\n" + measurements_csv(data, table=table)


def is_simulated(path: Path) -> bool:
    """Whether a file starts with the ``# simulated by mdhcal`` comment."""
    return first_line(path).startswith(SIMULATED_MARK)


def write_simulated(
    data: MeasurementSet,
    path: str | Path,
    offsets_mm: npt.ArrayLike,
    description: str,
    *,
    comments: Sequence[str] = (),
    table: MdhTable | None = None,
    force: bool = False,
) -> Path | None:
    """Write simulated data (:func:`simulated_csv`; ``-``: standard output); the path, or None for ``-``.

    Never over a file that mdhcal did not simulate (unless ``force``), never through a symbolic link.
    """
    text = simulated_csv(data, offsets_mm, description, comments=comments, table=table)
    return write_output(path, text, mine=is_simulated, what="simulated by mdhcal", force=force)
