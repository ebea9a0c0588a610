"""Which column of a measurement CSV holds what: the header's reading, shared by both row parsers."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class _Layout:
    """Which column holds what."""

    names: tuple[str, ...]
    joints: tuple[int, ...]  # column of q1..qN
    spheres: tuple[tuple[int, int, int], ...]  # columns of x, y, z of each sphere
    joint_units: tuple[str, ...]  # unit of each joint column
    point_unit: str  # unit of the sphere columns
    numbered: bool
    optional: dict[str, int]
    sphere_sigmas: tuple[int, ...] = ()  # columns sigma1_mm..sigmaS_mm, if given
