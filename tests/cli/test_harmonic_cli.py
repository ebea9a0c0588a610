"""simulate --harmonic-urad, identify --params kinematic,harmonic, compensate, export-urdf: main(argv)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mdhcal.calibration.files import load_calibration

from ..helpers import run

TRUTH_URAD = {"h1_s1": 38.0, "h1_c2": -52.0, "h3_c1": 45.0}


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory) -> tuple[Path, Path, str]:
    folder = tmp_path_factory.mktemp("harmonic")
    data = folder / "cell.csv"
    spec = ",".join(f"{k}={v:g}" for k, v in TRUTH_URAD.items())
    code, _, err = run("simulate", "--poses", 60, "--split", "--seed", 2, "--harmonic-urad", spec, "-o", data)
    assert code == 0, err
    params = "kinematic,h1_s1,h1_c1,h1_s2,h1_c2,h3_s1,h3_c1,h3_s2,h3_c2"
    code, out, err = run("identify", "--data", data, "--params", params, "--no-report", "--out", folder / "calib")
    assert code == 0, err
    return data, folder / "calib", out


def test_the_simulated_file_states_the_true_harmonic_errors(calibrated) -> None:
    data, *_ = calibrated
    assert "# true harmonic joint errors: h1_c2 = -52, h1_s1 = 38, h3_c1 = 45 urad" in data.read_text(encoding="utf-8")


def test_identify_recovers_them_and_says_the_urdf_cannot_hold_them(calibrated) -> None:
    _, calib, out = calibrated
    calibration = load_calibration(calib / "calibration.yaml")
    for name, value in TRUTH_URAD.items():
        assert calibration.values[calibration.parameters.index(name)] * 1e6 == pytest.approx(value, rel=0.1), name
    assert "h1_s1 " in out and " urad " in out
    assert "a rigid model cannot follow a configuration-dependent sag or a harmonic joint error" in out
    urdf = (calib / "corrected.urdf").read_text(encoding="utf-8")
    assert "or a harmonic joint error, periodic in each joint's angle" in urdf


def test_compensate_names_the_terms(calibrated, tmp_path: Path) -> None:
    data, calib, _ = calibrated
    rows = [line for line in data.read_text(encoding="utf-8").splitlines() if not line.startswith("#")][:4]
    q = np.array([[float(v) for v in row.split(",")[2:8]] for row in rows[1:]])
    targets = tmp_path / "targets.csv"
    lines = ["pose," + ",".join(f"q{j}_deg" for j in range(1, 7))]
    targets.write_text("\n".join(lines + [f"T{k}," + ",".join(map(str, r)) for k, r in enumerate(q)]) + "\n")
    code, out, err = run(
        "compensate", "--calibration", calib / "calibration.yaml", "--targets", targets, "-o", tmp_path / "c.csv"
    )
    assert code == 0, err
    assert "joint deflection compensated (harmonic h1_s1, h1_c1, h1_s2, h1_c2, h3_s1, h3_c1, h3_s2, h3_c2)" in out


@pytest.mark.parametrize(
    ("spec", "fragment"),
    [("h2_x1=3", "expected harmonic errors in urad"), ("h7_s1=3", "h7_s1 is for a joint the model (6 joints) lacks")],
)
def test_a_bad_harmonic_error_is_one_line(spec: str, fragment: str, tmp_path: Path) -> None:
    code, _, err = run("simulate", "--poses", 5, "--harmonic-urad", spec, "-o", tmp_path / "x.csv")
    assert code == 2 and fragment in err and "Traceback" not in err
    assert not (tmp_path / "x.csv").exists()
