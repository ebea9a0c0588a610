"""The visual geometry of a URDF file, placed at a configuration of the calibrated chain.

:func:`load_visuals` reads a URDF's ``<visual>`` elements (what each draws:
a resolved mesh file, or a box, cylinder or sphere with its size and colour)
and builds Pinocchio's model and VISUAL geometry model from an in-memory copy
of the XML in which every geometry is a small sphere: Pinocchio then gives
each visual's placement (``updateGeometryPlacements``) without opening a mesh
file, and a missing mesh does not stop it. The user's file is never changed.
A mesh that cannot be found gets a primitive stand-in and a note
(:mod:`mdhcal.model._visual_xml`).

:meth:`RobotVisuals.placements` places every visual in the chain's base frame
(the URDF link ``base_frame``, as in :func:`mdhcal.model.extract.extract_mdh`)
at the chain's joint values; every other joint of the URDF sits at zero,
clamped into its limits (a continuous joint at angle 0).
:func:`magnified_placements` exaggerates the difference between a nominal and a
corrected placement, for the eye.

Nothing here draws: the scene (:mod:`mdhcal.report`) does.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from ..exceptions import ModelError, clipped
from ._urdf_tree import read_urdf_file
from ._visual_xml import read_visuals

if TYPE_CHECKING:
    from lxml import etree

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Visual:
    """One ``<visual>`` of a URDF link.

    Attributes:
        name: Unique, without '/' (Pinocchio's ``<link>_<k>``, k-th visual of the link).
        link: URDF link it belongs to.
        kind: "mesh", "box", "cylinder" or "sphere".
        mesh_path: The resolved mesh file (kind "mesh"), any format; None otherwise.
        mesh_scale: The mesh's scale along its x, y, z.
        size: box (x, y, z), cylinder (radius, length), sphere (radius,) [m]; () for a mesh.
        rgba: The URDF material colour (0..1 each), or None.
        note: Why a stand-in is drawn instead of the URDF's mesh, or None.
    """

    name: str
    link: str
    kind: str
    mesh_path: Path | None
    mesh_scale: tuple[float, float, float]
    size: tuple[float, ...]
    rgba: tuple[float, float, float, float] | None
    note: str | None


class _Placer:
    """Pinocchio model, VISUAL geometry model and their data; places the visuals at chain configurations."""

    def __init__(self, xml: str, joint_names: Sequence[str], base_frame: str, geometry_names: Sequence[str]) -> None:
        self.model = pin.buildModelFromXML(xml)
        self.geometry = pin.buildGeomFromUrdfString(self.model, xml, pin.GeometryType.VISUAL)
        self.data = self.model.createData()
        self.geometry_data = pin.GeometryData(self.geometry)
        self.base_frame = int(self.model.getFrameId(base_frame, pin.FrameType.BODY))
        self.geometry_ids = [int(self.geometry.getGeometryId(name)) for name in geometry_names]
        if any(gid >= self.geometry.ngeoms for gid in self.geometry_ids):
            raise ModelError("Pinocchio's visual geometry does not match the URDF's visuals")
        self.q_indices, self.continuous = self._chain_layout(joint_names)
        self.q_rest = self._rest_configuration()
        self.chain_joints = {int(self.model.getJointId(name)): k + 1 for k, name in enumerate(joint_names)}

    def chain_bodies(self, tip: str) -> tuple[int, ...]:
        """Per visual, the chain joint (1-based) nearest above it in the tree, 0 when none moves it,
        n + 1 when the link ``tip`` lies between them (the visual rides on the flange)."""
        out, names = [], {self.model.names[j] for j in self.chain_joints}
        for gid in self.geometry_ids:
            joint = int(self.geometry.geometryObjects[gid].parentJoint)
            frame, beyond = int(self.geometry.geometryObjects[gid].parentFrame), False
            while frame > 0 and not beyond:
                here = self.model.frames[frame]
                if here.type == pin.FrameType.JOINT and here.name in names:
                    break
                beyond, frame = here.name == tip, int(here.parentFrame)
            while joint > 0 and joint not in self.chain_joints:
                joint = int(self.model.parents[joint])
            body = self.chain_joints.get(joint, 0)
            out.append(len(self.chain_joints) + 1 if beyond and body == len(self.chain_joints) else body)
        return tuple(out)

    def _chain_layout(self, joint_names: Sequence[str]) -> tuple[list[int], list[bool]]:
        model, indices, continuous = self.model, [], []
        moving = [name for jid, name in enumerate(model.names) if jid > 0 and model.nvs[jid] == 1]
        for name in joint_names:
            if name not in moving:
                raise ModelError(f"URDF has no moving joint '{clipped(name)}' (moving joints: {', '.join(moving)})")
            jid = model.getJointId(name)
            indices.append(int(model.idx_qs[jid]))
            continuous.append(int(model.nqs[jid]) == 2)
        return indices, continuous

    def _rest_configuration(self) -> Array:
        """Pinocchio's neutral configuration with each 1-coordinate joint clamped into its limits."""
        model = self.model
        q = np.array(pin.neutral(model), dtype=float)
        lower, upper = np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit)
        for jid in range(1, model.njoints):
            i = int(model.idx_qs[jid])
            if int(model.nqs[jid]) == 1 and lower[i] <= upper[i]:
                q[i] = np.clip(q[i], lower[i], upper[i])
        return q

    def placements(self, q: npt.ArrayLike) -> Array:
        qs = np.asarray(q, dtype=float)
        n = len(self.q_indices)
        if qs.shape[-1:] != (n,) or qs.ndim not in (1, 2):
            raise ValueError(f"expected joint values of shape ({n},) or (M, {n}), got {qs.shape}")
        batch = qs.reshape(-1, n)
        out = np.empty((len(batch), len(self.geometry_ids), 4, 4))
        for k, values in enumerate(batch):
            full = self.q_rest.copy()
            for i, value, continuous in zip(self.q_indices, values, self.continuous):
                full[i : i + 1 + continuous] = (np.cos(value), np.sin(value)) if continuous else value
            pin.forwardKinematics(self.model, self.data, full)
            pin.updateGeometryPlacements(self.model, self.data, self.geometry, self.geometry_data)
            base = pin.updateFramePlacement(self.model, self.data, self.base_frame).inverse()
            for v, gid in enumerate(self.geometry_ids):
                out[k, v] = (base * self.geometry_data.oMg[gid]).homogeneous
        return out if qs.ndim == 2 else out[0]


