"""Sensitivity (Table 8 with numbers): analytic |J| x unit against finite differences, and the paper's claim."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mdhcal import InputError, MdhRobot, MdhTable
from mdhcal.analysis.sensitivity import (
    check_paper_claim,
    compute_sensitivity,
    format_ranking,
    format_table8,
    rank_by_rms,
    table8_rows,
)
from mdhcal.analysis.table8 import CLAIM_HIGH, CLAIM_WRIST, PAPER_TABLE8, compact_names
from mdhcal.identification.parameters import ParameterSet, apply_errors
from mdhcal.simulation import sample_poses

from ..helpers import perturbed_table

UNIT_RAD = np.deg2rad(0.01)
UNIT_M = 1e-4
WRIST_LENGTHS = ("dd5", "dd6", "da4", "da5", "da6")


def _finite_difference(table: MdhTable, q: np.ndarray, params: ParameterSet, offsets: np.ndarray) -> np.ndarray:
    """|p(x + unit e_k) - p(x)| [mm] with the plain numpy MD-H product, shape (M, S, P)."""

    def points(t: MdhTable) -> np.ndarray:
        flange = np.array([t.flange_transform(qk) for qk in q])
        return flange[:, None, :3, 3] + np.einsum("mij,sj->msi", flange[:, :3, :3], offsets)

    base = points(table)
    out = np.empty((len(q), len(offsets), len(params)))
    for k, p in enumerate(params):
        step = np.zeros(len(params))
        step[k] = UNIT_RAD if p.unit == "rad" else UNIT_M
        out[..., k] = np.linalg.norm(points(apply_errors(table, params, step)) - base, axis=2) * 1e3
    return out


@pytest.fixture(scope="module")
def arm_poses(table: MdhTable) -> np.ndarray:
    return sample_poses(table, 500, np.random.default_rng(8))


@pytest.fixture(scope="module")
def arm(robot: MdhRobot, arm_poses: np.ndarray):
    return compute_sensitivity(robot, arm_poses)


@pytest.mark.parametrize("case", ["nominal arm, flange centre", "perturbed arm with betas, two spheres"])
def test_matches_finite_differences_and_ranking(table: MdhTable, case: str) -> None:
    rng = np.random.default_rng(31)
    if case.startswith("nominal"):
        model, offsets = table, np.zeros((1, 3))
    else:
        model, offsets = perturbed_table(table, rng), np.array([[0.05, -0.03, 0.12], [-0.08, 0.0, 0.2]])
    q = sample_poses(model, 80, rng)
    params = ParameterSet.kinematic(model)
    sens = compute_sensitivity(MdhRobot.from_table(model), q, params, offsets)
    fd = _finite_difference(model, q, params, offsets)
    fd_rms, fd_max = np.sqrt(np.mean(fd**2, axis=(0, 1))), fd.max(axis=(0, 1))

    np.testing.assert_allclose(sens.per_point_mm, fd, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(sens.rms_mm, fd_rms, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(sens.max_mm, fd_max, rtol=1e-6, atol=1e-9)
    assert rank_by_rms(params.names, fd_rms) == (sens.ranking, sens.ranks)
    assert sens.per_point_mm.shape == (80, len(offsets), len(params))


def test_arm_numbers_follow_the_geometry(arm, robot: MdhRobot, arm_poses: np.ndarray) -> None:
    """Lengths move the point by their own size; angles by unit x lever arm."""
    col = {n: arm.per_point_mm[:, 0, arm.index(n)] for n in arm.names}
    points = robot.measured_points(arm_poses)
    np.testing.assert_allclose(col["dtheta1"], np.hypot(points[:, 0], points[:, 1]) * UNIT_RAD * 1e3, rtol=1e-12)
    # The flange centre lies on axis 6, 215 mm from the wrist centre: axis 5 always has that lever, axis 6 none.
    np.testing.assert_allclose(col["dtheta5"], 0.215 * UNIT_RAD * 1e3, rtol=1e-12)
    assert arm.rms_of("dtheta6") < 1e-12 and arm.rms_of("dalpha6") < 1e-12
    for name in arm.names:
        if arm.units[arm.index(name)] == "0.1 mm":
            np.testing.assert_allclose(col[name], 0.1, rtol=1e-12)
    assert arm.ranking[:4] == ("dtheta2", "dtheta1", "dalpha1", "dtheta3")
    lengths = [n for n in arm.names if n[:2] in ("dd", "da") and not n.startswith("dalpha")]
    assert {arm.ranks[arm.index(n)] for n in lengths} == {8}  # all twelve lengths tie behind seven angles


def test_paper_claim_fails_only_because_lengths_tie(arm) -> None:
    """Measured truth: the claim does not hold as stated.

    The angular part holds by a factor of about 6 (dtheta1-3 at 0.225-0.339 mm RMS
    per 0.01 deg against at most 0.038 for dtheta4-6), and da1, da2 rank above
    every wrist angle. But da1 and da2 tie with the wrist lengths (dd5, dd6,
    da4-6): every length error moves the point by exactly 0.1 mm per 0.1 mm.
    """
    holds, text = check_paper_claim(arm)
    assert not holds
    angles = [arm.rms_of(n) for n in ("dtheta1", "dtheta2", "dtheta3")]
    wrist_angles = [arm.rms_of(n) for n in ("dtheta4", "dtheta5", "dtheta6")]
    assert min(angles) > 5.9 * max(wrist_angles)
    assert min(arm.rms_of(n) for n in ("da1", "da2")) > 2 * max(wrist_angles)
    assert {arm.ranks[arm.index(n)] for n in ("da1", "da2", *WRIST_LENGTHS)} == {8}
    assert "It does not hold: da1, da2 (0.100 mm RMS per 0.1 mm) tie with dd5, dd6, da4-6" in text
    assert "Angles alone: holds" in text and "Lengths alone: does not hold" in text
    assert "0.573 m lever" in text


def test_paper_claim_holds_without_the_wrist_lengths(robot: MdhRobot, table: MdhTable, arm_poses) -> None:
    params = ParameterSet.kinematic(table).without(WRIST_LENGTHS)
    holds, text = check_paper_claim(compute_sensitivity(robot, arm_poses, params))
    assert holds
    assert text.count("It holds") == 1 and "dtheta5 (0.038 mm RMS per 0.01 deg)" in text


def test_paper_claim_needs_its_parameters(robot: MdhRobot, table: MdhTable, arm_poses) -> None:
    params = ParameterSet.kinematic(table).without(["dtheta1"])
    with pytest.raises(InputError, match="needs dtheta1"):
        check_paper_claim(compute_sensitivity(robot, arm_poses, params))
    params = ParameterSet.kinematic(table).without(CLAIM_WRIST)
    with pytest.raises(InputError, match="needs a wrist term"):
        check_paper_claim(compute_sensitivity(robot, arm_poses, params))


def test_table8_has_every_row_and_parameter(arm) -> None:
    text = format_table8(arm)
    for source, _, reason in PAPER_TABLE8:
        assert source in text and reason in text
    assert "Other main-arm lengths *" in text
    grouped = [n for row in table8_rows(arm) for n in row.parameters]
    assert sorted(grouped) == sorted(arm.names)  # every parameter in exactly one row
    wrist = next(r for r in table8_rows(arm) if r.source == "Wrist joint errors")
    assert wrist.parameters == ("dtheta4", "dtheta5", "dtheta6", "dd5", "dd6", "da4", "da5", "da6")
    assert [p.unit for p in wrist.effect] == ["0.01 deg", "0.1 mm"]
    assert "0.337 RMS, 0.448 max mm per 0.01 deg (dtheta2)" in text
    assert arm.group_of("dd1") == arm.group_of("da1") == "First link length error"
    assert arm.group_of("dd4") == "Other main-arm lengths"
    ranking = format_ranking(arm)
    assert all(n in ranking for n in arm.names)


def test_to_dict_is_json(arm) -> None:
    data = json.loads(json.dumps(arm.to_dict()))
    by_name = {p["name"]: p for p in data["parameters"]}
    assert by_name["dtheta2"]["rank"] == 1 and by_name["dtheta2"]["rms_mm"] == pytest.approx(arm.rms_of("dtheta2"))
    assert data["ranking"] == list(arm.ranking) and data["n_poses"] == 500
    assert [row["source"] for row in data["table8"]][:8] == [row[0] for row in PAPER_TABLE8]
    assert data["paper_claim"]["holds"] is False
    assert set(CLAIM_HIGH) <= set(by_name)


def test_generic_robot_groups_by_kind(table: MdhTable) -> None:
    five = MdhTable(links=table.links[:5], name="five_axis")
    sens = compute_sensitivity(MdhRobot.from_table(five), sample_poses(five, 40, np.random.default_rng(2)))
    assert sens.grouping == "kind"
    assert [g.source for g in sens.groups] == [
        "Joint angle errors",
        "Joint offset errors",
        "Link length errors",
        "Twist errors",
        "Beta correction",
    ]
    assert sens.groups[0].names == tuple(f"dtheta{i}" for i in range(1, 6))
    assert "Joint angle errors *" in format_table8(sens)


def test_bad_input(robot: MdhRobot, table: MdhTable, arm_poses) -> None:
    with pytest.raises(ValueError, match="M >= 1"):
        compute_sensitivity(robot, np.zeros((0, 6)))
    with pytest.raises(ValueError, match="grouping"):
        compute_sensitivity(robot, arm_poses[:3], grouping="paper-ish")


def test_compact_names() -> None:
    assert compact_names(["dtheta4", "dtheta5", "dtheta6", "dd5", "dd6", "da4", "da5", "da6"]) == (
        "dtheta4-6, dd5, dd6, da4-6"
    )
    assert compact_names(["dd2", "dd3", "da3", "dd4", "target1_x"]) == "dd2, dd3, da3, dd4, target1_x"


def test_poses_in_blocks_give_the_same_sensitivity_to_the_bit(
    table: MdhTable, rng: np.random.Generator, monkeypatch: pytest.MonkeyPatch
) -> None:
    import mdhcal.analysis.sampling as sampling
    import mdhcal.analysis.sensitivity as sensitivity

    from ..helpers import assert_same_to_the_bit

    robot = MdhRobot.from_table(table, (0.06, 0.04, 0.1))
    q = sample_poses(table, 30, np.random.default_rng(4))
    whole = compute_sensitivity(robot, q)
    monkeypatch.setattr(sensitivity, "_BLOCK_ROWS", 4)
    monkeypatch.setattr(sampling, "_BLOCK_ROWS", 4)  # the sampler's constraint checks, too
    assert_same_to_the_bit(compute_sensitivity(robot, q), whole)
    assert_same_to_the_bit(sample_poses(table, 30, np.random.default_rng(4)), q)
