"""What corrected.urdf carries, in ``identify --json`` (the printed lines: :meth:`mdhcal.CalibrationRun.summary`)."""

from __future__ import annotations

from ..calibration.calibration import Calibration
from ..calibration.file_format.rigid import urdf_only_dict
from ..calibration.urdf_choice import urdf_only_accuracy
from ..units import MM_PER_M


def urdf_only_json(calibration: Calibration) -> dict | None:
    """The JSON ``urdf_only`` record: ``rmse_mm``, ``payload_kg``, region, choice, the full model's figure."""
    accuracy = urdf_only_accuracy(calibration)
    if accuracy is None:
        return None
    out = urdf_only_dict(accuracy.record, calibration.nominal_table, calibration.parameters)
    del out["errors"]
    return {**out, "full_model_rmse_mm": accuracy.full_rmse * MM_PER_M, "full_model_on": accuracy.full_on}
