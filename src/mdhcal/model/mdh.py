"""Modified Denavit-Hartenberg (MD-H) links and tables.

The link transform is the product of Eq. (1)'s text, not its printed matrix
(see the notes on the paper)::

    T_i = Rz(theta_offset_i + q_i) . Tz(d_i) . Tx(a_i) . Rx(alpha_i) . Ry(beta_i)

Joint i turns about z_(i-1); ``T_i`` is the placement of frame i in frame i-1.
A prismatic joint slides along z_(i-1) instead: d is its joint variable,
``T_i = Rz(theta_offset_i) . Tz(d_i + q_i) . Tx(a_i) . Rx(alpha_i) . Ry(beta_i)``.

A table may carry two fixed transforms: ``base``, the placement of MD-H frame 0
in the robot's base (URDF root) frame, and ``tool``, the placement of the tip
(the ``flange`` frame of the URDF) in frame N. Both default to the identity, so
frame 0 is the base and frame N the flange::

    transform_flange_to_base(q) = base . T_1(q_1) ... T_N(q_N) . tool

Inside the package every length is in metres and every angle in radians; the
YAML file (:mod:`mdhcal.model.mdh_yaml`) uses mm and deg, with the unit in each key
(``d_mm``, ``alpha_deg``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from ..units import JOINT_UNITS, PER_SI
from .rotations import rot_x, rot_y, rot_z

Array = npt.NDArray[np.float64]

REVOLUTE = "revolute"
PRISMATIC = "prismatic"
JOINT_TYPES = (REVOLUTE, PRISMATIC)
DEFAULT_EFFORT = 1000.0  # [N m] ([N] for a prismatic joint) effort limit of a link that states none

Transform = tuple[tuple[float, float, float, float], ...]
IDENTITY: Transform = tuple(tuple(float(v) for v in row) for row in np.eye(4))


@dataclass(frozen=True)
class LinkInertia:
    """Mass properties of the body that joint i moves, in the URDF link_i frame.

    Attributes:
        mass: [kg].
        com: Centre of mass in the link_i frame [m], shape (3,).
        inertia: (ixx, iyy, izz, ixy, ixz, iyz) about the centre of mass [kg m^2].
    """

    mass: float
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: tuple[float, float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class ErrorLimits:
    """The largest MD-H errors that manufacturing and assembly can give this arm (the model file's ``error_limits``).

    An identified error beyond its limit is a gross model error (a sphere offset, a joint
    zero or a sign), not a calibration (:mod:`mdhcal.identification.trust`). None: the
    default, scaled by the arm's reach.

    Attributes:
        length: Limit of the d and a errors (and of a prismatic joint's zero) [m].
        angle: Limit of the alpha and beta errors [rad].
        joint_zero: Limit of a revolute joint's zero error (dtheta) [rad].
    """

    length: float | None = None
    angle: float | None = None
    joint_zero: float | None = None


@dataclass(frozen=True)
class MdhLink:
    """One MD-H link: joint i and the fixed geometry that follows it.

    Attributes:
        theta_offset: Joint angle at q_i = 0 [rad].
        d: Offset along z_(i-1) [m] (at q_i = 0 for a prismatic joint).
        a: Length along the rotated x axis [m].
        alpha: Twist about that x axis [rad].
        beta: Rotation about the new y axis [rad], or None when the link
            carries no beta parameter (then it is 0 and is never identified).
        joint_name: Name of joint i in the URDF.
        q_min, q_max: Joint limits [rad] ([m] for a prismatic joint), in this table's zero;
            -inf and +inf for a revolute joint without limits (URDF ``continuous``).
        effort: Joint effort limit [N m] ([N] for a prismatic joint).
        velocity: Joint velocity limit [rad/s] ([m/s] for a prismatic joint).
        inertia: Mass properties of the moving body, or None.
        radius: Radius of the drawn link [m] (visual only).
        joint_type: ``"revolute"`` (q_i adds to theta) or ``"prismatic"``
            (q_i adds to d).
    """

    theta_offset: float
    d: float
    a: float
    alpha: float
    beta: float | None = None
    joint_name: str = ""
    q_min: float = -np.pi
    q_max: float = np.pi
    effort: float = DEFAULT_EFFORT
    velocity: float = 2.0
    inertia: LinkInertia | None = None
    radius: float = 0.05
    joint_type: str = REVOLUTE

    def __post_init__(self) -> None:
        if self.joint_type not in JOINT_TYPES:
            raise ValueError(f"joint_type must be one of {JOINT_TYPES}, got {self.joint_type!r}")
        unlimited = (self.q_min == -np.inf, self.q_max == np.inf)
        if any(unlimited) and not (all(unlimited) and self.joint_type == REVOLUTE):
            raise ValueError(
                f"joint {self.joint_name!r}: only a revolute joint may be without limits, and then without both "
                f"(q_min -inf and q_max +inf), got [{self.q_min}, {self.q_max}]"
            )

    @property
    def is_continuous(self) -> bool:
        """True for a revolute joint without limits (URDF ``continuous``): q_min -inf, q_max +inf."""
        return self.q_min == -np.inf and self.q_max == np.inf

    @property
    def has_beta(self) -> bool:
        """True when beta is a parameter of this link."""
        return self.beta is not None

    @property
    def is_prismatic(self) -> bool:
        """True when q_i is a length added to d."""
        return self.joint_type == PRISMATIC

    @property
    def unit(self) -> str:
        """The unit of q_i in files and printed text: ``deg`` (revolute) or ``mm`` (prismatic)."""
        return JOINT_UNITS[self.joint_type][0]

    def takes_unit(self, unit: str) -> bool:
        """Whether a value of q_i may be given in ``unit``: deg or rad (revolute), mm or m (prismatic)."""
        return unit in JOINT_UNITS[self.joint_type]

    def transform(self, q: float = 0.0) -> Array:
        """Placement of frame i in frame i-1 at joint value ``q`` [rad or m], shape (4, 4)."""
        if self.is_prismatic:
            return link_transform(self.theta_offset, self.d + q, self.a, self.alpha, self.beta or 0.0)
        return link_transform(self.theta_offset + q, self.d, self.a, self.alpha, self.beta or 0.0)


@dataclass(frozen=True)
class MdhTable:
    """An MD-H table of a serial arm with revolute and prismatic joints.

    Attributes:
        links: The links, base to flange.
        name: Robot name (used for the URDF).
        comment: Free text written as the YAML header (not compared).
        base: Placement of MD-H frame 0 in the base frame, a 4x4 homogeneous
            transform stored as a tuple of 4 row tuples [m]; any (4, 4) array
            is accepted. Default identity.
        tool: Placement of the tip (the URDF ``flange`` frame) in frame N, as
            ``base``. Default identity.
        controller_map: How the controller's joint values map to the model's
            (:class:`mdhcal.model.joints.JointMap`), or None when they are the same.
        error_limits: The largest errors manufacturing can give (:class:`ErrorLimits`), or None
            for the defaults.
    """

    links: tuple[MdhLink, ...]
    name: str = "robot"
    comment: str = field(default="", compare=False)
    base: Transform = IDENTITY
    tool: Transform = IDENTITY
    controller_map: object = field(default=None, compare=False)
    error_limits: ErrorLimits | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "links", tuple(self.links))
        object.__setattr__(self, "base", _as_transform_tuple(self.base, "base"))
        object.__setattr__(self, "tool", _as_transform_tuple(self.tool, "tool"))
        names = [link.joint_name or f"joint_{i + 1}" for i, link in enumerate(self.links)]
        if any(not link.joint_name for link in self.links):
            object.__setattr__(
                self,
                "links",
                tuple(replace(link, joint_name=n) for link, n in zip(self.links, names, strict=True)),
            )
        if len(set(names)) != len(names):
            raise ValueError(f"joint names are not unique: {names}")

    @property
    def n_joints(self) -> int:
        return len(self.links)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(link.joint_name for link in self.links)

    @property
    def joint_units(self) -> tuple[str, ...]:
        """The file unit of each joint variable (:attr:`MdhLink.unit`): deg for revolute, mm for prismatic."""
        return tuple(link.unit for link in self.links)

    @property
    def display_factors(self) -> Array:
        """SI -> file unit of each joint variable (:attr:`joint_units`), shape (n,)."""
        return np.array([PER_SI[unit] for unit in self.joint_units])

    def to_model_joints(self, q_controller: npt.ArrayLike) -> Array:
        """Model joint variables from controller values [SI], through ``controller_map``."""
        q = np.asarray(q_controller, dtype=float)
        return q if self.controller_map is None else self.controller_map.to_model(q)

    def to_controller_joints(self, q_model: npt.ArrayLike) -> Array:
        """Controller joint values from model variables [SI], through ``controller_map``."""
        q = np.asarray(q_model, dtype=float)
        return q if self.controller_map is None else self.controller_map.to_controller(q)

    @property
    def joint_types(self) -> tuple[str, ...]:
        """``"revolute"`` or ``"prismatic"`` per link."""
        return tuple(link.joint_type for link in self.links)

    @property
    def transform_frame0_to_base(self) -> Array:
        """Placement of MD-H frame 0 in the base frame (``base``), shape (4, 4), a fresh copy."""
        return np.array(self.base, dtype=float)

    @property
    def transform_flange_to_frame_n(self) -> Array:
        """Placement of the tip (URDF ``flange``) in MD-H frame N (``tool``), shape (4, 4), a fresh copy."""
        return np.array(self.tool, dtype=float)

    @property
    def has_base(self) -> bool:
        """True when ``base`` is not the identity."""
        return self.base != IDENTITY

    @property
    def has_tool(self) -> bool:
        """True when ``tool`` is not the identity."""
        return self.tool != IDENTITY

    @property
    def beta_links(self) -> tuple[int, ...]:
        """1-based indices of the links that carry a beta parameter."""
        return tuple(i + 1 for i, link in enumerate(self.links) if link.has_beta)

    @property
    def lower_limits(self) -> Array:
        """Lower joint limits [rad, m for prismatic joints], shape (n,); -inf for a continuous joint."""
        return np.array([link.q_min for link in self.links])

    @property
    def upper_limits(self) -> Array:
        """Upper joint limits [rad, m for prismatic joints], shape (n,); +inf for a continuous joint."""
        return np.array([link.q_max for link in self.links])

    def transform_flange_to_link_n(self) -> Array:
        """Placement of the flange in the URDF frame ``link_N``: ``T_N(0) . tool``, shape (4, 4).

        ``link_N`` is frame N-1 moved by q_N, the frame Pinocchio places for joint N.
        """
        last = self.links[-1].transform(0.0)
        # multiply only when needed, so that identity-tool URDFs stay byte-identical
        return last @ self.transform_flange_to_frame_n if self.has_tool else last

    def flange_transform(self, q: npt.ArrayLike) -> Array:
        """Placement of the flange in the base, Eq. (2), shape (4, 4).

        ``base . T_1(q_1) ... T_N(q_N) . tool``; without base and tool the
        flange is frame N. A plain numpy product of the link transforms;
        Pinocchio does the same through the URDF (``mdhcal.model.robot``).

        Args:
            q: Joint values [rad, m for prismatic joints], shape (N,).
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n_joints,):
            raise ValueError(f"expected {self.n_joints} joint values, got shape {q.shape}")
        transform = self.transform_frame0_to_base
        for link, qi in zip(self.links, q, strict=True):
            transform = transform @ link.transform(qi)
        return transform @ self.transform_flange_to_frame_n if self.has_tool else transform


def _as_transform_tuple(value: object, name: str) -> Transform:
    """A rigid 4x4 transform as a tuple of row tuples, or ValueError."""
    if isinstance(value, tuple):  # a table's own (``replace`` of a table): checked once, not at every copy
        try:
            return _checked_tuple(value, name)
        except TypeError:  # an unhashable row: checked as any other value
            pass
    return _checked_transform(value, name)


@lru_cache(maxsize=64)
def _checked_tuple(value: tuple, name: str) -> Transform:
    return _checked_transform(value, name)


def _checked_transform(value: object, name: str) -> Transform:
    matrix = np.asarray(value, dtype=float)
    if matrix.shape != (4, 4) or not np.all(np.isfinite(matrix)):
        raise ValueError(f"{name} must be a finite 4x4 transform, got shape {matrix.shape}")
    rotation = matrix[:3, :3]
    rigid = np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-9) and np.linalg.det(rotation) > 0
    if not rigid or not np.array_equal(matrix[3], [0.0, 0.0, 0.0, 1.0]):
        raise ValueError(f"{name} must be a rigid transform (rotation and last row 0 0 0 1)")
    return tuple(tuple(float(v) for v in row) for row in matrix)


def link_transform(theta: float, d: float, a: float, alpha: float, beta: float = 0.0) -> Array:
    """Rz(theta) . Tz(d) . Tx(a) . Rx(alpha) . Ry(beta), shape (4, 4).

    Args:
        theta: Joint angle including the offset [rad].
        d: [m]. a: [m]. alpha: [rad]. beta: [rad].
    """
    rz = rot_z(theta)
    transform = np.eye(4)
    transform[:3, :3] = rz @ rot_x(alpha) @ rot_y(beta)
    transform[:3, 3] = rz @ np.array([a, 0.0, d])
    return transform
