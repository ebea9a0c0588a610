"""Calibration file, corrected table and URDF: round trips through files."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
import yaml
import yourdfpy

from mdhcal import InputError, MdhRobot, MdhTable, Robot
from mdhcal._yaml import dump_yaml
from mdhcal.calibration.calibration import Calibration
from mdhcal.calibration.files import HEADER, calibration_to_dict, corrected_urdf, export_calibration, load_calibration
from mdhcal.identification.result import identify
from mdhcal.identification.solvers import build_identification_problem
from mdhcal.model.mdh_yaml import load_mdh_yaml
from mdhcal.model.urdf import table_to_urdf, urdf_to_string
from mdhcal.simulation import simulate_experiment
from mdhcal.units import DEG, MM

from ..helpers import ROOT, assert_same_to_the_bit, assert_tables_close, random_configurations

OFFSET = np.array([0.06, 0.04, 0.1])


@pytest.fixture(scope="module")
def calibrated(table: MdhTable, tmp_path_factory):
    experiment = simulate_experiment(table, target_offset=OFFSET, seed=3)
    nominal = MdhRobot.from_table(table).with_target_offset(OFFSET)
    result = identify(build_identification_problem(nominal, experiment.identification))
    data = tmp_path_factory.mktemp("data") / "data.csv"
    data.write_text("pose,q1_deg\n")  # any file: the calibration records its hash
    calibration = Calibration.from_result(result, data_path=data)
    out = tmp_path_factory.mktemp("out")
    return result, calibration, export_calibration(calibration, out), nominal


def test_corrected_urdf_reproduces_the_identified_model(calibrated, table: MdhTable, rng) -> None:
    result, _, paths, _ = calibrated
    q = random_configurations(table, rng, 200)
    identified = result.corrected_table
    expected = np.array([identified.flange_transform(qk) @ np.append(OFFSET, 1.0) for qk in q])[:, :3]
    in_pinocchio = Robot.from_urdf(paths["urdf"]).point_positions(q, "smr")
    np.testing.assert_allclose(in_pinocchio, expected, atol=1e-9)
    urdf = yourdfpy.URDF.load(str(paths["urdf"]), load_meshes=False)
    for qk, point in zip(q[:50], expected[:50]):
        urdf.update_cfg(qk)
        np.testing.assert_allclose(urdf.get_transform("smr", "base_link")[:3, 3], point, atol=1e-9)


def test_corrected_urdf_keeps_everything_but_joint_origins(calibrated, table: MdhTable) -> None:
    _, _, paths, _ = calibrated
    nominal = table_to_urdf(table)
    corrected = yourdfpy.URDF.load(str(paths["urdf"]), load_meshes=False)
    assert [j.name for j in corrected.robot.joints] == [j.name for j in nominal.robot.joints]
    for before, after in zip(nominal.robot.links, corrected.robot.links):
        assert before.name == after.name and before.inertial == after.inertial
        assert len(before.visuals) == len(after.visuals)
    for before, after in zip(nominal.robot.joints, corrected.robot.joints):
        assert before.limit == after.limit and before.type == after.type
    moved = [
        j.name for j, k in zip(nominal.robot.joints, corrected.robot.joints) if not np.allclose(j.origin, k.origin)
    ]
    assert "joint_2" in moved and "smr_joint" in moved


def test_calibration_file_reads_back_the_same_model(calibrated) -> None:
    result, calibration, paths, _ = calibrated
    loaded = load_calibration(paths["calibration"])
    assert_tables_close(loaded.corrected_table, result.corrected_table, atol=1e-14)
    assert_tables_close(load_mdh_yaml(paths["table"]), result.corrected_table, atol=1e-12)
    np.testing.assert_allclose(loaded.target_offsets, result.target_offsets, atol=1e-15)
    assert loaded.status.count("held") == len(result.held)
    provenance, record = loaded.provenance, loaded.identification
    assert len(provenance.data.sha256) == 64 and provenance.mdhcal_version and provenance.data.n_poses == 50
    assert record.after.total.rmse == pytest.approx(result.after.total.rmse, rel=1e-13)
    assert record.rank == result.rank and record.unidentifiable == tuple(str(d) for d in result.unidentifiable)
    assert provenance.created.startswith("20")
    i = result.parameters.index("da1")
    assert loaded.std[i] == pytest.approx(result.std[i], rel=1e-13)
    assert loaded.covariance.names == result.identified
    np.testing.assert_allclose(loaded.covariance.matrix, result.covariance, rtol=1e-13, atol=0.0)


def test_calibration_from_result_is_its_file_to_the_bit(calibrated) -> None:
    """from_result holds the file's numbers: the calibration read back has the same SI fields, bit for bit."""
    _, calibration, paths, _ = calibrated
    assert_same_to_the_bit(load_calibration(paths["calibration"]), calibration)


