"""The summary of a calibration in words (mm and deg): what ``mdhcal identify``, ``update``, ``validate``,
``demo`` and ``plan-poses`` print, so that a script prints the same.

Each function returns text (lines joined with newlines, no final newline) or
lines; the figures are the result's, converted with :mod:`mdhcal.units` and
each parameter's display unit.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..calibration.calibration import Calibration
from ..calibration.orientation import OrientationScore
from ..calibration.records import Comparison
from ..identification.cross_validation import Candidate, ModelChoice
from ..identification.metrics import Metrics, format_table6, format_table7
from ..identification.parameters import COMPLIANCE, GRAVITY, HARMONIC, SCALE
from ..identification.result import TRACKER_TO_BASE, IdentificationResult
from ..identification.robust import outlier_level_text
from ..model.rotations import matrix_to_rpy
from ..units import DEG_PER_RAD, MM, MM_PER_M

if TYPE_CHECKING:  # the planner's stage loads only for the plan's own text (identify prints no plan)
    from ..analysis.planning import PosePlan


def tracker_to_base_mm_deg(result: IdentificationResult) -> dict | None:
    """The identified tracker-to-base transform: xyz_mm, rpy_deg (URDF) and their std; None for base-frame data."""
    std = result.transform_tracker_to_base_std()
    if std is None:
        return None
    transform = result.transform_tracker_to_base
    return {
        "xyz_mm": [float(v * MM_PER_M) for v in transform[:3, 3]],
        "rpy_deg": [float(v * DEG_PER_RAD) for v in matrix_to_rpy(transform[:3, :3])],
        "xyz_std_mm": [float(v * MM_PER_M) for v in std[:3]],
        "rpy_std_deg": [float(v * DEG_PER_RAD) for v in std[3:]],
        "maps": TRACKER_TO_BASE,
    }


def identifiability_text(result: IdentificationResult) -> str:
    """The rank, the held parameters, the unseparable directions, the convergence and the RMSE, and warnings."""
    held = ", ".join(result.held) or "none"
    lines = [
        f"Identifiability: rank r = {result.rank} of P = {len(result.parameters)} parameters; held at nominal: "
        f"{held}; condition number {result.condition_number:.3g} (scaled Jacobian)"
    ]
    lines += [f"  not separable (mm, deg): {direction.format()}" for direction in result.unidentifiable]
    state = (
        f"converged in {result.iterations} iterations"
        if result.converged
        else f"NOT converged after {result.iterations} iterations ({result.stop_reason.value})"
    )
    if result.start_stride > 1:
        state += f", started at the fit of 1 pose in {result.start_stride}"
    lines.append(
        f"Identification ({result.method}, {result.loss} loss): {state}; comprehensive RMSE on the "
        f"{len(result.pose_ids)} identification poses {result.before.total.rmse * MM_PER_M:.3f} -> "
        f"{result.after.total.rmse * MM_PER_M:.3f} mm"
    )
    lines += orientation_lines(result) + thermal_lines(result)
    lines += [f"WARNING: {warning}" for warning in result.warnings]
    return "\n".join(lines)


def orientation_lines(result: IdentificationResult) -> list[str]:
    """A 6-DoF probe's rotation RMSE before -> after [deg] and its rotation in the flange; [] without them."""
    figures = orientation_mm_deg(result)
    if figures is None:
        return []
    rpy = ", ".join(f"{v:.4f}" for v in figures["probe_rpy_deg"])
    return [
        f"6-DoF probe: orientation RMSE on the {figures['n_poses']} oriented poses {figures['rmse_before_deg']:.4f} "
        f"-> {figures['rmse_after_deg']:.4f} deg; probe rotation in the flange rpy ({rpy}) deg"
    ]


def orientation_mm_deg(result: IdentificationResult) -> dict | None:
    """A 6-DoF fit's orientation figures [deg]: poses, RMSE before and after, the probe's rotation in the flange
    (URDF rpy) and the rotations' RMS in their sigma_deg; None without rotations (``identify --json``)."""
    if result.orientation_residuals_after is None:
        return None
    before, after = result.orientation_residuals_before, result.orientation_residuals_after
    seen = np.all(np.isfinite(after), axis=1)

    def rmse_deg(residuals: np.ndarray) -> float:
        return float(np.sqrt(np.mean(np.sum(residuals[seen] ** 2, axis=1))) * DEG_PER_RAD)

    return {
        "n_poses": int(seen.sum()),
        "rmse_before_deg": rmse_deg(before),
        "rmse_after_deg": rmse_deg(after),
        "probe_rpy_deg": [float(v * DEG_PER_RAD) for v in matrix_to_rpy(result.probe_rotation)],
        "sigma_ratio": result.rotation_sigma_ratio,
    }


