"""MD-H tables of URDF chains: extraction, prismatic joints, base and tool, corrected URDF."""

from __future__ import annotations

import copy
from dataclasses import fields, replace
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from mdhcal import InputError, MdhRobot, MdhTable, ModelError, load_mdh_yaml, save_mdh_yaml
from mdhcal.identification.jacobian import identification_jacobian
from mdhcal.identification.parameters import ParameterSet, apply_errors, target_parameters
from mdhcal.model.extract import MdhExtraction, extract_mdh
from mdhcal.model.mdh import MdhLink
from mdhcal.model.mdh_yaml import mdh_to_dict
from mdhcal.model.rotations import matrix_to_rpy, rpy_to_matrix
from mdhcal.model.urdf import load_urdf, table_to_urdf, urdf_to_string
from mdhcal.model.urdf_correction import corrected_urdf_from_extraction, corrected_urdf_xml

from ..helpers import ROOT, assert_tables_close, example_robot_urdf, perturbed_table

TIAGO = Path("/work/shared/data/tiago/tiago_48_schunk.urdf")
KR210 = ROOT / "urdf" / "kr210_r2700.urdf"
UR10 = "ur_description/urdf/ur10_robot.urdf"
PANDA = "panda_description/urdf/panda.urdf"

CHAINS = {
    "kr210": (lambda: KR210, "base_link", "flange"),
    "ur10": (lambda: example_robot_urdf(UR10), "base_link", "tool0"),
    "panda": (lambda: example_robot_urdf(PANDA), "panda_link0", "panda_hand"),
    "tiago": (lambda: TIAGO, "base_footprint", "wrist_ft_tool_link"),
}


def _pin_model(urdf: Path | yourdfpy.URDF) -> pin.Model:
    if isinstance(urdf, yourdfpy.URDF):
        return pin.buildModelFromXML(urdf_to_string(urdf))
    return pin.buildModelFromUrdf(str(urdf))


def _pin_tip_poses(model: pin.Model, extraction: MdhExtraction, qs: np.ndarray) -> np.ndarray:
    """Tip placement in the base frame by Pinocchio, chain joints set, every other joint neutral, (N, 4, 4)."""
    data = model.createData()
    base, tip = model.getFrameId(extraction.base_frame), model.getFrameId(extraction.tip_frame)
    out = []
    for q_chain in qs:
        q = pin.neutral(model)
        for name, value in zip(extraction.joint_names, q_chain, strict=True):
            joint = model.joints[model.getJointId(name)]
            if joint.nq == 2:  # continuous: (cos, sin)
                q[joint.idx_q : joint.idx_q + 2] = np.cos(value), np.sin(value)
            else:
                q[joint.idx_q] = value
        pin.framesForwardKinematics(model, data, q)
        out.append((data.oMf[base].inverse() * data.oMf[tip]).homogeneous)
    return np.array(out)


def _configurations(table: MdhTable, rng: np.random.Generator, n: int) -> np.ndarray:
    lower, upper = np.maximum(table.lower_limits, -np.pi), np.minimum(table.upper_limits, np.pi)
    return rng.uniform(lower, upper, size=(n, table.n_joints))


def _fk_errors(expected: np.ndarray, actual: np.ndarray) -> tuple[float, float]:
    """Max position error [m] and max rotation error [rad]."""
    position = np.abs(expected[:, :3, 3] - actual[:, :3, 3]).max()
    relative = np.einsum("nji,njk->nik", expected[:, :3, :3], actual[:, :3, :3])
    return position, max(np.linalg.norm(pin.log3(r)) for r in relative)


def _wrap(angle: float) -> float:
    return float(np.angle(np.exp(1j * angle)))


@pytest.fixture(scope="module")
def tiago() -> MdhExtraction:
    return extract_mdh(TIAGO, "base_footprint", "wrist_ft_tool_link")


# --- extraction reproduces the URDF ------------------------------------------


