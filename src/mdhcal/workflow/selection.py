"""Choosing the model by cross-validation: the candidate models of a run, the choice, its record and warning.

The families come from :func:`mdhcal.identification.cross_validation.model_families`;
this module only decides their columns for the run's robot and data: the
geometric columns of the default problem (MD-H errors, registration, sphere
offsets), gravity on the given gravity joints (default: every joint whose axis
is more than 1 deg from gravity in most identification poses,
:func:`~mdhcal.identification.cross_validation.gravity_joints`), the scale
of every joint, and the harmonic errors of every revolute joint (beside the
offsets alone, and beside the offsets and gravity). Forward selection then keeps
only the gravity, scale and harmonic columns that lower the CV RMSE.
"""

from __future__ import annotations

from collections.abc import Callable

from ..calibration.records import CrossValidationRecord
from ..exceptions import IdentificationError
from ..identification.cross_validation import Candidate, ModelChoice, choose_model, gravity_joints, model_families
from ..identification.options import IdentificationOptions
from ..identification.parameters import DEFLECTION_GROUPS, GRAVITY, HARMONIC, SCALE, ParameterSet
from ..identification.problem import build_identification_problem
from ..identification.thermal import thermal_family, thermal_reference
from ..measurements import MeasurementSet
from ..model.mdh import MdhTable
from ..model.robot import MdhRobot
from ..units import PER_SI

DEFAULT_FOLDS = 5
DEFAULT_SEED = 0
_SHOWN_EXTRAPOLATIONS = 3


def choose_parameters(
    nominal: MdhRobot,
    ident: MeasurementSet,
    options: IdentificationOptions,
    *,
    gravity: tuple[int, ...] = (),
    n_folds: int = DEFAULT_FOLDS,
    seed: int = DEFAULT_SEED,
    progress: Callable[[Candidate], None] | None = None,
) -> ModelChoice:
    """Cross-validate the families of this robot and data on the identification rows.

    Args:
        nominal: The nominal model.
        ident: The identification rows.
        options: The problem's options (their deflection groups are replaced by the families').
        gravity: The gravity family's joints; default :func:`gravity_joints` of the poses.
        n_folds: Folds of whole poses.
        seed: Seed of the folds.
        progress: Called with each candidate when it is scored.

    Raises:
        IdentificationError: when no candidate can be cross-validated.
    """
    plain = options.rigid().but(reference_temperature_c=thermal_reference(ident, options.reference_temperature_c))
    geometric = ParameterSet(
        tuple(
            p
            for p in build_identification_problem(nominal, ident, None, plain).parameters
            if p.group not in DEFLECTION_GROUPS
        )
    )
    joints = tuple(j for j in (gravity or gravity_joints(nominal, ident.q)) if j <= nominal.nq)
    revolute = tuple(j for j, link in enumerate(nominal.table.links, 1) if not link.is_prismatic)
    families = model_families(
        gravity=_group(nominal, ident, plain.but(gravity=joints), GRAVITY) if joints else None,
        scale=_group(nominal, ident, plain.but(scale=tuple(range(1, nominal.nq + 1))), SCALE),
        thermal=thermal_family(nominal.table, ident),
        harmonic=_group(nominal, ident, plain.but(harmonic=revolute), HARMONIC) if revolute else None,
        gravity_harmonic=(
            _group(nominal, ident, plain.but(gravity=joints, harmonic=revolute), HARMONIC)
            if joints and revolute
            else None
        ),
    )
    return choose_model(
        nominal, ident, geometric, families, n_folds=n_folds, seed=seed, progress=progress, **plain.as_keywords()
    )


def _group(nominal: MdhRobot, ident: MeasurementSet, options: IdentificationOptions, group: str) -> ParameterSet:
    """The columns of ``group`` the default problem with ``options`` holds."""
    try:
        return build_identification_problem(nominal, ident, None, options).parameters.group(group)
    except IdentificationError:
        return ParameterSet(())


def _joint_amount(table: MdhTable, joint: int, value: float) -> str:
    unit = table.links[joint - 1].unit
    return f"{value * PER_SI[unit]:.1f} {unit}"


def extrapolation_text(choice: ModelChoice, table: MdhTable, pose_ids: tuple[str, ...]) -> str:
    """The plain warning when the CV estimate rests on extrapolation, else ''."""
    if not choice.rests_on_extrapolation:
        return ""
    names = table.joint_names
    parts = []
    if choice.extrapolations:
        poses = sorted({e.pose for e in choice.extrapolations})
        worst = [
            f"pose {pose_ids[e.pose]} (fold {e.fold + 1}) {_joint_amount(table, e.joint, e.beyond)} beyond the "
            f"range of {names[e.joint - 1]} ({100 * e.fraction:.0f} % of its range)"
            for e in choice.extrapolations[:_SHOWN_EXTRAPOLATIONS]
        ]
        parts.append(
            f"{len(poses)} of {len(pose_ids)} held-out poses lie outside the joint ranges of the poses "
            f"their fit saw; worst: {'; '.join(worst)}"
        )
    for sweep in choice.lonely_sweeps:
        parts.append(
            f"the sweep of {names[sweep.joint - 1]} (poses {pose_ids[sweep.poses[0]]} to "
            f"{pose_ids[sweep.poses[-1]]}) lies wholly in one fold"
        )
    return (
        "the CV estimate rests on extrapolation: " + "; ".join(parts) + ". Poses beyond the identification poses' "
        "joint ranges may be predicted worse than the estimate says."
    )


def choice_record(choice: ModelChoice, warning: str) -> CrossValidationRecord:
    """What the calibration file keeps of the choice."""
    return CrossValidationRecord(
        n_folds=len(choice.folds),
        seed=choice.seed,
        chosen=choice.best.name,
        predicted_rmse=choice.predicted_rmse,
        candidates=tuple((c.name, len(c.parameters), c.cv_rmse) for c in choice.candidates),
        extrapolation=warning,
    )
