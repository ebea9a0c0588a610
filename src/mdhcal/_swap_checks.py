"""Before a set's run starts: whether its swap (:class:`mdhcal._atomic.StagedSet`) can complete.

A run that found out only at the swap ended with the new set in place and the
earlier one left beside it (a read-only folder), or with nothing written after
all the work; these checks say so before the work, in one line.
"""

from __future__ import annotations

import os
from pathlib import Path

# Module names: the fault tests replace them (a root process passes every permission check).
from ._fs import in_group as _in_group
from ._fs import writable as _writable
from .exceptions import OutputError


def check_swappable(target: str | Path, ancestor: str | Path | None = None) -> None:
    """Refuse a target whose set could not be put in place or whose earlier set could not be removed.

    Checked before the run starts: write permission on the folder that holds
    the target (the set is written beside it), on the earlier set (its files
    are removed once the new set is in place), one file system for both (the
    swap is a rename), and a group the new set can keep.

    Raises:
        OutputError: naming the target and what stands in the way.
    """
    target = Path(os.path.abspath(target))
    holder = Path(ancestor) if ancestor is not None else target.parent
    if not _writable(holder):
        raise OutputError(
            f"cannot write in {holder} (permission denied): a set is written beside its folder and moved into place",
            path=target,
        )
    if not os.path.isdir(target):
        return
    if not _writable(target):
        raise OutputError(
            "is read-only: a set replaces its folder as a whole, and the earlier set in it could not be removed "
            "(make it writable, or write the set elsewhere)",
            path=target,
        )
    st, parent = os.stat(target), os.stat(target.parent)
    if st.st_dev != parent.st_dev:
        raise OutputError(
            "is a mount point (another file system than its parent folder): a set is moved into place by a rename, "
            "which cannot cross file systems (write the set into a folder inside it)",
            path=target,
        )
    if not _in_group(st.st_gid):
        raise OutputError(
            f"belongs to group {st.st_gid}, which this user is not in: the new set could not keep it "
            "(write the set elsewhere)",
            path=target,
        )


__all__ = ["check_swappable"]
