"""The rules for one output file: never over an input, a link, or a file mdhcal did not write.

An existing file is replaced only when mdhcal wrote it (each writer knows its
mark: a header, a run id) or with ``force``; a symbolic link is refused even
then; the file is written beside its target and renamed over it
(:func:`mdhcal._atomic.staged_file`), so a failed write leaves the old file.
"""

from __future__ import annotations

import contextlib
import os
import stat
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

from ._atomic import clean_file_leftovers, staged_file
from .exceptions import MdhcalError, OutputError


class ForeignFile(OutputError):
    """An existing file that mdhcal did not write (replaced only with ``force``).

    Attributes:
        what: How its writer marks its files: ``written by mdhcal compensate``.
    """

    def __init__(self, path: str | Path, what: str) -> None:
        self.what = what
        super().__init__(
            f"exists and was not {what}; refusing to overwrite it (choose another file, or force)", path=path
        )


def first_line(path: Path) -> str:
    """The first line of a text file (undecodable bytes replaced)."""
    with path.open(encoding="utf-8-sig", errors="replace") as stream:
        return stream.readline()


def check_output_file(
    path: str | Path,
    *,
    mine: Callable[[Path], bool],
    what: str,
    force: bool = False,
    inputs: Sequence[str | Path | None] = (),
) -> Path:
    """The file to write, after the checks: not an input, not a link, a regular file mdhcal wrote or ``force``.

    Args:
        path: The file to write.
        mine: Whether an existing file was written by this writer.
        what: How the refusal names such a file: ``written by mdhcal compensate``.
        force: Replace an existing regular file whoever wrote it.
        inputs: The run's input files (never overwritten).

    Raises:
        MdhcalError: an empty name.
        OutputError: when the file may not be replaced (:class:`ForeignFile` when only ``force`` would do).
    """
    if not str(path).strip():  # Path("") is the current folder: refused below as "." with no word of why
        raise MdhcalError("the output file name is empty (give a file)")
    path = Path(path)
    guard_outputs([path], [Path(p) for p in inputs if p is not None])
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return path
    if stat.S_ISLNK(mode):
        raise OutputError("is a symbolic link; refusing to write through it (give the file itself)", path=path)
    if not stat.S_ISREG(mode):
        raise OutputError("exists and is not a regular file; refusing to replace it", path=path)
    if not force and not mine(path):
        raise ForeignFile(path, what)
    return path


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