@pytest.mark.parametrize("name", sorted(CHAINS))
def test_extracted_table_reproduces_the_urdf_forward_kinematics(name: str, rng) -> None:
    path, base, tip = CHAINS[name]
    extraction = extract_mdh(path(), base, tip)
    qs = _configurations(extraction.table, rng, 300)
    expected = _pin_tip_poses(_pin_model(path()), extraction, qs)
    position, rotation = _fk_errors(expected, np.array([extraction.table.flange_transform(q) for q in qs]))
    assert position < 1e-9 and rotation < 1e-9
    # and through the URDF that mdhcal writes for the table, in Pinocchio
    robot = MdhRobot.from_table(extraction.table)
    position, rotation = _fk_errors(expected, robot.flange_poses(qs))
    assert position < 1e-9 and rotation < 1e-9
    assert np.abs([link.d for link in extraction.table.links]).max() < 1.25  # KR210's d4 is 1.2 m


def test_tiago_chain_has_the_prismatic_torso_base_and_tool(tiago: MdhExtraction) -> None:
    table = tiago.table
    assert tiago.joint_names == ("torso_lift_joint", *(f"arm_{i}_joint" for i in range(1, 8)))
    assert table.joint_types == ("prismatic",) + ("revolute",) * 7
    assert (table.links[0].q_min, table.links[0].q_max) == (0.0, 0.35)  # metres, from the URDF
    assert table.has_base and table.has_tool
    # torso axis and arm_1 axis are both vertical: Hayati on link 1 (d = 0, beta)
    assert table.beta_links == (1,) and table.links[0].d == 0.0
    assert tiago.chain_joint_names[:2] == ("base_footprint_joint", "torso_fixed_joint")
    assert tiago.chain_joint_names[-3:] == ("arm_tool_joint", "wrist_ft_joint", "wrist_tool_joint")


def test_kr210_extraction_recovers_its_mdh_table(table: MdhTable) -> None:
    extraction = extract_mdh(KR210, "base_link", "flange")
    extracted = extraction.table
    assert not extracted.has_base and not extracted.has_tool
    assert extracted.beta_links == table.beta_links == (2,)
    for one, two in zip(extracted.links, table.links, strict=True):
        assert _wrap(one.theta_offset - two.theta_offset) == pytest.approx(0.0, abs=1e-12)
        for name in ("d", "a", "alpha", "q_min", "q_max"):
            assert getattr(one, name) == pytest.approx(getattr(two, name), abs=1e-12), name
    for transform in extraction.transforms_joint_to_link:  # URDF link_i is MD-H link_i
        np.testing.assert_allclose(transform, np.eye(4), atol=1e-12)
        assert not transform.flags.writeable


def _tilted_ur10(tilt_deg: float) -> yourdfpy.URDF:
    urdf = load_urdf(example_robot_urdf(UR10))
    joint = urdf.joint_map["shoulder_lift_joint"]
    assert np.allclose(joint.axis, [0, 1, 0])
    tilt = np.radians(tilt_deg)
    joint.axis = np.array([0.0, np.cos(tilt), np.sin(tilt)])  # axis 2 leaves axis 3 by tilt_deg
    return urdf


def test_nearly_parallel_axes_use_beta_and_no_d_explodes(rng) -> None:
    urdf = _tilted_ur10(0.01)
    extraction = extract_mdh(urdf, "base_link", "tool0")
    table = extraction.table
    assert np.abs([link.d for link in table.links]).max() < 1.0
    assert 2 in table.beta_links and abs(table.links[1].beta) == pytest.approx(np.radians(0.01), rel=1e-6)
    qs = _configurations(table, rng, 200)
    expected = _pin_tip_poses(_pin_model(urdf), extraction, qs)
    position, rotation = _fk_errors(expected, np.array([table.flange_transform(q) for q in qs]))
    assert position < 1e-9 and rotation < 1e-9
    # the failure it avoids: a common normal between the two axes lies kilometres away
    classic = extract_mdh(urdf, "base_link", "tool0", parallel_tolerance_deg=0.0)
    assert abs(classic.table.links[1].d) > 100.0


