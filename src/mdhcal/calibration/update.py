"""Online update: a few new poses refresh an old calibration (Table 10, "online parameter update").

A maximum a-posteriori step: the previous estimate and its covariance are the
prior, widened by the drift since (a random walk, i.e. additive prior
inflation)::

    prior mean  = previous values
    prior cov   = previous covariance + Q,   Q = diag(q_j^2)

Wear and maintenance move a few parameters, not all: so Q is not fixed but
learnt from the new poses by automatic relevance determination (MacKay's
evidence updates on the linearised problem, starting from ``drift``: 0.05 mm
for lengths, 0.01 deg for angles, one sigma). Parameters whose change the data
do not support get q_j -> 0 and keep their old value; the few that moved get
the room they need. ``learn_drift=False`` uses the fixed ``drift`` instead.
The tracker-to-base transform gets no prior: the tracker has usually moved, so
it is registered afresh. A 6-DoF probe's rotations are rows of their own, weighted
by their sigma_deg; a calibration without the probe's rotation gets it as new
columns (``probe_rx``.., no prior), as a new tracker does. The measurement sigma is taken as stated (variance
factor 1), since a handful of poses cannot estimate it.

The prior must be usable: :func:`check_prior_covariance` refuses a covariance
that is not positive definite. And a change is judged against it:
:func:`changes_beyond_prior` finds parameters that moved more than
``DRIFT_LIMIT`` (10) prior sigmas, sqrt(previous std^2 + drift^2) with the drift
the update allowed (at most 10 times ``drift``, so a move of more than about
5 mm or 1 deg): that is another arm, or a change that needs a new calibration.
"""

from __future__ import annotations

import hashlib
from dataclasses import replace
from pathlib import Path

import numpy as np
import numpy.typing as npt

from ..exceptions import InputError
from ..identification.parameters import (
    BASE,
    DEFLECTION_GROUPS,
    KINEMATIC,
    THERMAL,
    Parameter,
    ParameterSet,
    base_parameters,
    parameter_from_name,
)
from ..identification.problem import IdentificationProblem, build_identification_problem
from ..identification.result import IdentificationResult, result_from_solution
from ..identification.solvers import refine_start, solve
from ..identification.trust import Finding
from ..units import DEG, MM
from .calibration import Calibration, field_values
from .file_format import round_trip
from .records import ParameterCovariance, ParentRecord, UpdateRecord

Array = npt.NDArray[np.float64]

_ARD_TOLERANCE = 1e-3  # relative change of the ARD variances at which the fixed point has settled
# One sigma per update. The gravity coefficients drift as a compliance of 5e-9 rad/(N m) on a 100 kg link
# 0.1 m off the axis would (the payload's as that compliance with a centre of mass 0.1 m off); scale 10 ppm.
DEFAULT_DRIFT = {
    "m": 0.05 * MM,
    "rad": 0.01 * DEG,
    "rad/(N m)": 5e-9,
    "rad kg/(N m)": 5e-7,
    "rad kg/N": 5e-8,
    "rad/N": 5e-10,
    "1": 1e-5,
}
DRIFT_LIMIT = 10.0  # a change beyond this many prior sigmas (previous std and drift) is not a drift
DRIFT_BEYOND_PRIOR = "drift_beyond_prior"


