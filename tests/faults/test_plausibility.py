"""Class M: values no arm can have are refused where they are read: a model file's mass of 1e30 kg or a negative
inertia (a NaN mass in a URDF: tests/faults/test_urdf_values.py), an errors file's dd2 of 1e9 mm, -300 deg C,
two target_offset_mm comments that contradict each other, a continuous joint at 3.6e14 deg, a payload outside
the identified range, a payload centre of mass far outside the arm."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from mdhcal.exceptions import InputError
from mdhcal.model.mdh_yaml import load_mdh_yaml
from mdhcal.resources import default_model_path

from ..helpers import one_error_line, run


def _edited(tmp_path: Path, old: str, new: str) -> Path:
    text = default_model_path().read_text(encoding="utf-8")
    assert old in text, old
    path = tmp_path / "model.mdh.yaml"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    return path


def _line(path: Path, fragment: str) -> int:
    return next(i for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1) if fragment in line)


@pytest.mark.parametrize(
    ("old", "new", "field", "reason"),
    [
        ("mass_kg: 320.0", "mass_kg: 1.0e+30", "mass_kg", "at most 100000 kg"),
        ("mass_kg: 320.0", "mass_kg: -3", "mass_kg", "must be positive"),
        ("[20.3, 20.3, 14.4,", "[-20.3, 20.3, 14.4,", "inertia_kg_m2", "must not be negative"),
        ("[20.3, 20.3, 14.4,", "[1.0, 1.0, 14.4,", "inertia_kg_m2", "at most the sum of the other two"),
        ("[20.3, 20.3, 14.4,", "[.nan, 20.3, 14.4,", "inertia_kg_m2", "expected a list of 6 finite numbers"),
    ],
)
def test_an_impossible_mass_or_inertia_is_refused_with_its_line(tmp_path, old, new, field, reason) -> None:
    path = _edited(tmp_path, old, new)
    with pytest.raises(InputError, match=re.escape(reason)) as caught:
        load_mdh_yaml(path)
    assert (caught.value.field, caught.value.line) == (field, _line(path, new.split(":")[-1].strip()[:6]))


def test_the_shipped_model_passes() -> None:
    table = load_mdh_yaml(default_model_path())
    assert all(link.inertia is not None and 0 < link.inertia.mass < 1e3 for link in table.links)


# --- values that are legal numbers but no cell can have: the errors file, temperatures, offset comments ---


def test_an_errors_file_error_larger_than_the_arm_is_refused(tmp_path) -> None:
    from mdhcal import load_default_table
    from mdhcal.simulation import load_errors

    table = load_default_table()
    path = tmp_path / "errors.yaml"
    path.write_text("dd1: 0.5\ndd2: 1.0e9\n", encoding="utf-8")
    reach_mm = sum(abs(link.a) + abs(link.d) for link in table.links) * 1e3  # independent: no base, tool or stroke
    reach_mm += (np.linalg.norm(np.array(table.base)[:3, 3]) + np.linalg.norm(np.array(table.tool)[:3, 3])) * 1e3
    with pytest.raises(InputError, match=rf"1e\+09 mm is not a plausible error: within \+-{reach_mm:.4g} mm") as caught:
        load_errors(path, table)
    assert (caught.value.path, caught.value.line, caught.value.field) == (path, 2, "dd2")
    path.write_text("dtheta6: -180.5\n", encoding="utf-8")
    with pytest.raises(InputError, match=r"-180.5 deg is not a plausible error: within \+-180 deg \(half a turn\)"):
        load_errors(path, table)
    path.write_text(
        "dtheta6: 180\ndd6: 10\n", encoding="utf-8"
    )  # a joint zero off by half a turn: a gross error to simulate
    assert load_errors(path, table) == {"dtheta6": 180.0, "dd6": 10.0}


@pytest.mark.parametrize(
    ("value", "ok"), [(-300.0, False), (-273.16, False), (293.15, False), (-50.0, True), (100.0, True), (22.5, True)]
)
def test_a_temperature_outside_the_cell_band_is_refused_with_its_line(
    data: Path, tmp_path, value: float, ok: bool
) -> None:
    from mdhcal import load_default_table, load_measurements

    lines = data.read_text(encoding="utf-8").splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("pose,"))
    lines[header] += ",temperature_c"
    for i in range(header + 1, len(lines)):
        lines[i] += f",{value if i == header + 3 else 20.0}"
    path = tmp_path / "warm.csv"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    if ok:
        assert load_measurements(path, load_default_table()).temperature_c[2] == value
        return
    with pytest.raises(
        InputError, match=rf"{value:g} deg C is outside -50..100 deg C: not a working robot's temperature"
    ) as caught:
        load_measurements(path, load_default_table())
    assert (caught.value.line, caught.value.field) == (header + 4, "temperature_c")


def test_two_contradicting_target_offset_comments_are_refused_as_two_frames_are(data: Path, tmp_path) -> None:
    from mdhcal.measurements import read_target_offsets_comment

    text = data.read_text(encoding="utf-8")
    first = next(line for line in text.splitlines() if line.startswith("# target_offset_mm:"))
    same, other = tmp_path / "same.csv", tmp_path / "other.csv"
    same.write_text(first + "\n" + text, encoding="utf-8")
    offsets, line = read_target_offsets_comment(same)
    assert line == 1 and offsets.shape == (1, 3)  # the same offsets twice: no contradiction
    other.write_text("# target_offset_mm: 60, 40, 110\n" + text, encoding="utf-8")
    second = 1 + next(i for i, line in enumerate(text.splitlines(), 1) if line.startswith("# target_offset_mm:"))
    code, _, err = run("identify", "--data", other, "--out", tmp_path / "cal", "--no-report", "-q")
    assert code == 1
    one_error_line(
        err, f"other.csv, line {second}, field 'target_offset_mm'", "contradicts the target_offset_mm of line 1"
    )


def test_a_continuous_joint_beyond_any_turn_count_is_refused(data: Path, tmp_path) -> None:
    from mdhcal.measurements import load_measurements, load_poses, load_targets

    table = load_mdh_yaml(_edited(tmp_path, "  q_min_deg: -185.0\n  q_max_deg: 185.0\n", "  continuous: true\n"))
    assert table.links[0].q_max == np.inf  # joint_1 without limits
    targets = tmp_path / "targets.csv"
    targets.write_text("pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\nA,720,0,0,0,30,0\nB,3.6e14,0,0,0,30,0\n")
    with pytest.raises(
        InputError, match=r"3\.6e\+14 deg is beyond any turn count of joint_1 \(within \+-360000 deg"
    ) as caught:
        load_targets(targets, table, check_limits=False)  # as compensate reads them: limits judged per row
    assert (caught.value.line, caught.value.field) == (3, "q1_deg")
    targets.write_text(targets.read_text().replace("3.6e14", "-359999"))
    assert load_targets(targets, table, check_limits=False).q[1, 0] == pytest.approx(np.deg2rad(-359999))
    poses = tmp_path / "poses.csv"
    poses.write_text(
        "pose,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg,q1_rad,q2_rad,q3_rad,q4_rad,q5_rad,q6_rad\nA,2000,0,1500,0,90,0,1e13,0,0,0,0.5,0\n"
    )
    with pytest.raises(InputError, match=r"1e\+13 rad is beyond any turn count of joint_1") as caught:
        load_poses(poses, table)
    lines = data.read_text(encoding="utf-8").splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("pose,"))
    cells = lines[header + 1].split(",")
    cells[lines[header].split(",").index("q1_deg")] = "-3.6e14"
    lines[header + 1] = ",".join(cells)
    measured = tmp_path / "measured.csv"
    measured.write_text("\n".join(lines) + "\n", encoding="utf-8")
    with pytest.raises(InputError, match="-3.6e\\+14 deg is beyond any turn count") as caught:
        load_measurements(measured, table)
    assert caught.value.line == header + 2


def test_a_payload_centre_of_mass_far_outside_the_arm_is_refused(data: Path, tmp_path) -> None:
    from mdhcal import load_default_table, simulate
    from mdhcal.exceptions import OptionsError

    table = load_default_table()
    reach_mm = 1e3 * (
        sum(abs(link.a) + abs(link.d) for link in table.links)
        + np.linalg.norm(np.array(table.base)[:3, 3])
        + np.linalg.norm(np.array(table.tool)[:3, 3])
    )
    code, _, err = run(
        "identify",
        "--data",
        data,
        "--out",
        tmp_path / "c",
        "--no-report",
        "-q",
        "--compliance",
        "2,3",
        "--payload-com-mm",
        "0,0,250000",
    )
    assert code == 2 and not (tmp_path / "c").exists()
    line = err.strip()
    assert line == (
        "mdhcal identify: error: argument --payload-com-mm: (0, 0, 250000) mm is not a plausible payload centre "
        f"of mass: within {reach_mm:.0f} mm of the flange (the arm's reach)"
    )
    with pytest.raises(OptionsError, match=r"option 'payload_com': \(9000, 0, 0\) mm is not a plausible"):
        simulate(table, 5, compliance={2: 1e-7}, payload_com=(9.0, 0.0, 0.0))
    assert len(simulate(table, 5, compliance={2: 1e-7}, payload_com=(0.0, 0.0, 0.25)).data) == 5


@pytest.mark.slow  # several seconds: the README's command leaves it to .ci/run's slow run
def test_compensate_marks_a_payload_beyond_the_identified_range(tmp_path) -> None:
    from mdhcal.calibration.files import load_calibration

    data, out = tmp_path / "loaded.csv", tmp_path / "cal"
    code, _, err = run(
        "simulate", "--poses", 40, "--seed", 2, "--payloads", "0,105,210", "--compliance", "-o", data, "-q"
    )
    assert code == 0, err
    code, _, err = run("identify", "--data", data, "--out", out, "--compliance", "2,3", "--no-report", "-q")
    assert code == 0, err
    assert "payload_range_kg:" in (out / "calibration.yaml").read_text(encoding="utf-8")
    assert load_calibration(out / "calibration.yaml").payload_range == (0.0, 210.0)
    targets = tmp_path / "program.csv"
    targets.write_text(
        "pose,payload_kg,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\n"
        "light,0,10,-30,40,5,40,0\nfull,210,10,-30,40,5,40,0\nnear,230,10,-30,40,5,40,0\nheavy,2000,10,-30,40,5,40,0\n",
        encoding="utf-8",
    )
    commands = tmp_path / "commands.csv"
    code, _, err = run("compensate", "--calibration", out / "calibration.yaml", "--targets", targets, "-o", commands)
    assert code == 0, err
    assert "1 of 4 rows are not ok (heavy)" in err
    rows = {line.split(",")[0]: line for line in commands.read_text(encoding="utf-8").splitlines()[1:]}
    assert rows["near"].endswith(",ok") and rows["full"].endswith(",ok")  # within 10 % of the largest: trusted
    assert rows["heavy"].endswith(",payload 2000 kg outside the identified 0 to 210 kg")
    assert rows["heavy"].split(",")[2] == ""  # no command to send
    # the Cartesian path marks it the same way (the flange pose of the light row, sent at both payloads)
    pose = rows["light"].split(",")[8:14]
    poses = tmp_path / "poses.csv"
    poses.write_text(
        "pose,payload_kg,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\n"
        + "".join(f"{name},{kg},{','.join(pose)},10,-30,40,5,40,0\n" for name, kg in (("light", 0), ("heavy", 2000))),
        encoding="utf-8",
    )
    sent = tmp_path / "sent.csv"
    code, _, err = run("compensate", "--calibration", out / "calibration.yaml", "--poses", poses, "-o", sent)
    assert code == 0, err
    lines = sent.read_text(encoding="utf-8").splitlines()
    assert lines[1].endswith(",ok") and lines[2].endswith(",payload 2000 kg outside the identified 0 to 210 kg")
    # export-urdf by the same rule: it wrote a rigid equivalent at 2000 kg (and at 1e300 kg) with exit 0
    for kg in ("2000", "1e300"):
        urdf = tmp_path / "robot.urdf"
        code, _, err = run("export-urdf", "--calibration", out / "calibration.yaml", "--payload-kg", kg, "-o", urdf)
        assert code == 2 and not urdf.exists()
        assert err.startswith(f"mdhcal export-urdf: error: argument --payload-kg: payload {float(kg):g} kg outside")
        assert "identified 0 to 210 kg" in err and len(err.strip().splitlines()) == 1


def test_a_urdf_mass_of_1e30_is_refused_as_the_model_files_is(tmp_path) -> None:
    from mdhcal.model.robot import Robot

    text = (default_model_path().parent / "kr210_r2700.urdf").read_text(encoding="utf-8")
    assert '<mass value="170.0"/>' in text
    path = tmp_path / "heavy.urdf"
    path.write_text(text.replace('<mass value="170.0"/>', '<mass value="1e30"/>', 1), encoding="utf-8")
    with pytest.raises(InputError, match=r'mass value="1e30" is above 100000 kg') as caught:
        Robot.from_urdf(path)
    assert caught.value.line == _line(path, '<mass value="1e30"/>') and caught.value.field == "mass value"


# --- sphere offsets: finite is not enough (1e300 overflowed the kinematics into RuntimeWarnings and a 'units' blame) --


def test_a_sphere_offset_comment_beyond_100_m_is_refused_with_its_line(data: Path, tmp_path: Path) -> None:
    text = data.read_text(encoding="utf-8")
    assert "# target_offset_mm: 60, 40, 100\n" in text
    bad = tmp_path / "far.csv"
    bad.write_text(text.replace("# target_offset_mm: 60, 40, 100", "# target_offset_mm: 60, 40, 100; 1e300, 0, 0"))
    line = 1 + text.splitlines().index("# target_offset_mm: 60, 40, 100")
    for argv in (("identify", "--data", bad, "--out", tmp_path / "out"), ("sensitivity", "--data", bad)):
        code, _, err = run(*argv, "-q")
        assert code == 1
        one_error_line(err, f"{bad}, line {line}, field 'target_offset_mm'", "1e+300 mm is more than 100 m")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "argv",
    [
        ("identify", "--data", "{data}", "--out", "{tmp}/out"),
        ("simulate", "--poses", "5", "-o", "{tmp}/s.csv"),
        ("plan-poses", "--n", "10", "--pool", "60", "-o", "{tmp}/p.csv"),
        ("sensitivity", "--poses", "20"),
    ],
    ids=["identify", "simulate", "plan-poses", "sensitivity"],
)
def test_a_target_offset_option_beyond_100_m_is_a_usage_error(argv, data: Path, tmp_path: Path) -> None:
    code, out, err = run(*(a.format(data=data, tmp=tmp_path) for a in argv), "--target-offset-mm", "100001,0,0", "-q")
    assert code == 2, err
    assert err.startswith(f"mdhcal {argv[0]}: error: argument --target-offset-mm: a sphere offset of 100001 mm")
    assert len(err.strip().splitlines()) == 1 and "RuntimeWarning" not in err
    assert list(tmp_path.iterdir()) == []


def test_calibrate_refuses_a_far_or_nan_sphere_offset(data: Path) -> None:
    import mdhcal
    from mdhcal.exceptions import OptionsError

    robot = mdhcal.load_robot()
    fit, _ = mdhcal.load_measurements(data, robot).split()
    for offsets in ([[100.001, 0.0, 0.0]], [[np.nan, 0.0, 0.0]]):
        with pytest.raises(OptionsError, match="target_offsets"):
            mdhcal.calibrate(robot, fit, target_offsets=offsets)
    at_the_bound = mdhcal.calibrate(robot, fit, target_offsets=[[0.06, 0.04, 0.1]])  # the data's own offsets
    assert at_the_bound.calibration.target_offsets.tolist() == [[0.06, 0.04, 0.1]]


# --- simulate values its own reader would refuse (its 10 km points) or no arm carries (100 t) ----------------------


@pytest.mark.parametrize(
    ("option", "message"),
    [
        (("--noise-mm", "1001"), "argument --noise-mm: must be within 0 to 1000 mm, got 1001"),
        (("--compliance", "--payloads", "0,2e5"), "argument --payloads: 200000 kg is above 100000 kg"),
        (("--frame", "tracker", "--tracker-mm", "0,2e7,0"), "argument --tracker-mm: 2e+07 mm from the base"),
    ],
    ids=["noise", "payload", "tracker"],
)
def test_simulate_refuses_what_its_reader_would_refuse(option, message, tmp_path: Path) -> None:
    """1e300 mm of noise, a 1e300 kg payload or a tracker 1e300 mm away were simulated into a file no command reads."""
    out = tmp_path / "sim.csv"
    code, _, err = run("simulate", "--poses", 5, *option, "-o", out, "-q")
    assert code == 2 and not out.exists()
    assert err.startswith(f"mdhcal simulate: error: {message}") and len(err.strip().splitlines()) == 1


def test_plan_poses_refuses_a_sigma_above_1_m(tmp_path: Path) -> None:
    """--sigma-mm 1e300 printed a RuntimeWarning (overflow) and wrote the plan."""
    out = tmp_path / "plan.csv"
    code, _, err = run("plan-poses", "--n", 10, "--pool", 60, "--sigma-mm", "1001", "-o", out, "-q")
    assert code == 2 and not out.exists()
    assert err.strip() == "mdhcal plan-poses: error: argument --sigma-mm: must be within 0 and 1000 mm, got 1001 mm"
