"""Visual geometry of URDF files, placed along the chain: against yourdfpy's FK, MD-H products and Pinocchio."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from scipy.spatial.transform import Rotation

from mdhcal import InputError, MdhRobot, MdhTable, ModelError
from mdhcal.model.extract import extract_mdh
from mdhcal.model.mdh_yaml import load_mdh_yaml
from mdhcal.model.packages import find_package_dirs, installed_robot_dirs
from mdhcal.model.visuals import load_visuals, magnified_placements

from .. import tiago as tiago_data
from ..helpers import ROOT, example_robot_urdf, perturbed_table, random_configurations, run

KR210 = ROOT / "urdf" / "kr210_r2700.urdf"


def _yourdfpy_placements(path: Path, chain: dict[str, float], base: str) -> dict[str, list[np.ndarray]]:
    """Link name -> placement of each of its visuals in ``base``, by yourdfpy's own FK (no Pinocchio).

    The joints outside ``chain`` sit at 0 clamped into their limits.
    """
    urdf = yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)
    cfg = {}
    for name in urdf.actuated_joint_names:
        joint = urdf.joint_map[name]
        rest = 0.0
        if joint.type != "continuous" and joint.limit is not None and joint.limit.lower is not None:
            rest = float(np.clip(0.0, joint.limit.lower, joint.limit.upper))
        cfg[name] = chain.get(name, rest)
    urdf.update_cfg(cfg)
    out = {}
    for link in urdf.robot.links:
        placement = urdf.get_transform(frame_to=link.name, frame_from=base)
        out[link.name] = [placement @ (np.eye(4) if v.origin is None else v.origin) for v in link.visuals]
    return out


def _assert_placements_match_yourdfpy(visuals, q: np.ndarray) -> None:
    expected = _yourdfpy_placements(visuals.source, dict(zip(visuals.joint_names, q)), visuals.base_frame)
    got = visuals.placements(q)
    checked = 0
    for visual, placement in zip(visuals.visuals, got):
        if visual.note is None:  # a stand-in has its own origin
            np.testing.assert_allclose(placement, expected[visual.link][int(visual.name.rsplit("_", 1)[1])], atol=1e-9)
            checked += 1
    assert checked > 0


# --- the default arm, and its corrected URDF ---------------------------------------------------------------------


def test_kr210_placements_follow_the_md_h_chain(table: MdhTable, rng) -> None:
    visuals = load_visuals(KR210, table.joint_names)
    assert visuals.robot_name == "kr210_r2700" and visuals.base_frame == "base_link" and visuals.notes == ()
    assert [v.kind for v in visuals.visuals[:2]] == ["box", "cylinder"] and visuals.visuals[0].size == (0.65, 0.65, 0.2)
    assert len({v.name for v in visuals.visuals}) == len(visuals.visuals) == 14
    urdf = yourdfpy.URDF.load(str(KR210), load_meshes=False)
    plate = next(k for k, v in enumerate(visuals.visuals) if v.link == "flange")
    plate_origin = urdf.link_map["flange"].visuals[0].origin
    qs = random_configurations(table, rng, 20)
    placements = visuals.placements(qs)
    assert placements.shape == (20, 14, 4, 4)
    for q, placement in zip(qs, placements):
        # a visual of the tip: the plain numpy MD-H product (Eq. 2) times the visual's origin
        np.testing.assert_allclose(placement[plate], table.flange_transform(q) @ plate_origin, atol=1e-9)
    _assert_placements_match_yourdfpy(visuals, qs[0])


def test_kr210_placements_are_pinocchios_geometry_placements(table: MdhTable, rng) -> None:
    """The file as it is, through Pinocchio's geometry model and GeometryData."""
    visuals = load_visuals(KR210, table.joint_names)
    model, geometry = pin.buildModelsFromUrdf(str(KR210), geometry_types=pin.GeometryType.VISUAL)
    data, geometry_data = model.createData(), pin.GeometryData(geometry)
    q = random_configurations(table, rng, 1)[0]
    pin.forwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, geometry, geometry_data)
    by_name = {g.name: geometry_data.oMg[k].homogeneous for k, g in enumerate(geometry.geometryObjects)}
    for visual, placement in zip(visuals.visuals, visuals.placements(q)):
        np.testing.assert_allclose(placement, by_name[visual.name], atol=1e-12)
        assert visual.rgba == pytest.approx(geometry.geometryObjects[geometry.getGeometryId(visual.name)].meshColor)