def thermal_lines(result: IdentificationResult) -> list[str]:
    """The thermal group's reference temperature [deg C]; [] without thermal parameters."""
    figures = thermal_mm_deg(result)
    if figures is None:
        return []
    return [
        f"Thermal drift: the other errors hold at the reference temperature {figures['reference_temperature_c']:.2f} "
        "deg C (thermal.reference_temperature_c in calibration.yaml)"
    ]


def thermal_mm_deg(result: IdentificationResult) -> dict | None:
    """``{"reference_temperature_c": T_ref}`` [deg C] of a fit with thermal parameters, else None."""
    reference = result.reference_temperature_c
    return None if reference is None else {"reference_temperature_c": float(reference)}


def orientation_score_text(score: OrientationScore) -> str:
    """A 6-DoF probe's rotation RMSE on the oriented poses, before -> after [deg] (what ``validate`` prints)."""
    return (
        f"6-DoF probe: orientation RMSE on the {score.n_poses} oriented poses {score.rmse_before * DEG_PER_RAD:.4f} "
        f"-> {score.rmse_after * DEG_PER_RAD:.4f} deg (before: the nominal chain with the calibration's probe "
        "rotation and registration)"
    )


def held_explanation(result: IdentificationResult, n_joints: int) -> list[str]:
    """Plain words for the unidentifiable directions the rank analysis found (the demo's)."""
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


def parameters_text(result: IdentificationResult) -> str:
    """The parameter table: value, std, unit and status of each parameter, between blank lines."""
    width = max(4, *(len(p.display_unit) for p in result.parameters))
    lines = [f"\nParameter      value        std  {'unit':<{width}}  status"]
    for i, p in enumerate(result.parameters):
        f, unit = p.to_display, p.display_unit
        if p.name in result.identified:
            value, std = result.values[i] * f, result.std[i] * f
            lines.append(f"{p.name:<10} {value:>9.4f} {std:>10.4f}  {unit:<{width}}  identified")
        else:
            lines.append(f"{p.name:<10} {'0':>9} {'-':>10}  {unit:<{width}}  held at nominal")
    return "\n".join([*lines, ""])


def _with_std(values, stds, digits: int) -> str:
    return ", ".join(f"{v:.{digits}f} ± {s:.{digits}f}" for v, s in zip(values, stds, strict=True))


def measurement_model_text(result: IdentificationResult, offsets_source: str, payload_com=None) -> str:
    """Tracker transform, sphere offsets, joint compliances and an identified payload centre of mass [m]
    (relative to ``payload_com``, shape (3,)), each with its one-sigma; ends with a blank line."""
    lines = []
    transform = tracker_to_base_mm_deg(result)
    if transform:
        lines.append(
            "tracker-to-base transform (identified; p_base = R p_tracker + t):\n"
            f"  xyz ({_with_std(transform['xyz_mm'], transform['xyz_std_mm'], 3)}) mm\n"
            f"  rpy ({_with_std(transform['rpy_deg'], transform['rpy_std_deg'], 5)}) deg"
        )
    identified = any(name.startswith("target") for name in result.identified)
    if identified:
        state = "identified" if offsets_source.startswith("not given") else f"identified, starting {offsets_source}"
    else:
        state = f"given, {offsets_source}"
    lines.append(f"target offsets in the flange frame ({state}):")
    std = result.target_offsets_std() * MM_PER_M
    for s, row in enumerate(np.asarray(result.target_offsets) * MM_PER_M):
        text = _with_std(row, std[s], 3) if identified else ", ".join(f"{v:.3f}" for v in row)
        lines.append(f"  sphere {s + 1}: ({text}) mm")
    for k, p in enumerate(result.parameters):
        if p.group == COMPLIANCE and p.name in result.identified:
            lines.append(_compliance_line(p.name, float(result.values[k]), float(result.std[k])))
    return "\n".join([*lines, *_payload_com_lines(result, payload_com), ""])


