"""MD-H links and tables: the link transform and YAML I/O."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from mdhcal import InputError, MdhTable, load_default_table, load_mdh_yaml, save_mdh_yaml
from mdhcal.model.mdh import MdhLink, link_transform

from ..helpers import ROOT, assert_tables_close, perturbed_table


def _elementary_product(theta: float, d: float, a: float, alpha: float, beta: float) -> np.ndarray:
    """Rz(theta) Tz(d) Tx(a) Rx(alpha) Ry(beta), built from five 4x4 factors (scipy rotations)."""

    def rot(axis: str, angle: float) -> np.ndarray:
        out = np.eye(4)
        out[:3, :3] = Rotation.from_euler(axis, angle).as_matrix()
        return out

    def trans(x: float, y: float, z: float) -> np.ndarray:
        out = np.eye(4)
        out[:3, 3] = (x, y, z)
        return out

    return rot("z", theta) @ trans(0, 0, d) @ trans(a, 0, 0) @ rot("x", alpha) @ rot("y", beta)


def _printed_equation_1(theta: float, d: float, a: float, alpha: float, beta: float) -> np.ndarray:
    """The paper's printed Eq. (1), transcribed as printed (it is not a rotation)."""
    ct, st, ca, sa, cb, sb = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    return np.array(
        [
            [ct * cb + st * sa * sb, -st * ca, ct * sb + st * sa * cb, a * ct],
            [st * cb + ct * sa * sb, ct * ca, st * sb - ct * sa * cb, a * st],
            [-ca * sb, -sa, ca * cb, d],
            [0, 0, 0, 1],
        ]
    )


def test_link_transform_is_the_product_of_its_factors(rng: np.random.Generator) -> None:
    for _ in range(200):
        theta, alpha, beta = rng.uniform(-np.pi, np.pi, 3)
        d, a = rng.uniform(-2, 2, 2)
        np.testing.assert_allclose(
            link_transform(theta, d, a, alpha, beta), _elementary_product(theta, d, a, alpha, beta), atol=1e-14
        )


def test_link_transform_is_a_proper_rigid_transform(rng: np.random.Generator) -> None:
    worst_printed = 0.0
    for _ in range(500):
        theta, alpha, beta = rng.uniform(-np.pi, np.pi, 3)
        d, a = rng.uniform(-2, 2, 2)
        transform = link_transform(theta, d, a, alpha, beta)
        rotation = transform[:3, :3]
        np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=1e-12)
        assert np.linalg.det(rotation) == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_array_equal(transform[3], [0, 0, 0, 1])
        printed = _printed_equation_1(theta, d, a, alpha, beta)[:3, :3]
        worst_printed = max(worst_printed, np.abs(printed.T @ printed - np.eye(3)).max())
    # The printed matrix fails the same check (NOTES.md, item 1).
    assert worst_printed > 0.3


def test_nominal_arm_geometry(table: MdhTable) -> None:
    assert table.n_joints == 6
    assert table.beta_links == (2,)
    flange = table.flange_transform(np.zeros(6))
    np.testing.assert_allclose(flange[:3, 3], [1.765, 0.0, 1.866], atol=1e-12)
    # Upper arm vertical at q = 0: frame 1 and frame 2 differ only in z.
    frame1 = table.links[0].transform(0.0)
    frame2 = frame1 @ table.links[1].transform(0.0)
    np.testing.assert_allclose(frame2[:3, 3] - frame1[:3, 3], [0, 0, 1.15], atol=1e-12)
    np.testing.assert_allclose(np.degrees(table.lower_limits), [-185, -50, -210, -350, -122.5, -350])
    np.testing.assert_allclose(np.degrees(table.upper_limits), [185, 85, 78, 350, 122.5, 350])


def test_yaml_round_trip_is_exact(table: MdhTable, rng: np.random.Generator, tmp_path) -> None:
    perturbed = perturbed_table(table, rng)
    path = tmp_path / "t.mdh.yaml"
    save_mdh_yaml(perturbed, path, header="test table")
    again = load_mdh_yaml(path)
    assert_tables_close(again, perturbed, atol=1e-13)  # 15 significant digits in mm / deg
    assert path.read_text().startswith("# test table\n")


def test_yaml_uses_paper_units(table: MdhTable, tmp_path) -> None:
    path = tmp_path / "t.mdh.yaml"
    save_mdh_yaml(table, path)
    text = path.read_text()
    assert "d_mm: 675.0" in text and "alpha_deg: -90.0" in text
    assert load_mdh_yaml(ROOT / "urdf" / "kr210_r2700.mdh.yaml").links[0].d == pytest.approx(0.675)


