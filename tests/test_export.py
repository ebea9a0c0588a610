"""Calibration file, corrected table and URDF: round trips through files."""

from __future__ import annotations

import numpy as np
import pytest
import yourdfpy

from mdhcal import InputError, MdhRobot, MdhTable, Robot
from mdhcal.calibration.files import Calibration, corrected_urdf, export_calibration, load_calibration
from mdhcal.identification.result import identify
from mdhcal.identification.solvers import build_identification_problem
from mdhcal.model.mdh_yaml import load_mdh_yaml
from mdhcal.model.urdf import table_to_urdf, urdf_to_string
from mdhcal.simulation import simulate_experiment

from .helpers import assert_tables_close, random_configurations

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
    meta = loaded.metadata
    assert len(meta["data"]["sha256"]) == 64 and meta["mdhcal_version"]
    assert meta["metrics"]["after"]["rmse_mm"] == pytest.approx(result.after.total.rmse * 1e3)
    assert meta["created"].startswith("20")
    i = result.parameters.index("da1")
    assert loaded.std_display[i] == pytest.approx(result.std[i] * 1e3)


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
        values_display=np.zeros(len(calibration.parameters)),
        std_display=np.zeros(len(calibration.parameters)),
        status=calibration.status,
        target_offsets_mm=np.zeros((1, 3)),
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
    changed = [loaded.values_display[loaded.parameters.index(n)] for n in ("dd2", "dd3")]
    assert 1e-3 in changed
