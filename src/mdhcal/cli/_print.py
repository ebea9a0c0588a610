"""Human-readable output of the subcommands (mm and deg)."""

from __future__ import annotations

from typing import TextIO

import numpy as np

from ..identification.metrics import Metrics, format_table6, format_table7
from ..identification.parameters import COMPLIANCE
from ..identification.result import IdentificationResult
from ..identification.robust import outlier_level_text
from ..units import MM, MM_PER_M
from ._json import tracker_to_base_json


def print_identifiability(result: IdentificationResult, out: TextIO) -> None:
    held = ", ".join(result.held) or "none"
    print(
        f"Identifiability: rank r = {result.rank} of P = {len(result.parameters)} parameters; held at nominal: "
        f"{held}; condition number {result.condition_number:.3g} (scaled Jacobian)",
        file=out,
    )
    for direction in result.unidentifiable:
        print(f"  not separable (mm, deg): {direction.format()}", file=out)
    state = (
        f"converged in {result.iterations} iterations"
        if result.converged
        else f"NOT converged after {result.iterations} iterations ({result.stop_reason.value})"
    )
    print(
        f"Identification ({result.method}, {result.loss} loss): {state}; comprehensive RMSE on the "
        f"{len(result.pose_ids)} identification poses {result.before.total.rmse * MM_PER_M:.3f} -> "
        f"{result.after.total.rmse * MM_PER_M:.3f} mm",
        file=out,
    )
    for warning in result.warnings:
        print(f"WARNING: {warning}", file=out)


def explain_held(result: IdentificationResult, n_joints: int) -> list[str]:
    """Plain words for the unidentifiable directions the rank analysis found (demo)."""
    if not result.held:
        return ["Every parameter is identifiable from these data."]
    lines = []
    by_name = {p.name: p for p in result.parameters}
    for direction in result.unidentifiable:
        terms = [by_name[name] for name, _ in direction.terms()]
        kinds, links = {p.kind for p in terms}, sorted(p.index for p in terms)
        if kinds == {"d"} and len(links) == 2 and links[1] == links[0] + 1:
            i, k = links
            lines.append(
                f"d{i}/d{k}: joint axes {i} and {k} are parallel, so the data see only d{i} + d{k} (structural)."
            )
        elif terms and set(links) == {n_joints}:
            lines.append(
                f"link {n_joints}: one sphere gives 3 coordinates for its 4 errors, so one combination is unseen."
            )
    lines.append("Held parameters stay at nominal; the identified ones absorb their effect on the points.")
    return lines


def print_parameters(result: IdentificationResult, out: TextIO) -> None:
    width = max(4, *(len(p.display_unit) for p in result.parameters))
    print(f"\nParameter      value        std  {'unit':<{width}}  status", file=out)
    for i, p in enumerate(result.parameters):
        f, unit = p.to_display, p.display_unit
        if p.name in result.identified:
            print(
                f"{p.name:<10} {result.values[i] * f:>9.4f} {result.std[i] * f:>10.4f}  {unit:<{width}}  identified",
                file=out,
            )
        else:
            print(f"{p.name:<10} {'0':>9} {'-':>10}  {unit:<{width}}  held at nominal", file=out)
    print("", file=out)


def _with_std(values, stds, digits: int) -> str:
    return ", ".join(f"{v:.{digits}f} ± {s:.{digits}f}" for v, s in zip(values, stds, strict=True))


