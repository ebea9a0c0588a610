"""Which compensated rows are outside the payloads a calibration was identified at.

The rule, written out here from its statement (never from the code under test): a row is marked when
its payload lies farther than max(10 % of the largest identified payload, 1 kg) outside the identified
range, and only when an identified term depends on the payload (a compliance, a payload gravity column).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import mdhcal
from mdhcal.calibration.calibration import Calibration
from mdhcal.calibration.cartesian import compensate_poses
from mdhcal.calibration.files import load_calibration, save_calibration
from mdhcal.calibration.status import StatusCode
from mdhcal.identification.parameters import ParameterSet, parameter_from_name
from mdhcal.resources import load_default_table

OFFSET = np.array([[0.06, 0.04, 0.1]])
PAYLOADS = np.array([0.0, 0.5, 1.0, 1.5, 9.0, 10.9, 11.5, 50.0])  # [kg]


def _calibration(terms: dict[str, float], payload_range: tuple[float, float]) -> Calibration:
    table = load_default_table()
    kinematic = ParameterSet.kinematic(table)
    parameters = kinematic + ParameterSet(tuple(parameter_from_name(n) for n in terms))
    values = np.concatenate([np.random.default_rng(3).normal(0.0, 2e-4, len(kinematic)), list(terms.values())])
    n = len(parameters)
    return Calibration(table, parameters, values, np.zeros(n), ("identified",) * n, OFFSET, payload_range=payload_range)


def _expected(payload: np.ndarray, low: float, high: float) -> list[bool]:
    margin = max(0.1 * high, 1.0)
    return [bool(p < low - margin or p > high + margin) for p in payload]


def _marked(result) -> list[bool]:
    return [StatusCode.PAYLOAD_OUTSIDE_RANGE in status.codes for status in result.status]


@pytest.fixture(scope="module")
def targets() -> np.ndarray:
    table = load_default_table()
    rng = np.random.default_rng(11)
    low, high = np.maximum(table.lower_limits, -2.0), np.minimum(table.upper_limits, 2.0)
    return rng.uniform(0.5 * low, 0.5 * high, (len(PAYLOADS), table.n_joints))


@pytest.mark.parametrize("payload_range", [(0.0, 0.0), (0.0, 10.0), (9.0, 10.0)])
def test_a_compliance_is_trusted_within_10_percent_or_1_kg_of_its_payloads(targets, payload_range) -> None:
    calibration = _calibration({"c2": 5e-8, "c3": 1e-7}, payload_range)
    result = mdhcal.corrected_joint_commands(calibration, targets, payload_kg=PAYLOADS)
    assert _marked(result) == _expected(PAYLOADS, *payload_range)
    assert any(_marked(result)) and not all(_marked(result))
    # the Cartesian path marks the same rows (the flange poses of the nominal targets, no joint guess)
    poses = calibration.nominal_robot().flange_poses(targets)
    assert _marked(compensate_poses(calibration, poses, payload_kg=PAYLOADS)) == _expected(PAYLOADS, *payload_range)


def test_a_model_that_does_not_depend_on_the_payload_marks_no_row_in_memory_or_from_its_file(targets, tmp_path):
    """Scale and the arm's own gravity identified at 0 kg: the payload changes no command, so none is marked."""
    calibration = _calibration({"s1": 2e-4, "g2_m3": 3e-8}, (0.0, 0.0))
    assert calibration.payload_parameters == ()
    loaded = load_calibration(save_calibration(calibration, tmp_path / "calibration.yaml"))
    for model in (calibration, loaded):
        heavy = mdhcal.corrected_joint_commands(model, targets, payload_kg=PAYLOADS)
        light = mdhcal.corrected_joint_commands(model, targets, payload_kg=np.zeros(len(PAYLOADS)))
        assert not any(_marked(heavy))
        np.testing.assert_array_equal(heavy.q_commands, light.q_commands)


def test_a_compliance_that_is_zero_does_not_depend_on_the_payload(targets) -> None:
    calibration = _calibration({"c2": 0.0}, (0.0, 0.0))
    assert not any(_marked(mdhcal.corrected_joint_commands(calibration, targets, payload_kg=PAYLOADS)))
    marked = dataclasses.replace(calibration, values=np.where(calibration.values == 0.0, 1e-8, calibration.values))
    assert _marked(mdhcal.corrected_joint_commands(marked, targets, payload_kg=PAYLOADS)) == _expected(PAYLOADS, 0, 0)
