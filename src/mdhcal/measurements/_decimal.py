"""The number rule of a CSV cell on a whole column at once, with ``float()``'s value to the last bit.

:func:`parse_decimals` takes the cells of one column as a right-aligned byte matrix (each cell's last
byte in the last column, NUL before its first) and reads every cell that follows the number rule of
:mod:`._cells`, ``[+-]digits[.digits][(e|E)[+-]digits]``, in a few dozen numpy operations on the whole
matrix; no Python object per cell.

The value is the correctly rounded double of the decimal, as ``float()`` gives it:

- the mantissa's digits, the decimal point's slot counted as a 0, are summed eight bytes at a time
  (the SWAR digit sum, three multiplications per eight digits) into an exact integer ``m < 2**63``;
- ``m * 10**e`` is computed in double-double arithmetic (Dekker's exact product, Knuth's exact sum)
  from a table of ``10**e`` as two doubles: the result ``hi + lo`` is within ``2**-100 |hi|`` of the
  exact value, so ``hi`` is the correctly rounded double unless the exact value lies next to the
  midpoint between two doubles.

A cell outside that reach (a mantissa of 9.2e18 or more, an exponent beyond +-280 or of more than four
digits, a value within ``2**-38`` ulp of a midpoint, an overflow to infinity) is converted by
``float()`` itself: a handful of cells in a file, none in most. ``tests/measurements/test_numbers.py``
checks the values against ``float()``, midpoints and powers of two included.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
Mask = npt.NDArray[np.bool_]

_ZERO, _DOT, _PLUS, _MINUS, _E = (ord(c) for c in "0.+-e")
_MAX_EXPONENT = 280  # |e| of m * 10**e within reach of the double-double product (no overflow, no subnormal)
_MAX_EXPONENT_DIGITS = 4
_SPLIT = 134217729.0  # 2**27 + 1: Dekker's split of a double into two halves of 26 bits
_POW10_U64 = np.array([10**k for k in range(20)], dtype=np.uint64)
_LANES = np.uint64(0x0101010101010101)  # 1 in every byte of a word
_POSITIONS = np.uint64(0x0001020304050607)  # byte i holds 7 - i: a product's top byte sums i over set bytes


@cache
def _powers_of_ten() -> Array:
    """``10**e`` for e = -280..280 as ``hi + lo`` (hi the nearest double, lo the nearest to the rest), and hi
    cut in Dekker's two halves, then the same of ``-10**e``: shape (4, 1122), rows hi, lo, hi's upper half,
    its lower half."""
    high, low = [], []
    for e in range(-_MAX_EXPONENT, _MAX_EXPONENT + 1):
        numerator, denominator = (10**e, 1) if e >= 0 else (1, 10**-e)
        hi = numerator / denominator  # Python's int division is correctly rounded
        a, b = hi.as_integer_ratio()
        high.append(hi)
        low.append((numerator * b - a * denominator) / (denominator * b))
    upper, lower = _split(np.array(high))
    table = np.stack([np.array(high), np.array(low), upper, lower])
    return np.concatenate([table, -table], axis=1)  # then -10**e: a negative cell's product is negative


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
    digits = (chars.view("<u8") & np.uint64(0x0F0F0F0F0F0F0F0F) & (is_digit.view("<u8") * np.uint64(0xFF))).T.copy()
    if exponents:
        digits = digits & _before(exponent_at, len(digits))
    mantissa, exact = _mantissa(digits)
    n_fraction = np.where(n_dot > 0, exponent_at - dot_at - 1, 0)
    exponent, exact_exponent = _exponent(chars, exponent_sign, n_exponent_digits, n_exponent > 0)
    exact &= ok & exact_exponent & (width - exponent_at < 20) & (n_fraction < 19)
    mantissa = _drop_dot(mantissa, width - exponent_at if exponents else None, n_fraction, n_dot > 0, exact)
    scale = exponent - n_fraction
    exact &= np.abs(scale) <= _MAX_EXPONENT
    power = np.where(exact, scale, 0) + np.where(first == _MINUS, 3 * _MAX_EXPONENT + 1, _MAX_EXPONENT)
    values, exact = _scaled(mantissa, power, exact)  # power: the column of +-10**scale in the table
    return _by_float(chars, lengths, values, ok & ~exact), ok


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


def _before(at: npt.NDArray[np.intp], n_words: int) -> npt.NDArray[np.uint64]:
    """Word masks that keep the bytes of each row before byte ``at``, shape (K, M)."""
    keep = np.clip(at - 8 * np.arange(n_words)[:, None], 0, 8).astype(np.uint64)
    partial = (np.uint64(1) << (np.uint64(8) * np.minimum(keep, np.uint64(7)))) - np.uint64(1)
    return np.where(keep == 8, np.uint64(0xFFFFFFFFFFFFFFFF), partial)


def _mantissa(digits: npt.NDArray[np.uint64]) -> tuple[npt.NDArray[np.uint64], Mask]:
    """The integer each row's digits (0..9 a byte, shape (K, M) words) spell, and where it is below 2**63."""
    words = ((digits * np.uint64(2561)) >> np.uint64(8)) & np.uint64(0x00FF00FF00FF00FF)
    words = ((words * np.uint64(6553601)) >> np.uint64(16)) & np.uint64(0x0000FFFF0000FFFF)
    words = (words * np.uint64(42949672960001)) >> np.uint64(32)  # each word: its eight digits' number
    n = len(words)
    exact = np.ones(words.shape[1], dtype=bool)
    for k in range(n - 3):
        exact &= words[k] == 0
    if n >= 3:
        exact &= words[n - 3] < 922  # then the sum is below 9.22e18 < 2**63
    total = words[max(n - 3, 0)].copy()
    for k in range(max(n - 3, 0) + 1, n):
        total = total * np.uint64(10**8) + words[k]
    return np.where(exact, total, np.uint64(0)), exact