def update_calibration(
    calibration: Calibration,
    measurements,
    *,
    drift: dict[str, float] | None = None,
    method: str = "damped",
    loss: str = "linear",
    parent_path: str | Path | None = None,
    learn_drift: bool = True,
    data_path: str | Path | None = None,
) -> tuple[IdentificationResult, Calibration]:
    """Update ``calibration`` with new ``measurements``.

    Args:
        calibration: The previous calibration (with its covariance).
        measurements: A few new poses (MeasurementSet).
        drift: One-sigma drift per SI unit since the last calibration.
        method, loss: As for :func:`mdhcal.identification.result.identify`.
        parent_path: The previous calibration file, recorded as the parent (hash, date).
        data_path: The new data file, recorded with its hash.
        learn_drift: Learn Q from the data (ARD); else use ``drift`` as given.

    Returns:
        The identification result of the update and the new calibration.

    Raises:
        InputError: the calibration has no covariance, or one that is not positive definite.
    """
    drift = DEFAULT_DRIFT if drift is None else drift
    check_prior_covariance(calibration, parent_path)
    problem = update_problem(calibration, measurements)
    parameters = problem.parameters
    growth = np.array([drift.get(q.unit, 0.0) ** 2 for q in parameters])
    if learn_drift:
        growth = _learn_drift(problem, calibration, growth)
    problem = replace(problem, prior_precision=_prior_precision(calibration, growth, len(parameters)))
    solution = solve(problem, method=method, loss=loss, start=problem.prior_mean, known_sigma=True)
    # An update may be rank deficient (what its poses cannot see keeps its previous value): the covariance of
    # an ill-conditioned solve is symmetric only to rounding, the file wants it symmetric to 1e-9.
    solution = replace(solution, covariance=(solution.covariance + solution.covariance.T) / 2.0)
    result = result_from_solution(problem, solution, method, loss)
    record = UpdateRecord(
        {unit: float(v) for unit, v in drift.items()}, learn_drift, _learnt(parameters, growth), len(result.pose_ids)
    )
    new = Calibration.from_result(
        result,
        data_path=data_path,
        payload_com=calibration.payload_com,
        payload_range_kg=calibration.payload_range,
        parent=_parent_record(calibration, parent_path),
        update=record,
    )
    return result, carried_prior(calibration, new)


def carried_prior(previous: Calibration, updated: Calibration) -> Calibration:
    """``updated`` with the previous uncertainty of the parameters its poses could not see.

    The update holds what its poses cannot see at the previous value (its prior mean), so
    that value keeps its previous uncertainty too: each such parameter that the previous
    covariance holds (not a tracker placement, which is registered afresh) stays
    ``identified``, with its previous std and its previous covariance rows and columns
    among the carried ones; its covariance with the parameters the update identified is
    0 (the update's own covariance is conditional on the held values). Without this, a
    held parameter would leave the covariance, and the next update of a chain would have
    no prior on it.
    """
    if previous.covariance is None or updated.covariance is None:
        return updated
    parameters, before = updated.parameters, previous.covariance.names
    carried = [
        n
        for n, status, p in zip(parameters.names, updated.status, parameters)
        if status == "held" and n in before and p.group != BASE
    ]
    if not carried:
        return updated
    own, block = updated.covariance.names, [before.index(n) for n in carried]
    names = tuple(n for n in parameters.names if n in own or n in carried)  # in the parameters' order
    order = [names.index(n) for n in (*own, *carried)]
    matrix = np.zeros((len(names), len(names)))
    matrix[np.ix_(order[: len(own)], order[: len(own)])] = updated.covariance.matrix
    matrix[np.ix_(order[len(own) :], order[len(own) :])] = previous.covariance.matrix[np.ix_(block, block)]
    std = np.array(updated.std)
    std[[parameters.index(n) for n in carried]] = np.sqrt(np.diag(previous.covariance.matrix)[block])
    status = tuple("identified" if n in carried else s for n, s in zip(parameters.names, updated.status))
    fields = {**field_values(updated), "status": status, "std": std, "covariance": ParameterCovariance(names, matrix)}
    return Calibration(**round_trip(fields))  # the numbers its file will hold, as from_result's


