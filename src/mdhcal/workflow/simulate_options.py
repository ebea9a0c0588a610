"""The virtual cell of :func:`mdhcal.simulate`: its options, which of them fit together, and their words.

:class:`SimulateOptions` refuses, when it is made, options that do not fit
together (a thermal truth without temperatures, masses without compliance, a
6-DoF probe on a bending arm, ...), raising :class:`~mdhcal.exceptions.OptionsError`
that names the option's field. :meth:`SimulateOptions.effects` gives the words
the data file's first line and ``mdhcal simulate`` use for the cell effects.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from numbers import Integral
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._text import brief
from ..exceptions import OptionsError
from ..model import MASS_LIMIT_KG
from ..units import DEG_PER_RAD, MAX_DISTANCE, MM, MM_PER_M, target_offset_problem, temperature_problem
from ._inputs import real_array
from .error_sensitivity import DEMO_TARGET_OFFSET_MM

Array = npt.NDArray[np.float64]

# Default sphere centres in the flange frame [mm] for several spheres without given offsets.
DEFAULT_SPHERE_OFFSETS_MM = (
    DEMO_TARGET_OFFSET_MM,
    (-80.0, 50.0, 60.0),
    (30.0, -90.0, 80.0),
    (-60.0, -50.0, 120.0),
    (100.0, 0.0, 40.0),
    (0.0, 100.0, 140.0),
)
DEMO_POSES = 50
DEMO_NOISE_MM = 0.01
ERROR_KEYWORDS = ("table5", "random")
PER_MILLION = 1e-6  # ppm -> 1, urad -> rad
_TEMPERATURES = "(the rows' temperatures)"


@dataclass(frozen=True)
class SimulateOptions:
    """The virtual cell of :func:`mdhcal.simulate`.

    Attributes:
        errors: ``table5`` (the paper's), ``random``, an errors file (YAML or JSON, a path other
            than those words: :func:`mdhcal.simulation.load_errors`), or MD-H error name -> value in mm / deg.
        noise: Tracker noise std per axis [m].
        seed: Seed of errors, poses, noise and cell effects.
        target_offsets: Sphere centres in the flange frame [m], shape (S, 3); None: the first ``spheres`` of
            :data:`DEFAULT_SPHERE_OFFSETS_MM` (the paper's sphere alone by default).
        spheres: The number of target spheres; None: as many as ``target_offsets`` has, else 1.
        split: ``n_poses`` identification then ``n_poses`` validation rows (two pose samples).
        transform_tracker_to_base: Write tracker-frame points through this transform (:func:`tracker_pose`).
        missing: Fraction of sphere observations left empty (every pose keeps one); needs S >= 2.
        n_outliers: Identification poses whose points get a gross error of 1-3 mm.
        payloads_kg: Payloads the poses are spread over, in turn (``payload_kg`` column) [kg].
        compliance: Joint -> c [rad/(N m)]: the arm bends under gravity and payload.
        payload_com: Payload centre of mass in the flange frame [m], shape (3,); needs ``compliance``;
            None: the flange.
        mass_factors: The true link masses are the model's times these (one, or one per link); needs ``compliance``.
        scale: Joint -> transmission error s [1], or s1, s2, ... from joint 1: the arm turns by (1 + s) q
            (a joint at 0 turns true).
        temperature_range_c: Rows at temperatures uniform in (low, high) [deg C] (``temp_c`` column); None: none.
        validation_temperature_c: With ``split``: the validation rows all at this temperature [deg C].
        thermal_lengths: True thermal coefficients of the link lengths, each uniform in (low, high) [1/K].
        thermal_joints: True joint-offset drift rates, each uniform in +-this [rad/K].
        orientation_sigma: A 6-DoF probe: write each pose's rotation with this noise per axis [rad]
            (columns qw..qz, sigma_deg; a rigid arm only); None: points only.
        probe_rotation: The probe's rotation in the flange frame, shape (3, 3) (default the identity).
        harmonic: Harmonic joint errors, name (``h2_s2``) -> value [rad]
            (:mod:`mdhcal.identification.harmonic`): the arm turns by ``q_j + h sin 2q_j``.

    Raises:
        OptionsError: naming the field of an option that does not fit the others.
    """

    errors: str | Path | Mapping[str, float] = "table5"
    noise: float = DEMO_NOISE_MM * MM
    seed: int = 0
    target_offsets: npt.ArrayLike | None = None
    spheres: int | None = None
    split: bool = False
    transform_tracker_to_base: Array | None = None
    missing: float = 0.0
    n_outliers: int = 0
    payloads_kg: Sequence[float] = ()
    compliance: Mapping[int, float] | None = None
    payload_com: Sequence[float] | None = None
    mass_factors: float | Sequence[float] | None = None
    scale: Mapping[int, float] | Sequence[float] | None = None
    temperature_range_c: tuple[float, float] | None = None
    validation_temperature_c: float | None = None
    thermal_lengths: tuple[float, float] | None = None
    thermal_joints: float = 0.0
    orientation_sigma: float | None = None
    probe_rotation: npt.ArrayLike = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    harmonic: Mapping[str, float] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "target_offsets", _sphere_offsets(self.target_offsets, self.spheres))
        for name, reason in (
            ("payload_com", "needs {compliance} (the payload only matters for the deflection)"),
            ("mass_factors", "needs {compliance} (the masses only matter for the deflection)"),
        ):
            if getattr(self, name) is not None and not self.compliance:
                raise OptionsError(name, reason)
        if problem := target_offset_problem(self.target_offsets):
            raise OptionsError("target_offsets", problem)
        _check_bounds(self)
        if self.missing > 0.0 and self.n_spheres < 2:
            raise OptionsError("missing", "needs 2 spheres or more (every pose keeps at least one sphere)")
        if self.orientation_sigma is not None and (
            self.compliance or self.moved_joints or not self.orientation_sigma > 0.0
        ):
            reason = "must be > 0, and the 6-DoF rotations are simulated for a rigid arm (no compliance, no scale)"
            raise OptionsError("orientation_sigma", reason)
        _check_thermal(self)

    @property
    def n_spheres(self) -> int:
        """The number of target spheres (rows of ``target_offsets``)."""
        return len(np.asarray(self.target_offsets, dtype=float).reshape(-1, 3))

    @property
    def scale_by_joint(self) -> dict[int, float]:
        """``scale`` as joint -> s [1] (a sequence's joints counted from 1)."""
        scale = self.scale if self.scale is not None else {}
        return dict(scale) if isinstance(scale, Mapping) else {j + 1: float(s) for j, s in enumerate(scale)}

    @property
    def moved_joints(self) -> dict[int, float]:
        """The joints whose transmission errs: ``scale`` without its zeros."""
        return {j: s for j, s in self.scale_by_joint.items() if s != 0.0}

    def errors_name(self) -> str:
        """How the data file names the errors: ``table5``, ``random``, the errors file's name, or ``given``."""
        if isinstance(self.errors, Mapping):
            return "given"
        return self.errors if self.errors in ERROR_KEYWORDS else Path(self.errors).name

    def effects(self) -> tuple[str, ...]:
        """The cell effects in words, as the data file's first line and ``mdhcal simulate`` print them."""
        words = [f"{self.n_spheres} spheres"] if self.n_spheres > 1 else []
        words += [f"{self.missing:.0%} of the sphere cells empty"] if self.missing else []
        words += ["tracker frame"] if self.transform_tracker_to_base is not None else []
        if self.orientation_sigma is not None:
            words.append(f"6-DoF probe orientation, noise {self.orientation_sigma * DEG_PER_RAD:g} deg")
        words += [f"{self.n_outliers} outlier poses (1-3 mm)"] if self.n_outliers else []
        words += [f"payloads {_listed(self.payloads_kg)} kg"] if len(self.payloads_kg) else []
        if self.compliance:
            words.append(f"joint compliance {compliance_text(self.compliance)} rad/(N m)")
        if self.mass_factors is not None:
            words.append(f"true masses x {_listed(np.atleast_1d(self.mass_factors))}")
        if self.scale_by_joint:
            ppm = _listed([s for _, s in sorted(self.scale_by_joint.items())], 1 / PER_MILLION)
            words.append(f"joint scale errors {ppm} ppm")
        if self.harmonic:
            terms = ", ".join(f"{name} {v / PER_MILLION:g}" for name, v in self.harmonic.items())
            words.append(f"harmonic joint errors {terms} urad")
        return tuple(words) + _thermal_effects(self)


def _sphere_offsets(given: npt.ArrayLike | None, spheres: int | None) -> npt.ArrayLike:
    """The sphere centres [m]: ``given`` (``spheres`` of them, when that is given too), else the first
    ``spheres`` (default 1) of :data:`DEFAULT_SPHERE_OFFSETS_MM`.

    Raises:
        OptionsError: a count that is not the given offsets' (``target_offsets``), or beyond the defaults (``spheres``).
    """
    if spheres is not None and (isinstance(spheres, bool) or not isinstance(spheres, Integral) or spheres < 1):
        raise OptionsError("spheres", f"expected a whole number of spheres >= 1, got {spheres!r}")
    if given is not None:
        n_given = len(real_array("target_offsets", given, "sphere offsets [m] of shape (S, 3)", 3))
        if spheres is not None and spheres != n_given:
            raise OptionsError("target_offsets", f"{{spheres}} {spheres} needs {spheres} offsets, {n_given} given")
        return given
    n = 1 if spheres is None else spheres
    if n > len(DEFAULT_SPHERE_OFFSETS_MM):
        limit = len(DEFAULT_SPHERE_OFFSETS_MM)
        raise OptionsError("spheres", f"more than {limit} spheres need one {{target_offsets}} each")
    return tuple(tuple(v * MM for v in row) for row in DEFAULT_SPHERE_OFFSETS_MM[:n])


def compliance_text(compliance: Mapping[int, float]) -> str:
    """``c2 = 5e-08, c3 = 1e-07``: joint compliances [rad/(N m)] in words."""
    return ", ".join(f"c{j} = {c:g}" for j, c in sorted(compliance.items()))


def _listed(values, factor: float = 1.0) -> str:
    return ", ".join(f"{float(v) * factor:g}" for v in values)


def _thermal_effects(o: SimulateOptions) -> tuple[str, ...]:
    """The words of the rows' temperatures and the true thermal drift."""
    if o.temperature_range_c is None:
        return ()
    low, high = o.temperature_range_c
    words = [f"temperatures {low:g}..{high:g} deg C"]
    if o.validation_temperature_c is not None:
        words[0] += f" (validation at {o.validation_temperature_c:g} deg C)"
    if o.thermal_lengths is not None:
        low, high = (v / PER_MILLION for v in o.thermal_lengths)
        words.append(f"lengths +{low:g}..{high:g} ppm/K")
    if o.thermal_joints:
        words.append(f"joint offsets +-{o.thermal_joints / PER_MILLION:g} urad/K")
    return tuple(words)


MAX_NOISE = 1.0  # [m] a tracker's noise per axis: beyond it the points are no measurement


def _check_bounds(o: SimulateOptions) -> None:
    """Refuse values that would write a file no arm gives: beyond the reader's 10 km, a payload above 100 t."""
    if not 0.0 <= o.noise <= MAX_NOISE:
        raise OptionsError("noise", f"must be within 0 to {MAX_NOISE * MM_PER_M:g} mm, got {o.noise * MM_PER_M:g}")
    payloads = real_array("payloads_kg", o.payloads_kg, "payloads [kg]", 1) if len(o.payloads_kg) else np.zeros(0)
    if not np.all(payloads >= 0.0):  # NaN too
        raise OptionsError("payloads_kg", f"expected payloads >= 0 kg, got {brief(o.payloads_kg)}")
    heavy = [kg for kg in payloads.reshape(-1) if not kg <= MASS_LIMIT_KG]
    if heavy:
        raise OptionsError("payloads_kg", f"{heavy[0]:g} kg is above {MASS_LIMIT_KG:g} kg: no robot carries it")
    if o.transform_tracker_to_base is not None:
        _check_rigid(o.transform_tracker_to_base)
        far = float(np.max(np.abs(np.asarray(o.transform_tracker_to_base, dtype=float)[:3, 3])))
        if not far <= MAX_DISTANCE:
            reason = f"{far * MM_PER_M:g} mm from the base is beyond {MAX_DISTANCE:g} m"
            raise OptionsError("transform_tracker_to_base", reason)


def _check_rigid(transform: object) -> None:
    """Refuse a tracker pose that is no 4x4 rigid transform (a (3, 3) one was an IndexError, twice the identity
    simulated points twice as far apart)."""
    t = real_array("transform_tracker_to_base", transform, "a 4x4 rigid transform", 4)
    rotation = t[:3, :3] if t.shape == (4, 4) else np.zeros((3, 3))
    rigid = np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-9) and np.linalg.det(rotation) > 0
    if t.shape != (4, 4) or not rigid or not np.array_equal(t[3], [0.0, 0.0, 0.0, 1.0]):
        raise OptionsError("transform_tracker_to_base", f"expected a 4x4 rigid transform, got {brief(transform)}")


def _check_thermal(o: SimulateOptions) -> None:
    """Temperatures a robot works at, ranges low..high, and a thermal truth only with the rows' temperatures."""
    for name, pair in (("temperature_range_c", o.temperature_range_c), ("thermal_lengths", o.thermal_lengths)):
        if pair is not None and (len(pair) != 2 or pair[0] > pair[1]):
            raise OptionsError(name, "expected two values low, high, low <= high")
    given = [] if o.temperature_range_c is None else list(o.temperature_range_c)
    for name, values in (("temperature_range_c", given), ("validation_temperature_c", [o.validation_temperature_c])):
        for problem in (temperature_problem(float(v)) for v in values if v is not None):
            if problem:
                raise OptionsError(name, problem)
    if o.temperature_range_c is None:
        for name, given in (
            ("thermal_lengths", o.thermal_lengths is not None),
            ("thermal_joints", bool(o.thermal_joints)),
            ("validation_temperature_c", o.validation_temperature_c is not None),
        ):
            if given:
                raise OptionsError(name, "needs {temperature_range_c} " + _TEMPERATURES)
    if o.validation_temperature_c is not None and not o.split:
        raise OptionsError("validation_temperature_c", "needs {split} (it is the validation rows' temperature)")
