"""Corrected model files: calibration file, corrected MD-H table, corrected URDF.

The calibration file (YAML, mm and deg) is the record of one calibration: the
nominal table it applies to, every parameter with value, std, unit and status
(identified or held at nominal), the target offsets, the metrics, the data
file's SHA-256, the date and the mdhcal version. :func:`load_calibration`
reads it into a :class:`~mdhcal.calibration.calibration.Calibration` (SI
units; the conversion is :mod:`mdhcal.calibration._file_format`'s), and
exporting a loaded calibration writes the same files again (a fixed point).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from .._version import __version__
from .._yaml import dump_yaml, read_yaml
from ..model.mdh_yaml import save_mdh_yaml
from ..model.urdf import apply_table, set_target_offset, table_to_urdf, write_urdf
from ._file_format import CALIBRATION_FORMAT, from_file_dict, to_file_dict
from .calibration import Calibration, field_values

if TYPE_CHECKING:
    import yourdfpy

HEADER = (
    "# mdhcal calibration file. Values are errors added to the nominal MD-H table\n"
    "# below (mm and deg). 'held' parameters were not estimated because the data\n"
    "# cannot separate them (see 'unidentifiable'): they stay at nominal, or, after\n"
    "# an update, at the previous calibration's value.\n"
)


def calibration_to_dict(calibration: Calibration) -> dict:
    """The YAML form of a calibration (mm, deg)."""
    return to_file_dict(field_values(calibration))


def calibration_from_data(data: object, path: Path | None) -> Calibration:
    """A calibration from the parsed YAML of a calibration file (``path`` is named in errors).

    Raises:
        InputError: naming the file, line and key of the first bad entry.
    """
    return Calibration(**from_file_dict(data, path))


def save_calibration(calibration: Calibration, path: str | Path) -> Path:
    """Write the calibration file."""
    path = Path(path)
    path.write_text(dump_yaml(calibration_to_dict(calibration), header=HEADER), encoding="utf-8")
    return path


def load_calibration(path: str | Path) -> Calibration:
    """Read a calibration file.

    Raises:
        InputError: naming the file, line and key of the first bad entry.
    """
    path = Path(path)
    return calibration_from_data(read_yaml(path), path)


def corrected_urdf(calibration: Calibration, nominal_urdf: yourdfpy.URDF | None = None) -> yourdfpy.URDF:
    """The corrected URDF: the nominal one with corrected joint origins and target offset."""
    nominal_urdf = nominal_urdf or table_to_urdf(calibration.nominal_table)
    return set_target_offset(apply_table(nominal_urdf, calibration.corrected_table), calibration.target_offsets[0])


def export_calibration(
    calibration: Calibration,
    out_dir: str | Path,
    *,
    nominal_urdf: yourdfpy.URDF | None = None,
    urdf_text=None,
) -> dict[str, Path]:
    """Write calibration.yaml, corrected.mdh.yaml and corrected.urdf into ``out_dir``.

    Args:
        calibration: What to write.
        out_dir: Folder (created).
        nominal_urdf: The URDF to correct (generated from the table by default).
        urdf_text: ``corrected table -> URDF text``, for a robot whose own URDF
            is to be corrected in place (:func:`mdhcal.model.urdf_correction.corrected_urdf_xml`).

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
    save_calibration(calibration, paths["calibration"])
    header = (
        f"Corrected MD-H table of {calibration.nominal_table.name}: nominal + identified errors.\n"
        f"Written by mdhcal {__version__} from {paths['calibration'].name}."
    )
    save_mdh_yaml(calibration.corrected_table, paths["table"], header=header)
    if urdf_text is not None:
        paths["urdf"].write_text(urdf_text(calibration.corrected_table), encoding="utf-8")
    else:
        write_urdf(corrected_urdf(calibration, nominal_urdf), paths["urdf"])
    return paths


__all__ = [
    "CALIBRATION_FORMAT",
    "calibration_from_data",
    "calibration_to_dict",
    "corrected_urdf",
    "export_calibration",
    "load_calibration",
    "save_calibration",
]
