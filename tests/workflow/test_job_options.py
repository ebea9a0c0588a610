"""The option rules and printed words that moved from cli/ into the library (issue 19): SimulateOptions,
export_robot_urdf, compensate_poses, set_urdfs, sphere_offsets, and the refusal of commands none of which
may be sent.

A rule raises :class:`mdhcal.exceptions.OptionsError` naming the option's field (never a flag); the words are
checked against numbers written here; and for the same inputs the library writes the command line's bytes.
"""

from __future__ import annotations

import csv
import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

import mdhcal
from mdhcal.calibration.evaluation import nominal_calibration
from mdhcal.exceptions import CompensationError, OptionsError
from mdhcal.workflow import (
    SimulateOptions,
    compensate_poses,
    export_robot_urdf,
    load_poses,
    set_urdfs,
    simulate,
    sphere_offsets,
    tracker_pose,
    write_example,
)

from ..helpers import run

ROOT = Path(__file__).resolve().parents[2]
IDENTIFIED = ROOT / "tests" / "data" / "calibration" / "identified.yaml"
TWO_SPHERES = ((0.06, 0.04, 0.1), (-0.08, 0.05, 0.06))


@pytest.fixture(scope="module")
def robot() -> mdhcal.model.loading.RobotModel:
    return mdhcal.load_robot()


@pytest.mark.parametrize(
    ("fields", "option", "named"),
    [
        ({"payload_com": (0.0, 0.0, 0.1)}, "payload_com", "compliance"),
        ({"mass_factors": 1.2}, "mass_factors", "compliance"),
        ({"missing": 0.2}, "missing", None),
        ({"orientation_sigma": 1e-4, "compliance": {2: 5e-8}}, "orientation_sigma", None),
        ({"orientation_sigma": 1e-4, "scale": {2: 1e-4}}, "orientation_sigma", None),
        ({"orientation_sigma": 0.0}, "orientation_sigma", None),
        ({"thermal_lengths": (8e-6, 15e-6)}, "thermal_lengths", "temperature_range_c"),
        ({"thermal_joints": 2e-5}, "thermal_joints", "temperature_range_c"),
        ({"validation_temperature_c": 30.0}, "validation_temperature_c", "temperature_range_c"),
        ({"validation_temperature_c": 30.0, "temperature_range_c": (18.0, 24.0)}, "validation_temperature_c", "split"),
        ({"temperature_range_c": (24.0, 18.0)}, "temperature_range_c", None),
        ({"temperature_range_c": (18.0, 400.0)}, "temperature_range_c", None),
    ],
)
def test_options_that_do_not_fit_together_name_their_field(fields: dict, option: str, named: str | None) -> None:
    with pytest.raises(OptionsError) as caught:
        SimulateOptions(**fields)
    assert caught.value.option == option
    assert named is None or "{" + named + "}" in caught.value.template
    assert "--" not in str(caught.value)


def test_options_that_fit_are_kept() -> None:
    o = SimulateOptions(target_offsets=TWO_SPHERES, missing=0.1, compliance={2: 5e-8}, payload_com=(0.0, 0.0, 0.1))
    assert o.n_spheres == 2 and o.missing == 0.1
    assert SimulateOptions(scale={1: 2e-4, 2: 0.0}).moved_joints == {1: 2e-4}  # a joint at 0 turns true


@pytest.mark.parametrize(
    ("fields", "option", "words"),
    [
        ({"scale": {7: 1e-4}}, "scale", "joint 7 does not exist (the model has joints 1..6)"),
        ({"scale": (1e-4,) * 7}, "scale", "7 values but the model has 6 joints"),
        ({"harmonic": {"h7_s1": 1e-5}}, "harmonic", "h7_s1 is for a joint the model (6 joints) lacks"),
        ({"harmonic": {"s2": 1e-5}}, "harmonic", "s2 is no harmonic term"),
        ({"mass_factors": (1.0, 2.0), "compliance": {2: 5e-8}}, "mass_factors", "give one factor or 6"),
        ({"n_outliers": 7}, "n_outliers", "7 outlier poses but only 6 identification poses"),
    ],
)
def test_options_that_do_not_fit_the_model_name_their_field(robot, fields: dict, option: str, words: str) -> None:
    with pytest.raises(OptionsError, match=re.escape(words)) as caught:
        simulate(robot, 6, **fields)
    assert caught.value.option == option


