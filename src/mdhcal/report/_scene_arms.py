"""The arms of the meshcat scene: meshcat objects from URDF visuals, their node matrices at every pose, bounds.

A visual is a record of :mod:`mdhcal.model.visuals` (``kind`` mesh, box,
cylinder or sphere; ``mesh_path``, ``mesh_scale``, ``size``, ``rgba``). Meshes
are embedded as their bytes (meshcat's ``*MeshGeometry.from_file``), so the
static page needs no file. meshcat is imported only inside the functions.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ._dae import UnsafeDae, clean_dae

if TYPE_CHECKING:
    from ..calibration.calibration import Calibration

Array = npt.NDArray[np.float64]

# three.js cylinders run along their y axis, URDF cylinders along z: Rx(+90 deg) turns y into z.
_CYLINDER_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])
MESH_BYTES_LIMIT = 64_000_000  # [bytes] the largest mesh file embedded in a scene (a robot part is far smaller)
_MESH_LOADERS = {".stl": "StlMeshGeometry", ".obj": "ObjMeshGeometry", ".dae": "DaeMeshGeometry"}


def meshcat_object(visual: Any, material: Any) -> Any:
    """The meshcat mesh of one visual, with ``material``.

    Raises:
        ValueError: on a kind or mesh format meshcat cannot draw.
    """
    import meshcat.geometry as g

    kind = visual.kind
    if kind == "mesh":
        loader = _MESH_LOADERS.get(Path(visual.mesh_path).suffix.lower())
        if loader is None:
            raise ValueError(f"meshcat cannot draw the mesh {visual.mesh_path} (only .stl, .obj, .dae)")
        if loader == "DaeMeshGeometry":  # its XML read strictly, without a URL left to fetch
            geometry = g.MeshGeometry(clean_dae(visual.mesh_path)[0], "dae")
        else:
            geometry = getattr(g, loader).from_file(str(visual.mesh_path))
    elif kind == "box":
        geometry = g.Box([float(s) for s in visual.size])
    elif kind == "cylinder":
        radius, length = _cylinder(visual)
        geometry = g.Cylinder(length, radius)
    elif kind == "sphere":
        geometry = g.Sphere(float(np.ravel(visual.size)[0]))
    else:
        raise ValueError(f"unknown visual kind {kind!r}")
    return g.Mesh(geometry, material)


def intrinsic(visual: Any) -> Array:
    """What turns meshcat's object into the URDF visual's own frame: mesh scale, cylinder axis (4, 4)."""
    if visual.kind == "cylinder":
        return _CYLINDER_TO_Z.copy()
    if visual.kind == "mesh" and visual.mesh_scale is not None:
        return np.diag([*np.broadcast_to(np.asarray(visual.mesh_scale, dtype=float), (3,)), 1.0])
    return np.eye(4)


def local_bounds(visual: Any) -> Array:
    """Lower and upper corner of the visual in its own frame [m], shape (2, 3).

    A mesh that trimesh cannot read counts as a point at its origin (only the
    camera framing uses these bounds).
    """
    if visual.kind == "box":
        half = 0.5 * np.asarray(visual.size, dtype=float)
    elif visual.kind == "cylinder":
        radius, length = _cylinder(visual)
        half = np.array([radius, radius, 0.5 * length])
    elif visual.kind == "sphere":
        half = np.full(3, float(np.ravel(visual.size)[0]))
    else:
        bounds = _mesh_bounds(str(visual.mesh_path))
        scale = np.broadcast_to(np.asarray(visual.mesh_scale if visual.mesh_scale is not None else 1.0, float), (3,))
        corners = np.sort(bounds * scale, axis=0)
        return corners
    return np.array([-half, half])


def full_model_placements(
    calibration: Calibration,
    bodies: Sequence[int],
    nominal_placements: Array,
    q: Array,
    payload_kg: npt.ArrayLike,
) -> Array:
    """The nominal URDF's visuals carried by the calibration's full model: what the numbers describe.

    A visual on the body of chain joint k sits at ``B_k(q) X`` on the nominal chain
    (``B_k`` the frame ``link_k`` in the base, or the flange for k = n + 1, ``X`` fixed); on the full model it sits at
    ``B'_k(q + dq) X``, with ``B'`` the corrected chain and ``dq`` the joint deflection
    at the pose's payload (:meth:`~mdhcal.calibration.Calibration.joint_deflection`).
    So each placement is moved by ``B'_k(q + dq) B_k(q)^-1``; visuals on the base stay.

    Args:
        calibration: The calibration.
        bodies: Per visual, its chain joint (1-based), 0 for the base, n + 1 for the flange, (V,)
            (:meth:`mdhcal.model.visuals.RobotVisuals.chain_bodies`).
        nominal_placements: The visuals on the nominal chain at ``q``, base frame [m], shape (P, V, 4, 4).
        q: Commanded joints [rad or m], shape (P, n).
        payload_kg: Each pose's payload [kg], shape (P,).

    Returns:
        Placements [m], shape (P, V, 4, 4).
    """
    q = np.asarray(q, dtype=float)
    deflected = q + calibration.joint_deflection(q, payload_kg=payload_kg)
    nominal = calibration.nominal_robot().joint_placements(q)[:, : q.shape[1]]
    corrected = calibration.corrected_robot().joint_placements(deflected)[:, : q.shape[1]]
    flange = calibration.corrected_robot().flange_poses(deflected) @ np.linalg.inv(
        calibration.nominal_robot().flange_poses(q)
    )
    base = np.broadcast_to(np.eye(4), (len(q), 1, 4, 4))
    moves = np.concatenate([base, corrected @ np.linalg.inv(nominal), flange[:, None]], axis=1)  # (P, n + 2, 4, 4)
    return moves[:, list(bodies)] @ nominal_placements


def magnified_layer(nominal: Array, layer: Array, factor: float) -> Array:
    """A layer's placements (P, V, 4, 4) with their difference from the nominal ones magnified as the
    corrected arm's; as they are when the factor is 1 or the two URDFs have different visuals."""
    if factor == 1.0 or nominal.shape != layer.shape:
        return layer
    from ..model.visuals import magnified_placements

    return magnified_placements(nominal, layer, factor)


