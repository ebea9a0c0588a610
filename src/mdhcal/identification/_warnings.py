"""The softer remarks on an identification: what a user must know before trusting it (:mod:`.trust` has the
findings that make a result an error)."""

from __future__ import annotations

from ._noise import noise_warning
from .orientation import rotation_note
from .parameters import KINEMATIC
from .trust import (
    _LISTED,
    BAD_ROW,
    ILL_CONDITIONED,
    RANK_DEFICIENT,
    RESIDUALS_ABOVE_SIGMA,
    WEAK_STD_DISPLAY,
    Finding,
    Judged,
    rank_text,
)


def result_warnings(result: Judged, problems: tuple[Finding, ...]) -> tuple[str, ...]:
    """What a user must know before trusting ``result``: its ``problems`` first, then softer remarks."""
    out = [f"not trustworthy: {p.message}" for p in problems]
    codes = {p.code for p in problems}
    below_generic = result.generic_rank is not None and result.rank < result.generic_rank  # more than structural
    if getattr(result, "prior_holds_unseen", False) and below_generic and RANK_DEFICIENT not in codes:
        out.append(held_note(result))
    elif RANK_DEFICIENT not in codes and below_generic:
        out.append(f"{rank_text(result)}: predictions away from the measured poses can be worse than the nominal model")
    if result.condition_number > ILL_CONDITIONED:
        out.append(
            f"ill-conditioned (condition number {result.condition_number:.3g} > {ILL_CONDITIONED:g}): the poses do "
            "not spread over the workspace, so predictions away from them can be worse than the nominal model; "
            "measure more, better spread poses (pose planning chooses them)"
        )
    weak = []
    for name in result.identified:
        k = result.parameters.index(name)
        parameter = result.parameters.parameters[k]
        std = result.std[k]
        significant = std <= abs(result.values[k]) or std * parameter.to_display <= WEAK_STD_DISPLAY
        if parameter.group == KINEMATIC and not significant:
            weak.append(name)
    if len(weak) > len(result.identified) // 4:
        out.append(
            f"{len(weak)} parameters are not significant (std above their value and above 0.01 mm/deg): "
            f"{', '.join(weak)}"
        )
    if result.sigma_ratio > 5.0 and result.loss == "linear" and not codes & {RESIDUALS_ABOVE_SIGMA, BAD_ROW}:
        out.append(
            f"the residuals are {result.sigma_ratio:.1f} times the stated measurement sigma: the model "
            "misses an effect (compliance, thermal, a wrong target offset) or the sigma is too small"
            + rotation_note(result)
        )
    if result.noise_scale < 1.0:
        out.append(noise_warning(result.sigma_ratio, result.noise_scale))
    return tuple(out)


def held_note(result: Judged) -> str:
    """An update's note on the parameters its poses cannot see: they keep their previous value."""
    held = list(result.held)
    names = ", ".join(held[:_LISTED]) + (f", +{len(held) - _LISTED} more" if len(held) > _LISTED else "")
    return (
        f"{rank_text(result)}: the new poses cannot see {len(held)} parameters ({names}); they keep their "
        "previous value, which moves no measured point of these poses"
    )
