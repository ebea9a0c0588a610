"""Corrected model files: calibration file, corrected MD-H table, corrected URDF.

The calibration file (YAML, mm and deg) is the record of one calibration: the
nominal table it applies to, every parameter with value, std, unit and status
(identified or held at nominal), the target offsets, the metrics, the data
file's SHA-256, the date and the mdhcal version. :func:`load_calibration`
reads it into a :class:`~mdhcal.calibration.calibration.Calibration` (SI
units; the conversion is :mod:`mdhcal.calibration.file_format`'s), and
exporting a loaded calibration writes the same files again (a fixed point).

Written with a run id (:mod:`mdhcal._runs`), each file carries it as a comment:
``# mdhcal run: ID`` in the YAML files, ``<!-- mdhcal run: ID -->`` in the URDF.
The files of one run are one set; :func:`check_calibration_set` refuses a
calibration file whose siblings come from another run.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING

from .._runs import RUN_ID, mark_markup, read_run_id, run_comment
from .._set_manifest import MANIFEST_NAME, check_manifest
from .._version import __version__
from .._yaml import dump_yaml, read_yaml
from ..exceptions import InputError
from ..model.mdh_yaml import mdh_yaml_text
from ..model.urdf import apply_table, set_target_offset, table_to_urdf, urdf_to_string
from .calibration import Calibration, field_values
from .file_format import CALIBRATION_FORMAT, HEADER, from_file_dict, to_file_dict
from .rigid_record import rigid_description, rigid_urdf_comment

if TYPE_CHECKING:
    import yourdfpy

# The files written beside calibration.yaml: those of every set, then those of some.
SET_FILES = ("corrected.mdh.yaml", "corrected.urdf")
# The folder a set is written into, or the earlier set moved aside, until the swap (:mod:`mdhcal._atomic`).
_UNFINISHED = re.compile(rf"(?P<out>.+)\.(tmp|old)-{RUN_ID}")
OTHER_SET_FILES = ("report.html", "scene.html", "data.csv", "true_errors.yaml", MANIFEST_NAME)


def calibration_to_dict(calibration: Calibration) -> dict:
    """The YAML form of a calibration (mm, deg)."""
    return to_file_dict(field_values(calibration))


def calibration_from_data(data: object, path: Path | None) -> Calibration:
    """A calibration from the parsed YAML of a calibration file (``path`` is named in errors).

    Raises:
        InputError: naming the file, line and key of the first bad entry.
    """
    return Calibration(**from_file_dict(data, path))


def save_calibration(calibration: Calibration, path: str | Path, *, run_id: str | None = None) -> Path:
    """Write the calibration file; with ``run_id``, its header ends with the ``# mdhcal run: ID`` comment."""
    path = Path(path)
    header = HEADER + (run_comment(run_id) + "\n" if run_id is not None else "")
    path.write_text(dump_yaml(calibration_to_dict(calibration), header=header), encoding="utf-8")
    return path


def load_calibration(path: str | Path) -> Calibration:
    """Read a calibration file, after checking the set it is in (:func:`check_calibration_set`).

    Raises:
        InputError: naming the file of the set that changed or comes from another run, the unfinished
            folder of a stopped run, or the file, line and key of the first bad entry.
    """
    path = Path(path)
    check_calibration_set(path)
    return calibration_from_data(read_yaml(path), path)


def corrected_urdf(calibration: Calibration, nominal_urdf: yourdfpy.URDF | None = None) -> yourdfpy.URDF:
    """The corrected URDF: the nominal one with the URDF table's joint origins and the target offset."""
    nominal_urdf = nominal_urdf or table_to_urdf(calibration.nominal_table)
    return set_target_offset(apply_table(nominal_urdf, calibration.urdf_table), calibration.target_offsets[0])


def corrected_urdf_text(
    calibration: Calibration,
    nominal_urdf: yourdfpy.URDF | None = None,
    urdf_text=None,
    run_id: str | None = None,
) -> str:
    """The text of corrected.urdf: the URDF table (the rigid equivalent's, with its comment, if any).

    Args:
        nominal_urdf, urdf_text, run_id: As :func:`export_calibration`'s.
    """
    if urdf_text is not None:
        text = urdf_text(calibration.urdf_table)
    else:
        text = urdf_to_string(corrected_urdf(calibration, nominal_urdf))
    text = rigid_urdf_comment(text, calibration.urdf_model, calibration.parameters)
    return text if run_id is None else mark_markup(text, run_id)


