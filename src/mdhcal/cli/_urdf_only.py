"""What corrected.urdf carries, on the command line: identify's lines (stdout, the warning on stderr) and its JSON."""

from __future__ import annotations

import sys
from typing import TextIO

from ..calibration.calibration import Calibration
from ..calibration.file_format.rigid import urdf_only_dict
from ..calibration.urdf_choice import urdf_only_accuracy
from ..report.urdf_section import urdf_only_lines
from ..units import MM_PER_M


def urdf_only_json(calibration: Calibration) -> dict | None:
    """The JSON ``urdf_only`` record: ``rmse_mm``, ``payload_kg``, region, choice, the full model's figure."""
    accuracy = urdf_only_accuracy(calibration)
    if accuracy is None:
        return None
    out = urdf_only_dict(accuracy.record, calibration.nominal_table, calibration.parameters)
    del out["errors"]
    return {**out, "full_model_rmse_mm": accuracy.full_rmse * MM_PER_M, "full_model_on": accuracy.full_on}


def print_urdf_only(calibration: Calibration, out: TextIO) -> None:
    """identify's lines on what corrected.urdf carries (nothing for a purely geometric calibration)."""
    lines, warning = urdf_only_lines(calibration)
    for line in lines:
        print(line, file=out)
    if warning:
        print(f"mdhcal: warning: {warning}", file=sys.stderr)