def test_calibration_holds_si_values(calibrated) -> None:
    """Metres and radians in the type; mm and deg only in the file."""
    result, calibration, paths, _ = calibrated
    np.testing.assert_allclose(calibration.target_offsets, result.target_offsets, rtol=1e-14, atol=0.0)
    np.testing.assert_allclose(calibration.target_offsets, [OFFSET], rtol=1e-12)
    np.testing.assert_allclose(calibration.values, result.values, rtol=1e-14, atol=1e-20)
    assert calibration.identification.after.total.rmse == pytest.approx(result.after.total.rmse, rel=1e-14)
    assert calibration.identification.after.total.rmse < 0.05 * MM  # metres: some um
    text = paths["calibration"].read_text()
    i = result.parameters.index("dtheta2")
    assert f"dtheta2: {{value: {float(f'{result.values[i] / DEG:.15g}')!r}," in text
    assert "- [60.0, 40.0, 100.0]" in text  # the offsets in mm in the file
    for array in (calibration.values, calibration.std, calibration.target_offsets, calibration.covariance.matrix):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 1.0
    with pytest.raises(ValueError, match=r"values must have shape \(\d+,\)"):
        replace(calibration, values=calibration.values[:-1])


@pytest.mark.parametrize("name", ["identified.yaml", "updated.yaml"])
def test_files_written_before_the_si_type_are_rewritten_byte_for_byte(name: str) -> None:
    """Calibration files of mdhcal 0.1.0 (tracker frame, spheres, outliers, compliance, an update) read and
    written again give the same bytes: the format did not change."""
    path = ROOT / "tests" / "data" / "calibration" / name
    calibration = load_calibration(path)
    assert dump_yaml(calibration_to_dict(calibration), header=HEADER) == path.read_text()
    assert calibration.frame == "tracker" and calibration.payload_com[2] == pytest.approx(0.3, rel=1e-15)
    record = yaml.safe_load(path.read_text())["base_transform"]  # the file, read independently: mm and deg
    np.testing.assert_allclose(calibration.registration.xyz, np.array(record["xyz_mm"]) * MM, rtol=1e-15)
    np.testing.assert_allclose(calibration.registration.rpy, np.array(record["rpy_deg"]) * DEG, rtol=1e-15)
    expected = np.eye(4)
    expected[:3, :3] = pin.rpy.rpyToMatrix(*(np.array(record["rpy_deg"]) * DEG))
    expected[:3, 3] = np.array(record["xyz_mm"]) * MM
    np.testing.assert_allclose(calibration.transform_tracker_to_base, expected, atol=1e-15)
    assert calibration.validation.n_poses > 0 and calibration.validation.after.total.rmse < 5 * MM
    if name == "updated.yaml":
        assert calibration.provenance.parent.file == "id/calibration.yaml"
        assert calibration.provenance.update.drift_learnt["dd2"] == pytest.approx(0.5 * MM, rel=1e-12)
        assert calibration.validation.previous.n_points == calibration.validation.n_points
    else:
        assert [pose for pose, _ in calibration.identification.outliers] == ["I001", "I011", "I021", "I026", "I028"]
        assert calibration.identification.outliers[0][1] == pytest.approx(3.811 * MM, abs=1e-6)