@pytest.mark.parametrize(
    ("edit", "message", "line"),
    [
        (("d_mm: 675.0", "d_mm: abc"), r"line 22, field 'd_mm': expected a number", 22),
        (("  d_mm: 675.0\n", ""), r"field 'd_mm': missing value", None),
        (("a_mm: 350.0", "a_mm: 350.0\n  a_in: 3"), r"line 24, field 'a_in': unknown key", 24),
        (("q_min_deg: -185.0", "q_min_deg: 200.0"), r"field 'q_min_deg': q_min_deg must be below", None),
        (("links:", "links: ["), r"invalid YAML", None),
    ],
)
def test_bad_yaml_names_file_line_and_field(tmp_path, edit, message, line) -> None:
    text = (ROOT / "urdf" / "kr210_r2700.mdh.yaml").read_text()
    assert edit[0] in text
    path = tmp_path / "bad.mdh.yaml"
    path.write_text(text.replace(edit[0], edit[1], 1))
    with pytest.raises(InputError, match=message) as info:
        load_mdh_yaml(path)
    assert info.value.path == path
    assert "bad.mdh.yaml" in str(info.value)
    if line is not None:
        assert info.value.line == line


def test_tables_of_any_length() -> None:
    links = tuple(
        MdhLink(theta_offset=0.1 * i, d=0.1, a=0.2, alpha=0.3, beta=0.01 if i % 2 else None) for i in range(9)
    )
    table = MdhTable(links=links, name="nine")
    assert table.n_joints == 9 and table.beta_links == (2, 4, 6, 8)
    assert table.joint_names[0] == "joint_1"
    expected = np.eye(4)
    for link in links:
        expected = expected @ _elementary_product(link.theta_offset, link.d, link.a, link.alpha, link.beta or 0.0)
    np.testing.assert_allclose(table.flange_transform(np.zeros(9)), expected, atol=1e-12)
    with pytest.raises(ValueError, match="unique"):
        MdhTable(links=(replace(links[0], joint_name="j"), replace(links[1], joint_name="j")))


def test_a_continuous_joint_reads_and_writes_without_limits(table: MdhTable, tmp_path) -> None:
    text = (ROOT / "urdf" / "kr210_r2700.mdh.yaml").read_text()
    path = tmp_path / "c.mdh.yaml"
    path.write_text(text.replace("  q_min_deg: -185.0\n  q_max_deg: 185.0\n", "  continuous: true\n", 1))
    read = load_mdh_yaml(path)
    assert read.links[0].is_continuous and (read.links[0].q_min, read.links[0].q_max) == (-np.inf, np.inf)
    assert not any(link.is_continuous for link in read.links[1:])
    again = tmp_path / "again.mdh.yaml"
    save_mdh_yaml(read, again)
    written = again.read_text()
    first = written[written.index("- joint: joint_1") : written.index("- joint: joint_2")]
    assert "continuous: true" in first and "q_min_deg" not in first
    assert load_mdh_yaml(again) == read


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("  q_min_deg: -185.0\n", "  continuous: true\n  q_min_deg: -185.0\n", "a continuous joint has no limits"),
        ("  q_min_deg: -185.0\n", "  continuous: 1\n", "field 'continuous': expected true or false"),
    ],
)
def test_a_continuous_joint_with_limits_or_no_flag_is_refused(tmp_path, old, new, message) -> None:
    text = (ROOT / "urdf" / "kr210_r2700.mdh.yaml").read_text()
    path = tmp_path / "bad.mdh.yaml"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(InputError, match=message):
        load_mdh_yaml(path)


def test_only_a_revolute_joint_may_be_without_limits() -> None:
    with pytest.raises(ValueError, match="only a revolute joint may be without limits"):
        MdhLink(0.0, 0.1, 0.2, 0.3, q_min=-np.inf, q_max=1.0)
    with pytest.raises(ValueError, match="only a revolute joint may be without limits"):
        MdhLink(0.0, 0.1, 0.2, 0.3, q_min=-np.inf, q_max=np.inf, joint_type="prismatic")
    assert MdhLink(0.0, 0.1, 0.2, 0.3, q_min=-np.inf, q_max=np.inf).is_continuous


@pytest.mark.parametrize(
    "base",
    [
        ((2.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0)),  # a scale
        ((1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, float("nan")), (0.0, 0.0, 0.0, 1.0)),
        ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),  # 3 x 3
    ],
)
def test_a_base_tuple_is_checked_each_time_it_is_given(base) -> None:
    table = load_default_table()
    for _ in range(2):  # the checks of tuples are remembered: a refusal is not
        with pytest.raises(ValueError, match="base must be"):
            replace(table, base=base)
    moved = np.eye(4)
    moved[:3, 3] = [0.1, 0.2, 0.3]
    assert replace(replace(table, base=moved), links=table.links).base == tuple(map(tuple, moved.tolist()))
