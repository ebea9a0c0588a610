"""The number rule of a CSV cell on a whole column at once, by fastnumbers' conversion.

The rule of :mod:`._cells`, ``[+-](digits[.[digits]] | .digits)[(e|E)[+-]digits]`` in ASCII, is the
grammar of ``float()`` on an ASCII cell without blanks inside, less three things: underscores between digits, and the
words ``nan`` and ``inf`` / ``infinity``. :func:`fastnumbers.try_array` parses that grammar without the
underscores (its default) and gives ``float()``'s correctly rounded value (the fast_float algorithm, no
Python object per cell, some 3.5 times as fast as numpy's string-to-float cast on 17-digit cells); a cell it
cannot parse becomes NaN. The words give NaN or an infinity, as does a number beyond the largest double:
a cell follows the rule and holds a finite number exactly where its value is finite. (The message of a cell
that does not is the regular expressions' of :mod:`._cells`; tests/measurements hold the rule and this
conversion to each other on some 28,000 random cells.)
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
Mask = npt.NDArray[np.bool_]


def parse_decimals(chars: npt.NDArray[np.uint8], lengths: npt.NDArray[np.intp]) -> tuple[Array, Mask]:
    """The cells of a column read by the number rule: values, and where a cell follows it and is finite.

    Args:
        chars: The cells left-aligned, shape (M, W); NUL after each cell's last byte (a cell holds no NUL:
            the reader refuses a file with one).
        lengths: Each cell's byte count, shape (M,); 0 for an empty cell (which does not follow the rule).

    Returns:
        ``float()`` of each cell (NaN where it does not follow the rule, or not finite), and where a cell
        follows the rule with a finite value, shape (M,) each.
    """
    from fastnumbers import try_array  # here: a file of numbers needs it, ``--help`` does not

    cells = np.ascontiguousarray(chars).view(f"S{chars.shape[1]}").ravel()  # NUL-padded: numpy's bytes cells
    values = try_array(cells, dtype=np.float64, on_fail=np.nan)
    ok = np.isfinite(values) & (lengths > 0)
    values[~ok] = np.nan
    return values, ok


__all__ = ["parse_decimals"]
