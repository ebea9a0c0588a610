"""The rigid equivalent: its fit against independent checks, its record, export-urdf, validate --urdf-only.

The acceptance of issue 20 at one seed and fewer poses: the rigid URDF, loaded
in Pinocchio alone, against a geometric-only calibration's URDF on exact
held-out points (scripts/bench_rigid_urdf.py runs it over 5 seeds).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from mdhcal.calibration import JointRegion, fit_rigid_equivalent, load_calibration
from mdhcal.calibration.calibration import Calibration
from mdhcal.calibration.files import save_calibration
from mdhcal.calibration.rigid_equivalent import pose_residual
from mdhcal.calibration.urdf_choice import with_urdf_model
from mdhcal.cli import main
from mdhcal.identification.parameters import ParameterSet, parameter_from_name
from mdhcal.model.robot import MdhRobot
from mdhcal.resources import load_default_table
from mdhcal.simulation import PAPER_TABLE5_MM_DEG
from mdhcal.units import DEG, MM

OFFSET = np.array([0.06, 0.04, 0.1])
SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "bench_rigid_urdf.py"


def _calibration(extra: dict[str, float]) -> Calibration:
    """Table 5's errors on the default arm, plus ``extra`` non-geometric parameters (name -> SI value)."""
    table = load_default_table()
    kinematic = ParameterSet.kinematic(table)
    values = [PAPER_TABLE5_MM_DEG.get(p.name, 0.0) * (MM if p.unit == "m" else DEG) for p in kinematic]
    parameters = kinematic + ParameterSet(tuple(parameter_from_name(name) for name in extra))
    values = np.array([*values, *extra.values()])
    n = len(parameters)
    return Calibration(table, parameters, values, np.zeros(n), ("identified",) * n, OFFSET[None, :])


def _region(table, fixed: dict[int, float] | None = None) -> JointRegion:
    low = np.array([-2.0, -0.8, -2.0, -2.0, -1.5, -2.0])
    high = np.array([2.0, 1.2, 1.0, 2.0, 1.5, 2.0])
    for joint, value in (fixed or {}).items():
        low[joint - 1] = high[joint - 1] = value
    return JointRegion(low, high)


def test_a_geometric_calibration_is_its_own_rigid_equivalent() -> None:
    calibration = _calibration({})
    record = fit_rigid_equivalent(calibration, 0.0, _region(calibration.nominal_table), n_sample=200)
    kinematic = [k for k, p in enumerate(calibration.parameters) if p.group == "kinematic"]
    np.testing.assert_array_equal(record.values, calibration.values[kinematic])
    assert record.rmse == 0.0


def test_zero_deflection_fits_back_to_the_same_table() -> None:
    calibration = _calibration({"s2": 0.0, "s3": 0.0})  # moves the joints by nothing: the fit must not move
    record = fit_rigid_equivalent(calibration, 0.0, _region(calibration.nominal_table), n_sample=200)
    np.testing.assert_allclose(record.values, calibration.values[: len(record.values)], atol=1e-12)
    assert record.rmse < 1e-12


def test_a_known_rigid_change_is_recovered() -> None:
    """A 500 ppm scale on joint 1 held at 30 deg is a joint offset of 500e-6 * 30 deg, exactly rigid."""
    q1 = 30 * DEG
    calibration = _calibration({"s1": 5e-4})
    record = fit_rigid_equivalent(calibration, 0.0, _region(calibration.nominal_table, {1: q1}), n_sample=300)
    expected = calibration.values[: len(record.values)].copy()
    expected[record.parameters.index("dtheta1")] += 5e-4 * q1
    np.testing.assert_allclose(record.values, expected, atol=1e-11)
    assert record.rmse < 1e-9
    # the independent check: the rigid table's plain FK reproduces the scaled arm's flange poses
    q = _region(calibration.nominal_table, {1: q1}).sample(20, seed=5)
    rigid = MdhRobot.from_table(record.table(calibration.nominal_table)).flange_poses(q)
    scaled = calibration.corrected_robot().flange_poses(q * np.array([1 + 5e-4, 1, 1, 1, 1, 1]))
    np.testing.assert_allclose(rigid, scaled, atol=1e-10)