@dataclass(frozen=True)
class RobotVisuals:
    """Every visual of a URDF file, and their placements along the calibrated chain.

    Attributes:
        robot_name: The URDF's robot name.
        source: The URDF file drawn.
        visuals: One per ``<visual>``, in document order.
        notes: One line per visual drawn with a stand-in (a missing mesh, a geometry that is not drawn).
        joint_names: The chain's joints, in the order of ``q``.
        base_frame: The URDF link the placements are expressed in.
    """

    robot_name: str
    source: Path
    visuals: tuple[Visual, ...]
    notes: tuple[str, ...]
    joint_names: tuple[str, ...] = ()
    base_frame: str = ""
    _placer: _Placer | None = field(default=None, repr=False, compare=False)

    def placements(self, q: npt.ArrayLike) -> Array:
        """Placement of each visual in the chain's base frame.

        Args:
            q: The chain's joint values [rad or m] in the order of ``joint_names``, shape (n,) or (M, n).

        Returns:
            Homogeneous transforms [m], shape (V, 4, 4), or (M, V, 4, 4) for a batch.
        """
        if self._placer is None:
            raise ModelError("these visuals were not made by load_visuals: no kinematics to place them")
        return self._placer.placements(q)

    def chain_bodies(self, tip: str = "flange") -> tuple[int, ...]:
        """Per visual, the chain body that carries it: 0 the base, j the body of chain joint j
        (1-based, in ``joint_names``), n + 1 the flange (the visual's link is ``tip`` or below it).

        A visual moves rigidly with the frame ``link_j`` of its joint (or the flange): the chain's
        motion, and only it, places the visual (the URDF's other joints sit at rest).
        """
        if self._placer is None:
            raise ModelError("these visuals were not made by load_visuals: no kinematics to place them")
        return self._placer.chain_bodies(tip)


