"""Controller joint conventions: an affine map from controller joints to model joints.

Controllers don't always report the model's joint variables: some flip a
joint's sign or shift its zero, and FANUC arms report J3 relative to the
horizontal, so the model's third angle is J2 + J3. The model file declares::

    q_model = matrix . q_controller + offset        (SI: rad, m)

and every input (CSV joint columns) and output (corrected joint commands) of
mdhcal goes through it. In the MD-H YAML it reads (offsets in the joint's
display unit, deg or mm)::

    controller_map:
      matrix: [[1, 0, 0, ...], [0, 1, 0, ...], [0, 1, 1, ...], ...]
      offset: [0, 0, -90, ...]
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._yaml import line_of
from ..exceptions import InputError

Array = npt.NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class JointMap:
    """q_model = matrix q_controller + offset.

    Attributes:
        matrix: shape (n, n), invertible, read-only.
        offset: [rad or m], shape (n,), read-only.
    """

    matrix: Array
    offset: Array

    def __post_init__(self) -> None:
        matrix = np.array(self.matrix, dtype=float)
        offset = np.array(self.offset, dtype=float)
        n = len(offset)
        if matrix.shape != (n, n):
            raise ValueError(f"matrix must be {n}x{n}, got {matrix.shape}")
        if not np.all(np.isfinite(matrix)) or abs(np.linalg.det(matrix)) < 1e-12:
            raise ValueError("matrix must be finite and invertible")
        for name, value in (("matrix", matrix), ("offset", offset)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @classmethod
    def identity(cls, n: int) -> JointMap:
        return cls(np.eye(n), np.zeros(n))

    @property
    def is_identity(self) -> bool:
        return bool(np.array_equal(self.matrix, np.eye(len(self.offset))) and not np.any(self.offset))

    def to_model(self, q_controller: npt.ArrayLike) -> Array:
        """Model joint variables from controller values, shape like the input (..., n)."""
        return np.asarray(q_controller, dtype=float) @ self.matrix.T + self.offset

    def to_controller(self, q_model: npt.ArrayLike) -> Array:
        """Controller values from model joint variables, shape like the input (..., n)."""
        return np.linalg.solve(self.matrix, (np.asarray(q_model, dtype=float) - self.offset).T).T


def joint_map_from_yaml(block: object, display_factors: Array, path: Path | None, parent: object = None) -> JointMap:
    """Parse a ``controller_map`` YAML block.

    Args:
        block: The parsed block (mapping with ``matrix`` and ``offset``).
        display_factors: SI -> display factor of each model joint (deg or mm), shape (n,).
        path: File named in errors.
        parent: The mapping holding the block, for its line number.
    """
    n = len(display_factors)
    where = {"path": path, "line": line_of(parent, "controller_map"), "field": "controller_map"}
    if not isinstance(block, dict):
        raise InputError("expected a mapping with 'matrix' and 'offset'", **where)
    matrix = block.get("matrix", np.eye(n).tolist())
    offset = block.get("offset", [0.0] * n)
    try:
        matrix = np.array(matrix, dtype=float)
        offset = np.array(offset, dtype=float) / display_factors
        return JointMap(matrix, offset)
    except (ValueError, TypeError) as err:
        raise InputError(f"bad controller map: {err} (the model has {n} joints)", **where) from err


def joint_map_to_yaml(joint_map: JointMap, display_factors: Array) -> dict:
    """The YAML block of a map (offsets in deg / mm)."""
    return {
        "matrix": [[float(v) for v in row] for row in joint_map.matrix],
        "offset": [float(v) for v in joint_map.offset * display_factors],
    }
