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

from ..exceptions import InputError
from ..measurements import MeasurementSet
from ..units import MM
from ._model import OptionError
from ._outputs import first_line, guard_outputs, make_output_dir, write_output  # noqa: F401  (moved to ._outputs; still importable here)

Array = npt.NDArray[np.float64]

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