def load_visuals(
    urdf: str | Path,
    joint_names: Sequence[str],
    base_frame: str | None = None,
    package_dirs: Sequence[Path] = (),
    *,
    mesh_dir: Path | None = None,
) -> RobotVisuals:
    """The visuals of a URDF file, ready to be placed at the chain's joint values.

    Mesh files are resolved, never read (:func:`mdhcal.model.packages.resolve_mesh`).

    Args:
        urdf: The URDF file (the exported corrected URDF, or any robot's).
        joint_names: The calibrated chain's joints in order (``MdhTable.joint_names``).
        base_frame: The URDF link the chain's base is (``--base-frame`` of an
            extracted chain); None for the URDF's root link.
        package_dirs: Where ``package://`` is looked up, in order, as given
            (usually :func:`mdhcal.model.packages.find_package_dirs`).
        mesh_dir: Where relative mesh paths (``meshes/a.stl``, ``file://meshes/a.stl``)
            start; None for the URDF's own folder. A corrected URDF written into an
            output folder passes the original URDF's folder here.

    Raises:
        InputError: for a missing file, XML that is not a URDF tree, or a visual's bad size or colour.
        ModelError: for an unknown base link or chain joint, or a model Pinocchio cannot build.
    """
    path = Path(urdf)
    root = read_urdf_file(path)
    base = _base_link(root, base_frame)
    records = read_visuals(root, path, package_dirs, mesh_dir)
    from lxml import etree

    names = [f"{record.link}_{record.index}" for record in records]
    try:
        placer = _Placer(etree.tostring(root, encoding="unicode"), joint_names, base, names)
    except (RuntimeError, ValueError) as err:
        raise ModelError(f"{path}: Pinocchio cannot build the model: {err}") from err
    visuals = tuple(
        Visual(
            name,
            record.link,
            record.shape.kind,
            record.shape.mesh_path,
            record.shape.mesh_scale,
            record.shape.size,
            record.rgba,
            record.note,
        )
        for name, record in zip(_safe_names(names), records)
    )
    notes = tuple(visual.note for visual in visuals if visual.note is not None)
    return RobotVisuals(root.get("name") or "robot", path, visuals, notes, tuple(joint_names), base, placer)


def _base_link(root: etree._Element, base_frame: str | None) -> str:
    """``base_frame``, checked to be a link, or the root link (the one that is no joint's child)."""
    links = [link.get("name") for link in root.findall("link")]
    if base_frame is None:
        children = {joint.find("child").get("link") for joint in root.findall("joint")}
        return next(name for name in links if name not in children)
    if base_frame not in links:
        raise ModelError(
            f"URDF '{clipped(root.get('name'))}' has no link '{clipped(base_frame)}' (links: {', '.join(links)})"
        )
    return base_frame


def _safe_names(names: Sequence[str]) -> list[str]:
    """The names with '/' replaced, made unique by a suffix where that made two equal."""
    out: list[str] = []
    taken: set[str] = set()
    for name in names:
        candidate, k = name.replace("/", "_"), 1
        unique = candidate
        while unique in taken:
            unique, k = f"{candidate}-{k}", k + 1
        taken.add(unique)
        out.append(unique)
    return out


def magnified_placements(nominal: npt.ArrayLike, corrected: npt.ArrayLike, factor: float) -> Array:
    """The corrected placements with their difference from the nominal ones scaled by ``factor``.

    T_nom exp(factor log(T_nom^-1 T_corr)) per placement (``pin.log6`` / ``pin.exp6``):
    factor 0 gives the nominal placement, 1 the corrected one, 2 twice the correction.

    Args:
        nominal: Placements [m], shape (..., 4, 4).
        corrected: Placements [m], the same shape.
        factor: How much the correction is magnified.

    Returns:
        Placements [m], shape (..., 4, 4).
    """
    nominal, corrected = np.asarray(nominal, dtype=float), np.asarray(corrected, dtype=float)
    if nominal.shape != corrected.shape or nominal.shape[-2:] != (4, 4):
        raise ValueError(f"expected two arrays of shape (..., 4, 4), got {nominal.shape} and {corrected.shape}")
    flat_nominal, flat_corrected = nominal.reshape(-1, 4, 4), corrected.reshape(-1, 4, 4)
    out = np.empty_like(flat_nominal)
    for k, (first, second) in enumerate(zip(flat_nominal, flat_corrected)):
        start = pin.SE3(first[:3, :3], first[:3, 3])
        difference = start.actInv(pin.SE3(second[:3, :3], second[:3, 3]))
        out[k] = (start * pin.exp6(factor * pin.log6(difference))).homogeneous
    return out.reshape(nominal.shape)


__all__ = ["RobotVisuals", "Visual", "load_visuals", "magnified_placements"]