def test_continuous_joint_on_the_chain_uses_cos_sin_in_pinocchio(table: MdhTable, rng) -> None:
    urdf = load_urdf(KR210)
    urdf.joint_map["joint_4"].type = "continuous"
    model = _pin_model(urdf)
    assert model.nq == 7
    extraction = extract_mdh(urdf, "base_link", "flange")
    assert (extraction.table.links[3].q_min, extraction.table.links[3].q_max) == (-np.inf, np.inf)  # no limits
    assert extraction.table.links[3].is_continuous and not extraction.table.links[2].is_continuous
    qs = _configurations(extraction.table, rng, 100)
    expected = _pin_tip_poses(model, extraction, qs)
    position, rotation = _fk_errors(expected, np.array([extraction.table.flange_transform(q) for q in qs]))
    assert position < 1e-9 and rotation < 1e-9


def test_bad_chains_are_clear_errors() -> None:
    with pytest.raises(ModelError, match="no link 'tcp'"):
        extract_mdh(KR210, "base_link", "tcp")
    with pytest.raises(ModelError, match="'base_link' is not below 'flange'"):
        extract_mdh(KR210, "flange", "base_link")
    with pytest.raises(ModelError, match="no moving joint"):
        extract_mdh(KR210, "flange", "smr")
    with pytest.raises(ValueError, match="parallel_tolerance_deg"):
        extract_mdh(KR210, "base_link", "flange", parallel_tolerance_deg=-1.0)


# --- the corrected chain back into the original URDF -------------------------


def _perturbed(table: MdhTable, rng: np.random.Generator) -> MdhTable:
    links = []
    for link in table.links:
        beta = (link.beta or 0.0) + rng.normal(0.0, 0.01) if link.has_beta or rng.random() < 0.5 else None
        links.append(
            replace(
                link,
                theta_offset=link.theta_offset + rng.normal(0.0, 0.01),
                d=link.d + rng.normal(0.0, 0.003),
                a=link.a + rng.normal(0.0, 0.003),
                alpha=link.alpha + rng.normal(0.0, 0.01),
                beta=beta,
            )
        )
    shift = np.eye(4)
    shift[:3, :3] = pin.exp3(rng.normal(0.0, 0.01, 3))
    shift[:3, 3] = rng.normal(0.0, 0.003, 3)
    return replace(
        table,
        links=tuple(links),
        base=table.transform_frame0_to_base @ shift,
        tool=shift @ table.transform_flange_to_frame_n,
    )


def _assert_only_chain_origins_changed(original: yourdfpy.URDF, corrected: yourdfpy.URDF, changed: set[str]) -> None:
    assert corrected.robot.links == original.robot.links  # meshes, inertias, names
    assert corrected.robot.materials == original.robot.materials
    assert corrected.robot.name == original.robot.name
    assert [j.name for j in corrected.robot.joints] == [j.name for j in original.robot.joints]
    for before, after in zip(original.robot.joints, corrected.robot.joints, strict=True):
        for item in fields(yourdfpy.Joint):
            one, two = getattr(before, item.name), getattr(after, item.name)
            if item.name == "origin" and before.name in changed:
                continue
            if isinstance(one, np.ndarray):
                np.testing.assert_array_equal(one, two)
            else:
                assert one == two, (before.name, item.name)


@pytest.mark.parametrize(
    ("name", "tail_joint"), [("tiago", "arm_tool_joint"), ("panda", "panda_joint8"), ("ur10", None)]
)
def test_corrected_urdf_has_the_corrected_model_kinematics(name: str, tail_joint: str | None, rng) -> None:
    path, base, tip = CHAINS[name]
    original = load_urdf(path())
    extraction = extract_mdh(original, base, tip)
    corrected_table = _perturbed(extraction.table, rng)
    corrected = corrected_urdf_from_extraction(original, extraction, corrected_table)
    tail = tail_joint or "wrist_3_link-tool0_fixed_joint"
    _assert_only_chain_origins_changed(original, corrected, {*extraction.joint_names, tail})
    qs = _configurations(extraction.table, rng, 200)
    position, rotation = _fk_errors(
        _pin_tip_poses(_pin_model(corrected), extraction, qs),
        np.array([corrected_table.flange_transform(q) for q in qs]),
    )
    assert position < 1e-9 and rotation < 1e-9
    # the perturbation is seen (a test that can fail): the tip moved by millimetres
    nominal = np.array([extraction.table.flange_transform(q) for q in qs])
    assert (
        np.abs(nominal[:, :3, 3] - np.array([corrected_table.flange_transform(q) for q in qs])[:, :3, 3]).max() > 1e-3
    )
    # the nominal table writes the original origins back
    same = corrected_urdf_from_extraction(original, extraction, extraction.table)
    for before, after in zip(original.robot.joints, same.robot.joints, strict=True):
        np.testing.assert_allclose(after.origin, before.origin, atol=1e-12)