def export_calibration(
    calibration: Calibration,
    out_dir: str | Path,
    *,
    nominal_urdf: yourdfpy.URDF | None = None,
    urdf_text=None,
    run_id: str | None = None,
) -> dict[str, Path]:
    """Write calibration.yaml, corrected.mdh.yaml and corrected.urdf into ``out_dir``.

    The files are written in place, one after the other; ``mdhcal identify``
    writes them into a staged folder that replaces its output folder as a
    whole (:class:`mdhcal._atomic.StagedSet`).

    Args:
        calibration: What to write.
        out_dir: Folder (created).
        nominal_urdf: The URDF to correct (generated from the table by default).
        urdf_text: ``corrected table -> URDF text``, for a robot whose own URDF
            is to be corrected in place (:func:`mdhcal.model.urdf_correction.corrected_urdf_xml`).
        run_id: The run the files belong to, written in each as a comment; None: no run comment.

    Returns:
        Kind -> written path.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        "calibration": out / "calibration.yaml",
        "table": out / "corrected.mdh.yaml",
        "urdf": out / "corrected.urdf",
    }
    save_calibration(calibration, paths["calibration"], run_id=run_id)
    header = (
        f"Corrected MD-H table of {calibration.nominal_table.name}: nominal + identified errors.\n"
        if calibration.urdf_model is None
        else f"MD-H table of {calibration.nominal_table.name} for URDF-only tools: "
        f"{rigid_description(calibration.urdf_model, calibration.parameters)}\n"
    ) + f"Written by mdhcal {__version__} from {paths['calibration'].name}."
    if run_id is not None:
        header += "\n" + run_comment(run_id)[2:]  # save_mdh_yaml puts the '# '
    paths["table"].write_text(mdh_yaml_text(calibration.urdf_table, header), encoding="utf-8")  # a staged set's
    paths["urdf"].write_text(corrected_urdf_text(calibration, nominal_urdf, urdf_text, run_id), encoding="utf-8")
    return paths


def check_calibration_set(path: str | Path) -> str | None:
    """Refuse a calibration file whose sibling files come from another run, or changed; its run id, or None.

    A calibration file alone, or written without a run id (mdhcal 0.1.0) beside
    files without one, is fine. Otherwise ``corrected.mdh.yaml`` and
    ``corrected.urdf`` beside it must carry its run id, and the other files
    of a set (report, scene, the demo's data, the manifest) must not carry
    another one. A set with a manifest must hold each file as written: one
    edited by hand since (its SHA-256 changed) is refused
    (:func:`mdhcal._set_manifest.check_manifest`).

    Raises:
        InputError: naming the calibration file and the sibling of another run,
            or the file of the set that changed.
    """
    path = Path(path)
    unfinished = _UNFINISHED.fullmatch(path.parent.name)
    if unfinished:
        raise InputError(
            f"lies in {path.parent.name}, the folder of a run that did not finish (stopped while writing its "
            f"set, or the earlier set it replaced); read the set in {unfinished['out']} (where that is missing, "
            "the next mdhcal run that writes there moves the earlier set back)",
            path=path,
        )
    own = read_run_id(path)
    for name in SET_FILES + OTHER_SET_FILES:
        sibling = path.parent / name
        if sibling == path or not sibling.is_file():
            continue
        other = read_run_id(sibling)
        if other == own or (other is None and (own is None or name not in SET_FILES)):
            continue
        mine = f"run {own}" if own else "no run id (mdhcal 0.1.0)"
        theirs = f"run {other}" if other else "no run id"
        raise InputError(
            f"is not of the same run as {sibling} beside it ({mine}, {name}: {theirs}); "
            "use the files of one run together",
            path=path,
        )
    if own is not None and read_run_id(path.parent / MANIFEST_NAME) == own:
        check_manifest(path.parent)
    return own


__all__ = [
    "CALIBRATION_FORMAT",
    "calibration_from_data",
    "calibration_to_dict",
    "check_calibration_set",
    "corrected_urdf",
    "corrected_urdf_text",
    "export_calibration",
    "load_calibration",
    "save_calibration",
]
