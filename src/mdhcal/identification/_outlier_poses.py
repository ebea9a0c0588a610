"""The poses the outlier test flags in a solved problem, with their largest sphere residual.

The test (:func:`.robust.flag_outliers`) sees the whitened Jacobian of the free parameters at the
solution a block of poses at a time, the solver's normal equations there, and the first round when the
solver's last pass took it (:mod:`._deletion`).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ._blocked import normal_equations
from ._deletion import first_round
from ._whitening import whitened_rows
from .problem import IdentificationProblem
from .robust import flag_outliers

Array = npt.NDArray[np.float64]


def flagged_poses(
    problem: IdentificationProblem, x: Array, free: Array, residuals: Array
) -> tuple[tuple[str, float], ...]:
    """Flagged poses (:func:`mdhcal.identification.robust.flag_outliers`) with their largest sphere residual [m]."""
    sigma = problem.sigma[..., None]

    def jacobian(poses: slice) -> Array:  # a block at a time: the whole is (M, S, 3, F), 550 MB at 1M poses
        residual, jac = problem.evaluate_poses(x, poses)
        seen = problem.visible[poses]
        if not seen.all():  # the rows of every sphere, whitened (the unseen ones are set to 0 by the test)
            columns = np.moveaxis(jac, -1, 0)[free]  # (F, B, S, 3): one copy
            columns /= sigma[None, poses]
            return np.moveaxis(columns, 0, -1)
        # Whitened in place as the solver's passes do, then the free columns: one row-major copy, whose
        # (B, S, 3, F) view the test reshapes to rows (3 S B, F) without another.
        stacked = whitened_rows(residual, jac, 1.0 / problem.sigma[poses], seen, overwrite=True)[1]
        return stacked[:, free].reshape(jac.shape[:-1] + (len(free),))

    known = None
    if problem.orientation is None:  # the solver's normal equations at x hold the same rows (no rotation rows)
        equations = normal_equations(problem, x)
        known = equations.normal[np.ix_(free, free)], equations.gradient[free]
    test = flag_outliers(
        residuals,
        jacobian,
        problem.visible,
        problem.prior_precision[np.ix_(free, free)],
        normal_equations=known,
        first_round=first_round(problem, x, free),  # taken in the solver's last pass, when it was
        sigma=problem.sigma,  # whitened a block at a time: no (M, S, 3) copy
    )
    flagged = residuals[test.flagged]
    miss = np.nanmax(np.sqrt(np.einsum("msk,msk->ms", flagged, flagged)), axis=1)  # largest |r| per pose
    return tuple((problem.pose_ids[i], float(d)) for i, d in zip(test.flagged, miss, strict=True))