def test_the_effects_in_words() -> None:
    o = SimulateOptions(
        target_offsets=TWO_SPHERES,
        missing=0.25,
        payloads_kg=(0.0, 105.0),
        compliance={3: 1e-7, 2: 5e-8},
        mass_factors=(1.3,),
        scale={1: 200e-6, 2: 0.0, 3: -150e-6},
        harmonic={"h2_s2": 40e-6, "h3_c1": -30e-6},
        temperature_range_c=(18.0, 24.0),
        thermal_lengths=(8e-6, 15e-6),
        thermal_joints=20e-6,
        orientation_sigma=None,
    )
    assert o.effects() == (
        "2 spheres",
        "25% of the sphere cells empty",
        "payloads 0, 105 kg",
        "joint compliance c2 = 5e-08, c3 = 1e-07 rad/(N m)",
        "true masses x 1.3",
        "joint scale errors 200, 0, -150 ppm",
        "harmonic joint errors h2_s2 40, h3_c1 -30 urad",
        "temperatures 18..24 deg C",
        "lengths +8..15 ppm/K",
        "joint offsets +-20 urad/K",
    )
    probe = SimulateOptions(orientation_sigma=np.deg2rad(0.01), transform_tracker_to_base=np.eye(4), n_outliers=3)
    assert probe.effects() == ("tracker frame", "6-DoF probe orientation, noise 0.01 deg", "3 outlier poses (1-3 mm)")


def test_the_library_writes_the_command_lines_file(robot, tmp_path: Path) -> None:
    errors = tmp_path / "errors.yaml"
    errors.write_text("dd2: 0.208\ndtheta3: -0.102\n", encoding="utf-8")
    argv = ["simulate", "--poses", 6, "--split", "--seed", 2, "--errors", errors, "--spheres", 2, "--missing", 0.2]
    argv += ["--payloads", "0,210", "--compliance", "--scale-ppm", "200,0,150", "--temp-range-c", "18,24"]
    code, out, err = run(*argv, "-o", tmp_path / "cli.csv", "-q")
    assert code == 0, err
    fields = {
        "errors": errors,
        "seed": 2,
        "split": True,
        "target_offsets": np.array(mdhcal.workflow.DEFAULT_SPHERE_OFFSETS_MM[:2]) * 1e-3,
    }
    fields |= {"missing": 0.2, "payloads_kg": (0.0, 210.0), "compliance": mdhcal.model.SIMULATOR_COMPLIANCE}
    fields |= {"scale": (200e-6, 0.0, 150e-6), "temperature_range_c": (18.0, 24.0)}
    simulation = simulate(robot, 6, **fields)
    simulation.save(tmp_path / "lib.csv")
    assert (tmp_path / "lib.csv").read_bytes() == (tmp_path / "cli.csv").read_bytes()
    head = (tmp_path / "lib.csv").read_text(encoding="utf-8").splitlines()[:8]
    assert head[0].startswith("# simulated by mdhcal: errors errors.yaml, 6 identification + 6 validation poses")
    assert "# true joint scale errors: s1 = 200, s3 = 150 ppm" in head  # the zero is no error
    assert (
        out.splitlines()[0] == f"wrote {tmp_path / 'cli.csv'}: 12 rows (6 identification + 6 validation poses), "
        "errors errors.yaml, noise 0.01 mm"
    )
    assert simulation.summary(tmp_path / "cli.csv") == out.rstrip("\n")


