"""The rules for one output file: only over a file of its own kind; never over an input, a link, a set or data.

Each single-file output has its kind (:mod:`mdhcal._file_kinds`): an existing
file is replaced only when it is of that kind, read from its own first lines.
A file of another kind of mdhcal's (a calibration, a report, a URDF under a
scene's name), measured data, and any file in the folder of a set
(:func:`mdhcal._set_manifest.set_folder_of`: only that set's own swap replaces
its files) are never replaced, and a file mdhcal did not write only with
``force``; a symbolic link is refused even then. The file is written beside
its target and renamed over it (:func:`mdhcal._atomic.staged_file`), so a
failed write leaves the old file.
"""

from __future__ import annotations

import contextlib
import os
import stat
from collections.abc import Iterator, Sequence
from pathlib import Path

from ._atomic import clean_file_leftovers, staged_file
from ._file_kinds import MEASURED, FileKind, kind_of
from ._set_manifest import set_folder_of
from ._text import as_path
from .exceptions import MdhcalError, OutputError


class ForeignFile(OutputError):
    """An existing file that mdhcal did not write (replaced only with ``force``).

    Attributes:
        what: How its writer marks its files: ``written by mdhcal compensate``.
    """

    def __init__(self, path: str | Path, what: str) -> None:
        self.what = what
        super().__init__(
            f"exists and was not {what}; refusing to overwrite it (choose another file, or force=True)", path=path
        )


def first_line(path: Path) -> str:
    """The first line of a text file (undecodable bytes replaced)."""
    with path.open(encoding="utf-8-sig", errors="replace") as stream:
        return stream.readline()


def check_output_file(
    path: str | Path,
    *,
    kind: FileKind,
    force: bool = False,
    inputs: Sequence[str | Path | None] = (),
) -> Path:
    """The file to write, after the checks: not an input, a link, in a set's folder; a file of ``kind`` or ``force``.

    Args:
        path: The file to write.
        kind: The output's kind: an existing file is replaced when it is of this kind.
        force: Replace an existing regular file that mdhcal did not write (never one of
            mdhcal's of another kind, measured data, or a file of a set).
        inputs: The run's input files (never overwritten).

    Raises:
        MdhcalError: an empty name.
        OutputError: when the file may not be replaced (:class:`ForeignFile` when only ``force`` would do).
    """
    given = as_path(path, "path")
    if not str(path).strip():  # Path("") is the current folder: refused below as "." with no word of why
        raise MdhcalError("the output file name is empty (give a file)")
    path = given
    guard_outputs([path], [Path(p) for p in inputs if p is not None])
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        mode = None
    if mode is not None and stat.S_ISLNK(mode):
        raise OutputError("is a symbolic link; refusing to write through it (give the file itself)", path=path)
    if mode is not None and not stat.S_ISREG(mode):
        raise OutputError("exists and is not a regular file; refusing to replace it", path=path)
    _refuse_set_folder(path, kind, exists=mode is not None)
    if mode is None:
        return path
    found = kind_of(path)
    if found is kind:
        return path
    if found is MEASURED:
        raise OutputError(
            f"is {MEASURED.description}; mdhcal never replaces measured data (choose another file for the {kind.name})",
            path=path,
        )
    if found is not None:
        raise OutputError(
            f"is {found.description}, not {kind.description}; refusing to replace it (choose another file)", path=path
        )
    if not force:
        raise ForeignFile(path, kind.writer)
    return path


def _refuse_set_folder(path: Path, kind: FileKind, *, exists: bool) -> None:
    """Refuse a file in the folder of a set: a member is replaced only by its set's swap, and nothing joins one."""
    found = set_folder_of(path)
    if found is None:
        return
    folder, members = found
    if exists and path.name in members:
        what = kind_of(path)
        raise OutputError(
            f"is {'a file' if what is None else what.description} of the mdhcal set {folder.name}/, which only "
            f"the command that wrote it replaces, as a whole; not writing the {kind.name} "
            "(choose a file outside the set)",
            path=path,
        )
    raise OutputError(
        f"lies in the folder of the mdhcal set {folder.name}/, which holds the set's own files only; not writing "
        f"the {kind.name} (choose a file outside the set)",
        path=path,
    )


@contextlib.contextmanager
def staged_output_file(path: str | Path) -> Iterator[Path]:
    """A temporary file beside ``path`` (checked already) to write, renamed over it when the block ends."""
    path = Path(path)
    make_output_dir(path.parent)
    clean_file_leftovers(path)
    with staged_file(path) as tmp:
        yield tmp


def write_output_file(path: str | Path, text: str, **rules: object) -> Path:
    """Write ``text`` (UTF-8, newlines as given) to ``path`` by the rules of :func:`check_output_file`."""
    path = check_output_file(path, **rules)  # type: ignore[arg-type]
    with staged_output_file(path) as tmp:
        tmp.write_text(text, encoding="utf-8", newline="")
    return path


def make_output_dir(path: str | Path) -> Path:
    """Create an output folder (and its parents); a clear error when that is impossible."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OutputError(f"cannot create the output folder: {err.strerror or err}", path=path) from err
    return path


def guard_outputs(outputs: Sequence[Path], inputs: Sequence[Path | None]) -> None:
    """Refuse to write over an input file of the same run."""
    for out in outputs:
        for source in inputs:
            if source is not None and out.exists() and source.exists() and out.samefile(source):
                raise OutputError("is an input of this run; refusing to overwrite it (choose another output)", path=out)
