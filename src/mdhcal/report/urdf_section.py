"""What corrected.urdf carries (deflection or scale calibrations): the lines identify prints, the report section."""

from __future__ import annotations

import html

from ..calibration.calibration import Calibration
from ..calibration.rigid_record import sag_note
from ..calibration.urdf_choice import urdf_only_accuracy
from ..units import MM_PER_M


def urdf_only_lines(calibration: Calibration) -> tuple[list[str], str]:
    """The lines identify prints (none for a purely geometric calibration), and the warning line or ''."""
    accuracy = urdf_only_accuracy(calibration)
    if accuracy is None:
        return [], ""
    record = accuracy.record
    measured = "" if record.validation_rmse is None else f", {record.validation_rmse * MM_PER_M:.3f} mm measured"
    return [
        f"corrected.urdf: the {record.model} at {record.payload_kg:g} kg over the joint ranges of the "
        f"{record.region.source} ({sag_note(calibration.parameters)})",
        f"  URDF-only tools: {record.rmse * MM_PER_M:.3f} mm RMSE against the full model over "
        f"{record.n_sample} configurations{measured}"
        + ("" if record.validation_rmse is None else f" on the validation rows at {record.payload_kg:g} kg"),
        f"  mdhcal's full model: {accuracy.full_rmse * MM_PER_M:.3f} mm RMSE on {accuracy.full_on}",
        *([f"  why: {record.reason}"] if record.reason else []),
    ], accuracy.warning


def urdf_only_section(calibration: Calibration) -> tuple[str, str] | None:
    """The report's section (heading, HTML) on what corrected.urdf carries, or None."""
    lines, warning = urdf_only_lines(calibration)
    if not lines:
        return None
    body = "".join(f"<p>{html.escape(line.strip())}</p>" for line in lines if line.strip())
    if warning:
        body += f"<p><strong>warning:</strong> {html.escape(warning)}</p>"
    return "What corrected.urdf carries", body
