"""One BLAS thread for the tall, thin products of the passes over many poses.

A pass over a million poses takes ``J^T J`` and the QR of some hundred blocks of
24576 x 25. OpenBLAS splits each over all cores; on a machine whose cores are
busy its threads then wait for each other, and one product took 220 ms instead
of 2 ms with one thread (2 cores, load 8). The products are too thin to gain
from threads even on an idle machine, so the passes run with one:
:func:`one_blas_thread` sets every loaded OpenBLAS (numpy's and scipy's
copies) to one thread and puts the previous count back after.

Another BLAS, or a platform without ``/proc/self/maps``, is left as it is.
The count is the library's, not the Python thread's: a BLAS call of another
thread during the pass runs on one thread too.
"""

from __future__ import annotations

import ctypes
from collections.abc import Iterator
from contextlib import contextmanager
from functools import cache

_SETTERS = ("openblas_set_num_threads_local",)  # returns the previous count (OpenBLAS >= 0.3.27)


@cache
def _thread_setters() -> tuple:
    """``set(n) -> previous n`` of each OpenBLAS loaded in this process (found once numpy is imported)."""
    try:
        with open("/proc/self/maps") as maps:
            paths = sorted({line.split()[-1] for line in maps if "openblas" in line.rsplit("/", 1)[-1].lower()})
    except OSError:
        return ()
    setters = []
    for path in paths:
        try:
            library = ctypes.CDLL(path)
        except OSError:
            continue
        for name in _SETTERS:
            setter = getattr(library, name, None)
            if setter is not None:
                setter.restype, setter.argtypes = ctypes.c_int, [ctypes.c_int]
                setters.append(setter)
                break
    return tuple(setters)


@contextmanager
def one_blas_thread() -> Iterator[None]:
    """Run the block with one OpenBLAS thread, then restore the previous counts (nested uses are fine)."""
    import numpy  # noqa: F401  (the BLAS must be loaded before it is looked for)
    import scipy.linalg  # noqa: F401

    setters = _thread_setters()
    previous = [setter(1) for setter in setters]
    try:
        yield
    finally:
        for setter, count in zip(setters, previous, strict=True):
            setter(count)
