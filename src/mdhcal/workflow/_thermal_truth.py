"""The thermal side of a virtual cell: row temperatures and a true thermal drift (``mdhcal simulate``).

Private to :mod:`.simulating`. Its random numbers come from their own stream of the seed, so a
simulation without temperatures is the one it always was, and switching them on keeps the
poses and the noise.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..identification import ThermalModel, thermal_parameters
from ..model.mdh import MdhTable

Array = npt.NDArray[np.float64]

_STREAM = 0x7E4A  # the thermal stream's key beside the seed
TRUTH_REFERENCE_C = 20.0  # [deg C] the true errors hold at 20 deg C (ISO 1), whatever the rows' temperatures


def thermal_truth(
    table: MdhTable, seed: int, thermal_lengths: tuple[float, float] | None, thermal_joints: float, reference_c: float
) -> ThermalModel | None:
    """The true drift: each length's coefficient uniform in ``thermal_lengths`` [1/K], each joint offset's
    rate uniform in +-``thermal_joints`` [rad/K], about ``reference_c`` [deg C]; None without either."""
    if thermal_lengths is None and not thermal_joints:
        return None
    parameters = thermal_parameters(table)
    rng = np.random.default_rng((seed, _STREAM))
    low, high = thermal_lengths if thermal_lengths is not None else (0.0, 0.0)
    draws = rng.uniform(size=len(parameters))
    values = np.array(
        [
            (2.0 * u - 1.0) * thermal_joints if p.kind == "theta" else low + u * (high - low)
            for p, u in zip(parameters, draws)
        ]
    )
    return ThermalModel(parameters, values, float(reference_c), table)


def row_temperatures(
    seed: int, counts: list[int], temperature_range_c: tuple[float, float] | None, validation_c: float | None
) -> list[Array | None]:
    """Each set's row temperatures [deg C], shape (M_k,): uniform in the range; the second (validation)
    set at ``validation_c`` when given; Nones without a range."""
    if temperature_range_c is None:
        return [None] * len(counts)
    rng = np.random.default_rng((seed, _STREAM, 1))
    low, high = temperature_range_c
    out: list[Array | None] = [rng.uniform(low, high, size=n) for n in counts]
    if validation_c is not None and len(counts) > 1:
        out[1] = np.full(counts[1], float(validation_c))
    return out


def thermal_comment(model: ThermalModel | None) -> tuple[str, ...]:
    """The truth line of a data file: each coefficient in ppm/K or urad/K, and the reference."""
    if model is None:
        return ()
    values = ", ".join(
        f"{p.name} = {v * p.to_display:.3f}" for p, v in zip(model.parameters, model.values, strict=True)
    )
    return (
        f"true thermal drift (ppm/K for lengths, urad/K for joint offsets): {values}; "
        f"reference {model.reference_c:g} deg C",
    )