def test_export_robot_urdf_refuses_options_that_do_not_fit(robot, tmp_path: Path) -> None:
    calibration = nominal_calibration(robot.table, np.zeros((1, 3)))
    with pytest.raises(OptionsError, match="no thermal parameters") as caught:
        export_robot_urdf(calibration, tmp_path / "r.urdf", temperature_c=30.0)
    assert caught.value.option == "temperature_c"
    short = dataclasses.replace(robot, table=dataclasses.replace(robot.table, links=robot.table.links[:5]))
    with pytest.raises(OptionsError, match="are not the calibration's") as caught:
        export_robot_urdf(calibration, tmp_path / "r.urdf", robot=short)
    assert caught.value.option == "robot" and not (tmp_path / "r.urdf").exists()
    exported = export_robot_urdf(calibration, tmp_path / "r.urdf", robot=robot)
    assert exported.record is None and (tmp_path / "r.urdf").is_file()
    assert exported.summary() == (
        f"wrote {tmp_path / 'r.urdf'}: the corrected geometry (a purely geometric calibration: the URDF is its model)"
        "; no validation poses measured its accuracy"
    )


def test_compensate_poses_writes_the_command_lines_file(robot, tmp_path: Path) -> None:
    write_example(tmp_path / "ex")
    program = tmp_path / "ex" / "program_tcp.csv"
    code, out, err = run("compensate", "--calibration", IDENTIFIED, "--poses", program, "-o", tmp_path / "cli.csv")
    assert code == 0, err
    commands = compensate_poses(mdhcal.load_calibration(IDENTIFIED), load_poses(program, robot))
    commands.save(tmp_path / "lib.csv")
    assert (tmp_path / "lib.csv").read_bytes() == (tmp_path / "cli.csv").read_bytes()
    with (tmp_path / "lib.csv").open(encoding="utf-8") as stream:
        rows = list(csv.DictReader(row for row in stream if not row.startswith("#")))
    failed = [row["pose"] for row in rows if row["status"] != "ok"]
    assert commands.failed() == failed and commands.n_ok == len(rows) - len(failed) > 0
    assert (
        out.splitlines()[0]
        == commands.summary(tmp_path / "cli.csv")
        == (f"wrote {tmp_path / 'cli.csv'}: {len(rows)} poses, {commands.n_ok} ok")
    )


def test_set_urdfs_finds_the_corrected_urdf_beside_the_calibration(tmp_path: Path) -> None:
    calibration, own = tmp_path / "calibration.yaml", tmp_path / "robot.urdf"
    assert set_urdfs(None, own) == (own, own)  # the nominal model alone, drawn twice
    assert set_urdfs(calibration) == (None, None)  # generated from the tables
    with pytest.raises(OptionsError, match="corrected.urdf, which does not exist") as caught:
        set_urdfs(calibration, own)
    assert caught.value.option == "nominal_urdf"
    (tmp_path / "corrected.urdf").write_text("<robot/>", encoding="utf-8")
    assert set_urdfs(calibration, own) == (own, tmp_path / "corrected.urdf")


def test_sphere_offsets_come_from_the_file_then_the_calibration(robot, tmp_path: Path) -> None:
    data = tmp_path / "poses.csv"
    data.write_text("# target_offset_mm: 10, -20, 30\npose,q1_deg\nP1,0\n", encoding="utf-8")
    offsets, words = sphere_offsets(None, data)
    np.testing.assert_array_equal(offsets, [[0.010, -0.020, 0.030]])
    assert words == f"from the '# target_offset_mm' comment of {data}"
    calibration = nominal_calibration(robot.table, np.array([[0.0, 0.0, 0.2]]))
    offsets, words = sphere_offsets(calibration)
    np.testing.assert_array_equal(offsets, [[0.0, 0.0, 0.2]])
    assert words == "from the calibration"
    offsets, words = sphere_offsets(None)
    np.testing.assert_allclose(offsets, [[0.060, 0.040, 0.100]], atol=1e-15)
    assert words == "the default"


def test_the_sphere_offsets_by_count() -> None:
    """Without offsets, the first N default spheres (mm written here); with offsets, their count must be N."""
    three = np.asarray(SimulateOptions(spheres=3).target_offsets)
    np.testing.assert_allclose(three, [[0.060, 0.040, 0.100], [-0.080, 0.050, 0.060], [0.030, -0.090, 0.080]])
    np.testing.assert_allclose(SimulateOptions().target_offsets, [[0.060, 0.040, 0.100]])  # the paper's sphere
    assert SimulateOptions(target_offsets=TWO_SPHERES).n_spheres == 2
    assert SimulateOptions(target_offsets=TWO_SPHERES, spheres=2).target_offsets == TWO_SPHERES
    with pytest.raises(OptionsError, match=r"spheres 3 needs 3 offsets, 2 given") as caught:
        SimulateOptions(target_offsets=TWO_SPHERES, spheres=3)
    assert caught.value.option == "target_offsets"
    with pytest.raises(OptionsError, match=r"more than 6 spheres need one target_offsets each") as caught:
        SimulateOptions(spheres=7)
    assert caught.value.option == "spheres"
    with pytest.raises(OptionsError, match=r"expected a whole number of spheres >= 1, got 0"):
        SimulateOptions(spheres=0)


