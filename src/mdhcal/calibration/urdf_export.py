"""A URDF of a calibration for another payload or region: what ``mdhcal export-urdf`` writes.

For a calibration whose model moves the joints, the URDF is the rigid
equivalent (:mod:`.rigid_equivalent`) at the payload asked for, over the
identification joint ranges the calibration file records, or over a working
set of joint configurations. At the recorded payload and region it is the
recorded geometry (the one ``corrected.urdf`` carries, the cross-validation's
choice included), so the file is ``corrected.urdf`` again. A purely geometric
calibration's URDF is its corrected table, whatever the payload: its
``corrected.urdf``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from numbers import Real
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from .._file_kinds import URDF
from .._output_file import write_output_file
from .._runs import new_run_id
from .._text import brief
from ..exceptions import InputError, OptionsError
from ..units import temperature_problem
from .calibration import Calibration
from .files import corrected_urdf_text
from .rigid_equivalent import fit_rigid_equivalent
from .rigid_record import JointRegion, RigidEquivalent
from .status import RowStatus, with_payload_reasons
from .temperature import at_temperature

if TYPE_CHECKING:
    import yourdfpy


def urdf_model_for(
    calibration: Calibration,
    payload_kg: float | None = None,
    working: npt.ArrayLike | None = None,
    working_source: str = "working configurations",
) -> RigidEquivalent | None:
    """What the URDF carries at ``payload_kg`` (default: the recorded one) over ``working`` (default: the record's).

    Args:
        calibration: The calibration.
        payload_kg: The payload [kg]; None: the recorded payload.
        working: Joint configurations [rad, m], shape (M, n): the region instead of the recorded one.
        working_source: How the record names that region (the file).

    Returns:
        The geometry, or None for a purely geometric calibration (its corrected table).

    Raises:
        InputError: for a calibration with deflection or scale whose file records no region
            (written before the record existed) and no ``working``; for a negative payload.
        OptionsError: for a payload beyond those the deflection was identified at (compensate marks
            such rows not ok).
    """
    if not isinstance(calibration, Calibration):
        raise InputError(f"expected a Calibration (mdhcal.load_calibration), got {type(calibration).__name__}")
    if payload_kg is not None and (isinstance(payload_kg, bool) or not isinstance(payload_kg, Real)):
        raise InputError(f"a payload must be a number of kg, got {brief(payload_kg)}", field="payload_kg")
    if payload_kg is not None and not (np.isfinite(payload_kg) and payload_kg >= 0.0):  # a geometric one too
        raise InputError(f"a payload must be a finite number >= 0 kg, got {payload_kg}", field="payload_kg")
    if not calibration.moves_joints:
        return None
    if payload_kg is not None:
        _check_payload_range(calibration, float(payload_kg))
    record = calibration.urdf_model
    if working is not None:
        q = np.atleast_2d(np.asarray(working, dtype=float))
        payload = record.payload_kg if payload_kg is None and record is not None else (payload_kg or 0.0)
        return fit_rigid_equivalent(calibration, payload, JointRegion.of(q, working_source), working=q)
    if record is None:
        raise InputError(
            "the calibration records no identification joint ranges for its rigid equivalent (no urdf_only: "
            "written before mdhcal recorded them): give a working set of joint configurations",
            field="urdf_only",
        )
    if payload_kg is None or abs(payload_kg - record.payload_kg) <= 1e-9:
        return record
    return fit_rigid_equivalent(calibration, payload_kg, record.region, n_sample=record.n_sample or 2000)


def _check_payload_range(calibration: Calibration, payload_kg: float) -> None:
    """Refuse a payload beyond the identified ones (compensate's rule: :func:`~.status.with_payload_reasons`).

    Raises:
        OptionsError: naming the payload and the identified range (option ``payload_kg``).
    """
    (status,) = with_payload_reasons((RowStatus(),), (payload_kg,), calibration.checked_payload_range)
    if not status.ok:
        reason = (
            f"{status.reasons[0].format()}: the joint deflection was fitted there, and a rigid equivalent "
            "this far out is an extrapolation of unknown error (identify with rows at this payload)"
        )
        raise OptionsError("payload_kg", reason)


def export_urdf(
    calibration: Calibration,
    path: str | Path,
    *,
    payload_kg: float | None = None,
    working: npt.ArrayLike | None = None,
    working_source: str = "working configurations",
    nominal_urdf: yourdfpy.URDF | None = None,
    urdf_text: str | None = None,
    run_id: str | None = None,
    force: bool = False,
    inputs: Sequence[str | Path | None] = (),
    temperature_c: float | None = None,
) -> RigidEquivalent | None:
    """Write the URDF of ``calibration`` for ``payload_kg`` and ``working`` (:func:`urdf_model_for`) to ``path``.

    The file is written beside ``path`` and renamed over it. With the
    calibration's ``nominal_urdf`` / ``urdf_text`` and ``run_id`` (those of its
    set), at the recorded payload and region, the text is its ``corrected.urdf``.

    Args:
        calibration: The calibration.
        path: The URDF file to write (its folder is created). An existing file is replaced
            only when mdhcal wrote it (its run comment) or with ``force``; never a link or an input.
        payload_kg: The payload [kg]; None: the recorded one.
        working: Joint configurations [rad, m], shape (M, n): the region instead of the recorded one.
        working_source: How the record names that region (the file).
        nominal_urdf: The user's URDF the calibration was identified with; None: the generated one.
        urdf_text: Its text, written corrected instead of a generated URDF.
        run_id: The run comment of the file (the set's).
        force: Replace an existing regular file whoever wrote it.
        inputs: The run's input files, never overwritten.
        temperature_c: With thermal parameters: the URDF is the chain at this temperature [deg C]
            (:func:`~.temperature.at_temperature`); None: at the calibration's reference temperature.

    Returns:
        What the URDF carries (None: a purely geometric calibration's corrected table).

    Raises:
        InputError: as :func:`urdf_model_for`; a temperature that is no robot's.
        OutputError: when ``path`` may not be written or replaced.
    """
    calibration = getattr(calibration, "calibration", calibration)  # the run mdhcal.calibrate returns
    if temperature_c is not None:
        _check_temperature(temperature_c)  # without thermal parameters too (it was ignored)
        calibration = at_temperature(calibration, temperature_c)
    record = urdf_model_for(calibration, payload_kg, working, working_source)
    run_id = run_id or new_run_id()  # a file of no run was its own writer's 'file mdhcal did not write'
    text = corrected_urdf_text(replace_urdf_model(calibration, record), nominal_urdf, urdf_text, run_id)
    write_output_file(path, text, kind=URDF, force=force, inputs=inputs)
    return record


def _check_temperature(temperature_c: object) -> None:
    """Refuse a temperature [deg C] that is no number or no robot's (:func:`mdhcal.units.temperature_problem`)."""
    fits = isinstance(temperature_c, Real) and not isinstance(temperature_c, bool)
    problem = temperature_problem(float(temperature_c)) if fits else f"expected deg C, got {brief(temperature_c)}"
    if problem:
        raise InputError(problem, field="temperature_c")


def replace_urdf_model(calibration: Calibration, record: RigidEquivalent | None) -> Calibration:
    """The calibration with ``record`` as its URDF's geometry (no file rounding: for writing a URDF)."""
    if record is calibration.urdf_model:
        return calibration
    return replace(calibration, urdf_model=record)


__all__ = ["export_urdf", "urdf_model_for"]
