"""Plain-numpy geometry of the meshcat scene: sphere and arrow meshes, transforms, colours.

Nothing here imports meshcat: the meshes are vertex, face and colour arrays
that :mod:`mdhcal.report._drawing` hands to it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
Faces = npt.NDArray[np.int64]

RESIDUAL_STOPS = np.array([[0.0, 0.65, 0.25], [0.95, 0.8, 0.1], [0.85, 0.1, 0.1]])  # green, yellow, red


def residual_colors(norms: npt.ArrayLike, vmax: float) -> Array:
    """Colours of residual norms: green at 0, yellow at vmax / 2, red at vmax and above.

    Args:
        norms: Residual norms [m], shape (M,).
        vmax: The norm drawn red [m], > 0.

    Returns:
        RGB in [0, 1], shape (M, 3).
    """
    t = 2.0 * np.clip(np.asarray(norms, dtype=float).reshape(-1) / vmax, 0.0, 1.0)
    low = np.minimum(t.astype(int), 1)
    frac = (t - low)[:, None]
    return (1.0 - frac) * RESIDUAL_STOPS[low] + frac * RESIDUAL_STOPS[low + 1]


def hex_color(rgb: Any) -> int:
    """An RGB triple in [0, 1] as the integer 0xRRGGBB that three.js takes."""
    r, g, b = (int(round(255 * float(np.clip(c, 0.0, 1.0)))) for c in rgb[:3])
    return (r << 16) | (g << 8) | b


def sphere_mesh(centers: Array, radius: float, colors: Array) -> tuple[Array, Faces, Array]:
    """One mesh of M spheres: vertices (K, 3) [m], faces (F, 3), vertex colours (K, 3)."""
    lat, lon = np.meshgrid(np.linspace(0.0, np.pi, 9), np.linspace(0.0, 2.0 * np.pi, 13), indexing="ij")
    unit = np.stack([np.sin(lat) * np.cos(lon), np.sin(lat) * np.sin(lon), np.cos(lat)], axis=-1).reshape(-1, 3)
    a = (np.arange(8)[:, None] * 13 + np.arange(12)[None, :]).ravel()
    template = np.concatenate([np.stack([a, a + 13, a + 1], 1), np.stack([a + 1, a + 13, a + 14], 1)])
    return _tile(centers[:, None, :] + radius * unit[None], template, colors)


def arrow_mesh(starts: Array, ends: Array, radius: float, colors: Array) -> tuple[Array, Faces, Array]:
    """One mesh of M arrows (shaft of ``radius`` [m] and cone) from ``starts`` to ``ends`` [m], shape (M, 3)."""
    length = np.linalg.norm(ends - starts, axis=1, keepdims=True)
    unit = np.where(length > 1e-12, (ends - starts) / np.maximum(length, 1e-12), [0.0, 0.0, 1.0])
    neck = ends - np.minimum(0.5 * length, 8.0 * radius) * unit
    helper = np.where(np.abs(unit[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    e1 = np.cross(helper, unit)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    angle = np.linspace(0.0, 2.0 * np.pi, 10, endpoint=False)[None, :, None]
    ring = np.cos(angle) * e1[:, None] + np.sin(angle) * np.cross(unit, e1)[:, None]  # (M, 10, 3)
    rings = [starts[:, None] + radius * ring, neck[:, None] + radius * ring, neck[:, None] + 2.5 * radius * ring]
    vertices = np.concatenate([*rings, ends[:, None], starts[:, None]], axis=1)  # (M, 32, 3)
    k = np.arange(10)
    n = (k + 1) % 10
    template = np.concatenate(
        [np.stack([r + k, r + n, r + 10 + k], 1) for r in (0, 10)]
        + [np.stack([r + n, r + 10 + n, r + 10 + k], 1) for r in (0, 10)]
        + [np.stack([20 + k, 20 + n, np.full(10, 30)], 1), np.stack([n, k, np.full(10, 31)], 1)]
    )
    return _tile(vertices, template, colors)


def _tile(vertices: Array, template: Faces, colors: Array) -> tuple[Array, Faces, Array]:
    """Merge M copies: vertices (M, V, 3), the faces of one copy (F, 3), one colour per copy (M, 3)."""
    m, v = vertices.shape[:2]
    faces = (template[None] + v * np.arange(m)[:, None, None]).reshape(-1, 3)
    return vertices.reshape(-1, 3), faces, np.repeat(colors, v, axis=0)


def select_copies(mesh: tuple[Array, Faces, Array], count: int, mask: npt.ArrayLike) -> tuple[Array, Faces, Array]:
    """The copies ``mask`` (shape (count,) of bool) of a mesh of ``count`` equal copies (as :func:`_tile` makes)."""
    vertices, faces, colors = mesh
    per = len(vertices) // count
    template = faces[: len(faces) // count]
    picked = np.asarray(mask)
    return _tile(vertices.reshape(count, per, 3)[picked], template, colors.reshape(count, per, 3)[picked, 0])


def merge_meshes(parts: list[tuple[Array, Faces, Array]]) -> tuple[Array, Faces, Array]:
    """One mesh of several (vertices (V, 3), faces (F, 3), colours (V, 3)), in their order."""
    offsets = np.cumsum([0] + [len(v) for v, _, _ in parts[:-1]])
    vertices = np.concatenate([v for v, _, _ in parts])
    faces = np.concatenate([f + o for (_, f, _), o in zip(parts, offsets, strict=True)])
    return vertices, faces, np.concatenate([c for _, _, c in parts])


def translation(offset: Any) -> Array:
    """The transform (4, 4) that moves by ``offset`` [m], shape (3,)."""
    transform = np.eye(4)
    transform[:3, 3] = offset
    return transform
