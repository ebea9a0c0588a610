"""The bound on every count a user gives (poses, candidates, workspace samples): what memory allows.

A count allocates arrays in proportion to it; past the machine's memory the run swaps for minutes or
dies. Each job checks its counts here before it allocates anything: a count above half the machine's
physical memory divided by the bytes one item takes at the peak is an
:class:`~mdhcal.exceptions.OptionsError` naming the option, the value and the limit.
"""

from __future__ import annotations

import os
from numbers import Integral

from ..exceptions import OptionsError

# Peak bytes per item, measured with /usr/bin/time -v and rounded up about 2.5x: simulate 1.5 KB per
# pose (200,000 poses: 451 MB), plan-poses 3.6 KB per candidate (40,000: 314 MB against 188 MB at 5,000).
BYTES_PER_POSE = 4_096  # a simulated or sampled pose: joints, points, the CSV text
BYTES_PER_CANDIDATE = 8_192  # a candidate or working pose of a plan: its identification Jacobian rows
_FALLBACK_MEMORY = 8 * 2**30  # [bytes] when the machine does not say
_SHARE = 0.5  # of the physical memory one run may take


def physical_memory() -> int:
    """The machine's physical memory [bytes] (8 GiB when the system does not report it)."""
    try:
        total = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return _FALLBACK_MEMORY
    return total if total > 0 else _FALLBACK_MEMORY


def count_limit(bytes_each: int) -> int:
    """The largest count of items of ``bytes_each`` bytes that one run may hold."""
    return max(1, int(physical_memory() * _SHARE) // bytes_each)


def check_count(option: str, value: object, bytes_each: int, what: str) -> int:
    """``value`` when it is a whole number from 1 to :func:`count_limit`.

    Args:
        option: The option's name in the job's options (``pool_size``), named by the error.
        value: The count given.
        bytes_each: Peak memory per item [bytes].
        what: The items, plural (``candidate poses``).

    Raises:
        OptionsError: naming the option, the value and the limit.
    """
    if isinstance(value, bool) or not isinstance(value, Integral) or value < 1:
        raise OptionsError(option, f"expected a whole number of {what} >= 1, got {value!r}")
    limit = count_limit(bytes_each)
    if value > limit:
        memory = physical_memory() / 2**30
        raise OptionsError(
            option,
            f"{int(value):,} {what} is more than this machine's memory allows ({limit:,} at most: "
            f"about {bytes_each // 1024} KiB each, half of {memory:.3g} GiB)",
        )
    return int(value)
