"""The registration of the measurement model: the tracker-to-base transform ``T = Exp(delta) . T0`` and its columns.

``T0`` is a closed-form rigid fit (Kabsch) of the measured (tracker) points onto the
nominal (base) ones, ``delta`` = (base_tx, base_ty, base_tz, base_rx, base_ry, base_rz)
a left perturbation in base axes (:mod:`.problem`).

Private to :mod:`mdhcal.identification`.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..exceptions import IdentificationError
from ..model.robot import MdhRobot
from ..model.rotations import exp_so3, right_jacobian_so3
from .jacobian import predict_points
from .parameters import BASE, ParameterSet

Array = npt.NDArray[np.float64]

_TRANSLATIONS = {"tx": 0, "ty": 1, "tz": 2}


def rigid_fit(source: Array, target: Array) -> Array:
    """Closed-form rigid transform T minimising |T source - target| (Kabsch/Umeyama, no scale).

    Args:
        source, target: Corresponding points [m], shape (K, 3), K >= 3 not collinear.

    Returns:
        T, shape (4, 4).
    """
    from scipy.spatial.transform import Rotation

    c_source, c_target = source.mean(axis=0), target.mean(axis=0)
    rotation, _ = Rotation.align_vectors(target - c_target, source - c_source)
    transform = np.eye(4)
    transform[:3, :3] = rotation.as_matrix()
    transform[:3, 3] = c_target - transform[:3, :3] @ c_source
    return transform


def base_perturbation(delta: Array) -> Array:
    """Exp of the 6-vector (translation [m], rotation vector [rad]) as a 4x4 transform."""
    transform = np.eye(4)
    transform[:3, :3] = exp_so3(delta[3:])
    transform[:3, 3] = delta[:3]
    return transform


def registration_start(
    nominal: MdhRobot, q: Array, measured: Array, visible: Array, offsets: Array, frame: str
) -> Array:
    """The start of the tracker-to-base transform, shape (4, 4): the identity for base-frame points, else
    the Kabsch fit of the measured (tracker) points onto the nominal (base) ones."""
    if frame != "tracker":
        return np.eye(4)
    predicted = predict_points(nominal, q, offsets)
    if visible.sum() < 3:
        raise IdentificationError("the tracker frame needs at least 3 measured points", points=int(visible.sum()))
    return rigid_fit(measured[visible], predicted[visible])


def fill_base_columns(jac: Array, parameters: ParameterSet, delta: Array, lever: Array) -> None:
    """Write the registration group's columns of d(model)/dx into ``jac`` (..., 3, P), in place.

    ``T p = Exp(w) (T0 p) + t``, so ``d(T p)/dt = I`` and ``d(T p)/dw_k = (Jl(w) e_k) x (T p - t)``, with
    ``Jl`` the left Jacobian of SO(3) (``right_jacobian_so3`` is the right one, ``Jl = Jr^T``). The
    residual is ``T p - model``, so the "model" column is the negative.

    Args:
        jac: The Jacobian, shape (..., 3, P).
        parameters: Its columns.
        delta: The registration group's values (tx, ty, tz [m], rx, ry, rz [rad]), shape (6,).
        lever: The points ``T p`` [m], shape (..., 3) (the model's for the consistent Jacobian).
    """
    left_jacobian = right_jacobian_so3(delta[3:]).T
    lever = lever - delta[:3]
    for k in parameters.group_indices(BASE):
        kind = parameters.parameters[k].kind
        if kind in _TRANSLATIONS:
            jac[..., _TRANSLATIONS[kind], k] = -1.0
        else:
            jac[..., k] = -np.cross(left_jacobian[:, "xyz".index(kind[1])], lever)