def world_corners(bounds: Array, placements: Array) -> Array:
    """Corners of local boxes (V, 2, 3) placed by (..., V, 4, 4), shape (..., V, 8, 3) [m]."""
    pick = np.array(np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij")).reshape(3, -1).T  # (8, 3)
    local = bounds[:, pick, [0, 1, 2]]  # (V, 8, 3)
    return np.einsum("...vij,vkj->...vki", placements[..., :3, :3], local) + placements[..., None, :3, 3]


def column_major(matrices: Array, decimals: int = 6) -> list:
    """Transforms (..., 4, 4) as nested lists of 16 numbers in meshcat's (column-major) order."""
    flat = np.swapaxes(matrices, -1, -2).reshape(*matrices.shape[:-2], 16)
    return np.round(flat, decimals).tolist()


def _cylinder(visual: Any) -> tuple[float, float]:
    """(radius, length) [m] of a cylinder visual."""
    radius, length = (float(v) for v in np.ravel(visual.size)[:2])
    return radius, length


def _mesh_bounds(path: str) -> Array:
    bounds = _read_bounds(path)
    return np.zeros((2, 3)) if bounds is None else bounds


@lru_cache(maxsize=256)
def _read_bounds(path: str) -> Array | None:
    """The mesh's bounds (2, 3) as trimesh reads them; None for a file too large, unreadable or without faces."""
    import trimesh  # declared in pyproject.toml (yourdfpy needs it too)

    try:
        if os.path.getsize(path) > MESH_BYTES_LIMIT:
            return None
        if path.lower().endswith(".dae"):
            clean_dae(path)  # strict XML first: trimesh's reader would expand entities
        loaded = trimesh.load(path, force="mesh")
    except Exception as err:  # noqa: BLE001 trimesh's readers raise any type (pycollada: a DAE missing nodes)
        # an unreadable mesh (UnsafeDae too): the caller draws a 5 cm box and a note saying so
        del err
        return None
    bounds = getattr(loaded, "bounds", None)
    return None if bounds is None else np.asarray(bounds, dtype=float)


def _unreadable(path: str) -> str | None:
    """Why meshcat should not embed this mesh file (too large, not a mesh of its format), or None."""
    if path.lower().endswith(".dae"):
        try:
            clean_dae(path)
        except UnsafeDae as err:
            return str(err)
    if _read_bounds(path) is not None:
        return None
    try:
        size = os.path.getsize(path)
    except OSError as err:
        return f"cannot be read ({err.strerror})"
    if size > MESH_BYTES_LIMIT:
        return f"is {size / 1e6:.0f} MB (at most {MESH_BYTES_LIMIT / 1e6:.0f} MB are embedded)"
    return f"is not a {Path(path).suffix.lower().lstrip('.').upper()} mesh trimesh can read"


def drawable(visuals: tuple[Any, ...]) -> tuple[tuple[Any, ...], list[str]]:
    """The visuals with a box in place of each mesh meshcat cannot draw (not .stl/.obj/.dae), and a note for each.

    The box is the mesh's bounds when trimesh reads it, else 5 cm. A .stl/.obj/.dae file is embedded only
    when trimesh reads it as a mesh with faces and it is at most :data:`MESH_BYTES_LIMIT` bytes (a URDF
    naming ``/etc/passwd`` as ``part.stl``, or a 3 GB file, gets a 5 cm box and a note).
    """
    from dataclasses import replace

    out, notes = [], []
    for visual in visuals:
        if visual.kind == "mesh" and Path(visual.mesh_path).suffix.lower() not in _MESH_LOADERS:
            bounds = local_bounds(visual)
            size = tuple(float(s) for s in np.maximum(bounds[1] - bounds[0], 0.05))
            notes.append(
                f"{visual.link}: a box stands in for {Path(visual.mesh_path).name} (meshcat draws .stl, .obj, .dae)"
            )
            visual = replace(visual, kind="box", mesh_path=None, size=size)
        elif visual.kind == "mesh" and (why := _unreadable(str(visual.mesh_path))) is not None:
            notes.append(f"{visual.link}: a 5 cm box stands in for {Path(visual.mesh_path).name}, which {why}")
            visual = replace(visual, kind="box", mesh_path=None, size=(0.05, 0.05, 0.05))
        out.append(visual)
    return tuple(out), notes
