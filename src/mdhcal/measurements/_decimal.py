"""The number rule of a CSV cell on a whole column at once; the values by fastnumbers' conversion.

:func:`parse_decimals` takes the cells of one column as a right-aligned byte matrix (each cell's last
byte in the last column, NUL before its first) and checks every cell against the number rule of
:mod:`._cells`, ``[+-]digits[.digits][(e|E)[+-]digits]``, in a few dozen numpy operations on the whole
matrix (no Python object per cell); the cells that follow it are converted by :func:`fastnumbers.try_array`
(the fast_float algorithm: ``float()``'s correctly rounded value, without a Python object per cell, about
3.5 times as fast as numpy's string-to-float cast on 17-digit cells).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
Mask = npt.NDArray[np.bool_]

_ZERO, _DOT, _PLUS, _MINUS, _E, _SPACE = (ord(c) for c in "0.+-e ")
_LANES = np.uint64(0x0101010101010101)  # 1 in every byte of a word
_POSITIONS = np.uint64(0x0001020304050607)  # byte i holds 7 - i: a product's top byte sums i over set bytes


def parse_decimals(chars: npt.NDArray[np.uint8], lengths: npt.NDArray[np.intp]) -> tuple[Array, Mask]:
    """The cells of a column read by the number rule: values, and where a cell follows the rule.

    Args:
        chars: The cells right-aligned, shape (M, W) with W a multiple of 8; NUL before each cell's first byte.
        lengths: Each cell's byte count, shape (M,); 0 for an empty cell (which does not follow the rule).

    Returns:
        ``float()`` of each cell that follows the rule (inf where it overflows; any value for a cell that
        does not), and where a cell follows it, shape (M,) each.
    """
    m, width = chars.shape
    flat, rows = chars.reshape(-1), np.arange(m) * width
    first = flat.take(rows + np.minimum(width - lengths, width - 1))
    lead_sign = (lengths > 0) & ((first == _PLUS) | (first == _MINUS))
    is_digit = (chars - np.uint8(_ZERO)) < 10
    is_dot, is_exponent = chars == _DOT, (chars | np.uint8(0x20)) == _E
    is_sign = (chars == _PLUS) | (chars == _MINUS)
    known = is_digit | is_dot | is_exponent | is_sign
    n_dot, dot_at = _tally(is_dot)
    n_exponent = _count(is_exponent)
    exponents = bool(n_exponent.any())
    exponent_at, exponent_sign, n_exponent_digits = _exponent_part(flat, rows, is_exponent, n_exponent, exponents)
    dot_at = np.where(n_dot > 0, dot_at, exponent_at)
    ok = (_count(known) == lengths) & (lengths > 0) & (n_dot <= 1) & (dot_at <= exponent_at)
    ok &= exponent_at - (width - lengths) - lead_sign - n_dot >= 1  # a digit in the mantissa
    ok &= _count(is_sign) == lead_sign.astype(np.intp) + exponent_sign
    if exponents:
        ok &= (n_exponent <= 1) & ((n_exponent == 0) | (n_exponent_digits >= 1))
    values = np.zeros(m)
    if ok.any():
        values[ok] = _converted(chars[ok])
    return values, ok


def _converted(chars: npt.NDArray[np.uint8]) -> Array:
    """The value of each cell (rows of ``chars``, right-aligned, all following the rule), as ``float()`` gives it.

    The NULs before a cell become blanks, which the conversion skips as ``float()`` does.
    """
    from fastnumbers import try_array  # here: a file of numbers needs it, ``--help`` does not

    cells = np.where(chars == 0, np.uint8(_SPACE), chars)
    return try_array(cells.view(f"S{chars.shape[1]}").ravel(), dtype=np.float64)


def _exponent_part(
    flat: npt.NDArray[np.uint8], rows: npt.NDArray[np.intp], is_exponent: Mask, count: npt.NDArray[np.intp], any_: bool
) -> tuple[npt.NDArray[np.intp], Mask, npt.NDArray[np.intp]]:
    """Where each row's ``e`` is (W without one), whether a sign follows it, and how many bytes after it."""
    m, width = is_exponent.shape
    if not any_:
        return np.full(m, width), np.zeros(m, dtype=bool), np.zeros(m, dtype=np.intp)
    at = np.where(count > 0, _tally(is_exponent)[1], width)
    after = flat.take(rows + np.minimum(at + 1, width - 1))
    signed = (count > 0) & ((after == _PLUS) | (after == _MINUS))
    return at, signed, width - at - 1 - signed


def _count(flags: Mask) -> npt.NDArray[np.intp]:
    """How many bytes of each row of ``flags`` (M, W) are set, shape (M,)."""
    words = flags.view("<u8").T.copy()  # (K, M): 0 or 1 a byte
    return ((words * _LANES) >> np.uint64(56)).sum(axis=0).astype(np.intp)  # a word's byte sum: its top byte


def _tally(flags: Mask) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]:
    """How many bytes of each row of ``flags`` (M, W) are set, and the position of the one when one is."""
    words = flags.view("<u8").T.copy()  # (K, M): 0 or 1 a byte
    counts = (words * _LANES) >> np.uint64(56)  # the sum of a word's bytes lands in its top byte
    positions = (words * _POSITIONS) >> np.uint64(56)  # the sum of the set bytes' positions in the word
    for k in range(1, len(words)):
        positions[k] += counts[k] * np.uint64(8 * k)
    return counts.sum(axis=0).astype(np.intp), positions.sum(axis=0).astype(np.intp)


__all__ = ["parse_decimals"]
