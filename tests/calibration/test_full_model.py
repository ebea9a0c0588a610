"""The full model of a calibration (geometry, compliance, gravity, scale) in every prediction and joint command.

The expected values come from a plain numpy MD-H product of the nominal table plus the errors, with the
joint deflection ``dq = -sum x_k dV_k/dq + s q`` computed from potential energies by central finite
differences, and from Pinocchio on the URDF of the corrected table: never from the code under test.
"""

from __future__ import annotations

import numpy as np
import pytest

import mdhcal
from mdhcal.calibration.calibration import Calibration
from mdhcal.exceptions import CompensationError, InputError, PayloadRequiredError
from mdhcal.identification.parameters import ParameterSet, parameter_from_name
from mdhcal.model.urdf import FLANGE_FRAME
from mdhcal.model.urdf_layout import table_urdf_text
from mdhcal.resources import load_default_table

G = 9.81  # [m/s^2] Pinocchio's default gravity, along -z of the base
OFFSET = np.array([0.06, 0.04, 0.1])
COM = np.array([0.05, -0.03, 0.15])
DEFLECTION = {"c2": 5e-8, "c3": 1e-7, "g2_pm": 4e-8, "g3_pmz": -6e-8, "g2_m3": 3e-8, "g3_mx4": 2e-8}
SCALE = {"s1": 2e-4, "s3": -1.5e-4}