def check_prior_covariance(calibration: Calibration, path: str | Path | None = None) -> None:
    """Raise unless ``calibration`` has a covariance that can be a prior: positive definite (a Cholesky).

    The check is on the correlation matrix, so that parameters in m and rad weigh alike.

    Raises:
        InputError: naming ``path`` and the covariance field.
    """
    if calibration.covariance is None or not calibration.covariance.names:
        raise InputError(
            "the calibration has no covariance block: an update needs the previous uncertainty as its prior",
            path=path,
            field="covariance",
        )
    names, matrix = calibration.covariance.names, calibration.covariance.matrix
    variance = np.diag(matrix)
    bad = [n for n, v in zip(names, variance) if not v > 0.0]
    try:
        if bad:
            raise np.linalg.LinAlgError
        np.linalg.cholesky(matrix / np.sqrt(np.outer(variance, variance)))
    except np.linalg.LinAlgError:
        where = f" (the variance of {bad[0]} is {variance[names.index(bad[0])]:.3g})" if bad else ""
        reason = (
            f"the covariance matrix is not positive definite{where}: it cannot be the prior of an update "
            "(a Cholesky factorisation fails)"
        )
        raise InputError(reason, path=path, field="covariance.matrix") from None


def update_problem(calibration: Calibration, measurements) -> IdentificationProblem:
    """The update's problem: the calibration's parameters (plus a tracker placement for tracker-frame data),
    the previous values as prior mean and start (0 for the tracker placement), no prior precision yet."""
    parameters = calibration.parameters
    frame = getattr(measurements, "frame", "base")
    if frame == "tracker" and not len(parameters.group_indices(BASE)):
        parameters = parameters + base_parameters()  # the new session's tracker placement
    oriented = getattr(measurements, "oriented", None)
    if oriented is not None and oriented.any() and "probe_rx" not in parameters.names:  # the probe's rotation
        parameters = parameters + ParameterSet(tuple(parameter_from_name(f"probe_{k}") for k in ("rx", "ry", "rz")))
    problem = build_identification_problem(
        calibration.nominal_robot(),
        measurements,
        parameters,
        target_offsets=np.asarray(calibration.target_offsets),
        frame=frame,
        prior={},
        payload_com=calibration.payload_com,
        reference_temperature_c=calibration.reference_temperature_c,  # the thermal drift keeps its reference
    )
    mean = np.zeros(len(parameters))  # parameters added after the old ones (a new tracker) start at 0
    mean[: len(calibration.parameters)] = _prior_mean(calibration)
    if problem.orientation is not None and calibration.probe_rotation is not None:  # as the offsets: from the
        start = replace(problem.orientation, probe_rotation_start=calibration.probe_rotation)  # previous value
        problem = replace(problem, orientation=start)
    return refine_start(replace(problem, prior_mean=mean, informative_prior=True))


def changes_beyond_prior(
    previous: Calibration, updated: Calibration, limit: float = DRIFT_LIMIT
) -> tuple[Finding, ...]:
    """The robot's own parameters that moved more than ``limit`` prior sigmas, largest first.

    The prior sigma of a change is sqrt(previous std^2 + drift^2), with the drift the
    update allowed (learnt or given). A change beyond it is not a drift: another arm,
    or a crash that needs a new calibration. Parameters the previous calibration held
    have no prior (the update is free to move them) and are not judged.
    """
    names = previous.parameters.names
    before = {
        n: v for n, v, status in zip(names, previous.values, previous.status, strict=True) if status == "identified"
    }
    std = dict(zip(names, previous.std, strict=True))
    drift = updated.provenance.update.drift_learnt if updated.provenance.update is not None else {}
    out = []
    for p, value in zip(updated.parameters, updated.values):
        if p.group in (KINEMATIC, THERMAL, *DEFLECTION_GROUPS) and p.name in before:
            change, sigma = value - before[p.name], max(float(np.hypot(std[p.name], drift.get(p.name, 0.0))), 1e-15)
            if abs(change) > limit * sigma:
                out.append(_drift_finding(p, change, sigma))
    return tuple(sorted(out, key=lambda f: -f.details["sigmas"]))


