"""The whitened rows of a block's residual and Jacobian: each seen sphere's rows times its weight.

A pass over a million poses whitens some hundred blocks of (P, B, S, 3) Jacobian columns: each column is
multiplied by the weight of each of its rows as one long loop over the block's rows.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]


def whitened_rows(
    residual: Array, jac: Array, weight: Array, rows: Array, overwrite: bool = False
) -> tuple[Array, Array]:
    """The seen rows of a residual (B, S, 3) and Jacobian (B, S, 3, P), each times its weight (B, S).

    With ``overwrite`` a Jacobian whose rows are all seen is whitened in place (no copy).

    Returns:
        The residual (K,) and the Jacobian (K, P), K = 3 x the spheres seen: a view of a
        parameter-major array (one copy of the Jacobian, taken column by column), whose
        ``J^T J`` is one product.
    """
    columns = np.moveaxis(jac, -1, 0)  # (P, B, S, 3): contiguous for a Jacobian of :func:`column_array`
    if rows.all():
        flat = columns.reshape(len(columns), -1)  # (P, K): a view of a contiguous Jacobian, else a copy
        row_weight = np.repeat(weight.reshape(-1), 3)  # each row's: one long loop a column, not loops of 3
        in_place = overwrite or not np.may_share_memory(flat, jac)
        stacked_jac = np.multiply(flat, row_weight, out=flat if in_place else None)
        stacked_residual = residual * weight[..., None]
    else:
        weight = weight[rows]  # the seen rows are picked first, one copy of the Jacobian
        stacked_jac = columns[:, rows]
        stacked_jac *= weight[None, :, None]
        stacked_residual = residual[rows] * weight[:, None]
    return stacked_residual.reshape(-1), stacked_jac.reshape(len(columns), -1).T
