"""The command line's side of the output rules: ``-`` for standard input and output, and their wording.

The rules are the library's: one set per run (:mod:`mdhcal.workflow.sets`),
one file never over an input, a link or a file mdhcal did not write
(:mod:`mdhcal._output_file`). Here: ``-`` as a CSV input read from standard
input (errors name ``<stdin>``) and as a CSV output written to standard
output (the command's other text then goes to standard error), the refusal
worded with ``--force``.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TextIO

from .._file_kinds import FileKind
from .._output_file import ForeignFile, check_output_file, staged_output_file
from .._text import decode_text
from ..exceptions import MdhcalError
from ..measurements import MeasurementSet, load_measurements
from ..model.mdh import MdhTable

STDIO = "-"
STDIN = Path("<stdin>")


def is_stdio(arg: object) -> bool:
    """Whether a file argument is ``-`` (standard input or output)."""
    return str(arg) == STDIO


def csv_input(arg: str | Path) -> tuple[Path, str | None]:
    """The name and, for ``-``, the text of a CSV input: (``<stdin>``, text) or (path, None)."""
    if not is_stdio(arg):
        return Path(arg), None
    stream = sys.stdin
    if stream is None:  # started with standard input closed ('<&-')
        raise MdhcalError(f"{STDIN}: standard input is closed; give the file, or pipe the data in")
    data = stream.buffer.read() if hasattr(stream, "buffer") else stream.read().encode("utf-8")
    return STDIN, decode_text(data, STDIN, encoding="utf-8-sig")


def load_data(arg: str | Path, table: MdhTable) -> tuple[MeasurementSet, str | None]:
    """A measurement CSV (``-``: standard input) and its text when it came from standard input."""
    path, text = csv_input(arg)
    return load_measurements(path, table, text=text), text


def shown(arg: str | Path) -> str:
    """A file argument as messages name it: ``<stdin>`` for ``-``."""
    return str(STDIN) if is_stdio(arg) else str(arg)


def check_output(arg: str | Path, *, kind: FileKind, force: bool = False, inputs: Sequence = ()) -> Path | None:
    """The file to write (None for ``-``), after :func:`mdhcal._output_file.check_output_file`.

    Raises:
        MdhcalError: when the file may not be replaced.
    """
    if is_stdio(arg):
        return None
    sources = [p for p in inputs if p is not None and not is_stdio(p)]
    try:
        return check_output_file(arg, kind=kind, force=force, inputs=sources)
    except ForeignFile as err:
        raise MdhcalError(
            f"{err.path}: exists and was not {err.what}; refusing to overwrite it (choose another file, or --force)"
        ) from err


def write_output(arg: str | Path, text: str, **rules) -> tuple[str, TextIO]:
    """Write a CSV output (``-``: standard output) by the rules of :func:`check_output`.

    Returns:
        How the printed line names it, and the stream for the command's other lines (stderr when
        standard output holds the CSV alone).
    """
    path = check_output(arg, **rules)
    if path is None:
        sys.stdout.write(text)
        sys.stdout.flush()
        return "the CSV to standard output", sys.stderr
    with staged_output_file(path) as tmp:
        tmp.write_text(text, encoding="utf-8", newline="")
    return str(path), sys.stdout


def print_json(payload: dict) -> None:
    """``payload`` as indented JSON on standard output."""
    json.dump(payload, sys.stdout, indent=2)
    sys.stdout.write("\n")
