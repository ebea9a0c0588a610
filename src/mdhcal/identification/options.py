"""The options of an identification problem: one frozen type instead of keyword dicts.

:class:`IdentificationOptions` holds what :func:`~mdhcal.identification.problem.build_identification_problem`
needs besides the model, the data and the columns; :func:`check_joints` is the
check every joint option passes where the problem is built (a joint that exists,
named once, of the type its model needs).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from ..exceptions import OptionsError
from ..model.compliance import DEFAULT_PAYLOAD_COM
from ..model.mdh import MdhTable

Array = npt.NDArray[np.float64]

DEFAULT_SIGMA = 1e-5  # [m] laser tracker, +-0.01 mm


@dataclass(frozen=True, eq=False)
class IdentificationOptions:
    """How to build an identification problem (SI).

    Attributes:
        target_offsets: Known (or starting) sphere offsets in the flange [m], shape (S, 3), or None.
        identify_targets: Identify the sphere offsets; None: when none are given and the data
            have several spheres or are in the tracker frame.
        frame: ``base`` or ``tracker``; None: the measurement set's frame.
        prior: Prior std of kinematic errors per SI unit (``{"m": .., "rad": ..}``); ``{}``
            switches the prior off; None: the package's.
        default_sigma: Measurement std [m] where the data give none.
        compliance: 1-based joints whose compliance joins the default columns.
        payload_com: Payload centre of mass in the flange frame [m], shape (3,).
        torques: Gravity torques per pose [N m], shape (M, n), or None (from the model).
        gravity: 1-based joints whose gravity deflection (without masses) joins the default columns.
        identify_payload_com: With ``gravity`` and varying payloads: identify the payload's centre of mass.
        scale: 1-based joints whose transmission error joins the default columns.
        reference_temperature_c: The thermal group's reference temperature [deg C]; None: the mean
            of the data's temperatures (:mod:`.thermal`).
        harmonic: 1-based revolute joints whose harmonic errors (:mod:`.harmonic`) join the default columns.
    """

    target_offsets: npt.ArrayLike | None = None
    identify_targets: bool | None = None
    frame: str | None = None
    prior: dict[str, float] | None = None
    default_sigma: float = DEFAULT_SIGMA
    compliance: tuple[int, ...] = ()
    payload_com: npt.ArrayLike = DEFAULT_PAYLOAD_COM
    torques: npt.ArrayLike | None = None
    gravity: tuple[int, ...] = ()
    identify_payload_com: bool = True
    scale: tuple[int, ...] = ()
    reference_temperature_c: float | None = None
    harmonic: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        for name in ("compliance", "gravity", "scale", "harmonic"):
            object.__setattr__(self, name, tuple(int(j) for j in getattr(self, name)))

    def but(self, **changes: object) -> IdentificationOptions:
        """These options with ``changes`` (field -> value)."""
        return replace(self, **changes)

    def rigid(self) -> IdentificationOptions:
        """These options without deflection groups (no compliance, gravity, scale or harmonic errors)."""
        return replace(self, compliance=(), gravity=(), scale=(), harmonic=())

    def as_keywords(self) -> dict[str, object]:
        """The options as keywords of :func:`~mdhcal.identification.problem.build_identification_problem`."""
        return {name: getattr(self, name) for name in self.__dataclass_fields__}


def as_options(options: IdentificationOptions | None, keywords: dict[str, object]) -> IdentificationOptions:
    """``options`` (default: the defaults) with the keyword overrides ``keywords``.

    Raises:
        TypeError: on a keyword that is no option.
    """
    base = IdentificationOptions() if options is None else options
    return replace(base, **keywords) if keywords else base


def check_joints(joints: Sequence[int], table: MdhTable, option: str) -> tuple[int, ...]:
    """1-based joint numbers, each once and within the model.

    Raises:
        OptionsError: naming ``option``.
    """
    joints = tuple(int(j) for j in joints)
    n_joints = table.n_joints
    bad = [j for j in joints if not 1 <= j <= n_joints]
    if bad:
        raise OptionsError(option, f"joint {bad[0]} does not exist (the model has joints 1..{n_joints})")
    if len(set(joints)) != len(joints):
        raise OptionsError(option, "a joint is named twice")
    return joints


def check_joint_options(options: IdentificationOptions, table: MdhTable) -> None:
    """The joint options fit the model: joints that exist, each deflection once, gravity on revolute joints.

    Raises:
        OptionsError: naming the option.
    """
    compliance = check_joints(options.compliance, table, "compliance")
    gravity = check_joints(options.gravity, table, "gravity")
    check_joints(options.scale, table, "scale")
    harmonic = check_joints(options.harmonic, table, "harmonic")
    prismatic = [j for j in harmonic if table.links[j - 1].is_prismatic]
    if prismatic:
        raise OptionsError("harmonic", f"joint {prismatic[0]} is prismatic: harmonic errors are of an angle")
    both = sorted(set(gravity) & set(compliance))
    if both:
        raise OptionsError("gravity", f"joint {both[0]} is also in {{compliance}}: give each joint's deflection once")
    prismatic = [j for j in gravity if table.links[j - 1].is_prismatic]
    if prismatic:
        j = prismatic[0]
        raise OptionsError(
            "gravity",
            f"joint {j} ({table.joint_names[j - 1]}) is prismatic: the gravity model is "
            "for revolute joints (an angle per torque): leave it out",
        )