def test_corrected_urdf_text_keeps_every_other_element(tiago: MdhExtraction, rng) -> None:
    from lxml import etree

    corrected_table = _perturbed(tiago.table, rng)
    text = corrected_urdf_xml(TIAGO, tiago, corrected_table)
    before, after = etree.parse(str(TIAGO)).getroot(), etree.fromstring(text.encode("utf-8"))
    changed = {*tiago.joint_names, "arm_tool_joint"}
    pairs = list(zip(before.iter(), after.iter(), strict=True))  # same elements, same order
    assert sum(1 for one, _ in pairs if one.tag == "gazebo") == 56
    rewritten = set()
    for one, two in pairs:
        assert (one.tag, one.text, one.tail) == (two.tag, two.text, two.tail)
        parent = one.getparent()
        if one.tag == "origin" and parent.tag == "joint" and parent.get("name") in changed:
            rewritten.add(parent.get("name"))
            continue
        assert dict(one.attrib) == dict(two.attrib)
    assert rewritten == changed
    model = pin.buildModelFromXML(text)
    qs = _configurations(tiago.table, rng, 100)
    expected = np.array([corrected_table.flange_transform(q) for q in qs])
    position, rotation = _fk_errors(_pin_tip_poses(model, tiago, qs), expected)
    assert position < 1e-9 and rotation < 1e-9
    # the yourdfpy writer keeps mesh names as they are (it would resolve them)
    assert 'filename="package://tiago_description/meshes/arm/arm_1.stl"' in urdf_to_string(load_urdf(TIAGO))


def test_corrected_urdf_with_the_tip_on_the_last_joint(rng) -> None:
    path = example_robot_urdf(UR10)
    extraction = extract_mdh(path, "base_link", "wrist_3_link")
    last = extraction.table.links[-1]
    # joint offset and d of the last link keep the tip on its axis: written into the last joint's origin
    table = replace(
        extraction.table,
        links=(*extraction.table.links[:-1], replace(last, theta_offset=last.theta_offset + 0.01, d=last.d + 0.002)),
    )
    corrected = corrected_urdf_from_extraction(path, extraction, table)
    qs = _configurations(table, rng, 50)
    position, rotation = _fk_errors(
        _pin_tip_poses(_pin_model(corrected), extraction, qs), np.array([table.flange_transform(q) for q in qs])
    )
    assert position < 1e-9 and rotation < 1e-9
    moved = replace(extraction.table, links=(*extraction.table.links[:-1], replace(last, a=0.001)))
    with pytest.raises(ModelError, match="child link of joint 'wrist_3_joint'"):
        corrected_urdf_from_extraction(path, extraction, moved)


def test_corrected_urdf_checks_the_table(tiago: MdhExtraction) -> None:
    other = extract_mdh(KR210, "base_link", "flange")
    with pytest.raises(ModelError, match="corrected table joints differ"):
        corrected_urdf_from_extraction(TIAGO, tiago, other.table)
    with pytest.raises(ModelError, match="chain differs"):
        corrected_urdf_from_extraction(KR210, replace(other, chain_joint_names=("x",)), other.table)
    moved = load_urdf(KR210)
    origin = moved.joint_map["joint_3"].origin.copy()
    origin[0, 3] += 1e-3  # a URDF that is not the extraction's
    moved.joint_map["joint_3"].origin = origin
    with pytest.raises(ModelError, match="joint 'joint_3' of the URDF is not where the extraction found it"):
        corrected_urdf_from_extraction(moved, other, other.table)