def test_pose_residual_jacobian_matches_finite_differences() -> None:
    """At the target (zero residual, where Gauss-Newton ends) the Jacobian is the residual's derivative."""
    from mdhcal.identification.parameters import apply_errors

    table = load_default_table()
    parameters = ParameterSet.kinematic(table)
    values = np.random.default_rng(3).normal(0, 1e-4, len(parameters))
    q = _region(table).sample(5, seed=1)
    offsets = np.vstack([OFFSET, OFFSET + 0.05])

    def residual(x, target):
        return pose_residual(MdhRobot.from_table(apply_errors(table, parameters, x)), q, parameters, offsets, target)

    target = MdhRobot.from_table(apply_errors(table, parameters, values)).flange_poses(q)
    r0, jacobian = residual(values, target)
    assert np.abs(r0).max() < 1e-12
    step = 1e-7
    for k in range(len(parameters)):
        shifted = values.copy()
        shifted[k] += step
        numeric = -(residual(shifted, target)[0] - residual(values - (shifted - values), target)[0]) / (2 * step)
        np.testing.assert_allclose(jacobian[:, k], numeric, atol=1e-7)


def test_the_record_survives_the_file(tmp_path) -> None:
    calibration = _calibration({"s2": 2e-4, "s3": -1e-4})
    record = fit_rigid_equivalent(calibration, 105.0, _region(calibration.nominal_table), n_sample=300)
    path = save_calibration(with_urdf_model(calibration, record), tmp_path / "calibration.yaml")
    loaded = load_calibration(path).urdf_model
    assert loaded.payload_kg == 105.0 and loaded.n_sample == 300 and loaded.model == "rigid equivalent"
    np.testing.assert_allclose(loaded.values, record.values, rtol=1e-13, atol=1e-18)
    np.testing.assert_allclose(loaded.region.q_max, record.region.q_max, rtol=1e-13)
    assert loaded.rmse == pytest.approx(record.rmse, rel=1e-13)
    assert save_calibration(load_calibration(path), tmp_path / "again.yaml").read_text() == path.read_text()