def print_measurement_model(result: IdentificationResult, offsets_source: str, out: TextIO, payload_com=None) -> None:
    """Tracker transform, sphere offsets, joint compliances and an identified payload centre of mass [m]
    (relative to ``payload_com``, shape (3,)), each with its one-sigma."""
    transform = tracker_to_base_json(result)
    if transform:
        print(
            "tracker-to-base transform (identified; p_base = R p_tracker + t):\n"
            f"  xyz ({_with_std(transform['xyz_mm'], transform['xyz_std_mm'], 3)}) mm\n"
            f"  rpy ({_with_std(transform['rpy_deg'], transform['rpy_std_deg'], 5)}) deg",
            file=out,
        )
    identified = any(name.startswith("target") for name in result.identified)
    if identified:
        state = "identified" if offsets_source.startswith("not given") else f"identified, starting {offsets_source}"
    else:
        state = f"given, {offsets_source}"
    print(f"target offsets in the flange frame ({state}):", file=out)
    std = result.target_offsets_std() * MM_PER_M
    for s, row in enumerate(np.asarray(result.target_offsets) * MM_PER_M):
        text = _with_std(row, std[s], 3) if identified else ", ".join(f"{v:.3f}" for v in row)
        print(f"  sphere {s + 1}: ({text}) mm", file=out)
    for k, p in enumerate(result.parameters):
        if p.group == COMPLIANCE and p.name in result.identified:
            c, sigma = result.values[k], result.std[k]
            stiffness = f"; stiffness {1e-6 / c:.3g} MN m/rad" if c > 0 else ""
            print(f"joint compliance {p.name} = {c:.4g} ± {sigma:.2g} rad/(N m){stiffness}", file=out)
    _print_payload_com(result, payload_com, out)
    print("", file=out)


def _print_payload_com(result: IdentificationResult, payload_com, out: TextIO) -> None:
    """The payload centre of mass the gravity joints imply, and their compliance, each with its one-sigma."""
    from ..identification.deflection import combined_payload_com, payload_com_estimates

    estimates = payload_com_estimates(
        result.parameters,
        result.values,
        result.identified,
        result.covariance,
        np.zeros(3) if payload_com is None else payload_com,
    )
    for joint, (com, std) in estimates.items():
        k = result.parameters.index(f"g{joint}_pm")
        print(
            f"payload centre of mass from joint {joint}: ({_with_std(com * MM_PER_M, std * MM_PER_M, 2)}) mm "
            f"in the flange frame; compliance c{joint} = {result.values[k]:.4g} ± {result.std[k]:.2g} rad/(N m)",
            file=out,
        )
    if len(estimates) > 1:
        com, std = combined_payload_com(estimates)
        print(f"payload centre of mass, joints combined: ({_with_std(com * MM_PER_M, std * MM_PER_M, 2)}) mm", file=out)


def outlier_line(result: IdentificationResult) -> str:
    """One line: none flagged, or the flagged poses with their residual; and the test's false-alarm rate."""
    level = outlier_level_text(result.outlier_level, len(result.pose_ids))
    if not result.outliers:
        return f"outliers: none flagged ({result.loss} loss; {level})"
    flagged = ", ".join(f"{pid} ({residual / MM:.3f} mm)" for pid, residual in result.outliers)
    return (
        f"outliers: {len(result.outliers)} flagged (improbably large residual for the noise of the others, "
        f"{result.loss} loss; {level}): {flagged}"
    )


def print_metric_tables(before: Metrics, after: Metrics, where: str, out: TextIO) -> None:
    print(f"Table 6. Errors on {where}, before and after calibration", file=out)
    print(format_table6(before, after), file=out)
    print(f"Table 7. Accuracy metrics on {where} and improvement eta, Eq. (14)", file=out)
    try:
        print(format_table7(before, after), file=out)
    except ValueError as err:  # a statistic is 0 before calibration
        print(f"(not available: {err})\n", file=out)


def validation_rmse_line(measured_m: float, predicted_m: float | None) -> str:
    """Measured against predicted comprehensive RMSE on the validation poses."""
    if predicted_m is None:
        return f"validation RMSE: measured {measured_m * MM_PER_M:.4f} mm (no prediction)"
    return (
        f"validation RMSE: measured {measured_m * MM_PER_M:.4f} mm, predicted {predicted_m * MM_PER_M:.4f} mm "
        "(from the parameter covariance and the tracker sigma)"
    )
