"""The nominal model of a calibration, from the file a user has: an MD-H table, a URDF, or none.

:func:`load_robot` is the one way in: an ``.mdh.yaml`` table, a URDF with its
``<name>.mdh.yaml`` beside it, any serial chain of a URDF (``base_frame`` and
``tip_frame``), or the heavy-load arm shipped with mdhcal.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .._text import as_path
from ..exceptions import InputError, ModelError
from ..resources import default_model_path
from ..units import DEG, MM
from .extract import MdhExtraction, extract_mdh
from .mdh import PRISMATIC, REVOLUTE, MdhTable
from .mdh_yaml import load_mdh_yaml
from .urdf import POINT_JOINT, apply_table, joint_origins, load_urdf

if TYPE_CHECKING:
    import yourdfpy


@dataclass(frozen=True)
class RobotModel:
    """The nominal model of a run.

    Attributes:
        table: The nominal MD-H table.
        source: The file it came from (the MD-H YAML, or the URDF).
        urdf: The user's URDF (with mdhcal's frame names), the base of the corrected URDF;
            None to generate the URDF from the table.
        notes: Remarks for the user.
        extraction: How the table sits in the user's URDF, when it was extracted from any URDF.
    """

    table: MdhTable
    source: Path
    urdf: yourdfpy.URDF | None = None
    notes: tuple[str, ...] = ()
    extraction: MdhExtraction | None = None

    def corrected_urdf_text(self, corrected: MdhTable) -> str | None:
        """The user's own URDF with the corrected chain, every other element kept (or None)."""
        if self.extraction is None:
            return None
        from .urdf_correction import corrected_urdf_xml

        return corrected_urdf_xml(self.source, self.extraction, corrected)


def load_robot(
    path: str | Path | None = None, *, base_frame: str | None = None, tip_frame: str | None = None
) -> RobotModel:
    """The nominal model of a calibration.

    Args:
        path: ``robot.mdh.yaml`` (any ``.yaml``/``.yml``); ``robot.urdf`` with its table
            ``robot.mdh.yaml`` beside it; any URDF with ``base_frame`` and ``tip_frame``;
            or None for the heavy-load arm shipped with mdhcal.
        base_frame: With ``tip_frame``: the chain ``base_frame -> tip_frame`` of the URDF
            ``path`` is the model (its MD-H table is extracted).
        tip_frame: See ``base_frame``.

    Raises:
        InputError: on a missing or bad file, a URDF without its table or without the
            table's joints, or unknown frames.
    """
    if (base_frame is None) != (tip_frame is None):
        raise InputError("give both base_frame and tip_frame, or neither", path=path, field="base_frame/tip_frame")
    if base_frame is not None:
        if path is None:
            raise InputError("base_frame and tip_frame need a URDF file", field="base_frame/tip_frame")
        return load_urdf_chain(path, base_frame, tip_frame)
    return load_model(path)


def widen_limits(table: MdhTable, margin_deg: float = 0.0, margin_mm: float = 0.0) -> MdhTable:
    """The table with joint limits widened by a margin, to read data that sit just past a limit.

    A reading tolerance only: identify, validate and write with the real table.

    Args:
        table: The model's table.
        margin_deg: Added to both limits of each revolute joint [deg].
        margin_mm: Added to both limits of each prismatic joint [mm].
    """
    if margin_deg == 0.0 and margin_mm == 0.0:
        return table
    margins = {REVOLUTE: margin_deg * DEG, PRISMATIC: margin_mm * MM}
    links = tuple(
        replace(link, q_min=link.q_min - margins[link.joint_type], q_max=link.q_max + margins[link.joint_type])
        for link in table.links
    )
    return replace(table, links=links)


def load_urdf_chain(path: str | Path, base_frame: str, tip_frame: str) -> RobotModel:
    """The MD-H model of the chain ``base_frame`` -> ``tip_frame`` of any URDF.

    Raises:
        InputError: on a missing or unreadable URDF or unknown frames.
    """
    path = as_path(path, "path")
    if path.is_dir():
        raise InputError("is a folder, not a file: give the URDF file inside it", path=path)
    if not path.is_file():
        raise InputError("URDF file not found", path=path)
    try:
        extraction = extract_mdh(path, base_frame, tip_frame)
    except ModelError as err:
        raise InputError(str(err), path=path, field="base_frame/tip_frame") from err
    note = (
        f"{path.name}: chain {base_frame} -> {tip_frame}, joints {', '.join(extraction.table.joint_names)}; "
        "other joints stay at 0"
    )
    return RobotModel(extraction.table, path, None, (note,), extraction)


def load_model(path: str | Path | None) -> RobotModel:
    """The nominal model from an MD-H YAML, or a URDF with ``<name>.mdh.yaml`` beside it.

    Args:
        path: ``robot.mdh.yaml`` (any ``.yaml``/``.yml``), ``robot.urdf``
            (its table is ``robot.mdh.yaml`` in the same folder), or None for
            the arm shipped with mdhcal.

    Raises:
        InputError: on a missing or bad file, or a URDF without its table or
            without the table's joints.
    """
    if path is None:
        return RobotModel(load_mdh_yaml(default_model_path()), default_model_path())
    path = as_path(path, "path")
    if path.is_dir():
        raise InputError("is a folder, not a file: give the model file inside it", path=path)
    if not path.is_file():
        raise InputError("model file not found", path=path)
    suffix = path.suffix.lower()
    if suffix in (".yaml", ".yml"):
        return RobotModel(load_mdh_yaml(path), path)
    if suffix != ".urdf":
        raise InputError("unknown model file type: give an MD-H table (.mdh.yaml) or a URDF (.urdf)", path=path)
    yaml_path = path.with_name(path.name[: -len(".urdf")] + ".mdh.yaml")
    if not yaml_path.is_file():
        reason = f"a URDF model needs its MD-H table beside it, but {yaml_path} does not exist"
        raise InputError(reason, path=path)
    table = load_mdh_yaml(yaml_path)
    urdf = load_urdf(path)
    try:
        apply_table(urdf, table)
    except ModelError as err:
        raise InputError(f"does not match {yaml_path.name}: {err}", path=path) from err
    notes = []
    origins = {joint.name: joint.origin for joint in urdf.robot.joints}
    if any(not np.allclose(origins[n], o, atol=1e-9) for n, o in joint_origins(table).items()):
        notes.append(f"{path.name}: joint origins differ from {yaml_path.name}; the MD-H table is the nominal model")
    if POINT_JOINT not in origins:
        notes.append(f"{path.name} has no '{POINT_JOINT}': corrected.urdf is generated from the MD-H table")
        urdf = None
    return RobotModel(table, path, urdf, tuple(notes))
