"""Writing outputs safely: a set into a folder beside its target, moved into place when complete.

A set (the files of one run) is written into ``OUT.tmp-<run id>/`` beside the
target folder ``OUT`` (same parent, hence same file system), every file is
synced to disk, and then the folder takes OUT's place:

1. OUT does not exist: rename ``OUT.tmp-ID`` to ``OUT``.
2. OUT holds an earlier set (every entry a regular file with one mdhcal run id,
   :mod:`mdhcal._runs`, and a manifest or a calibration.yaml among them: not
   single-file outputs alone; an empty folder counts as one): on Linux
   ``renameat2(RENAME_EXCHANGE)`` swaps the two folders in one step and
   ``OUT.tmp-ID``, now the earlier set, is removed; where the system cannot
   swap, ``OUT`` is renamed to ``OUT.old-ID``, ``OUT.tmp-ID`` to ``OUT``, and
   ``OUT.old-ID`` is removed.

What a reader of OUT sees at every instant: the earlier set, complete, until
the swap; then the new set, complete; never part of one, never a mix.
Without the exchange, OUT does not exist between the two renames (a reader
gets "no such file", not wrong files).

A run killed at any moment leaves OUT as the earlier or the new set, and at
most a folder beside it that the next run into OUT recognises by its name
(:func:`clean_leftovers`): ``OUT.tmp-ID`` (a set never finished, or an earlier
set being removed) is removed; ``OUT.old-ID`` is removed, or moved back to
OUT when the kill came between the two renames. Each is said in a note, and
none is ever taken as a result. A running writer holds a lock (``flock``) on
its folders until it is done, so the folder of a run that is still going is
not a leftover: it is an error ("another mdhcal run is writing").

Before a run starts, :func:`mdhcal._swap_checks.check_swappable` makes sure the swap can
complete (write permission on the parent and on the earlier set, one file
system, a group the new set can keep); the new set's folder takes the
earlier one's group, owner (as root) and mode, setgid included.

Nothing is written through a symbolic link: a target that is one, or a set
folder that holds one, is refused; renames replace directory entries and
never follow them; removal never descends a link (:func:`shutil.rmtree`).
A file that is not mdhcal's is never removed: an earlier set is checked
before the swap and once more after it, and kept (renamed ``OUT.kept-ID``)
if a file appeared in it meanwhile.

Each set holds its manifest (:mod:`mdhcal._set_manifest`), written last:
the SHA-256 of each of its files.

Single files (:func:`staged_file`) are written beside their target as
``.NAME.tmp-ID`` and renamed over it.
"""

from __future__ import annotations

import contextlib
import os
import re
import stat
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

# The system calls are module names here: the fault tests replace _exchange and _remove_tree.
from ._fs import copy_folder_mode as _copy_folder_mode
from ._fs import copy_folder_owner as _copy_folder_owner
from ._fs import exchange as _exchange
from ._fs import lock as _lock
from ._fs import remove_tree as _remove_tree
from ._fs import sync_dir as _sync_dir
from ._fs import sync_file as _sync_file
from ._fs import sync_folder as _sync_folder
from ._fs import unlock as _unlock
from ._runs import RUN_ID, new_run_id, read_run_id
from ._set_manifest import read_manifest, write_manifest
from ._swap_checks import check_swappable
from .exceptions import OutputError

# A folder without a manifest (mdhcal 0.4.0) holds a set when one of these files is among its own.
SET_HEADS = ("calibration.yaml", "true_errors.yaml")
_LEFTOVER = re.compile(rf"(?P<name>.+)\.(?P<kind>tmp|old)-(?P<run>{RUN_ID})")
_FILE_LEFTOVER = re.compile(rf"\.(?P<name>.+)\.tmp-{RUN_ID}")


@dataclass(frozen=True)
class ExistingSet:
    """The earlier set in a target folder.

    Attributes:
        run_id: The run that wrote it; None for an empty folder.
        names: Its file names, sorted.
    """

    run_id: str | None
    names: tuple[str, ...]


def check_target(target: str | Path, inputs: Sequence[str | Path | None] = ()) -> ExistingSet | None:
    """Refuse a target folder that a set cannot replace; the earlier set in it, or None when there is none.

    Raises:
        OutputError: when the target is the current folder or holds it, holds one
            of ``inputs``, is a symbolic link or a file, or holds anything but
            the files of one earlier mdhcal run.
    """
    target = Path(os.path.abspath(target))
    cwd, real = Path.cwd().resolve(), Path(os.path.realpath(target))
    if target == target.parent or real == cwd or real in cwd.parents:
        raise OutputError(
            "is the current folder, or holds it; a set replaces its folder as a whole, so it needs a folder of its own",
            path=target,
        )
    ancestor = next(p for p in target.parents if os.path.lexists(p))
    if not ancestor.is_dir():
        raise OutputError(f"cannot create the output folder: {ancestor} is not a folder", path=target)
    for source in inputs:
        if source is None:
            continue
        plain, resolved = Path(os.path.abspath(source)), Path(os.path.realpath(source))
        if target in plain.parents or real in resolved.parents:
            raise OutputError(
                f"is an input of this run and lies in {target}, which the set replaces as a whole; "
                "refusing to overwrite it (write the set elsewhere)",
                path=source,
            )
    existing = inspect_set(target)
    check_swappable(target, ancestor)
    return existing