def _exponent(
    chars: npt.NDArray[np.uint8], signed: Mask, count: npt.NDArray[np.intp], given: Mask
) -> tuple[npt.NDArray[np.intp], Mask]:
    """The exponent after each ``e`` (0 without one; its digits end the cell), and where it has at most four."""
    m, width = chars.shape
    exponent = np.zeros(m, dtype=np.intp)
    rows = np.flatnonzero(given)
    if not len(rows):
        return exponent, np.ones(m, dtype=bool)
    tail = chars[rows, width - _MAX_EXPONENT_DIGITS - 1 :].astype(np.intp)  # up to the sign, then four digits
    for r in range(_MAX_EXPONENT_DIGITS):
        exponent[rows] += np.where(count[rows] > r, tail[:, -1 - r] - _ZERO, 0) * 10**r
    negative = signed & (chars[np.arange(m), np.clip(width - 1 - count, 0, width - 1)] == _MINUS)
    return np.where(negative, -exponent, exponent), ~given | (count <= _MAX_EXPONENT_DIGITS)


def _drop_dot(
    total: npt.NDArray[np.uint64],
    tail: npt.NDArray[np.intp] | None,
    n_fraction: npt.NDArray[np.intp],
    dot: Mask,
    exact: Mask,
) -> npt.NDArray[np.uint64]:
    """The mantissa without the trailing zeros of the exponent's bytes and without the dot's 0 digit."""
    if tail is not None:
        total = total // _POW10_U64[np.where(exact, tail, 0)]
    low = _POW10_U64[np.where(exact & dot, n_fraction + 1, 0)]
    upper, rest = np.divmod(total, low)
    return np.where(dot, upper * _POW10_U64[np.where(exact, n_fraction, 0)] + rest, total)


def _scaled(mantissa: npt.NDArray[np.uint64], power: npt.NDArray[np.intp], exact: Mask) -> tuple[Array, Mask]:
    """``mantissa * (+-10**e)`` correctly rounded, and where the double-double product decides it.

    With ``mantissa < 2**63`` and ``|e| <= 280`` every term below is a normal double: no overflow, no
    subnormal.

    Args:
        power: The column of :func:`_powers_of_ten` of each row's ``+-10**e``.
    """
    p_hi, p_lo, p_upper, p_lower = _powers_of_ten().take(power, axis=1)
    m_hi = mantissa.astype(np.float64)
    m_lo = (mantissa - m_hi.astype(np.uint64)).view(np.int64).astype(np.float64)  # exact: |m - m_hi| <= 512
    m_upper, m_lower = _split(m_hi)
    product = m_hi * p_hi  # and its rounding error, exactly (Dekker's product, without a fused multiply-add)
    error = ((m_upper * p_upper - product) + m_upper * p_lower + m_lower * p_upper) + m_lower * p_lower
    error += m_hi * p_lo + m_lo * p_hi
    hi = np.copysign(product + error, p_hi)  # -0.0 for a negative zero
    lo = np.abs(error - (hi - product))  # Knuth's exact sum (Fast2Sum: |product| >= |error|)
    gap = (hi.view(np.uint64) & np.uint64(0x7FF0000000000000)).view(np.float64) * 2.0**-53  # half of ulp(hi)
    # hi is the nearest double unless hi + lo lies near a midpoint: half an ulp away, or a quarter below a
    # power of two (where the gap below is half the one above; |lo| is never more than that quarter there).
    # The product's error is below 2**-100 |hi|, under 2**-47 ulp(hi): the margin is 2**-38 ulp(hi).
    margin = gap * 2.0**-37
    exact = exact & (((np.abs(lo - gap) > margin) & (np.abs(lo - 0.5 * gap) > margin)) | (mantissa == 0))
    return hi, exact


def _split(a: Array) -> tuple[Array, Array]:
    """``a`` as the sum of two doubles of 26 significant bits each (Veltkamp)."""
    c = _SPLIT * a
    hi = c - (c - a)
    return hi, a - hi


def _by_float(chars: npt.NDArray[np.uint8], lengths: npt.NDArray[np.intp], values: Array, rows: Mask) -> Array:
    """``values`` with the cells of ``rows`` converted by ``float()`` (the few out of the fast reach).

    The values of cells that do not follow the rule are left as they are (the caller ignores them).
    """
    width = chars.shape[1]
    for row in np.flatnonzero(rows).tolist():
        values[row] = float(chars[row, width - lengths[row] :].tobytes())
    return values


__all__ = ["parse_decimals"]
