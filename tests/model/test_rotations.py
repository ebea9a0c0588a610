"""The SO(3) exponential and its right Jacobian, checked against scipy and finite differences."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from mdhcal.model.rotations import exp_so3, right_jacobian_so3

VECTORS = [np.zeros(3), np.array([0.3, -0.2, 0.1]), np.array([1e-9, 0.0, -2e-9]), np.array([-1.2, 2.0, 0.7])]


@pytest.mark.parametrize("w", VECTORS)
def test_exp_so3_is_scipys_rotation_of_the_rotation_vector(w: np.ndarray) -> None:
    np.testing.assert_allclose(exp_so3(w), Rotation.from_rotvec(w).as_matrix(), atol=1e-14)


@pytest.mark.parametrize("w", VECTORS)
def test_right_jacobian_so3_matches_finite_differences(w: np.ndarray) -> None:
    """Exp(w)^T Exp(w + h e_k) = Exp(h Jr e_k) + O(h^2): column k is Log(...) / h."""
    h = 1e-6
    base = Rotation.from_rotvec(w)
    expected = np.column_stack(
        [
            (
                (base.inv() * Rotation.from_rotvec(w + h * e)).as_rotvec()
                - (base.inv() * Rotation.from_rotvec(w - h * e)).as_rotvec()
            )
            / (2 * h)
            for e in np.eye(3)
        ]
    )
    np.testing.assert_allclose(right_jacobian_so3(w), expected, atol=1e-8)
