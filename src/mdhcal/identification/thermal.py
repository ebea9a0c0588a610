"""Thermal drift: link lengths and joint offsets linear in the temperature, about a reference temperature.

The ``thermal`` group holds, for each link k with a non-zero nominal length and each revolute joint j::

    thermal_a<k>     [1/K]    a_k  grows by  thermal_a<k> * a_k_nominal * dT_k
    thermal_d<k>     [1/K]    d_k  grows by  thermal_d<k> * d_k_nominal * dT_k   (not for a prismatic joint's d)
    thermal_theta<j> [rad/K]  the joint offset turns by thermal_theta<j> * dT_j

with ``dT = T - T_ref`` [K] per row: each joint's own temperature (``temp<j>_c``) drives its link,
or one temperature (``temp_c``) drives every link. Files show the coefficients in ppm/K and urad/K.

Both effects are exact, not linearised, for a given row: a joint-offset drift is a joint deflection
``dq_j = thermal_theta<j> dT_j`` (the chain sits at ``q + dq``, as for the compliance and scale
groups); a length change moves everything after it along the length's own axis without turning it,
so it shifts the flange by ``sum_k u_k(q + dq) dL_k``, with ``u_k`` the unit axis of that length
(``z`` of link k for d, ``x'`` for a; the ``dd_k`` and ``da_k`` columns of
:mod:`.jacobian`). The length change uses the nominal length (the identified error changes it by
< 1e-9 m at 20 K).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from ..exceptions import IdentificationError
from ..model.mdh import MdhTable
from ..model.robot import MdhRobot
from .parameters import THERMAL, ParameterSet, kinematic_parameter, parameter_from_name

Array = npt.NDArray[np.float64]

LENGTH_KINDS = ("a", "d")
JOINT_KIND = "theta"
_SMALLEST_LENGTH = 0.05  # [m] a shorter length has no thermal column: at 20 ppm/K it grows < 0.01 mm in 10 K


def thermal_parameters(table: MdhTable) -> ParameterSet:
    """The thermal group of ``table``: ``thermal_a<k>``/``thermal_d<k>`` of its lengths of 50 mm or more,
    ``thermal_theta<j>`` of its revolute joints (order: theta, d, a, as Eq. (4))."""
    names = [f"thermal_theta{j}" for j, link in enumerate(table.links, 1) if not link.is_prismatic]
    for kind in ("d", "a"):
        for k, link in enumerate(table.links, 1):
            if abs(getattr(link, kind)) >= _SMALLEST_LENGTH and not (kind == "d" and link.is_prismatic):
                names.append(f"thermal_{kind}{k}")
    return ParameterSet(tuple(parameter_from_name(n) for n in names))


def has_thermal(parameters: ParameterSet) -> bool:
    """Whether any parameter is of the thermal group."""
    return any(p.group == THERMAL for p in parameters)


def temperature_per_joint(temperature_c: npt.ArrayLike, n_joints: int) -> Array:
    """Temperatures [deg C] per row and joint, shape (M, n), from one per row (M,) or one per joint (M, n)."""
    temperature = np.asarray(temperature_c, dtype=float)
    if temperature.ndim == 1:
        return np.repeat(temperature[:, None], n_joints, axis=1)
    if temperature.ndim != 2 or temperature.shape[1] != n_joints:
        raise ValueError(f"temperatures: expected shape (M,) or (M, {n_joints}), got {temperature.shape}")
    return temperature


def reference_of(temperature_c: npt.ArrayLike) -> float:
    """The default reference temperature [deg C]: the mean of the fit data's temperatures (every row and joint)."""
    return float(np.mean(np.asarray(temperature_c, dtype=float)))


def problem_temperatures(
    parameters: ParameterSet, temperature_c: npt.ArrayLike | None, n_joints: int, reference_c: float | None
) -> tuple[Array | None, float | None]:
    """The rows' temperature differences to the reference [K], shape (M, n), and the reference [deg C].

    (None, None) without thermal parameters; the reference is ``reference_c``, else the data's mean.

    Raises:
        IdentificationError: thermal parameters on data without temperatures.
    """
    if not has_thermal(parameters):
        return None, reference_c
    if temperature_c is None:
        raise IdentificationError(
            "the thermal parameters need a temperature per row: a temp_c column (or temp1_c..tempN_c, one per joint)"
        )
    per_joint = temperature_per_joint(temperature_c, n_joints)
    reference = reference_of(per_joint) if reference_c is None else float(reference_c)
    return per_joint - reference, reference