def test_export_reimport_export_is_a_fixed_point(calibrated, tmp_path) -> None:
    _, _, paths, _ = calibrated
    again = export_calibration(load_calibration(paths["calibration"]), tmp_path)
    for kind in ("calibration", "table", "urdf"):
        assert again[kind].read_text() == paths[kind].read_text(), kind


def test_zero_error_gives_back_the_nominal_urdf(calibrated, table: MdhTable) -> None:
    _, calibration, _, _ = calibrated
    zero = Calibration(
        nominal_table=table,
        parameters=calibration.parameters,
        values=np.zeros(len(calibration.parameters)),
        std=np.zeros(len(calibration.parameters)),
        status=calibration.status,
        target_offsets=np.zeros((1, 3)),
    )
    assert urdf_to_string(corrected_urdf(zero)) == urdf_to_string(table_to_urdf(table))


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (("unit: mm", "unit: in"), r"field 'dd1': unit must be 'mm'"),
        (("status: identified", "status: maybe"), r"expected \{value, std, unit, status"),
        (("format: mdhcal-calibration/1", "format: other"), r"not an mdhcal calibration file"),
        (("  dd1:", "  dq1:"), r"field 'dq1': unknown parameter name"),
        (("- [60.0, 40.0, 100.0]", "- [60.0, 40.0]"), r"field 'target_offsets_mm': expected rows of 3 finite numbers"),
        (("frame: base", "frame: trakcer"), r"field 'frame': frame must be 'base' or 'tracker'"),
        (("status: held", "status: held, extra: 1"), None),
        (("value: 0.0, std: 0.0", "value: true, std: 0.0"), r"'value' must be a finite number, got True"),
        (("  parameters: [dtheta1, ", "  parameters: [dq9, "), r"field 'covariance'"),
        (("method: damped", "methd: damped"), r"field 'methd': unknown key"),
        (("loss: linear\n", ""), r"field 'loss': the identification record .* lacks loss"),
        (("converged: true", "converged: 1"), r"field 'converged': expected true or false, got 1"),
        (("  after:\n    mean_mm:", "  after:\n    mean_m:"), r"field 'metrics.after': missing key 'mean_mm'"),
        (("base_transform: null", "base_transform: [1, 2]"), r"field 'base_transform': expected xyz_mm and rpy_deg"),
        (("data: {n_poses: 50,", "data: {n_poses: many,"), r"field 'data.n_poses': expected a whole number"),
    ],
)
def test_bad_calibration_files_name_the_line(calibrated, tmp_path, edit, message) -> None:
    _, _, paths, _ = calibrated
    text = paths["calibration"].read_text()
    assert edit[0] in text, edit[0]
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace(edit[0], edit[1], 1))
    if message is None:  # an extra key in a parameter entry is tolerated
        assert load_calibration(bad).parameters.names
        return
    with pytest.raises(InputError, match=message) as info:
        load_calibration(bad)
    assert info.value.line is not None and "bad.yaml" in str(info.value)


def test_numbers_with_an_exponent_and_no_dot_are_numbers(calibrated, tmp_path) -> None:
    """PyYAML alone reads 1e-3 as a string; a hand-edited file must not fail on it."""
    _, _, paths, _ = calibrated
    text = paths["calibration"].read_text()
    edited = tmp_path / "edited.yaml"
    edited.write_text(
        text.replace("dd2: {value: 0.0,", "dd2: {value: 1e-3,", 1).replace("dd3: {value: 0.0,", "dd3: {value: 1e-3,", 1)
    )
    loaded = load_calibration(edited)
    changed = [loaded.values[loaded.parameters.index(n)] for n in ("dd2", "dd3")]
    assert any(v == pytest.approx(1e-3 * MM, rel=1e-12) for v in changed)
