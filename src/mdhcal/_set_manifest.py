"""A set's manifest: the SHA-256 of each of its files, written by the set writer, checked by its readers.

Every set (:class:`mdhcal._atomic.StagedSet`) holds ``manifest.yaml`` beside
its files, written last, before the set is moved into place::

    # mdhcal set: the SHA-256 of each file of this set, as written. A reader that uses
    # two of them together refuses a file that no longer has its SHA-256 (edited by hand).
    # mdhcal run: 20250101T120000Z-1a2b3c
    format: mdhcal-set/1
    files:
      calibration.yaml: 9f2c...
      corrected.urdf: 41aa...

The files keep their own bytes (a calibration's golden text is unchanged);
the manifest is a member of the set like the others. It also tells, from
the folder alone, which files are a set's members (:func:`set_folder_of`):
those a single-file output never replaces, and beside which it never writes.
A set written before the manifest (mdhcal 0.4.0) is recognised by two of its
known files that carry one run id.
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path

from ._runs import read_run_id, run_comment
from ._text import file_sha256
from .exceptions import InputError

MANIFEST_NAME = "manifest.yaml"
MANIFEST_FORMAT = "mdhcal-set/1"
# The members of the sets mdhcal 0.4.0 wrote (without a manifest).
LEGACY_MEMBERS = (
    "calibration.yaml",
    "corrected.mdh.yaml",
    "corrected.urdf",
    "report.html",
    "scene.html",
    "data.csv",
    "true_errors.yaml",
)
_ENTRY = re.compile(r"  (?P<name>[^\s:/][^:/]*): (?P<sha>[0-9a-f]{64})")


sha256_of = file_sha256  # the SHA-256 (hex) of a file's bytes, read a MB at a time


def manifest_text(folder: str | Path, run_id: str) -> str:
    """The manifest of the regular files of ``folder`` (the manifest itself excepted), marked with ``run_id``."""
    folder = Path(folder)
    with os.scandir(folder) as scan:
        names = sorted(e.name for e in scan if e.is_file(follow_symlinks=False) and e.name != MANIFEST_NAME)
    lines = [
        "# mdhcal set: the SHA-256 of each file of this set, as written. A reader that uses",
        "# two of them together refuses a file that no longer has its SHA-256 (edited by hand).",
        run_comment(run_id),
        f"format: {MANIFEST_FORMAT}",
        "files:",
        *(f"  {name}: {sha256_of(folder / name)}" for name in names),
    ]
    return "\n".join(lines) + "\n"


def write_manifest(folder: str | Path, run_id: str) -> Path:
    """Write ``manifest.yaml`` of the files now in ``folder``; its path."""
    path = Path(folder) / MANIFEST_NAME
    path.write_text(manifest_text(folder, run_id), encoding="utf-8")
    return path


def read_manifest(folder: str | Path) -> dict[str, str] | None:
    """File name -> SHA-256 that ``folder``'s manifest records; None when it has none (or it is no manifest)."""
    path = Path(folder) / MANIFEST_NAME
    try:
        if not stat.S_ISREG(os.lstat(path).st_mode):
            return None
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return None
    if not re.search(rf"^format:\s*{re.escape(MANIFEST_FORMAT)}\s*$", text, re.M):
        return None
    return {m["name"]: m["sha"] for line in text.splitlines() if (m := _ENTRY.fullmatch(line))}


def set_folder_of(path: str | Path) -> tuple[Path, tuple[str, ...]] | None:
    """The set whose folder holds ``path``: (folder, its member names), or None when that folder holds no set.

    A folder with a manifest holds the set it lists; one without (mdhcal 0.4.0)
    holds a set when two of :data:`LEGACY_MEMBERS` carry the same run id.
    """
    folder = Path(os.path.abspath(path)).parent
    listed = read_manifest(folder)
    if listed is not None:
        return folder, (*sorted(listed), MANIFEST_NAME)
    runs: dict[str, list[str]] = {}
    for name in LEGACY_MEMBERS:
        member = folder / name
        if member.is_file() and not member.is_symlink() and (run := read_run_id(member)) is not None:
            runs.setdefault(run, []).append(name)
    members = max(runs.values(), key=len, default=[])
    return (folder, tuple(members)) if len(members) >= 2 else None


def check_manifest(folder: str | Path) -> None:
    """Refuse a set whose files no longer have the SHA-256 its manifest records (a file missing is no refusal).

    Raises:
        InputError: naming the first file that changed.
    """
    folder = Path(folder)
    listed = read_manifest(folder)
    for name, sha in sorted((listed or {}).items()):
        member = folder / name
        if not member.is_file():
            continue
        if sha256_of(member) != sha:
            raise InputError(
                f"changed since mdhcal wrote the set {folder} (its SHA-256 is not the one {MANIFEST_NAME} records), "
                "so the set's files no longer agree; write the set again, or copy the file out of the set "
                "to use it alone",
                path=member,
            )


__all__ = [
    "LEGACY_MEMBERS",
    "MANIFEST_FORMAT",
    "MANIFEST_NAME",
    "check_manifest",
    "manifest_text",
    "read_manifest",
    "set_folder_of",
    "sha256_of",
    "write_manifest",
]
