"""One BLAS thread for the tall, thin products of the passes over many poses.

A pass over a million poses takes ``J^T J`` and the QR of some hundred blocks of
24576 x 25. OpenBLAS splits each over all cores; on a machine whose cores are
busy its threads then wait for each other, and one product took 220 ms instead
of 2 ms with one thread (2 cores, load 8). The products are too thin to gain
from threads even on an idle machine, so the passes run with one:
:func:`one_blas_thread` limits every BLAS loaded in the process to one thread
with threadpoolctl, and puts the previous counts back after.

The limit is the library's, not the Python thread's: a BLAS call of another
thread during the pass runs on one thread too.

Finding the loaded BLAS (threadpoolctl reads ``/proc/self/maps``) took 2-3 ms, and
``identify --select cv`` enters the limit some 300 times: the libraries found are kept
and looked for again only once a module was imported since (a shared library comes
with an import).
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

_found: list[tuple[int, Any]] = []  # [(len(sys.modules) when looked, the ThreadpoolController)], the last search


@contextmanager
def one_blas_thread() -> Iterator[None]:
    """Run the block with one BLAS thread, then restore the previous counts (nested uses are fine)."""
    import numpy  # noqa: F401  (the BLAS must be loaded before threadpoolctl looks for it)
    from threadpoolctl import ThreadpoolController

    if not _found or _found[0][0] != len(sys.modules):
        _found[:] = [(len(sys.modules), ThreadpoolController())]
    with _found[0][1].limit(limits=1, user_api="blas"):
        yield