@pytest.fixture(scope="module")
def calibration(tmp_path_factory) -> Path:
    """The output folder of ``mdhcal identify`` on a small simulated set."""
    work = tmp_path_factory.mktemp("identify")
    assert run("simulate", "--poses", "12", "--seed", "3", "-o", work / "data.csv", "-q")[0] == 0
    assert run("identify", "--data", work / "data.csv", "--out", work / "calib", "--no-report")[0] == 0
    return work / "calib"


def test_corrected_urdf_places_the_tip_where_the_corrected_model_does(calibration: Path, table: MdhTable, rng) -> None:
    corrected = load_mdh_yaml(calibration / "corrected.mdh.yaml")
    nominal = load_visuals(KR210, table.joint_names)
    visuals = load_visuals(calibration / "corrected.urdf", corrected.joint_names)
    assert [v.name for v in visuals.visuals] == [v.name for v in nominal.visuals]
    robot = MdhRobot.from_table(corrected)
    plate = next(k for k, v in enumerate(visuals.visuals) if v.link == "flange")
    origin = yourdfpy.URDF.load(str(calibration / "corrected.urdf"), load_meshes=False).link_map["flange"].visuals[0]
    qs = random_configurations(table, rng, 5)
    got = visuals.placements(qs)[:, plate]
    np.testing.assert_allclose(got, robot.flange_poses(qs) @ origin.origin, atol=1e-9)
    np.testing.assert_allclose(got, [corrected.flange_transform(q) @ origin.origin for q in qs], atol=1e-9)
    moved = np.linalg.norm(got[:, :3, 3] - nominal.placements(qs)[:, plate, :3, 3], axis=1)
    assert np.all((moved > 1e-4) & (moved < 1e-2))  # the calibration moved the tip by millimetres


# --- any robot ---------------------------------------------------------------------------------------------------


@pytest.mark.skipif(not tiago_data.available(), reason="TIAGo data not found")
def test_tiago_from_its_base_frame(rng) -> None:
    extraction = extract_mdh(tiago_data.DATA / tiago_data.URDF, tiago_data.BASE_FRAME, tiago_data.TIP_FRAME)
    table = extraction.table
    visuals = load_visuals(
        tiago_data.DATA / tiago_data.URDF, table.joint_names, tiago_data.BASE_FRAME, find_package_dirs((), {})
    )
    by_link = {v.link: v for v in visuals.visuals}
    robots = installed_robot_dirs()[0]
    # the arm's meshes are in example-robot-data; the base's (pmb2_description) and the gripper's are not
    assert by_link["arm_3_link"].mesh_path == robots / "tiago_description" / "meshes" / "arm" / "arm_3.stl"
    assert by_link["arm_3_link"].rgba is not None
    for link in ("base_link", "gripper_link"):
        assert by_link[link].kind != "mesh" and "not found (searched" in by_link[link].note
    assert all(v.note is None for v in visuals.visuals if v.link.startswith(("arm_", "torso_", "head_")))
    assert len(visuals.notes) == sum(v.note is not None for v in visuals.visuals) == 21
    qs = random_configurations(table, rng, 3)
    for q in qs:
        _assert_placements_match_yourdfpy(visuals, q)
    # a visual on the chain's last links follows the extracted MD-H model's flange
    robot = MdhRobot.from_table(table)
    urdf = yourdfpy.URDF.load(str(tiago_data.DATA / tiago_data.URDF), build_scene_graph=True, load_meshes=False)
    k = next(k for k, v in enumerate(visuals.visuals) if v.link == "arm_tool_link")
    tool_in_tip = urdf.get_transform(frame_to="arm_tool_link", frame_from=tiago_data.TIP_FRAME)  # fixed joints only
    origin = urdf.link_map["arm_tool_link"].visuals[0].origin
    expected = robot.flange_poses(qs) @ tool_in_tip @ (np.eye(4) if origin is None else origin)
    np.testing.assert_allclose(visuals.placements(qs)[:, k], expected, atol=1e-9)