def test_rpy_is_accurate_near_gimbal_lock(rng) -> None:
    for pitch in (np.pi / 2, -np.pi / 2, np.pi / 2 - 1e-11, -np.pi / 2 + 3e-9, 0.3):
        for _ in range(20):
            rotation = rpy_to_matrix([rng.uniform(-np.pi, np.pi), pitch, rng.uniform(-np.pi, np.pi)])
            np.testing.assert_allclose(rpy_to_matrix(matrix_to_rpy(rotation)), rotation, atol=1e-14)


# --- prismatic joints, base and tool in the MD-H model -------------------------


def test_prismatic_link_slides_along_z() -> None:
    link = MdhLink(theta_offset=0.3, d=0.2, a=0.1, alpha=0.4, beta=0.05, joint_type="prismatic")
    np.testing.assert_allclose(link.transform(0.15), replace(link, d=0.35).transform(0.0), atol=1e-15)
    with pytest.raises(ValueError, match="joint_type"):
        MdhLink(theta_offset=0.0, d=0.0, a=0.0, alpha=0.0, joint_type="screw")
    with pytest.raises(ValueError, match="4x4"):
        MdhTable(links=(link,), base=np.eye(3))
    with pytest.raises(ValueError, match="rigid"):
        MdhTable(links=(link,), tool=2.0 * np.eye(4))


def test_table_with_base_and_tool_is_frozen_comparable_and_hashable(tiago: MdhExtraction) -> None:
    table = tiago.table
    again = replace(table)
    assert again == table and hash(again) == hash(table)
    assert replace(table, tool=np.eye(4)) != table
    transform = table.transform_frame0_to_base
    transform[0, 3] = 5.0  # a copy: the table does not change
    assert table.transform_frame0_to_base[0, 3] == pytest.approx(-0.062)
    q = np.full(8, 0.1)
    expected = table.transform_frame0_to_base
    for link, qi in zip(table.links, q, strict=True):
        expected = expected @ link.transform(qi)
    np.testing.assert_allclose(table.flange_transform(q), expected @ table.transform_flange_to_frame_n, atol=1e-15)


def test_yaml_round_trip_with_prismatic_joint_base_and_tool(tiago: MdhExtraction, rng, tmp_path) -> None:
    table = _perturbed(tiago.table, rng)
    path = tmp_path / "tiago.mdh.yaml"
    save_mdh_yaml(table, path)
    text = path.read_text()
    assert "joint_type: prismatic" in text and text.count("joint_type") == 1
    assert "q_max_mm: 350.0" in text and "base:" in text and "tool:" in text
    again = load_mdh_yaml(path)
    assert_tables_close(again, table, atol=1e-12)
    assert again.joint_types == table.joint_types
    np.testing.assert_allclose(again.transform_frame0_to_base, table.transform_frame0_to_base, atol=1e-13)
    np.testing.assert_allclose(again.transform_flange_to_frame_n, table.transform_flange_to_frame_n, atol=1e-13)
    assert "base" not in mdh_to_dict(replace(table, base=np.eye(4)))
    bad = tmp_path / "bad.mdh.yaml"
    bad.write_text(text.replace("q_max_mm: 350.0", "q_max_deg: 350.0", 1))
    with pytest.raises(InputError, match="field 'q_max_deg': a prismatic joint takes 'q_max_mm'"):
        load_mdh_yaml(bad)
    bad.write_text(text.replace("xyz_mm", "xyz_m", 1))
    with pytest.raises(InputError, match="field 'xyz_m': unknown key in base"):
        load_mdh_yaml(bad)


