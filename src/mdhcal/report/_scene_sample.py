"""How many poses a scene draws: a cap by the visuals to place, and a deterministic spread sample above it.

A scene holds, per pose, the placement of every visual of both arms and the pose's points and arrows;
10,000 poses of a six-link arm made a 223 MB page and a 2.9 GB process. Above the cap the scene draws
an even spread of the poses (in the data's order, the first and the last included, and the pose shown
first), and its legend says how many of how many are drawn.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

# Visual placements (poses x visuals of both arms) a scene holds at most. The KR 210's two arms have
# 28 visuals: 10,000 poses drawn made 223 MB and a 2.9 GB process; capped, 715 drawn make 16.8 MB and
# 325 MB peak. The page grows with the placements, so the cap keeps it near 25 MB for any robot.
PLACEMENT_BUDGET = 20_000
MIN_POSES = 20  # a robot with very many visuals still steps through this many poses


def scene_pose_cap(n_visuals: int) -> int:
    """The largest number of poses a scene of ``n_visuals`` visuals (both arms together) draws."""
    return max(MIN_POSES, PLACEMENT_BUDGET // max(n_visuals, 1))


def spread_sample(n_poses: int, cap: int, keep: npt.ArrayLike | None = None) -> npt.NDArray[np.int64]:
    """The 0-based poses to draw, sorted: all when ``n_poses <= cap``, else ``cap`` evenly spread ones.

    Args:
        n_poses: How many poses there are.
        cap: How many to draw at most (one more when a kept pose is not on the spread).
        keep: Boolean mask, shape (n_poses,), of poses that must be drawn (the one shown first).
    """
    if n_poses <= cap:
        return np.arange(n_poses)
    spread = np.unique(np.round(np.linspace(0, n_poses - 1, cap)).astype(np.int64))
    kept = np.zeros(0, dtype=np.int64) if keep is None else np.flatnonzero(keep)
    return np.union1d(spread, kept[:1])


def sampled_note(drawn: int, total: int) -> str:
    """The legend's line of a sampled scene."""
    return f"{drawn:,} of {total:,} poses drawn (an even spread in the data's order; the scene holds at most this many)"
