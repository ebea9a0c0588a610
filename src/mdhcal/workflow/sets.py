"""One run writes one set: the files go into a folder beside the target that replaces it when complete.

An earlier mdhcal set there is replaced as a whole (a note says so); anything
else in the folder (a file mdhcal did not write, a link) and an input of the
run inside it make the run refuse before it starts
(:class:`mdhcal._atomic.StagedSet`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from .._atomic import ExistingSet, StagedSet, check_target, clean_leftovers, inspect_set
from .._set_manifest import MANIFEST_NAME
from ..calibration.calibration import Calibration
from ..calibration.files import export_calibration
from ..exceptions import OptionsError

Writer = Callable[[Path, str], dict[str, Path]]
STDIN_NAMES = ("-", "<stdin>")


def prepare_set(out: str | Path, inputs: Sequence[str | Path | None]) -> list[str]:
    """Before a run: deal with what an interrupted run left beside ``out``, and refuse an ``out`` it cannot replace.

    Args:
        out: The set's folder.
        inputs: The run's input files (None, ``-`` and ``<stdin>`` are skipped).

    Returns:
        Notes on the leftovers dealt with.

    Raises:
        OptionsError: when ``out`` is ``-`` (standard output): a set is a folder of several files (option ``out``).
        OutputError: see :func:`mdhcal._atomic.check_target` and :func:`mdhcal._atomic.clean_leftovers`.
    """
    if str(out) == "-":  # not a folder named '-': the name stands for standard output, which holds one file
        raise OptionsError(
            "out",
            "'-' stands for standard output, but a set is a folder of several files (calibration.yaml, "
            "corrected.urdf, ...): give a folder (./- for a folder of that name)",
        )
    check_target(out, [p for p in inputs if p is not None and str(p) not in STDIN_NAMES])
    notes = clean_leftovers(out)
    inspect_set(out)  # again: what a leftover gave back
    return notes


def write_set(out: str | Path, write: Writer, staged: StagedSet | None = None) -> tuple[dict[str, Path], list[str]]:
    """Write a set with ``write(folder, run_id) -> {kind: path}`` and put it in place of ``out``.

    With ``staged`` (a set that holds more, the demo's), the files go into its
    folder and the caller commits.

    Returns:
        Kind -> path in ``out`` (where the file is once the set is in place; with the
        ``manifest`` the commit writes, unless ``staged``), and notes.
    """
    out = Path(out)
    if staged is not None:
        return _final(out, write(staged.folder, staged.run_id)), []
    with StagedSet(out) as own:
        files = write(own.folder, own.run_id)
        replaced = own.commit()
    return {**_final(out, files), "manifest": out / MANIFEST_NAME}, replaced_notes(out, replaced) + own.notes


def write_calibration_set(
    out: str | Path,
    calibration: Calibration,
    inputs: Sequence[str | Path | None],
    *,
    urdf_text: Callable | None,
    report: Callable[[Path, str], Path] | None,
    progress: Callable[[str], None],
    what: str = "calibration",
    nominal_urdf: object = None,
    staged: StagedSet | None = None,
) -> tuple[dict[str, Path], list[str]]:
    """The set of a calibration job (``identify``, ``update``): its files, then ``report.html``.

    Args:
        out: The set's folder.
        calibration: What ``calibration.yaml`` and the corrected files hold (:func:`export_calibration`).
        inputs: The run's input files, which the set must not replace (:func:`prepare_set`).
        urdf_text, nominal_urdf: How ``corrected.urdf`` is written (:func:`export_calibration`).
        report: ``report(path, run_id) -> path`` writes ``report.html``; None: no report.
        progress: Called with a line before each step.
        what: The job's result in the progress line (``exporting the <what> to <out>``).
        staged: Write into this set (which holds more files) instead; its owner commits it.

    Returns:
        Kind -> path, and notes (leftovers dealt with, an earlier set replaced).
    """
    notes = [] if staged is not None else prepare_set(out, inputs)
    progress(f"exporting the {what} to {out}")

    def write(target: Path, run_id: str) -> dict[str, Path]:
        files = export_calibration(calibration, target, nominal_urdf=nominal_urdf, urdf_text=urdf_text, run_id=run_id)
        if report is not None:
            progress("writing report.html")
            files["report"] = report(target / "report.html", run_id)
        return files

    files, written = write_set(out, write, staged)
    return files, notes + written


def replaced_notes(out: Path, replaced: ExistingSet | None) -> list[str]:
    """The note that an earlier set was replaced, when one was."""
    if replaced is None or not replaced.names:
        return []
    return [
        f"replaced the earlier mdhcal result in {out} as a whole (run {replaced.run_id}: {', '.join(replaced.names)})"
    ]


def _final(out: Path, files: dict[str, Path]) -> dict[str, Path]:
    return {kind: out / path.name for kind, path in files.items()}