def _compliance_line(name: str, c: float, sigma: float) -> str:
    """``joint compliance c2 = <c> ± <sigma> rad/(N m)``, and the stiffness 1/c only when c is above 0 by two sigma.

    Args:
        name: The parameter (``c2``).
        c, sigma: Its value and standard deviation [rad/(N m)].
    """
    if c > 2.0 * sigma:
        stiffness = f"; stiffness {1e-6 / c:.3g} MN m/rad"
    else:  # 1/c of a compliance the data do not resolve from 0 (or a negative one) is no stiffness
        stiffness = "; no stiffness: c is not above 0 by two sigma"
    return f"joint compliance {name} = {c:.4g} ± {sigma:.2g} rad/(N m){stiffness}"


def _payload_com_lines(result: IdentificationResult, payload_com) -> list[str]:
    """The payload centre of mass the gravity joints imply, and their compliance, each with its one-sigma."""
    from ..identification.deflection import combined_payload_com, payload_com_estimates

    estimates = payload_com_estimates(
        result.parameters,
        result.values,
        result.identified,
        result.covariance,
        np.zeros(3) if payload_com is None else payload_com,
    )
    lines = []
    for joint, (com, std) in estimates.items():
        k = result.parameters.index(f"g{joint}_pm")
        lines.append(
            f"payload centre of mass from joint {joint}: ({_with_std(com * MM_PER_M, std * MM_PER_M, 2)}) mm "
            f"in the flange frame; compliance c{joint} = {result.values[k]:.4g} ± {result.std[k]:.2g} rad/(N m)"
        )
    if len(estimates) > 1:
        com, std = combined_payload_com(estimates)
        lines.append(f"payload centre of mass, joints combined: ({_with_std(com * MM_PER_M, std * MM_PER_M, 2)}) mm")
    return lines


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


def outliers_comment_line(result: IdentificationResult, outliers: tuple[str, ...]) -> str:
    """For simulated data: the flagged poses against the ``# outliers`` comment's."""
    truth = set(outliers)
    flagged = {pid for pid, _ in result.outliers}
    found, missed, extra = truth & flagged, sorted(truth - flagged), sorted(flagged - truth)
    return (
        f"  the data's '# outliers' comment names {len(truth)}: {len(found)} flagged"
        + (f", missed {', '.join(missed)}" if missed else "")
        + (f"; flagged but not in the comment: {', '.join(extra)}" if extra else "")
    )


def comparison_line(where: str, comparison: Comparison) -> str:
    """The previous against the updated calibration on ``where`` (an update's)."""
    before, after = comparison.previous.total, comparison.updated.total
    return (
        f"on {where}: comprehensive RMSE previous {before.rmse * MM_PER_M:.4f} -> "
        f"updated {after.rmse * MM_PER_M:.4f} mm, max {before.max * MM_PER_M:.4f} -> {after.max * MM_PER_M:.4f} mm"
    )


def plan_scores_text(plan: PosePlan, random_scores: dict[str, float]) -> str:
    """The planned poses' scores against a random draw of the same size from the same pool."""
    rows = [
        ("D index, log det(J^T J)", f"{plan.log_det:.2f}", f"{random_scores['log_det']:.2f}"),
        ("O1 index", f"{plan.o1:.4f}", f"{random_scores['o1']:.4f}"),
        ("condition number", f"{plan.condition_number:.2f}", f"{random_scores['condition_number']:.2f}"),
        ("predicted RMSE/axis [mm]", f"{plan.predicted_rmse / MM:.5f}", f"{random_scores['predicted_rmse'] / MM:.5f}"),
        ("least flange dexterity", f"{plan.dexterity:.3f}", f"{random_scores['dexterity']:.3f}"),
    ]
    lines = [f"{'':<26}{'planned':>10}  {'random (same pool and size)':>28}"]
    lines += [f"{label:<26}{planned:>10}  {random:>28}" for label, planned, random in rows]
    return "\n".join(lines)


def metric_tables_text(before: Metrics, after: Metrics, where: str) -> str:
    """The paper's Tables 6 and 7 on ``where`` (Eq. (14)'s improvement)."""
    lines = [f"Table 6. Errors on {where}, before and after calibration", format_table6(before, after)]
    lines.append(f"Table 7. Accuracy metrics on {where} and improvement eta, Eq. (14)")
    try:
        lines.append(format_table7(before, after))
    except ValueError as err:  # a statistic is 0 before calibration
        lines.append(f"(not available: {err})\n")
    return "\n".join(lines)


