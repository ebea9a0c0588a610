"""The ``#`` comments of a measurement file that carry data: sphere offsets and simulated outliers.

``# target_offset_mm: X, Y, Z`` (several spheres separated by ``;``) gives the
sphere centres in the flange frame (``mdhcal simulate`` writes it);
``# outliers: I004, I011`` names the poses a simulation made gross
(``mdhcal simulate --outliers``). The ``# frame:`` comment is the reader's.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from ..exceptions import InputError
from ..units import MM, target_offset_problem

Array = npt.NDArray[np.float64]

_OFFSET_RE = re.compile(r"#\s*target_offsets?_mm\s*:(.*)$", re.IGNORECASE)
_OUTLIERS_RE = re.compile(r"#\s*outliers\s*:(.*)$", re.IGNORECASE)


Comments = Sequence[tuple[int, str]]  # (1-based line, text stripped) of each comment line, as the reader has them


def _comment_lines(path: Path, text: str | None = None) -> Comments:
    """(line, text stripped) of every line of the file (of ``text`` when given) that starts with ``#``."""
    if text is None:
        text = Path(path).read_text(encoding="utf-8-sig")
    lines = enumerate(text.split("\n"), start=1)  # numbered as the reader numbers them
    return [(number, line.strip()) for number, line in lines if line.lstrip().startswith("#")]


def _matches(comments: Comments, pattern: re.Pattern[str]) -> list[tuple[int, str]]:
    """Line number and value of every comment that matches ``pattern``."""
    return [(number, match.group(1)) for number, line in comments if (match := pattern.match(line))]


def read_target_offsets_comment(path: str | Path, text: str | None = None) -> tuple[Array, int] | None:
    """The ``# target_offset_mm: X, Y, Z[; X, Y, Z]`` comment of a data file: offsets [m], shape (S, 3), and its line.

    The comment may be repeated with the same offsets; two that differ contradict each other (as
    two ``# frame:`` comments do) and are refused.

    Args:
        path: The file (named in errors).
        text: The file's text, when it is not to be read from ``path`` (standard input).

    Returns:
        (offsets, line of the first), or None without the comment.

    Raises:
        InputError: naming the file, line and field of a bad or contradicting comment.
    """
    return target_offsets_of(_comment_lines(Path(path), text), path)


def target_offsets_of(comments: Comments, path: str | Path | None) -> tuple[Array, int] | None:
    """:func:`read_target_offsets_comment` of a file's comment lines (``path`` is named in errors)."""
    first = None
    for number, value in _matches(comments, _OFFSET_RE):
        offsets = _offsets(path, number, value)
        if first is None:
            first = offsets, number
        elif not np.array_equal(offsets, first[0]):
            reason = f"{value.strip()!r} mm contradicts the target_offset_mm of line {first[1]}"
            raise InputError(reason, path=path, line=number, field="target_offset_mm")
    return None if first is None else (first[0] * MM, first[1])


def _offsets(path: str | Path | None, number: int, value: str) -> Array:
    """The offsets of one comment [mm], shape (S, 3)."""
    try:
        offsets = np.array([[float(v) for v in part.split(",")] for part in value.split(";")], dtype=float)
    except ValueError:
        offsets = np.zeros((0, 0))
    if offsets.ndim != 2 or offsets.shape[1:] != (3,) or not np.all(np.isfinite(offsets)):
        reason = "expected X, Y, Z in mm (';' between spheres)"
        raise InputError(reason, path=path, line=number, field="target_offset_mm")
    problem = target_offset_problem(offsets * MM)
    if problem:
        raise InputError(problem, path=path, line=number, field="target_offset_mm")
    return offsets


def read_outliers_comment(path: str | Path, text: str | None = None) -> tuple[str, ...]:
    """The pose ids of a ``# outliers: I004, I011`` comment; () when none."""
    return outliers_of(_comment_lines(Path(path), text))


def outliers_of(comments: Comments) -> tuple[str, ...]:
    """:func:`read_outliers_comment` of a file's comment lines."""
    found = _matches(comments, _OUTLIERS_RE)
    if not found or found[0][1].strip() in ("", "none"):
        return ()
    return tuple(pid.strip() for pid in found[0][1].split(",") if pid.strip())
