"""Blocks of poses on a few threads, their results in the blocks' order.

numpy runs each operation on a block's arrays outside the interpreter's lock, so that two threads evaluating
two blocks of poses at once take some 0.7 of the time of one (not 0.5: the lock is held between the
operations). Results come back in the blocks' order, so that sums over them do not depend on the thread count.
Only work that shares nothing mutable may run here: numpy's kinematics of a robot, not Pinocchio's loop over
one ``pin.Data`` (:attr:`mdhcal.model.robot.MdhRobot.batched`).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

MAX_WORKERS = 2  # threads at most: beyond two, the interpreter's lock between numpy's operations dominates

Item = TypeVar("Item")
Result = TypeVar("Result")


def usable_workers(blocks: int) -> int:
    """Threads for ``blocks`` blocks: up to :data:`MAX_WORKERS`, the cores this process may use, and the blocks."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, min(MAX_WORKERS, cores, blocks))


def in_order(work: Callable[[Item], Result], blocks: Sequence[Item], workers: int) -> Iterator[Result]:
    """``work`` of each block, yielded in the blocks' order, ``workers`` at a time.

    This thread takes the first block of each group and ``workers - 1`` threads the others: one thread
    fewer, and one of malloc's per-thread arenas fewer (a million poses' peak memory).
    """
    if workers <= 1:
        yield from map(work, blocks)
        return
    with ThreadPoolExecutor(workers - 1) as pool:
        for at in range(0, len(blocks), workers):
            others = [pool.submit(work, block) for block in blocks[at + 1 : at + workers]]
            yield work(blocks[at])
            for other in others:
                yield other.result()


__all__ = ["MAX_WORKERS", "in_order", "usable_workers"]
