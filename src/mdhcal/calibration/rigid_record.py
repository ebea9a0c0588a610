"""What a URDF carries for a calibration whose model moves the joints: the rigid equivalent's record.

A URDF has no place for joint deflection (compliance, gravity without masses)
or joint scale errors. For such a calibration, ``corrected.urdf`` holds one
rigid MD-H geometry: the rigid equivalent of the full model at one payload
over one region of joint space (:mod:`mdhcal.calibration.rigid_equivalent`),
or, where cross-validation says a URDF-only tool predicts better with it, the
geometric-only fit of the same data. This record says which one, for what
payload and region, and what accuracy a URDF-only tool gets from it.
A rigid model cannot follow a configuration-dependent sag: the figures say how
far it stays from the full model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .._arrays import read_only
from ..identification.parameters import HARMONIC, ParameterSet, apply_errors
from ..model.mdh import MdhTable
from ..units import MM_PER_M

Array = npt.NDArray[np.float64]

RIGID_EQUIVALENT = "rigid equivalent"
GEOMETRIC_FIT = "geometric fit"
URDF_MODELS = (RIGID_EQUIVALENT, GEOMETRIC_FIT)
IDENTIFICATION_POSES = "identification poses"
SAG_NOTE = "a rigid model cannot follow a configuration-dependent sag"
HARMONIC_NOTE = "or a harmonic joint error, periodic in each joint's angle"
ORIENTATION_LENGTH = 0.1
"""[m]: an orientation error of 1 mrad counts as 0.1 mm, the error it makes 100 mm from the flange."""


@dataclass(frozen=True, eq=False)
class JointRegion:
    """A box of joint space: the joint ranges of the identification poses (or of a working set).

    Attributes:
        q_min: Lower joint values [rad, m], shape (n,).
        q_max: Upper joint values [rad, m], shape (n,).
        source: Where it comes from: ``identification poses`` or the working file.
    """

    q_min: Array
    q_max: Array
    source: str = IDENTIFICATION_POSES

    def __post_init__(self) -> None:
        object.__setattr__(self, "q_min", read_only(self.q_min).reshape(-1))
        object.__setattr__(self, "q_max", read_only(self.q_max).reshape(-1))
        if self.q_min.shape != self.q_max.shape or np.any(self.q_max < self.q_min):
            raise ValueError("a joint region needs q_min <= q_max, one of each per joint")

    @classmethod
    def of(cls, q: npt.ArrayLike, source: str = IDENTIFICATION_POSES) -> JointRegion:
        """The joint ranges of configurations ``q`` [rad, m], shape (M, n)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        return cls(q.min(axis=0), q.max(axis=0), source)

    def sample(self, n: int, seed: int = 0) -> Array:
        """``n`` configurations drawn uniformly in the box [rad, m], shape (n, joints); seeded, reproducible."""
        rng = np.random.default_rng(seed)
        return self.q_min + rng.random((n, len(self.q_min))) * (self.q_max - self.q_min)


@dataclass(frozen=True, eq=False)
class RigidEquivalent:
    """The rigid geometry a URDF carries for a calibration, and what a URDF-only tool gets from it.

    Attributes:
        parameters: The kinematic errors of the rigid table, in order.
        values: Their values on the nominal table [m, rad], shape (P,).
        payload_kg: The payload the geometry is for [kg].
        region: Where in joint space it was fitted (its dense sample).
        rmse: Against the full model over that sample, at the measured points [m] (Eq. (13)).
        validation_rmse: Measured on the validation rows at this payload [m], or None.
        model: ``rigid equivalent`` or ``geometric fit`` (the geometric-only fit of the same data).
        reason: Why this model is the URDF (the cross-validation's figures), or ''.
        n_sample: Configurations fitted on: the region's sample, or the working set's own.
    """

    parameters: ParameterSet
    values: Array
    payload_kg: float
    region: JointRegion
    rmse: float
    validation_rmse: float | None = None
    model: str = RIGID_EQUIVALENT
    reason: str = ""
    n_sample: int = 0

    def __post_init__(self) -> None:
        array = read_only(self.values).reshape(-1)
        if array.shape != (len(self.parameters),):
            raise ValueError(f"values must have shape ({len(self.parameters)},), got {array.shape}")
        object.__setattr__(self, "values", array)
        if self.model not in URDF_MODELS:
            raise ValueError(f"model must be one of {URDF_MODELS}, got {self.model!r}")

    def table(self, nominal: MdhTable) -> MdhTable:
        """The rigid MD-H table: ``nominal`` plus these errors."""
        return apply_errors(nominal, self.parameters, self.values)


def sag_note(parameters: ParameterSet | None = None) -> str:
    """:data:`SAG_NOTE`, and :data:`HARMONIC_NOTE` after it when the full model's ``parameters`` hold harmonic terms."""
    if parameters is not None and len(parameters.group(HARMONIC)):
        return f"{SAG_NOTE} {HARMONIC_NOTE}"
    return SAG_NOTE


def rigid_description(record: RigidEquivalent, parameters: ParameterSet | None = None) -> str:
    """One sentence: which geometry, for what payload and region, with what accuracy, and the sag caveat.

    Args:
        record: The URDF's geometry.
        parameters: The full model's parameters (the caveat names harmonic joint errors when they are in).
    """
    what = (
        "the rigid equivalent of mdhcal's full model"
        if record.model == RIGID_EQUIVALENT
        else "the geometric-only fit of the same data (cross-validation chose it)"
    )
    sample = (
        f"{record.n_sample} configurations in the joint ranges of the {record.region.source}"
        if record.region.source == IDENTIFICATION_POSES
        else f"the {record.n_sample} {record.region.source}"
    )
    measured = (
        ""
        if record.validation_rmse is None
        else f", {record.validation_rmse * MM_PER_M:.3f} mm on the validation rows at {record.payload_kg:g} kg"
    )
    return (
        f"{what}, at payload {record.payload_kg:g} kg over {sample}: {record.rmse * MM_PER_M:.3f} mm RMSE against the "
        f"full model{measured}; {sag_note(parameters)} (the full model: calibration.yaml's parameters, "
        "mdhcal compensate, the Python API)."
    )


def rigid_urdf_comment(text: str, record: RigidEquivalent | None, parameters: ParameterSet | None = None) -> str:
    """URDF ``text`` with a leading comment saying what it carries (unchanged for ``record`` None).

    ``parameters``: the full model's, as :func:`rigid_description`'s.
    """
    if record is None:
        return text
    comment = "<!-- mdhcal: " + rigid_description(record, parameters).replace("--", "- -") + " -->\n"
    if text.startswith("<?xml"):
        end = text.index("?>") + 2
        return text[:end] + "\n" + comment + text[end:].lstrip("\n")
    return comment + text


__all__ = [
    "GEOMETRIC_FIT",
    "ORIENTATION_LENGTH",
    "RIGID_EQUIVALENT",
    "HARMONIC_NOTE",
    "SAG_NOTE",
    "rigid_description",
    "sag_note",
    "rigid_urdf_comment",
    "URDF_MODELS",
    "JointRegion",
    "RigidEquivalent",
]
