"""Modified Denavit-Hartenberg (MD-H) links and tables.

The link transform is the product of Eq. (1)'s text, not its printed matrix
(see the notes on the paper)::

    T_i = Rz(theta_offset_i + q_i) . Tz(d_i) . Tx(a_i) . Rx(alpha_i) . Ry(beta_i)

Joint i turns about z_(i-1); ``T_i`` is the placement of frame i in frame i-1.
Frame 0 is the base, frame N the flange. Inside the package every length is in
metres and every angle in radians; the YAML file uses mm and deg, with the unit
in each key (``d_mm``, ``alpha_deg``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import numpy.typing as npt

from ._yaml import dump_yaml, get_number, get_vector, line_of, read_yaml
from .exceptions import InputError

Array = npt.NDArray[np.float64]

_LINK_KEYS = {
    "joint",
    "theta_offset_deg",
    "d_mm",
    "a_mm",
    "alpha_deg",
    "beta_deg",
    "q_min_deg",
    "q_max_deg",
    "effort_nm",
    "velocity_deg_s",
    "mass_kg",
    "com_mm",
    "inertia_kg_m2",
    "radius_mm",
}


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
class MdhLink:
    """One MD-H link: joint i and the fixed geometry that follows it.

    Attributes:
        theta_offset: Joint angle at q_i = 0 [rad].
        d: Offset along z_(i-1) [m].
        a: Length along the rotated x axis [m].
        alpha: Twist about that x axis [rad].
        beta: Rotation about the new y axis [rad], or None when the link
            carries no beta parameter (then it is 0 and is never identified).
        joint_name: Name of joint i in the URDF.
        q_min, q_max: Joint limits [rad], in this table's zero.
        effort: Joint effort limit [N m].
        velocity: Joint velocity limit [rad/s].
        inertia: Mass properties of the moving body, or None.
        radius: Radius of the drawn link [m] (visual only).
    """

    theta_offset: float
    d: float
    a: float
    alpha: float
    beta: float | None = None
    joint_name: str = ""
    q_min: float = -np.pi
    q_max: float = np.pi
    effort: float = 1000.0
    velocity: float = 2.0
    inertia: LinkInertia | None = None
    radius: float = 0.05

    @property
    def has_beta(self) -> bool:
        """True when beta is a parameter of this link."""
        return self.beta is not None

    def transform(self, q: float = 0.0) -> Array:
        """Placement of frame i in frame i-1 at joint value ``q`` [rad], shape (4, 4)."""
        return link_transform(self.theta_offset + q, self.d, self.a, self.alpha, self.beta or 0.0)


@dataclass(frozen=True)
class MdhTable:
    """An MD-H table of a serial arm with revolute joints.

    Attributes:
        links: The links, base to flange.
        name: Robot name (used for the URDF).
    """

    links: tuple[MdhLink, ...]
    name: str = "robot"
    comment: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "links", tuple(self.links))
        names = [link.joint_name or f"joint_{i + 1}" for i, link in enumerate(self.links)]
        if any(not link.joint_name for link in self.links):
            object.__setattr__(
                self,
                "links",
                tuple(replace(link, joint_name=n) for link, n in zip(self.links, names)),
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
    def beta_links(self) -> tuple[int, ...]:
        """1-based indices of the links that carry a beta parameter."""
        return tuple(i + 1 for i, link in enumerate(self.links) if link.has_beta)

    @property
    def lower_limits(self) -> Array:
        """Lower joint limits [rad], shape (n,)."""
        return np.array([link.q_min for link in self.links])

    @property
    def upper_limits(self) -> Array:
        """Upper joint limits [rad], shape (n,)."""
        return np.array([link.q_max for link in self.links])

    def flange_transform(self, q: npt.ArrayLike) -> Array:
        """Placement of the flange (frame N) in the base, Eq. (2), shape (4, 4).

        A plain numpy product of the link transforms; Pinocchio does the same
        through the URDF (``mdhcal.robot``).
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n_joints,):
            raise ValueError(f"expected {self.n_joints} joint values, got shape {q.shape}")
        transform = np.eye(4)
        for link, qi in zip(self.links, q):
            transform = transform @ link.transform(qi)
        return transform