def joint_terms(parameters: ParameterSet, delta_k: Array) -> Array:
    """``w_k`` of the joint-offset drifts: ``dT_j`` for ``thermal_theta<j>``, 0 for the others [K], shape (M, P)."""
    out = np.zeros((len(delta_k), len(parameters)))
    for k, p in enumerate(parameters):
        if p.group == THERMAL and p.kind == JOINT_KIND:
            out[:, k] = delta_k[:, p.index - 1]
    return out


def length_scales(parameters: ParameterSet, table: MdhTable, delta_k: Array) -> Array:
    """``L_k dT_k`` [m K] of each length coefficient (0 for the others), shape (M, P): the factor of its axis."""
    out = np.zeros((len(delta_k), len(parameters)))
    for k, p in enumerate(parameters):
        if p.group == THERMAL and p.kind in LENGTH_KINDS:
            out[:, k] = getattr(table.links[p.index - 1], p.kind) * delta_k[:, p.index - 1]
    return out


def length_axes(parameters: ParameterSet) -> ParameterSet:
    """The MD-H columns (``dd<k>``, ``da<k>``) whose axis each length coefficient moves along."""
    return ParameterSet(
        tuple(kinematic_parameter(p.kind, p.index) for p in parameters if p.group == THERMAL and p.kind in LENGTH_KINDS)
    )


def spread_deltas(delta_k: Array | None, n_rows: int, seed: int = 0) -> Array | None:
    """``n_rows`` temperature differences [K], shape (n_rows, n), uniform over the range of ``delta_k``
    (one per row when every joint of ``delta_k`` shares its row's, else one per joint); None for None.

    The temperatures of the well-spread poses of :func:`~.trust.generic_rank`.
    """
    if delta_k is None:
        return None
    shared = bool(np.all(delta_k == delta_k[:, :1]))
    rng = np.random.default_rng(seed + 1)
    drawn = rng.uniform(delta_k.min(), delta_k.max(), size=(n_rows, 1 if shared else delta_k.shape[1]))
    return np.array(np.broadcast_to(drawn, (n_rows, delta_k.shape[1])))


@dataclass(frozen=True, eq=False)
class ThermalModel:
    """A calibration's thermal drift: its coefficients and reference temperature.

    Attributes:
        parameters: The thermal parameters (no other group).
        values: Their values [1/K, rad/K], shape (P,).
        reference_c: The temperature the geometric errors hold at [deg C].
        nominal_table: The table whose lengths expand.
    """

    parameters: ParameterSet
    values: Array
    reference_c: float
    nominal_table: MdhTable

    def delta_k(self, temperature_c: npt.ArrayLike | None, n_rows: int) -> Array:
        """``T - T_ref`` [K] per row and joint, shape (M, n), from one temperature [deg C], one per row (M,) or
        one per row and joint (M, n); zeros (the reference) without temperatures."""
        n = self.nominal_table.n_joints
        if temperature_c is None:
            return np.zeros((n_rows, n))
        temperature = np.asarray(temperature_c, dtype=float)
        if temperature.ndim == 0 or temperature.shape == (1,):
            temperature = np.full(n_rows, float(temperature.reshape(-1)[0]))
        return np.array(np.broadcast_to(temperature_per_joint(temperature, n) - self.reference_c, (n_rows, n)))

    def joint_drift(self, delta_k: Array) -> Array:
        """``dq`` [rad] of the joint-offset drifts, shape (M, n)."""
        out = np.zeros_like(delta_k)
        for p, v in zip(self.parameters, self.values):
            if p.kind == JOINT_KIND:
                out[:, p.index - 1] += v * delta_k[:, p.index - 1]
        return out

    def flange_shift(self, robot: MdhRobot, q_arm: Array, delta_k: Array) -> Array:
        """The flange's translation [m] by the length changes, shape (M, 3), with the arm at ``q_arm``.

        Args:
            robot: The corrected rigid chain (:class:`~mdhcal.model.robot.MdhRobot`).
            q_arm: Where the arm sits (commanded plus every joint deflection) [rad], shape (M, n).
            delta_k: ``T - T_ref`` [K], shape (M, n).
        """
        from .jacobian import identification_jacobian

        axes = length_axes(self.parameters)
        if not len(axes):
            return np.zeros((len(q_arm), 3))
        _, jac = identification_jacobian(robot, q_arm, axes, np.zeros((1, 3)))
        scales = length_scales(self.parameters, self.nominal_table, delta_k)
        lengths = [k for k, p in enumerate(self.parameters) if p.kind in LENGTH_KINDS]
        amounts = scales[:, lengths] * np.asarray(self.values)[lengths]  # (M, L) [m]
        return np.einsum("mil,ml->mi", jac[:, 0], amounts)

    def flange_poses(self, robot: MdhRobot, q_arm: Array, temperature_c: npt.ArrayLike | None) -> Array:
        """``transform_flange_to_base`` [m], shape (M, 4, 4), of ``robot`` (the corrected chain) at ``q_arm``
        (every other deflection included) [rad], shape (M, n), drifted to ``temperature_c`` (:meth:`delta_k`)."""
        delta = self.delta_k(temperature_c, len(q_arm))
        q = q_arm + self.joint_drift(delta)
        poses = robot.flange_poses(q)
        poses[:, :3, 3] += self.flange_shift(robot, q, delta)
        return poses

    def table_at(self, table: MdhTable, temperature_c: float) -> MdhTable:
        """``table`` (the corrected one) as the rigid chain it is at ``temperature_c`` [deg C] everywhere."""
        delta = float(temperature_c) - self.reference_c
        links = list(table.links)
        for p, v in zip(self.parameters, self.values):
            link, nominal = links[p.index - 1], self.nominal_table.links[p.index - 1]
            if p.kind == JOINT_KIND:
                links[p.index - 1] = replace(link, theta_offset=link.theta_offset + v * delta)
            else:
                changed = getattr(link, p.kind) + v * getattr(nominal, p.kind) * delta
                links[p.index - 1] = replace(link, **{p.kind: changed})
        return replace(table, links=tuple(links))


