"""Run ids: the mark that ties the files of one output set together.

Every file of a set that mdhcal writes (``calibration.yaml``,
``corrected.mdh.yaml``, ``corrected.urdf``, ``report.html``, and the demo's
``data.csv``, ``true_errors.yaml`` and ``scene.html``) carries the id of the
run that wrote it, as a comment line near its top (within its first
:data:`MARK_LINES` lines)::

    # mdhcal run: 20250101T120000Z-1a2b3c                  YAML and CSV
    <!-- mdhcal run: 20250101T120000Z-1a2b3c -->           HTML and XML, after the <?xml ?> or <!DOCTYPE> line

Every reader skips comments, so a marked file reads as before (mdhcal 0.1.0
reads it too). The id is the UTC time of the run and 24 random bits.
"""

from __future__ import annotations

import re
import secrets
import time
from pathlib import Path

RUN_ID = r"[0-9]{8}T[0-9]{6}Z-[0-9a-f]{6}"
MARK_LINES = 10
_MARK = re.compile(rf"(?:#\s*mdhcal run:\s*(?P<hash>{RUN_ID})|<!--\s*mdhcal run:\s*(?P<markup>{RUN_ID})\s*-->)")
_DECLARATION = re.compile(r"\s*<(?:\?xml\b|!doctype\b)[^>]*>[ \t]*(?:\r?\n)?", re.IGNORECASE)


def new_run_id() -> str:
    """A fresh run id: ``YYYYMMDDTHHMMSSZ-xxxxxx`` (UTC time, 6 random hex digits)."""
    return time.strftime("%Y%m%dT%H%M%SZ", time.gmtime()) + "-" + secrets.token_hex(3)


def run_comment(run_id: str, *, markup: bool = False) -> str:
    """The comment line (without newline) that marks a file of run ``run_id``: ``#`` or ``<!-- -->`` form."""
    if not re.fullmatch(RUN_ID, run_id):
        raise ValueError(f"not a run id: {run_id!r}")
    return f"<!-- mdhcal run: {run_id} -->" if markup else f"# mdhcal run: {run_id}"


def mark_markup(text: str, run_id: str, also: str | None = None) -> str:
    """HTML or XML ``text`` with the run comment after its ``<?xml ?>`` or ``<!DOCTYPE>`` line (else first).

    ``also``: a line written after it (a kind's mark, :data:`mdhcal._file_kinds.SCENE_MARK`).
    """
    comment = run_comment(run_id, markup=True) + "\n" + ("" if also is None else also + "\n")
    declaration = _DECLARATION.match(text)
    if declaration is None:
        return comment + text
    end = declaration.end()
    newline = "" if text[:end].endswith("\n") else "\n"
    return text[:end] + newline + comment + text[end:]


def run_id_of_text(text: str) -> str | None:
    """The run id of the first run comment in the first :data:`MARK_LINES` lines of ``text``, or None."""
    for line in text.splitlines()[:MARK_LINES]:
        match = _MARK.fullmatch(line.strip())
        if match:
            return match.group("hash") or match.group("markup")
    return None


def read_run_id(path: str | Path) -> str | None:
    """The run id a file carries (:func:`run_id_of_text` of its first lines), or None (no mark, or unreadable)."""
    try:
        with Path(path).open("rb") as stream:
            head = stream.read(16384)
    except OSError:
        return None
    return run_id_of_text(head.decode("utf-8", errors="replace").lstrip("\ufeff"))


__all__ = ["MARK_LINES", "RUN_ID", "mark_markup", "new_run_id", "read_run_id", "run_comment", "run_id_of_text"]
