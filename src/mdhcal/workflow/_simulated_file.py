"""The file of simulated data: its marks (``# simulated by mdhcal``, ``# target_offset_mm:``) and its text."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._file_kinds import SIMULATED, read_head
from .._file_kinds import SIMULATED_MARK as SIMULATED_MARK  # the file's mark
from .._runs import run_comment
from ..measurements import MeasurementSet
from ..measurements.writer import measurements_csv
from ..model.mdh import MdhTable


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
    comment the reader takes the sphere offsets from, the run comment
    (with ``run_id``, for a file of a set), and ``comments`` (each written
    as ``# text``); a tracker-frame set then has its ``# frame: tracker``
    comment. With ``table`` the joint columns are the controller's values (its
    controller map) in deg or mm (prismatic joints).

    Args:
        offsets_mm: The sphere centres in the flange frame [mm], shape (S, 3).
    """
    head = [f"{SIMULATED_MARK}: {description}", f"# target_offset_mm: {format_offsets_mm(offsets_mm)}"]
    head += ([run_comment(run_id)] if run_id is not None else []) + [f"# {line}" for line in comments]
    return "\n".join(head) + "\n" + measurements_csv(data, table=table)


def is_simulated(path: Path) -> bool:
    """Whether a file starts with the ``# simulated by mdhcal`` comment."""
    head = read_head(path)
    return head is not None and SIMULATED.recognise(head)