def _bench():
    spec = importlib.util.spec_from_file_location("bench_rigid_urdf", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow  # several seconds: the README's command leaves it to .ci/run's slow run
@pytest.mark.parametrize("scenario", ["gravity"])
def test_acceptance_one_seed(tmp_path, scenario) -> None:
    """Rigid URDF no worse than the geometric-only one at its payload (2 %), stated figure within 25 %."""
    rows = _bench().run_seed(3, scenario, 45, 40, tmp_path)
    for row in rows:
        assert row["rigid"] <= 1.02 * row["geometric"], row
        assert abs(row["stated"] / row["rigid"] - 1.0) <= 0.25, row
    assert np.mean([r["rigid"] for r in rows]) < np.mean([r["geometric"] for r in rows])
    # export-urdf at the recorded payload is corrected.urdf, byte for byte; validate --urdf-only scores it
    full = tmp_path / "full"
    assert (
        main(["-q", "export-urdf", "--calibration", str(full / "calibration.yaml"), "-o", str(tmp_path / "e.urdf")])
        == 0
    )
    assert (tmp_path / "e.urdf").read_bytes() == (full / "corrected.urdf").read_bytes()
    assert "payload 0 kg" in (full / "corrected.urdf").read_text().splitlines()[2]


def test_export_urdf_of_a_geometric_calibration_is_its_corrected_urdf(tmp_path, capsys) -> None:
    data = tmp_path / "d.csv"
    assert main(["-q", "simulate", "--poses", "30", "--split", "--seed", "2", "-o", str(data)]) == 0
    assert main(["-q", "identify", "--data", str(data), "--out", str(tmp_path / "c"), "--no-report"]) == 0
    calibration = tmp_path / "c" / "calibration.yaml"
    assert "urdf_only" not in calibration.read_text()
    out = tmp_path / "x.urdf"
    capsys.readouterr()
    assert main(["-q", "export-urdf", "--calibration", str(calibration), "--payload-kg", "210", "-o", str(out)]) == 0
    said = capsys.readouterr().out  # what the URDF holds: the calibration's figure on its validation poses
    assert out.read_bytes() == (tmp_path / "c" / "corrected.urdf").read_bytes()
    (tmp_path / "mine.urdf").write_text("<robot/>")
    code = main(["-q", "export-urdf", "--calibration", str(calibration), "-o", str(tmp_path / "mine.urdf")])
    assert code != 0 and (tmp_path / "mine.urdf").read_text() == "<robot/>"
    # validate --urdf-only: the URDF alone in Pinocchio gives the calibration's own figures (a rigid model)
    capsys.readouterr()
    assert main(["-q", "validate", "--calibration", str(calibration), "--data", str(data), "--json"]) == 0
    plain = capsys.readouterr().out
    args = ["-q", "validate", "--calibration", str(calibration), "--data", str(data), "--json", "--urdf-only"]
    assert main(args) == 0
    import json

    alone = json.loads(capsys.readouterr().out)
    assert alone["after"]["rmse_mm"] == pytest.approx(json.loads(plain)["after"]["rmse_mm"], rel=1e-9)
    assert f"the URDF is its model), {alone['after']['rmse_mm']:.3f} mm RMSE on its 30 validation poses" in said
    model = pin.buildModelFromXML(out.read_text())
    assert model.nq == 6


def test_the_geometric_fit_is_the_urdf_when_cross_validation_prefers_it(tmp_path, monkeypatch) -> None:
    """The chosen geometric-only fit is the kinematic part of a plain geometric calibration of the same data."""
    from mdhcal.calibration import urdf_choice
    from mdhcal.calibration.rigid_equivalent import kinematic_parameters

    monkeypatch.setattr(urdf_choice, "_cross_validate", lambda *args: np.array([2e-3, 1e-3]))
    data = tmp_path / "d.csv"
    simulate = ["-q", "simulate", "--poses", "40", "--payloads", "0,210", "--compliance", "--seed", "4"]
    assert main([*simulate, "-o", str(data)]) == 0
    assert main(["-q", "identify", "--data", str(data), "--out", str(tmp_path / "g"), "--gravity", "2,3"]) == 0
    assert main(["-q", "identify", "--data", str(data), "--out", str(tmp_path / "k"), "--no-report"]) == 0
    record = load_calibration(tmp_path / "g" / "calibration.yaml").urdf_model
    assert record.model == "geometric fit" and "geometric-only fit 1.000 mm" in record.reason
    geometric = kinematic_parameters(load_calibration(tmp_path / "k" / "calibration.yaml"))
    assert record.parameters.names == geometric[0].names
    np.testing.assert_allclose(record.values, geometric[1], rtol=1e-6, atol=1e-9)
    assert "What corrected.urdf carries" in (tmp_path / "g" / "report.html").read_text()


def test_a_bad_urdf_only_block_is_refused_naming_its_line(tmp_path) -> None:
    from mdhcal.exceptions import InputError

    calibration = _calibration({"s2": 2e-4})
    record = fit_rigid_equivalent(calibration, 0.0, _region(calibration.nominal_table), n_sample=100)
    path = save_calibration(with_urdf_model(calibration, record), tmp_path / "calibration.yaml")
    text = path.read_text()
    line = 1 + text.splitlines().index("  model: rigid equivalent")
    path.write_text(text.replace("  model: rigid equivalent", "  model: elastic"))
    with pytest.raises(InputError, match=rf"line {line}.*urdf_only\.model"):
        load_calibration(path)
    path.write_text(text.replace("errors: {dtheta1:", "errors: {dgamma1:"))
    with pytest.raises(InputError, match=r"urdf_only\.errors\.dgamma1"):
        load_calibration(path)