@pytest.mark.skipif(not tiago_data.available(), reason="TIAGo data not found")
def test_tiago_corrected_urdf_follows_the_corrected_table(tmp_path: Path, rng) -> None:
    """The user's URDF with a corrected chain (written elsewhere): its visuals follow MdhRobot of that table."""
    from mdhcal.model.urdf_correction import corrected_urdf_xml

    source = tiago_data.DATA / tiago_data.URDF
    extraction = extract_mdh(source, tiago_data.BASE_FRAME, tiago_data.TIP_FRAME)
    corrected = perturbed_table(extraction.table, rng)
    path = tmp_path / "out" / "corrected.urdf"
    path.parent.mkdir()
    path.write_text(corrected_urdf_xml(source, extraction, corrected))
    dirs = find_package_dirs((), {})
    nominal = load_visuals(source, corrected.joint_names, tiago_data.BASE_FRAME, dirs)
    visuals = load_visuals(path, corrected.joint_names, tiago_data.BASE_FRAME, dirs, mesh_dir=source.parent)
    assert [(v.name, v.mesh_path) for v in visuals.visuals] == [(v.name, v.mesh_path) for v in nominal.visuals]
    urdf = yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)
    tool_in_tip = urdf.get_transform(frame_to="arm_tool_link", frame_from=tiago_data.TIP_FRAME)
    origin = urdf.link_map["arm_tool_link"].visuals[0].origin
    k = next(k for k, v in enumerate(visuals.visuals) if v.link == "arm_tool_link")
    qs = random_configurations(corrected, rng, 3)
    expected = MdhRobot.from_table(corrected).flange_poses(qs) @ tool_in_tip @ origin
    np.testing.assert_allclose(visuals.placements(qs)[:, k], expected, atol=1e-9)
    moved = np.linalg.norm(expected[:, :3, 3] - nominal.placements(qs)[:, k, :3, 3], axis=1)
    assert np.all(moved > 1e-3)


@pytest.mark.parametrize(
    ("relative", "base", "tip"),
    [
        ("ur_description/urdf/ur10_robot.urdf", "base_link", "tool0"),
        ("panda_description/urdf/panda.urdf", "panda_link0", "panda_hand"),
    ],
)
def test_example_robot_data_arms(relative: str, base: str, tip: str, rng) -> None:
    path = example_robot_urdf(relative)
    table = extract_mdh(path, base, tip).table
    visuals = load_visuals(path, table.joint_names, base, find_package_dirs((), {}))
    assert visuals.notes == () and all(v.kind == "mesh" and v.mesh_path.is_file() for v in visuals.visuals)
    for q in random_configurations(table, rng, 3):
        _assert_placements_match_yourdfpy(visuals, q)


def test_ur10_meshes_and_placements_are_pinocchios(rng) -> None:
    """Pinocchio loading the meshes itself resolves the same files and places them alike."""
    path = example_robot_urdf("ur_description/urdf/ur10_robot.urdf")
    dirs = find_package_dirs((), {})
    table = extract_mdh(path, "base_link", "tool0").table
    visuals = load_visuals(path, table.joint_names, None, dirs)
    model, geometry = pin.buildModelsFromUrdf(
        str(path), package_dirs=[str(d) for d in dirs], geometry_types=pin.GeometryType.VISUAL
    )
    data, geometry_data = model.createData(), pin.GeometryData(geometry)
    q = random_configurations(table, rng, 1)[0]
    pin.forwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, geometry, geometry_data)
    for visual, placement in zip(visuals.visuals, visuals.placements(q)):
        gid = geometry.getGeometryId(visual.name)
        assert Path(geometry.geometryObjects[gid].meshPath) == visual.mesh_path
        np.testing.assert_allclose(placement, geometry_data.oMg[gid].homogeneous, atol=1e-12)


# --- stand-ins and bad input -------------------------------------------------------------------------------------

