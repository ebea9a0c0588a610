"""Data files of a run: comments mdhcal writes and reads back, row selection, simulated data.

Target offsets (the sphere centres in the flange frame) come, in this order,
from the command line, from a ``# target_offset_mm: X, Y, Z`` comment in the
data file (``mdhcal simulate`` writes one; several spheres are separated by
``;``), or are unknown (start at zero).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._runs import run_comment
from ..exceptions import InputError
from ..measurements import MeasurementSet
from ..measurements.writer import measurements_csv
from ..model.mdh import MdhTable
from ..units import MM
from ._model import OptionError
from ._outputs import first_line, guard_outputs, make_output_dir, write_output  # noqa: F401  (moved to ._outputs; still importable here)

Array = npt.NDArray[np.float64]

SIMULATED_MARK = "# simulated by mdhcal"
_OFFSET_RE = re.compile(r"#\s*target_offsets?_mm\s*:(.*)$", re.IGNORECASE)
_OUTLIERS_RE = re.compile(r"#\s*outliers\s*:(.*)$", re.IGNORECASE)


def _comment(path: Path, pattern: re.Pattern[str], text: str | None = None) -> tuple[int, str] | None:
    """Line number and value of the first comment that matches ``pattern`` (in ``text`` when given)."""
    if text is None:
        text = Path(path).read_text(encoding="utf-8-sig")
    for number, line in enumerate(text.split("\n"), start=1):  # numbered as the reader numbers them
        match = pattern.match(line.strip())
        if match:
            return number, match.group(1)
    return None


def read_target_offsets_comment(path: str | Path, text: str | None = None) -> Array | None:
    """The ``# target_offset_mm: X, Y, Z[; X, Y, Z]`` comment of a data file [m], shape (S, 3), or None.

    ``text``: the file's text, when it is not to be read from ``path`` (standard input).
    """
    found = _comment(Path(path), _OFFSET_RE, text)
    if found is None:
        return None
    number, text = found
    try:
        offsets = np.array([[float(v) for v in part.split(",")] for part in text.split(";")], dtype=float)
    except ValueError:
        offsets = np.zeros((0, 0))
    if offsets.ndim != 2 or offsets.shape[1:] != (3,) or not np.all(np.isfinite(offsets)):
        reason = "expected X, Y, Z in mm (';' between spheres)"
        raise InputError(reason, path=path, line=number, field="target_offset_mm")
    return offsets * MM


def read_outliers_comment(path: str | Path, text: str | None = None) -> tuple[str, ...]:
    """The pose ids of a ``# outliers: I004, I011`` comment (``mdhcal simulate --outliers``); () when none."""
    found = _comment(Path(path), _OUTLIERS_RE, text)
    if found is None or found[1].strip() in ("", "none"):
        return ()
    return tuple(pid.strip() for pid in found[1].split(",") if pid.strip())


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
        offsets = read_target_offsets_comment(data.source, text) if data.source is not None else None
        if offsets is None:
            return None, "not given, start at zero"
        source = f"from the '# target_offset_mm' comment of {data.source.name}"
    if len(offsets) != n:
        raise OptionError("--target-offset-mm", f"the data have {n} spheres but {len(offsets)} offsets were given")
    return offsets, source


def select_rows(data: MeasurementSet, which: str = "auto") -> tuple[MeasurementSet, str]:
    """Rows to evaluate: ``auto`` (validation rows if any, else all), ``all``, ``validation``, ``identification``.

    Raises:
        InputError: when the selection is empty.
    """
    validation = np.array([s == "validation" for s in data.sets], dtype=bool)
    if which == "auto":
        which = "validation" if validation.any() else "all"
    mask = {"all": np.ones(len(data), bool), "validation": validation, "identification": ~validation}[which]
    if not mask.any():
        raise InputError(f"no {which} rows (see the 'set' column)", path=data.source, field="set")
    return data.subset(mask), which


def concatenate(first: MeasurementSet, second: MeasurementSet) -> MeasurementSet:
    """The rows of both sets, in order (same joints, spheres and frame)."""
    if first.frame != second.frame:
        raise ValueError(f"cannot join {first.frame}-frame and {second.frame}-frame rows")

    def joined(a: Array | None, b: Array | None) -> Array | None:
        return None if a is None or b is None else np.concatenate([a, b])

    return MeasurementSet(
        q=np.vstack([first.q, second.q]),
        points=np.concatenate([first.points, second.points]),
        pose_ids=first.pose_ids + second.pose_ids,
        sets=first.sets + second.sets,
        payload_kg=np.concatenate([first.payload_kg, second.payload_kg]),
        temperature_c=joined(first.temperature_c, second.temperature_c),
        sigma=joined(first.sigma, second.sigma),
        frame=first.frame,
    )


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
