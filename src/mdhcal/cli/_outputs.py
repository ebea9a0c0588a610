"""The output rules of the command line, and ``-`` for standard input and output.

Sets (``identify``, ``update``, ``demo``): one run writes one set. The files
go into a folder beside ``--out`` that replaces it when complete
(:class:`mdhcal._atomic.StagedSet`); an earlier mdhcal set there is replaced as
a whole (a note says so), anything else in the folder makes the run refuse
before it starts, and so does an input of the run inside it.

Single files (``simulate -o``, ``plan-poses -o``, ``compensate -o``,
``view --html``): an existing file is replaced only when mdhcal wrote it (each
command knows its mark) or with ``--force``; a symbolic link is refused even
then; the file is written beside its target and renamed over it.

``-``: a CSV input read from standard input (errors name ``<stdin>``), a CSV
output written to standard output (the command's other text then goes to
standard error).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import stat
import sys
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

from .._atomic import clean_file_leftovers, staged_file
from .._text import decode_text
from ..exceptions import MdhcalError, OutputError
from ..measurements import MeasurementSet, load_measurements
from ..model.mdh import MdhTable
from ..workflow.sets import prepare_set as prepare_set  # the set rules are the library's
from ..workflow.sets import replaced_notes as replaced_notes
from ..workflow.sets import write_set as write_set

STDIO = "-"
STDIN = Path("<stdin>")
SET_RULE = (
    "One run writes one set: the files are written beside DIR, each with the run's id ('mdhcal run:'),\n"
    "and replace DIR as a whole when complete; an earlier mdhcal result in DIR is replaced (a note says\n"
    "so), and anything else in DIR (a file mdhcal did not write, a link) makes the run refuse."
)


def is_stdio(arg: object) -> bool:
    """Whether a file argument is ``-`` (standard input or output)."""
    return str(arg) == STDIO


def csv_input(arg: str | Path) -> tuple[Path, str | None]:
    """The name and, for ``-``, the text of a CSV input: (``<stdin>``, text) or (path, None)."""
    if not is_stdio(arg):
        return Path(arg), None
    stream = sys.stdin
    data = stream.buffer.read() if hasattr(stream, "buffer") else stream.read().encode("utf-8")
    return STDIN, decode_text(data, STDIN, encoding="utf-8-sig")


def load_data(arg: str | Path, table: MdhTable) -> tuple[MeasurementSet, str | None]:
    """A measurement CSV (``-``: standard input) and its text when it came from standard input."""
    path, text = csv_input(arg)
    return load_measurements(path, table, text=text), text


def text_sha256(text: str | None) -> str | None:
    """The SHA-256 (hex) of a text as UTF-8, or None."""
    return None if text is None else hashlib.sha256(text.encode("utf-8")).hexdigest()


def shown(arg: str | Path) -> str:
    """A file argument as messages name it: ``<stdin>`` for ``-``."""
    return str(STDIN) if is_stdio(arg) else str(arg)


# --- sets: the library's (mdhcal.workflow.sets) ---------------------------------------------------------


# --- single files -------------------------------------------------------------------------------------------


def first_line(path: Path) -> str:
    """The first line of a text file (undecodable bytes replaced)."""
    with path.open(encoding="utf-8-sig", errors="replace") as stream:
        return stream.readline()


def check_output(
    arg: str | Path, *, mine: Callable[[Path], bool], what: str, force: bool = False, inputs: Sequence = ()
) -> Path | None:
    """The file to write (None for ``-``), after the checks: not an input, not a link, mdhcal's or ``force``.

    Args:
        mine: Whether an existing file was written by this command.
        what: How the refusal names such a file: ``simulated by mdhcal``.

    Raises:
        MdhcalError: when the file may not be replaced.
    """
    if is_stdio(arg):
        return None
    path = Path(arg)
    guard_outputs([path], [Path(p) for p in inputs if p is not None and not is_stdio(p)])
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return path
    if stat.S_ISLNK(mode):
        raise OutputError("is a symbolic link; refusing to write through it (give the file itself)", path=path)
    if not stat.S_ISREG(mode):
        raise OutputError("exists and is not a regular file; refusing to replace it", path=path)
    if not force and not mine(path):
        raise MdhcalError(
            f"{path}: exists and was not {what}; refusing to overwrite it (choose another file, or --force)"
        )
    return path


def write_output(arg: str | Path, text: str, **rules) -> Path | None:
    """Write a CSV output (``-``: standard output) by the rules of :func:`check_output`; the path, or None."""
    path = check_output(arg, **rules)
    if path is None:
        sys.stdout.write(text)
        sys.stdout.flush()
        return None
    with staged_output(path, checked=True) as tmp:
        tmp.write_text(text, encoding="utf-8", newline="")
    return path


@contextlib.contextmanager
def staged_output(arg: str | Path, *, checked: bool = False, **rules) -> Iterator[Path]:
    """A temporary file to write, renamed over the output when the block ends (checks of :func:`check_output`)."""
    path = Path(arg) if checked else check_output(arg, **rules)
    if path is None:
        raise MdhcalError("this output cannot go to standard output ('-'): give a file")
    make_output_dir(path.parent)
    clean_file_leftovers(path)
    with staged_file(path) as tmp:
        yield tmp


def make_output_dir(path: str | Path) -> Path:
    """Create an output folder (and its parents); a clear error when that is impossible."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise MdhcalError(f"{path}: cannot create the output folder: {err.strerror or err}") from err
    return path


def guard_outputs(outputs: Sequence[Path], inputs: Sequence[Path | None]) -> None:
    """Refuse to write over an input file of the same run."""
    for out in outputs:
        for source in inputs:
            if source is not None and out.exists() and source.exists() and out.samefile(source):
                raise MdhcalError(f"{out}: is an input of this run; refusing to overwrite it (choose another output)")