_STAND_INS = """<robot name="r">
  <material name="red"><color rgba="1 0 0 1"/></material>
  <link name="base"/>
  <link name="a">
    <visual><origin xyz="0 0 0.5"/><geometry><mesh filename="package://nowhere/a.stl"/></geometry>
      <material name="red"/></visual>
    <collision><origin xyz="0.1 0 0" rpy="0 0 1"/><geometry><box size="0.1 0.2 0.3"/></geometry></collision>
  </link>
  <link name="b">
    <visual><geometry><mesh filename="meshes/missing.stl" scale="2 2 2"/></geometry></visual>
  </link>
  <link name="c">
    <visual><origin xyz="0 0.3 0"/><geometry><mesh filename="meshes/present.obj" scale="-1 1 1"/></geometry></visual>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 1"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j3" type="fixed"><parent link="b"/><child link="c"/><origin xyz="0.2 0 0.4"/></joint>
</robot>
"""


def test_missing_meshes_get_primitives_and_notes(tmp_path: Path) -> None:
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "present.obj").write_text("not read")  # only resolved, never opened
    path = tmp_path / "r.urdf"
    path.write_text(_STAND_INS)
    visuals = load_visuals(path, ["j1", "j2"])
    a, b, c = visuals.visuals
    assert (a.kind, a.size, a.rgba) == ("box", (0.1, 0.2, 0.3), (1.0, 0.0, 0.0, 1.0))
    assert a.note.startswith("link a: mesh package://nowhere/a.stl not found (searched the URDF's folder and those")
    assert a.note.endswith("drawn as its collision box")
    assert (b.kind, b.size) == ("box", (0.2, 0.04, 0.4)) and "spanning its child joints" in b.note
    assert str(tmp_path) in b.note and "meshes/missing.stl not found (searched" in b.note
    assert (c.kind, c.mesh_path, c.mesh_scale, c.note) == (
        "mesh",
        tmp_path / "meshes" / "present.obj",
        (-1, 1, 1),
        None,
    )
    assert visuals.notes == (a.note, b.note)
    assert path.read_text() == _STAND_INS  # the user's file is not changed
    q = np.array([0.3, -0.4])
    placements = visuals.placements(q)
    rz, ry = Rotation.from_euler("z", 0.3).as_matrix(), Rotation.from_euler("y", -0.4).as_matrix()
    # the stand-in of a sits at the collision's origin, not at the visual's
    np.testing.assert_allclose(placements[0, :3, 3], rz @ [0.1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(placements[0, :3, :3], rz @ Rotation.from_euler("z", 1.0).as_matrix(), atol=1e-12)
    # b's box spans from its origin to its child joint's, (0.2, 0, 0.4): centred half way
    np.testing.assert_allclose(placements[1, :3, 3], [0, 0, 1] + rz @ ry @ [0.1, 0, 0.2], atol=1e-12)
    np.testing.assert_allclose(placements[2, :3, 3], [0, 0, 1] + rz @ ry @ [0.2, 0.3, 0.4], atol=1e-12)


def test_mesh_dir_and_continuous_joints(tmp_path: Path, rng) -> None:
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "present.obj").write_text("")
    (tmp_path / "elsewhere").mkdir()
    path = tmp_path / "elsewhere" / "r.urdf"
    path.write_text(_STAND_INS.replace('"j2" type="revolute"', '"j2" type="continuous"'))
    assert load_visuals(path, ["j1", "j2"]).visuals[2].kind == "box"  # not beside this copy
    visuals = load_visuals(path, ["j1", "j2"], mesh_dir=tmp_path)
    assert visuals.visuals[2].mesh_path == tmp_path / "meshes" / "present.obj"
    for q in rng.uniform(-3.0, 3.0, size=(3, 2)):  # j2 is continuous: Pinocchio's (cos, sin)
        _assert_placements_match_yourdfpy(visuals, q)


def test_a_geometry_pinocchio_does_not_know_gets_a_stand_in(tmp_path: Path) -> None:
    path = tmp_path / "r.urdf"
    path.write_text(_STAND_INS.replace('<mesh filename="meshes/present.obj" scale="-1 1 1"/>', '<capsule radius="1"/>'))
    c = load_visuals(path, ["j1", "j2"]).visuals[2]
    assert (c.kind, c.size, c.note) == (
        "box",
        (0.04,) * 3,
        "link c: geometry <capsule> is not drawn: drawn as a 4 cm box",
    )


def test_bad_input_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="URDF file not found"):
        load_visuals(tmp_path / "none.urdf", [])
    path = tmp_path / "r.urdf"
    path.write_text(_STAND_INS)
    with pytest.raises(ModelError, match="no moving joint 'j3'"):
        load_visuals(path, ["j1", "j3"])
    with pytest.raises(ModelError, match="has no link 'tool'"):
        load_visuals(path, ["j1"], base_frame="tool")
    path.write_text(_STAND_INS.replace('size="0.1 0.2 0.3"', 'size="0.1 -0.2 0.3"'))
    with pytest.raises(InputError, match="not 3 numbers, finite and not negative") as info:
        load_visuals(path, ["j1"])
    assert (info.value.line, info.value.field) == (7, "box size")
    path.write_text(_STAND_INS.replace('<color rgba="1 0 0 1"/>', '<color rgba="1 0 0"/>'))
    with pytest.raises(InputError, match="rgba"):
        load_visuals(path, ["j1"])
    visuals = load_visuals(KR210, [f"joint_{i}" for i in range(1, 7)])
    with pytest.raises(ValueError, match=r"shape \(6,\) or \(M, 6\)"):
        visuals.placements(np.zeros(5))