MIN_TEMPERATURE_SPREAD_K = 1.0  # [K] rows whose temperatures span less cannot show a thermal drift


def thermal_reference(measurements: object, reference_c: float | None = None) -> float | None:
    """``reference_c``, else the mean temperature of ``measurements`` [deg C]; None for rows without temperatures."""
    temperature = getattr(measurements, "temperature_c", None)
    if reference_c is not None or temperature is None:
        return reference_c
    return reference_of(temperature)


def thermal_family(table: MdhTable, measurements: object) -> ParameterSet | None:
    """The thermal columns ``--select cv`` offers: the group, for rows whose temperatures span
    :data:`MIN_TEMPERATURE_SPREAD_K` or more; None else."""
    temperature = getattr(measurements, "temperature_c", None)
    if temperature is None or np.ptp(np.asarray(temperature, dtype=float)) < MIN_TEMPERATURE_SPREAD_K:
        return None
    return thermal_parameters(table)


def temperature_note(model: ThermalModel | None, temperature_c: npt.ArrayLike | None, rows: str = "the rows") -> str:
    """The status note of rows a thermal calibration predicts without their temperature ('' when none is due)."""
    if model is None or temperature_c is not None:
        return ""
    return (
        f"{rows} carry no temperature (temp_c or temp1_c..tempN_c): the thermal drift is taken at the "
        f"calibration's reference temperature, {model.reference_c:.2f} deg C"
    )


def thermal_model(
    parameters: ParameterSet, values: npt.ArrayLike, reference_c: float | None, nominal_table: MdhTable
) -> ThermalModel | None:
    """The :class:`ThermalModel` of a calibration's parameters, or None without thermal ones."""
    keep = [k for k, p in enumerate(parameters) if p.group == THERMAL]
    if not keep:
        return None
    if reference_c is None:
        raise ValueError("thermal parameters need their reference temperature")
    chosen = ParameterSet(tuple(parameters.parameters[k] for k in keep))
    return ThermalModel(chosen, np.asarray(values, dtype=float)[keep], float(reference_c), nominal_table)


__all__ = [
    "ThermalModel",
    "has_thermal",
    "joint_terms",
    "length_axes",
    "length_scales",
    "problem_temperatures",
    "reference_of",
    "spread_deltas",
    "temperature_note",
    "temperature_per_joint",
    "thermal_family",
    "thermal_reference",
    "thermal_model",
    "thermal_parameters",
]
