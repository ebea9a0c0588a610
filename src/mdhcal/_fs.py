"""The file-system calls of :mod:`mdhcal._atomic`: exchange two entries, lock, remove a tree, sync to disk.

Each does one system call (or a short fixed sequence) and knows nothing of sets
or run ids; :mod:`mdhcal._atomic` decides when to call them.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import stat
import sys
from pathlib import Path

from .exceptions import OutputError


def exchange(a: Path, b: Path) -> bool:
    """Swap two directory entries in one step (Linux ``renameat2(RENAME_EXCHANGE)``); False where impossible."""
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (AttributeError, OSError):
        return False
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    at_cwd, rename_exchange = -100, 2  # AT_FDCWD, RENAME_EXCHANGE
    if renameat2(at_cwd, os.fsencode(a), at_cwd, os.fsencode(b), rename_exchange) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False  # the kernel or the file system cannot exchange
    raise OSError(code, os.strerror(code), str(b))


def lock(path: Path, target: Path, *, directory: bool = True) -> int | None:
    """An exclusive ``flock`` on ``path`` (not following a link), or None where there is no flock.

    Raises:
        OutputError: when another process holds it (a run into ``target`` that is still going).
    """
    try:
        import fcntl
    except ImportError:
        return None
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | (getattr(os, "O_DIRECTORY", 0) if directory else 0)
    fd = os.open(path, flags)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise OutputError(
            f"another mdhcal run is writing {target}; wait for it to finish, or write elsewhere", path=path
        ) from None
    return fd


def unlock(fd: int | None) -> None:
    """Release a lock from :func:`lock` (None: there was none)."""
    if fd is not None:
        os.close(fd)


def remove_tree(path: Path) -> None:
    """Remove a folder and what it holds; never a link, never through one."""
    if not stat.S_ISDIR(os.lstat(path).st_mode):
        raise OutputError("is not a folder; not removed", path=path)
    shutil.rmtree(path)


def writable(path: Path) -> bool:
    """Whether this process may create and remove entries in the folder ``path`` (``os.access`` W and X)."""
    return os.access(path, os.W_OK | os.X_OK)


def in_group(gid: int) -> bool:
    """Whether this process may give a file the group ``gid`` (its own groups; root any)."""
    return os.geteuid() == 0 or gid == os.getegid() or gid in os.getgroups()


def copy_folder_owner(source: Path, folder: Path) -> None:
    """Give ``folder`` the group (and, as root, the owner) of ``source``, and its mode bits the owner can write with.

    The files then written into ``folder`` take its group where ``source`` is setgid, as they would in ``source``.
    """
    st = os.stat(source)
    uid = st.st_uid if os.geteuid() == 0 else -1
    own = os.stat(folder)
    if st.st_gid != own.st_gid or (uid != -1 and uid != own.st_uid):
        os.chown(folder, uid, st.st_gid)
    os.chmod(folder, stat.S_IMODE(st.st_mode) | stat.S_IRWXU)


def copy_folder_mode(source: Path, folder: Path) -> None:
    """Give ``folder`` the mode bits of ``source`` (permissions, setgid, sticky)."""
    os.chmod(folder, stat.S_IMODE(os.stat(source).st_mode))


def sync_file(path: Path) -> None:
    """A regular file's contents to disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def sync_folder(folder: Path) -> None:
    """Every regular file of ``folder``, then the folder itself, to disk."""
    with os.scandir(folder) as scan:
        for entry in scan:
            if entry.is_file(follow_symlinks=False):
                sync_file(folder / entry.name)
    sync_dir(folder)


def sync_dir(path: Path) -> None:
    """A folder's entries to disk, where the system can (not every one opens or syncs a folder)."""
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


__all__ = [
    "copy_folder_mode",
    "copy_folder_owner",
    "exchange",
    "in_group",
    "lock",
    "remove_tree",
    "sync_dir",
    "sync_file",
    "sync_folder",
    "unlock",
    "writable",
]
