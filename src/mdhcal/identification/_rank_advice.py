"""What can be done with data whose rank is far below the model's: the parameters to drop for a model these
data identify, built from the directions they cannot see.

Each unseen direction needs one parameter dropped (held at nominal); any set of parameters whose rows of
the null-space basis are independent will do. The fit holds the ones its pivoting picks (often kinematic
errors such as dtheta3); the advice picks, where the directions allow, the columns a family added (gravity,
scale, compliance) first, then the kinematic errors the fit held, then the other kinematic ones, and the
tracker registration and sphere offsets last: the model the data support keeps the paper's MD-H errors.
"""

from __future__ import annotations

from collections import Counter
from typing import Protocol

import numpy as np

from .identifiability import UnidentifiableDirection
from .parameters import DEFLECTION_GROUPS, KINEMATIC, ParameterSet

_INDEPENDENT_RTOL = 1e-8  # a candidate's residual, relative to its norm, above which it adds a direction


class Unseen(Protocol):
    """What the advice needs of a result (:class:`~mdhcal.identification.result.IdentificationResult` has it)."""

    parameters: ParameterSet
    held: tuple[str, ...]
    unidentifiable: tuple[UnidentifiableDirection, ...]


def parameters_to_drop(result: Unseen) -> tuple[str, ...]:
    """One parameter per direction the data cannot see, such that the others are identifiable, in the
    parameter order; the preference of the module docstring. () when every direction is seen."""
    names = result.parameters.names
    if not result.unidentifiable:
        return ()
    basis = np.array([d.vector(names) for d in result.unidentifiable])  # (k, P), SI
    norms = np.linalg.norm(basis, axis=0)
    columns = basis / np.where(norms > 0.0, norms, 1.0)  # independence does not depend on the column scale
    chosen: list[int] = []
    span = np.zeros((len(basis), 0))
    for i in _preference(result):
        if norms[i] == 0.0:
            continue
        residual = columns[:, i] - span @ (span.T @ columns[:, i])
        size = np.linalg.norm(residual)
        if size > _INDEPENDENT_RTOL:
            chosen.append(i)
            span = np.column_stack([span, residual / size])
            if len(chosen) == len(basis):
                break
    return tuple(names[i] for i in sorted(chosen))


def _preference(result: Unseen) -> list[int]:
    """Parameter indices, the first to drop first."""
    held = set(result.held)

    def rank(k: int) -> tuple[int, int, int]:
        parameter = result.parameters.parameters[k]
        family = 0 if parameter.group in DEFLECTION_GROUPS else 1 if parameter.group == KINEMATIC else 2
        return family, 0 if parameter.name in held else 1, k

    return sorted(range(len(result.parameters)), key=rank)


def drop_text(result: Unseen, drop: tuple[str, ...]) -> str:
    """``dtheta3 +10 more, 8 of 26 gravity``: the parameters ``drop``, short."""
    groups = {p.name: p.group for p in result.parameters}
    own = [n for n in drop if groups[n] not in DEFLECTION_GROUPS]
    counts = Counter(groups[n] for n in drop if groups[n] in DEFLECTION_GROUPS)
    totals = Counter(p.group for p in result.parameters)
    parts = [own[0] + (f" +{len(own) - 1} more" if len(own) > 1 else "")] if own else []
    parts += [f"{count} of {totals[group]} {group}" for group, count in counts.items()]
    return ", ".join(parts)


__all__ = ["drop_text", "parameters_to_drop"]
