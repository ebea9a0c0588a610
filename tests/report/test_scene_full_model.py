"""The scene of a calibration whose joints deflect: the corrected arm is the full model at each pose's
payload, and ``corrected.urdf`` (the rigid URDF) is a layer of its own in the legend."""

from __future__ import annotations

import meshcat
import numpy as np
import pytest

from mdhcal.measurements import MeasurementSet
from mdhcal.model.urdf_layout import table_urdf_text
from mdhcal.model.visuals import load_visuals
from mdhcal.report import scene as viz
from mdhcal.report.calibration_scene import SceneSource, make_scene

from ..calibration.full_model_data import OFFSET, expected_dq, full_model_calibration
from .scene_data import Recorder, overlay_data


@pytest.fixture(scope="module")
def drawn(tmp_path_factory):
    calibration = full_model_calibration()
    table = calibration.nominal_table
    rng = np.random.default_rng(3)
    low, high = np.maximum(table.lower_limits, -2.0), np.minimum(table.upper_limits, 2.0)
    q = rng.uniform(0.5 * low, 0.5 * high, (4, table.n_joints))
    payload = np.array([0.0, 210.0, 105.0, 210.0])
    data = MeasurementSet(q, np.zeros((4, 3)), payload_kg=payload)
    work = tmp_path_factory.mktemp("scene")
    scene = make_scene(calibration, SceneSource(), data, None, work, magnify=1.0)
    return calibration, q, payload, scene, work


def test_the_corrected_arm_is_the_corrected_urdf_at_the_deflected_joints(drawn) -> None:
    calibration, q, payload, scene, work = drawn
    physical = work / "physical.urdf"  # the corrected chain's own URDF, placed by Pinocchio
    physical.write_text(
        table_urdf_text(calibration.corrected_table, OFFSET, nominal=calibration.nominal_table), encoding="utf-8"
    )
    visuals = load_visuals(physical, calibration.nominal_table.joint_names)
    deflected = np.array([qk + expected_dq(calibration, qk, m) for qk, m in zip(q, payload, strict=True)])
    expected = visuals.placements(deflected)
    assert scene.corrected.placements.shape == expected.shape
    np.testing.assert_allclose(scene.corrected.placements, expected, atol=1e-9)
    rigid = load_visuals(work / "corrected.urdf", calibration.nominal_table.joint_names).placements(q)
    np.testing.assert_allclose(scene.rigid.placements, rigid, atol=1e-12)  # corrected.urdf as written, at q
    sag = np.linalg.norm(scene.corrected.placements[..., :3, 3] - scene.rigid.placements[..., :3, 3], axis=-1)
    assert sag[1].max() > 1e-4  # at 210 kg the two layers are apart: the deflection is drawn


def test_the_rigid_urdf_is_a_layer_of_its_own_in_the_legend(drawn) -> None:
    *_, scene, _ = drawn
    recorder = Recorder()
    _, overlay = viz.build_scene(meshcat.Visualizer(window=recorder), scene)
    rigid = recorder.paths("set_object", f"/meshcat/{viz.SCENE_PATH}/{viz.RIGID_PATH}/")
    assert rigid  # drawn where it differs from the full model
    assert "rigid URDF (corrected.urdf), what a URDF-only tool draws" in overlay
    assert "corrected: full model at each pose&#x27;s payload, deflection included" in overlay
    paths = [path for arm in overlay_data(overlay)["arms"] for path in arm["paths"]]
    assert any(p.startswith(f"/meshcat/{viz.SCENE_PATH}/{viz.RIGID_PATH}/") for p in paths)  # it follows the pose


def test_a_geometric_calibration_draws_corrected_urdf_alone(tmp_path) -> None:
    calibration = full_model_calibration(deflection=False)
    q = np.zeros((1, calibration.nominal_table.n_joints))
    scene = make_scene(calibration, SceneSource(), MeasurementSet(q, np.zeros((1, 3))), None, tmp_path, magnify=1.0)
    assert scene.rigid is None
    rigid = load_visuals(tmp_path / "corrected.urdf", calibration.nominal_table.joint_names).placements(q)
    np.testing.assert_allclose(scene.corrected.placements, rigid, atol=1e-12)