def _drift_finding(p: Parameter, change: float, sigma: float) -> Finding:
    """``p`` moved by ``change`` [SI], beyond its prior sigma [SI]."""
    f, unit, ratio = p.to_display, p.display_unit, abs(change) / sigma
    message = (
        f"{p.name} changed by {change * f:+.4g} {unit}, {ratio:.3g} times its prior sigma ({sigma * f:.3g} "
        f"{unit}: previous std and the drift allowed): not a drift; another arm, or a change that needs a new "
        "calibration"
    )
    details = {
        "parameter": p.name,
        "change": float(change * f),
        "unit": unit,
        "prior_sigma": float(sigma * f),
        "sigmas": float(ratio),
    }
    return Finding(DRIFT_BEYOND_PRIOR, message, details)


def _learnt(parameters: ParameterSet, growth: Array) -> dict[str, float]:
    """One-sigma drift per parameter [SI], those above 1e-6 mm, deg, ..."""
    return {
        n: float(np.sqrt(g))
        for n, g, q in zip(parameters.names, growth, parameters)
        if g > 0 and np.sqrt(g) * q.to_display > 1e-6
    }


def _prior_mean(calibration: Calibration) -> Array:
    """Previous values [SI] of the robot's own parameters, 0 for registration ones, shape (P,)."""
    own = [q.group in (KINEMATIC, THERMAL, *DEFLECTION_GROUPS) for q in calibration.parameters]
    return np.where(own, calibration.values, 0.0)


def _previous_covariance(calibration: Calibration) -> tuple[list[int], Array]:
    """Indices (robot's own, identified) and their previous covariance [SI^2]."""
    names, covariance = calibration.covariance.names, calibration.covariance.matrix
    parameters = calibration.parameters
    keep = [k for k, n in enumerate(names) if parameters.parameters[parameters.index(n)].group != BASE]
    index = [parameters.index(names[k]) for k in keep]
    return index, covariance[np.ix_(keep, keep)]


def _prior_precision(calibration: Calibration, growth: Array, p: int) -> Array:
    """Prior information [1/SI^2]: inverse of (previous covariance + diag(growth)), shape (p, p)."""
    index, covariance = _previous_covariance(calibration)
    precision = np.zeros((p, p))
    if index:
        block = covariance + np.diag(growth[index])
        precision[np.ix_(index, index)] = np.linalg.pinv(block, hermitian=True)
    return precision


def _learn_drift(problem, calibration: Calibration, growth: Array, rounds: int = 200) -> Array:
    """ARD on the drift variances q_j^2 (MacKay's fixed point), on the linearised update.

    Model: r = J (u + delta) + e, u ~ N(0, C_previous), delta_j ~ N(0, q_j^2),
    e white (the residuals are whitened). Returns the learnt q^2 [SI^2], shape (P,).
    """
    index, covariance = _previous_covariance(calibration)
    if not index:
        return growth
    r, jac = problem.stacked(problem.prior_mean)
    j = jac[:, index]
    q2 = np.maximum(growth[index], 1e-30)
    for _ in range(rounds):
        prior = covariance + np.diag(q2)
        # posterior of delta: Cov = Q - Q J^T S^-1 J Q with S = J P J^T + I
        s = j @ prior @ j.T + np.eye(len(r))
        solve_r = np.linalg.solve(s, r)
        gain = np.diag(q2) @ j.T
        mu = gain @ solve_r
        sigma_diag = q2 - np.einsum("ik,ki->i", gain, np.linalg.solve(s, gain.T))
        gamma = np.clip(1.0 - sigma_diag / q2, 1e-12, 1.0)
        updated = np.clip(mu**2 / gamma, 1e-30, np.maximum(growth[index] * 100.0, 1e-30))  # no drift: stays 1e-30
        if np.max(np.abs(np.log(updated) - np.log(q2))) < _ARD_TOLERANCE:
            q2 = updated
            break
        q2 = updated
    out = np.zeros_like(growth)
    out[index] = q2
    return out


def _parent_record(calibration: Calibration, parent_path: str | Path | None) -> ParentRecord:
    created = calibration.provenance.created
    if parent_path is None:
        return ParentRecord(created)
    path = Path(parent_path)
    return ParentRecord(created, str(path), hashlib.sha256(path.read_bytes()).hexdigest())