def rot_x(angle: float) -> Array:
    """Rotation about x by ``angle`` [rad], shape (3, 3)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> Array:
    """Rotation about y by ``angle`` [rad], shape (3, 3)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> Array:
    """Rotation about z by ``angle`` [rad], shape (3, 3)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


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


# --- YAML I/O -------------------------------------------------------------


def load_mdh_yaml(path: str | Path) -> MdhTable:
    """Read an MD-H table from YAML (mm and deg, unit in each key).

    Raises:
        InputError: naming the file, line and key of the first bad entry.
    """
    path = Path(path)
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise InputError("expected a mapping with 'name' and 'links'", path=path, line=1)
    links_data = data.get("links")
    if not isinstance(links_data, list) or not links_data:
        raise InputError("expected a non-empty list of links", path=path, line=line_of(data, "links"), field="links")
    links = tuple(_link_from_dict(entry, i, path) for i, entry in enumerate(links_data))
    name = str(data.get("name", path.stem.split(".")[0]))
    try:
        return MdhTable(links=links, name=name)
    except ValueError as err:
        raise InputError(str(err), path=path, line=line_of(data, "links"), field="joint") from err


def _link_from_dict(entry: object, index: int, path: Path) -> MdhLink:
    if not isinstance(entry, dict):
        raise InputError(f"link {index + 1} is not a mapping", path=path)
    unknown = sorted(set(entry) - _LINK_KEYS)
    if unknown:
        raise InputError(
            f"unknown key in link {index + 1} (known: {', '.join(sorted(_LINK_KEYS))})",
            path=path,
            line=line_of(entry, unknown[0]),
            field=unknown[0],
        )
    mm, deg = 1e-3, np.pi / 180.0

    def num(key: str, default: float | None = None) -> float:
        return get_number(entry, key, path=path, default=default)

    beta = None if entry.get("beta_deg") is None else num("beta_deg") * deg
    q_min, q_max = num("q_min_deg", -180.0) * deg, num("q_max_deg", 180.0) * deg
    if q_min >= q_max:
        raise InputError(
            "q_min_deg must be below q_max_deg", path=path, line=line_of(entry, "q_min_deg"), field="q_min_deg"
        )
    inertia = None
    if entry.get("mass_kg") is not None:
        mass = num("mass_kg")
        if mass <= 0:
            raise InputError("mass must be positive", path=path, line=line_of(entry, "mass_kg"), field="mass_kg")
        com = get_vector(entry, "com_mm", 3, path=path, default=[0.0, 0.0, 0.0])
        tensor = get_vector(entry, "inertia_kg_m2", 6, path=path, default=[0.0] * 6)
        inertia = LinkInertia(mass=mass, com=tuple(c * mm for c in com), inertia=tuple(tensor))
    return MdhLink(
        theta_offset=num("theta_offset_deg") * deg,
        d=num("d_mm") * mm,
        a=num("a_mm") * mm,
        alpha=num("alpha_deg") * deg,
        beta=beta,
        joint_name=str(entry.get("joint") or f"joint_{index + 1}"),
        q_min=q_min,
        q_max=q_max,
        effort=num("effort_nm", 1000.0),
        velocity=num("velocity_deg_s", 120.0) * deg,
        inertia=inertia,
        radius=num("radius_mm", 50.0) * mm,
    )


def mdh_to_dict(table: MdhTable) -> dict:
    """The YAML form of a table (mm, deg), as plain Python data."""
    deg = 180.0 / np.pi
    links = []
    for link in table.links:
        entry: dict[str, object] = {
            "joint": link.joint_name,
            "theta_offset_deg": float(link.theta_offset * deg),
            "d_mm": float(link.d * 1e3),
            "a_mm": float(link.a * 1e3),
            "alpha_deg": float(link.alpha * deg),
            "beta_deg": None if link.beta is None else float(link.beta * deg),
            "q_min_deg": float(link.q_min * deg),
            "q_max_deg": float(link.q_max * deg),
            "effort_nm": float(link.effort),
            "velocity_deg_s": float(link.velocity * deg),
            "radius_mm": float(link.radius * 1e3),
        }
        if link.inertia is not None:
            entry["mass_kg"] = float(link.inertia.mass)
            entry["com_mm"] = [float(c * 1e3) for c in link.inertia.com]
            entry["inertia_kg_m2"] = [float(v) for v in link.inertia.inertia]
        links.append(entry)
    return {"name": table.name, "links": links}


def save_mdh_yaml(table: MdhTable, path: str | Path, header: str = "") -> None:
    """Write a table as YAML that :func:`load_mdh_yaml` reads back exactly."""
    text = dump_yaml(mdh_to_dict(table), header=_comment_block(header or table.comment))
    Path(path).write_text(text, encoding="utf-8")


def _comment_block(text: str) -> str:
    if not text:
        return ""
    return "".join(f"# {line}".rstrip() + "\n" for line in text.strip().splitlines())