def inspect_set(target: str | Path) -> ExistingSet | None:
    """The earlier set in ``target``, or None when nothing is there.

    Raises:
        OutputError: when ``target`` is a symbolic link or not a folder, or holds a
            link, a folder, a file without an mdhcal run id, or files of different runs.
    """
    target = Path(target)
    try:
        mode = os.lstat(target).st_mode
    except FileNotFoundError:
        return None
    if stat.S_ISLNK(mode):
        raise OutputError(
            "is a symbolic link; refusing to write a set through it (give the folder itself)", path=target
        )
    if not stat.S_ISDIR(mode):
        raise OutputError("exists and is not a folder", path=target)
    runs: dict[str, str] = {}
    held = f"refusing to replace the folder {target} that holds it"
    with os.scandir(target) as scan:
        entries = sorted(scan, key=lambda e: e.name)
    for entry in entries:
        path = target / entry.name
        if entry.is_symlink():
            raise OutputError(f"is a symbolic link; {held}", path=path)
        if not entry.is_file(follow_symlinks=False):
            raise OutputError(f"was not written by mdhcal (a folder or special file); {held}", path=path)
        run = read_run_id(path)
        if run is None:
            raise OutputError(f"was not written by mdhcal (it has no mdhcal run id); {held}", path=path)
        runs[entry.name] = run
    distinct = sorted(set(runs.values()))
    if len(distinct) > 1:
        a, b = (next(name for name, run in runs.items() if run == r) for r in distinct[:2])
        raise OutputError(
            f"holds files of different mdhcal runs ({a}: run {runs[a]}, {b}: run {runs[b]}); refusing to replace it",
            path=target,
        )
    if runs and read_manifest(target) is None and not set(SET_HEADS) & set(runs):
        raise OutputError(
            f"holds files mdhcal wrote that are no set ({', '.join(runs)}): a single-file output (a scene, an "
            "exported URDF) is replaced only by its own command; refusing to replace the folder",
            path=target,
        )
    return ExistingSet(distinct[0] if distinct else None, tuple(runs))


def clean_leftovers(target: str | Path) -> list[str]:
    """Deal with the folders an interrupted run into ``target`` left beside it; one note per folder.

    ``TARGET.tmp-ID`` is removed; ``TARGET.old-ID`` is removed, or renamed back
    to ``TARGET`` when that does not exist (the run died between its two renames).

    Raises:
        OutputError: when such a folder belongs to a run that is still going, or is not a folder.
    """
    target = Path(os.path.abspath(target))
    if not target.parent.is_dir():
        return []
    notes = []
    with os.scandir(target.parent) as scan:
        found = sorted(e.name for e in scan if (m := _LEFTOVER.fullmatch(e.name)) and m["name"] == target.name)
    for name in found:
        path = target.parent / name
        if not stat.S_ISDIR(os.lstat(path).st_mode):
            raise OutputError(
                f"is in the way of the set {target} and is not a folder mdhcal left; remove it", path=path
            )
        lock = _lock(path, target)
        try:
            if _LEFTOVER.fullmatch(name)["kind"] == "old" and not os.path.lexists(target):
                os.rename(path, target)
                notes.append(f"restored {target} from {name}, left by an interrupted run")
            else:
                _remove_tree(path)
                notes.append(f"removed {name}, left by an interrupted run")
        finally:
            _unlock(lock)
    return notes