def test_urdf_of_a_prismatic_table_and_the_calibration_layer(tiago: MdhExtraction, rng) -> None:
    table = tiago.table
    urdf = table_to_urdf(table)
    torso = urdf.joint_map["torso_lift_joint"]
    assert torso.type == "prismatic" and (torso.limit.lower, torso.limit.upper) == (0.0, 0.35)
    np.testing.assert_allclose(
        torso.origin, table.transform_frame0_to_base, atol=1e-15
    )  # base: origin of the first joint
    expected_flange = table.links[-1].transform(0.0) @ table.transform_flange_to_frame_n  # tool: inside flange_joint
    np.testing.assert_allclose(urdf.joint_map["flange_joint"].origin, expected_flange, atol=1e-15)
    robot = MdhRobot.from_table(table, target_offset=(0.01, 0.02, 0.03))
    perturbed = _perturbed(table, rng)
    qs = _configurations(table, rng, 50)
    for r, t in ((robot, table), (robot.with_table(perturbed), perturbed)):
        expected = np.array([t.flange_transform(q) for q in qs])
        np.testing.assert_allclose(r.flange_poses(qs), expected, atol=1e-12)
        np.testing.assert_allclose(
            r.measured_points(qs), expected[:, :3, 3] + expected[:, :3, :3] @ [0.01, 0.02, 0.03], atol=1e-12
        )
    revolute = replace(
        table, links=(replace(table.links[0], joint_type="revolute", q_min=-1.0, q_max=1.0), *table.links[1:])
    )
    with pytest.raises(ModelError, match="joint types"):
        robot.with_table(revolute)


@pytest.mark.parametrize("seed", [0, 1])
def test_identification_jacobian_with_prismatic_joint_base_and_tool(tiago: MdhExtraction, seed: int) -> None:
    rng = np.random.default_rng(seed)
    nominal = perturbed_table(tiago.table, rng, beta_links=(1, 3, 6))
    kinematic = ParameterSet.kinematic(nominal, extra_beta_links=(2, 8))
    parameters = kinematic + target_parameters(2)
    offsets = np.array([[0.06, 0.04, 0.1], [-0.1, 0.08, 0.05]])
    q = _configurations(nominal, rng, 15)
    points, jac = identification_jacobian(MdhRobot.from_table(nominal), q, parameters, offsets)

    def numpy_points(table: MdhTable, targets: np.ndarray) -> np.ndarray:
        flanges = np.array([table.flange_transform(qk) for qk in q])
        return flanges[:, None, :3, 3] + np.einsum("mij,sj->msi", flanges[:, :3, :3], targets)

    np.testing.assert_allclose(points, numpy_points(nominal, offsets), atol=1e-12)
    h, n_kin = 1e-6, len(kinematic)
    numeric = np.zeros_like(jac)
    for k in range(len(parameters)):
        dx = np.zeros(len(parameters))
        dx[k] = h
        if k < n_kin:
            plus = numpy_points(apply_errors(nominal, kinematic, dx[:n_kin]), offsets)
            minus = numpy_points(apply_errors(nominal, kinematic, -dx[:n_kin]), offsets)
        else:
            delta = dx[n_kin:].reshape(-1, 3)
            plus, minus = numpy_points(nominal, offsets + delta), numpy_points(nominal, offsets - delta)
        numeric[..., k] = (plus - minus) / (2 * h)
    scale = np.abs(numeric).max(axis=(0, 1, 2))
    relative = np.abs(jac - numeric).max(axis=(0, 1, 2)) / np.maximum(scale, 1e-12)
    assert relative.max() < 1e-6, dict(zip(parameters.names, relative, strict=True))
    # the prismatic joint's d column is its joint Jacobian column: the torso axis in the base
    axis = nominal.transform_frame0_to_base[:3, 2]
    np.testing.assert_allclose(jac[..., parameters.index("dd1")], np.broadcast_to(axis, points.shape), atol=1e-12)
    assert np.count_nonzero(scale > 1e-3) >= 35


def test_extraction_transforms_are_read_only(tiago: MdhExtraction) -> None:
    with pytest.raises(ValueError, match="read-only"):
        tiago.transforms_joint_to_link[0][0, 0] = 2.0
    assert copy.deepcopy(tiago) == tiago