def test_commands_of_which_no_row_may_be_sent_are_refused(robot, tmp_path: Path) -> None:
    calibration = mdhcal.load_calibration(IDENTIFIED)
    header = "pose," + ",".join(f"q{j}_deg" for j in range(1, 7))
    beyond = [f"B{k},500,20,-30,40,50,60" for k in range(1, 7)]  # q1 far outside its limits
    program = tmp_path / "program.csv"
    program.write_text("\n".join([header, "T1,10,20,-30,40,50,60", *beyond]) + "\n", encoding="utf-8")
    commands = mdhcal.compensate(calibration, mdhcal.load_targets(program, robot))
    assert commands.failed() == [f"B{k}" for k in range(1, 7)]
    commands.refuse_unsendable("program.csv", "commands.csv")  # one row may be sent: no error
    expected = "6 of 7 rows are not ok (B1, B2, B3, B4, B5, ...); they have no commands, see the status column"
    assert commands.warning() == expected
    program.write_text("\n".join([header, *beyond[:2]]) + "\n", encoding="utf-8")
    none = mdhcal.compensate(calibration, mdhcal.load_targets(program, robot))
    assert none.warning() == "2 of 2 rows are not ok (B1, B2); they have no commands, see the status column"
    with pytest.raises(
        CompensationError, match=r"^x.csv: no target could be corrected \(see the status column of y\)$"
    ):
        none.refuse_unsendable("x.csv", "y")


def test_poses_of_which_none_may_be_sent_are_refused(robot, tmp_path: Path) -> None:
    calibration = mdhcal.load_calibration(IDENTIFIED)
    poses = tmp_path / "tcp.csv"
    head = "pose,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg"
    poses.write_text(f"{head}\nP1,1500,300,1200,180,0,0\nP2,9000,0,1000,180,0,0\n", encoding="utf-8")
    some = compensate_poses(calibration, load_poses(poses, robot))
    assert some.failed() == ["P2"]  # 9 m away: out of reach
    some.refuse_unsendable("tcp.csv")
    assert some.warning() == "1 of 2 poses are not ok (P2); see the status column"
    poses.write_text(f"{head}\nP2,9000,0,1000,180,0,0\n", encoding="utf-8")
    with pytest.raises(CompensationError, match=r"^tcp.csv: no pose could be compensated \(see the status column\)$"):
        compensate_poses(calibration, load_poses(poses, robot)).refuse_unsendable("tcp.csv")


def test_the_tracker_pose_takes_its_defaults_for_none() -> None:
    """A yaw or tilt not given is the simulator's (130 deg, 2 deg); the head 4 m out at azimuth yaw + 30 deg."""
    pose = tracker_pose(None, None, None)
    yaw, tilt = np.radians(130.0), np.radians(2.0)
    rz = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, np.cos(tilt), -np.sin(tilt)], [0, np.sin(tilt), np.cos(tilt)]])
    np.testing.assert_allclose(pose[:3, :3], rx @ rz, atol=1e-12)  # yaw about the base z, then tilt about x
    azimuth = np.radians(160.0)
    np.testing.assert_allclose(pose[:3, 3], [4.0 * np.cos(azimuth), 4.0 * np.sin(azimuth), 0.5], atol=1e-12)
    moved = tracker_pose((1000.0, -2000.0, 300.0), 160.0, None)
    np.testing.assert_allclose(moved[:3, 3], [1.0, -2.0, 0.3], atol=1e-15)
    np.testing.assert_array_equal(moved, tracker_pose((1000.0, -2000.0, 300.0), 160.0))