class StagedSet:
    """A set being written: files go into :attr:`folder`; :meth:`commit` puts the folder in the target's place.

    Use as a context manager; leaving the block without a commit (an error)
    removes the folder, and the target stays as it was::

        with StagedSet(out) as staged:
            write(staged.folder / "calibration.yaml", ...)
            replaced = staged.commit()

    Attributes:
        target: The folder the set is for (absolute).
        run_id: The run's id, for the files' marks.
        folder: ``TARGET.tmp-<run id>``, beside the target.
        notes: Remarks made by :meth:`commit` (an earlier set kept because it changed).
    """

    def __init__(self, target: str | Path) -> None:
        self.target = Path(os.path.abspath(target))
        self._given = Path(target)  # as the user named it, for errors
        self.run_id = new_run_id()
        self.folder = self._folder()
        self.notes: list[str] = []
        self._lock: int | None = None
        self._done = False

    def _folder(self) -> Path:
        return self.target.parent / f"{self.target.name}.tmp-{self.run_id}"

    def __enter__(self) -> StagedSet:
        try:
            self.target.parent.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise OutputError(f"cannot create the output folder: {err.strerror or err}", path=self.target) from err
        while True:
            try:
                os.mkdir(self.folder)
                break
            except FileExistsError:
                self.run_id = new_run_id()
                self.folder = self._folder()
            except OSError as err:  # the folder the user gave, not the hidden one beside the target
                raise _unwritable(self._given.parent, err, self._given) from err
        self._lock = _lock(self.folder, self.target)
        if os.path.isdir(self.target) and not os.path.islink(self.target):
            _copy_folder_owner(self.target, self.folder)  # before its files: they take a setgid folder's group
        return self

    def __exit__(self, *exc: object) -> None:
        try:
            if not self._done and os.path.lexists(self.folder):
                _remove_tree(self.folder)
        finally:
            _unlock(self._lock)
            self._lock = None

    def commit(self) -> ExistingSet | None:
        """Write the manifest, sync the files, check the target again, and put the set in its place.

        Returns:
            The earlier set replaced, or None.

        Raises:
            OutputError: when the target can no longer be replaced (see :func:`inspect_set`).
        """
        write_manifest(self.folder, self.run_id)
        _sync_folder(self.folder)
        existing = inspect_set(self.target)
        if existing is not None:
            _copy_folder_mode(self.target, self.folder)  # the folder keeps its mode, setgid and group
        if existing is None:
            os.rename(self.folder, self.target)
            self._done = True
        else:
            self._swap()
        _sync_dir(self.target.parent)
        return existing

    def _swap(self) -> None:
        earlier = _lock(self.target, self.target)  # held until the earlier set is gone
        try:
            if _exchange(self.folder, self.target):
                old = self.folder
            else:
                old = self.target.parent / f"{self.target.name}.old-{self.run_id}"
                os.rename(self.target, old)
                try:
                    os.rename(self.folder, self.target)
                except OSError:
                    os.rename(old, self.target)  # put the earlier set back
                    raise
            self._done = True  # from here on the set is in place, whatever happens to the earlier one
            _sync_dir(self.target.parent)
            self._retire(old)
        finally:
            _unlock(earlier)

    def _retire(self, old: Path) -> None:
        """Remove the earlier set, unless something that is not mdhcal's came into it since the check.

        An earlier set that cannot be removed (its permissions changed during the run) is kept
        as ``TARGET.kept-ID``, with a note: never left under a leftover's name that would stop
        every later run.
        """
        kept = self.target.parent / f"{self.target.name}.kept-{self.run_id}"
        try:
            inspect_set(old)
        except OutputError as err:
            os.rename(old, kept)
            self.notes.append(f"kept the earlier set as {kept.name}: it changed while this run wrote ({err})")
            return
        try:
            _remove_tree(old)
        except OSError as err:
            os.rename(old, kept)
            self.notes.append(f"could not remove the earlier set ({err.strerror or err}): kept as {kept.name}")


def clean_file_leftovers(path: str | Path) -> list[str]:
    """Remove the ``.NAME.tmp-ID`` files an interrupted write of ``path`` left (not those of a running one)."""
    path = Path(path)
    if not path.parent.is_dir():
        return []
    notes = []
    with os.scandir(path.parent) as scan:
        found = sorted(e.name for e in scan if (m := _FILE_LEFTOVER.fullmatch(e.name)) and m["name"] == path.name)
    for name in found:
        leftover = path.parent / name
        if not stat.S_ISREG(os.lstat(leftover).st_mode):
            continue
        try:
            lock = _lock(leftover, path, directory=False)
        except OutputError:
            continue  # another run is writing it
        try:
            os.unlink(leftover)
            notes.append(f"removed {name}, left by an interrupted run")
        finally:
            _unlock(lock)
    return notes


@contextlib.contextmanager
def staged_file(path: str | Path) -> Iterator[Path]:
    """A new file beside ``path`` to write; renamed over ``path`` when the block ends without an error.

    The rename replaces the directory entry: a symbolic link at ``path`` is
    replaced, never followed (callers refuse one before). On an error the
    temporary file is removed and ``path`` stays as it was.
    """
    path = Path(path)
    tmp = path.parent / f".{path.name}.tmp-{new_run_id()}"
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    except OSError as err:  # the folder the user gave, not the hidden file beside the target
        raise _unwritable(path.parent, err, path) from err
    os.close(fd)
    lock = _lock(tmp, path, directory=False)
    try:
        yield tmp
        _sync_file(tmp)
        os.replace(tmp, path)
        _sync_dir(path.parent)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    finally:
        _unlock(lock)


def _unwritable(folder: Path, err: OSError, target: Path) -> OutputError:
    """The error of a ``folder`` a file cannot be created in, named as the user gave it (not the temporary name)."""
    return OutputError(f"cannot write in the folder {folder}: {err.strerror or err}", path=target)


__all__ = [
    "ExistingSet",
    "StagedSet",
    "check_target",
    "clean_file_leftovers",
    "clean_leftovers",
    "inspect_set",
    "staged_file",
]