def test_a_base_frame_below_the_root(table: MdhTable, rng) -> None:
    """Placements in link_1's frame: the root's placements seen from link_1."""
    names = table.joint_names
    from_root = load_visuals(KR210, names)
    from_link_1 = load_visuals(KR210, names[1:], base_frame="link_1")
    q = random_configurations(table, rng, 1)[0]
    link_1 = next(k for k, v in enumerate(from_root.visuals) if v.link == "link_1")
    root_placements = from_root.placements(np.concatenate([[0.0], q[1:]]))
    first_origin = yourdfpy.URDF.load(str(KR210), load_meshes=False).link_map["link_1"].visuals[0].origin
    link_1_frame = root_placements[link_1] @ np.linalg.inv(first_origin)
    np.testing.assert_allclose(from_link_1.placements(q[1:]), np.linalg.inv(link_1_frame) @ root_placements, atol=1e-9)


# --- magnification -----------------------------------------------------------------------------------------------


def _random_pose(rng, scale: float) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = Rotation.from_rotvec(rng.normal(0.0, scale, 3)).as_matrix()
    out[:3, 3] = rng.normal(0.0, scale, 3)
    return out


def test_magnified_placements(rng) -> None:
    nominal = np.array([[_random_pose(rng, 1.0) for _ in range(3)] for _ in range(2)])  # (2, 3, 4, 4)
    corrected = nominal @ np.array([[_random_pose(rng, 0.01) for _ in range(3)] for _ in range(2)])
    np.testing.assert_allclose(magnified_placements(nominal, corrected, 0.0), nominal, atol=1e-12)
    np.testing.assert_allclose(magnified_placements(nominal, corrected, 1.0), corrected, atol=1e-12)
    difference = np.linalg.inv(nominal) @ corrected
    twice = magnified_placements(nominal, corrected, 2.0)
    assert twice.shape == (2, 3, 4, 4)
    np.testing.assert_allclose(twice, nominal @ difference @ difference, atol=1e-12)  # exp(2 log D) = D D
    # rotation part: the rotation vector of the correction, scaled (scipy, not Pinocchio)
    tenfold = magnified_placements(nominal, corrected, 10.0)
    angles = Rotation.from_matrix(difference[..., :3, :3].reshape(-1, 3, 3)).as_rotvec()
    expected = nominal[..., :3, :3].reshape(-1, 3, 3) @ Rotation.from_rotvec(10.0 * angles).as_matrix()
    np.testing.assert_allclose(tenfold[..., :3, :3].reshape(-1, 3, 3), expected, atol=1e-12)
    # half: applied twice it gives the correction
    half = magnified_placements(nominal, corrected, 0.5)
    step = np.linalg.inv(nominal) @ half
    np.testing.assert_allclose(nominal @ step @ step, corrected, atol=1e-12)
    with pytest.raises(ValueError, match="shape"):
        magnified_placements(nominal, corrected[0], 2.0)