def validation_rmse_line(measured_m: float, predicted_m: float | None) -> str:
    """Measured against predicted comprehensive RMSE on the validation poses."""
    if predicted_m is None:
        return f"validation RMSE: measured {measured_m * MM_PER_M:.4f} mm (no prediction)"
    return (
        f"validation RMSE: measured {measured_m * MM_PER_M:.4f} mm, predicted {predicted_m * MM_PER_M:.4f} mm "
        "(from the parameter covariance and the tracker sigma)"
    )


def _candidate_line(candidate: Candidate) -> str:
    """One row of the candidates' table."""
    rmse = f"{'failed':>21s}"
    if np.isfinite(candidate.cv_rmse):
        rmse = f"{candidate.cv_rmse * MM_PER_M:12.4f} ± {candidate.cv_rmse_se * MM_PER_M:.4f}"
    tail = f"  ({candidate.failure})" if candidate.failure else ""
    return f"  {candidate.name:44s} {len(candidate.parameters):10d} {rmse}{tail}"


def model_choice_text(choice: ModelChoice, warning: str, n_poses: int) -> str:
    """The candidates with their CV RMSE, the chosen one, the predicted accuracy and any extrapolation warning."""
    lines = [
        f"Model choice: {len(choice.folds)}-fold cross-validation on the {n_poses} identification poses "
        f"(whole poses, seed {choice.seed})"
    ]
    if choice.sweeps:
        joints = ", ".join(str(j) for j in sorted({s.joint for s in choice.sweeps}))
        how = "each dealt over all folds" if choice.stratified else "not stratified"
        lines.append(f"  {len(choice.sweeps)} single-joint sweeps found (joints {joints}), {how}")
    lines.append(f"  {'candidate':44s} {'parameters':>10s} {'CV RMSE ± se (mm)':>21s}")
    for k, candidate in enumerate(choice.candidates):
        lines.append(_candidate_line(candidate) + ("  <- chosen" if k == choice.chosen else ""))
    families = [c.name for c in choice.candidates if ", forward subset" not in c.name]
    missing = [f for f in families if f"{f}, forward subset" not in {c.name for c in choice.candidates}]
    if missing:
        lines.append(
            f"  (not listed: the forward subset of {', '.join(missing)}: the columns of a model above, or no fit)"
        )
    lines.append(
        f"  chosen: {choice.best.name} ({len(choice.best.parameters)} parameters, the fewest within one standard "
        f"error of the lowest CV RMSE); predicted hold-out RMSE "
        f"{choice.predicted_rmse * MM_PER_M:.4f} mm (its CV RMSE)"
    )
    if warning:
        lines.append(f"  warning: {warning}")
    return "\n".join([*lines, ""])


def cross_validation_line(measured_m: float, choice: ModelChoice) -> str:
    """Measured validation RMSE against the cross-validation estimate."""
    predicted = choice.predicted_rmse
    return (
        f"validation RMSE against the cross-validation estimate: measured {measured_m * MM_PER_M:.4f} mm, "
        f"predicted {predicted * MM_PER_M:.4f} mm ({100 * (predicted / measured_m - 1):+.0f} %)"
    )


__all__ = [
    "comparison_line",
    "cross_validation_line",
    "deflection_text",
    "held_explanation",
    "identifiability_text",
    "measurement_model_text",
    "metric_tables_text",
    "model_choice_text",
    "outlier_line",
    "outliers_comment_line",
    "parameters_text",
    "plan_scores_text",
    "tracker_to_base_mm_deg",
    "validation_rmse_line",
]


def deflection_text(calibration: Calibration) -> str:
    """``c2 = 5e-08, c3 = 1e-07 rad/(N m); gravity of joints 2, 3; scale s1, s2`` for what moves the joints."""
    parts = []
    if calibration.compliance:
        parts.append(", ".join(f"c{j} = {c:.4g}" for j, c in sorted(calibration.compliance.items())) + " rad/(N m)")
    parameters = calibration.joint_parameters[0]
    gravity = sorted({p.index for p in parameters if p.group == GRAVITY})
    if gravity:
        parts.append(f"gravity of joint{'s' * (len(gravity) > 1)} {', '.join(str(j) for j in gravity)}")
    scale = [p.name for p in parameters if p.group == SCALE]
    if scale:
        parts.append(f"scale {', '.join(scale)}")
    harmonic = [p.name for p in parameters if p.group == HARMONIC]
    if harmonic:
        parts.append(f"harmonic {', '.join(harmonic)}")
    return "; ".join(parts)