def _rot(axis: int, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out = np.eye(4)
    out[i, i], out[i, j], out[j, i], out[j, j] = c, -s, s, c
    return out


def _shift(axis: int, length: float) -> np.ndarray:
    out = np.eye(4)
    out[axis, 3] = length
    return out


def _links(calibration: Calibration) -> list[dict[str, float]]:
    """The corrected MD-H values per link: nominal plus the d<kind><link> errors, by hand."""
    links = []
    for k, link in enumerate(calibration.nominal_table.links, start=1):
        values = {"theta": link.theta_offset, "d": link.d, "a": link.a, "alpha": link.alpha, "beta": link.beta or 0.0}
        for kind in values:
            name = f"d{kind}{k}"
            if name in calibration.parameters.names:
                values[kind] += calibration.values[calibration.parameters.index(name)]
        links.append(values)
    return links


def _frames(calibration: Calibration, q: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
    """The URDF link_k frames (joint k turned, its fixed geometry not yet) and the flange, in the base."""
    frame, link_frames = np.eye(4), []
    for values, qk in zip(_links(calibration), q, strict=True):
        link_frames.append(frame @ _rot(2, qk))
        frame = link_frames[-1] @ _rot(2, values["theta"]) @ _shift(2, values["d"]) @ _shift(0, values["a"])
        frame = frame @ _rot(0, values["alpha"]) @ _rot(1, values["beta"])
    return link_frames, frame


def _potentials(calibration: Calibration, q: np.ndarray, payload_kg: float) -> dict[str, float]:
    """Per deflection parameter, the potential energy [J per unit] whose q-gradient is its torque column."""
    link_frames, flange = _frames(calibration, q)
    arm = 0.0
    for frame, link in zip(link_frames, calibration.nominal_table.links, strict=True):
        arm += link.inertia.mass * (frame @ np.r_[link.inertia.com, 1.0])[2]
    payload_at = (flange @ np.r_[COM, 1.0])[2]
    return {
        "c2": G * (arm + payload_kg * payload_at),
        "c3": G * (arm + payload_kg * payload_at),
        "g2_pm": G * payload_kg * payload_at,
        "g3_pmz": G * payload_kg * flange[2, 2],  # per metre of centre-of-mass shift along the flange z
        "g2_m3": G * link_frames[2][2, 3],  # unit mass at the origin of link_3
        "g3_mx4": G * link_frames[3][2, 0],  # unit first moment along link_4's x
    }


def _expected_dq(calibration: Calibration, q: np.ndarray, payload_kg: float, step: float = 1e-6) -> np.ndarray:
    """``dq = -sum_k x_k dV_k/dq_j + s_j q_j``, the gradient by central differences."""
    dq = np.zeros_like(q)
    for j in range(len(q)):
        e = np.zeros_like(q)
        e[j] = step
        up, down = _potentials(calibration, q + e, payload_kg), _potentials(calibration, q - e, payload_kg)
        for name, value in DEFLECTION.items():
            if int(name[1]) == j + 1:
                dq[j] -= value * (up[name] - down[name]) / (2 * step)
    for name, value in SCALE.items():
        dq[int(name[1]) - 1] += value * q[int(name[1]) - 1]
    return dq


def _calibration(deflection: bool = True) -> Calibration:
    table = load_default_table()
    parameters = ParameterSet.kinematic(table)
    rng = np.random.default_rng(20)
    values = list(rng.normal(0.0, 3e-4, len(parameters)))  # [m, rad]: mm-sized and 0.02 deg-sized errors
    if deflection:
        names = [*DEFLECTION, *SCALE]
        parameters = parameters + ParameterSet(tuple(parameter_from_name(n) for n in names))
        values += [{**DEFLECTION, **SCALE}[n] for n in names]
    n = len(parameters)
    return Calibration(
        table, parameters, np.array(values), np.zeros(n), ("identified",) * n, OFFSET[None, :], payload_com=COM
    )


@pytest.fixture(scope="module")
def calibration() -> Calibration:
    return _calibration()


@pytest.fixture(scope="module")
def poses() -> np.ndarray:
    table = load_default_table()
    rng = np.random.default_rng(7)
    low, high = np.maximum(table.lower_limits, -2.0), np.minimum(table.upper_limits, 2.0)
    return rng.uniform(0.6 * low, 0.6 * high, (8, table.n_joints))


def test_joint_deflection_matches_finite_differences_of_the_potential(calibration, poses) -> None:
    payload = np.array([0.0, 210.0] * 4)
    dq = calibration.joint_deflection(poses, payload_kg=payload)
    expected = np.array([_expected_dq(calibration, q, m) for q, m in zip(poses, payload, strict=True)])
    assert np.abs(expected).max() > 1e-4  # the deflection is large enough to matter (0.006 deg and more)
    np.testing.assert_allclose(dq, expected, rtol=0, atol=1e-10)
    np.testing.assert_allclose(calibration.joint_deflection(poses[3], payload_kg=210.0), expected[3], atol=1e-10)


def test_flange_pose_and_points_are_the_corrected_chain_at_the_deflected_joints(calibration, poses) -> None:
    for m in (0.0, 105.0):
        poses_full = calibration.flange_pose(poses, payload_kg=m)
        points = calibration.target_points(poses, payload_kg=m)
        for k, q in enumerate(poses):
            flange = _frames(calibration, q + _expected_dq(calibration, q, m))[1]
            np.testing.assert_allclose(poses_full[k], flange, atol=1e-9)
            np.testing.assert_allclose(points[k, 0], flange[:3, :3] @ OFFSET + flange[:3, 3], atol=1e-9)
            rigid = _frames(calibration, q)[1]
            assert np.linalg.norm(poses_full[k][:3, 3] - rigid[:3, 3]) > 2e-5  # the deflection is not dropped
    assert calibration.flange_pose(poses[0], payload_kg=0.0).shape == (4, 4)


def test_pinocchio_on_the_corrected_urdf_at_q_plus_dq_gives_the_flange_pose(calibration, poses, tmp_path) -> None:
    pin = pytest.importorskip("pinocchio")
    table = calibration.nominal_table
    urdf = tmp_path / "physical.urdf"
    urdf.write_text(table_urdf_text(calibration.corrected_table, OFFSET, nominal=table), encoding="utf-8")
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    frame = model.getFrameId(FLANGE_FRAME)
    assert model.nq == table.n_joints
    for q in poses:
        dq = calibration.joint_deflection(q, payload_kg=210.0)
        pin.framesForwardKinematics(model, data, q + dq)
        np.testing.assert_allclose(data.oMf[frame].homogeneous, calibration.flange_pose(q, payload_kg=210.0), atol=1e-9)


def test_a_prediction_that_needs_the_payload_says_so(calibration, poses) -> None:
    assert set(calibration.payload_parameters) == {"c2", "c3", "g2_pm", "g3_pmz"}
    for call in (calibration.joint_deflection, calibration.flange_pose, calibration.target_points):
        with pytest.raises(PayloadRequiredError, match=r"depends on the payload \(c2, c3, g2_pm, g3_pmz\)"):
            call(poses)
    with pytest.raises(PayloadRequiredError, match="payload_kg"):
        mdhcal.corrected_joint_commands(calibration, poses)
    bad = poses.copy()
    bad[2, 1] = np.nan
    with pytest.raises(CompensationError, match="not finite in row 2"):
        mdhcal.corrected_joint_commands(calibration, bad, payload_kg=0.0)
    with pytest.raises(InputError, match="payload >= 0 kg"):
        calibration.flange_pose(poses, payload_kg=-1.0)
    with pytest.raises(InputError, match="one per pose"):
        calibration.flange_pose(poses, payload_kg=[0.0, 1.0])


def test_without_payload_terms_no_payload_is_needed(poses) -> None:
    geometric = _calibration(deflection=False)
    assert geometric.payload_parameters == ()
    np.testing.assert_array_equal(geometric.joint_deflection(poses), np.zeros_like(poses))
    for q in poses:
        np.testing.assert_allclose(geometric.flange_pose(q), _frames(geometric, q)[1], atol=1e-9)


def test_corrected_joint_commands_use_the_full_model_at_each_payload(calibration, poses) -> None:
    payload = np.array([0.0, 210.0, 105.0, 210.0, 0.0, 105.0, 0.0, 210.0])
    result = mdhcal.corrected_joint_commands(calibration, poses, payload_kg=payload)
    assert result.ok.all()
    nominal = _calibration(deflection=False)
    nominal = Calibration(
        nominal.nominal_table, nominal.parameters, np.zeros(len(nominal.values)), nominal.std, nominal.status, OFFSET
    )
    for k, (q_nom, q_cmd) in enumerate(zip(poses, result.q_commands, strict=True)):
        target = _frames(nominal, q_nom)[1]
        reached = _frames(calibration, q_cmd + _expected_dq(calibration, q_cmd, payload[k]))[1]
        np.testing.assert_allclose(reached[:3, 3], target[:3, 3], atol=2e-7)
        np.testing.assert_allclose(reached[:3, :3], target[:3, :3], atol=2e-7)
    rigid = mdhcal.corrected_joint_commands(calibration, poses, payload_kg=0.0)
    assert np.abs(rigid.q_commands[1] - result.q_commands[1]).max() > 1e-5  # the payload changes the command
