"""Meshes in a scene: the URDF's relative meshes are drawn; a link, a huge file or no mesh at all is not embedded.

A symbolic link to a text file, a file too large to embed and a file that is
not a mesh are each drawn as a box with a note; a good mesh beside the URDF is
drawn as itself, and ``view --urdf`` finds it relative to the URDF.
"""

from __future__ import annotations

from pathlib import Path

from ..helpers import run

_STL = (
    "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0.1 0\n"
    "endloop\nendfacet\nendsolid t\n"
)


def _urdf_with_mesh(folder: Path, filename: str) -> Path:
    """The shipped KR210 URDF with link_1's first visual a mesh ``filename``."""
    text = (Path(__file__).parents[2] / "urdf" / "kr210_r2700.urdf").read_text(encoding="utf-8")
    cylinder = '<cylinder radius="0.20800000000000002" length="0.312"/>'
    assert cylinder in text
    path = folder / f"{filename.replace('/', '_')}.urdf"
    path.write_text(text.replace(cylinder, f'<mesh filename="{filename}"/>', 1), encoding="utf-8")
    return path


def test_a_mesh_that_is_no_mesh_or_huge_is_not_embedded_in_the_scene(tmp_path):
    from mdhcal.model import load_visuals
    from mdhcal.report import _scene_arms
    from mdhcal.report._scene_arms import drawable

    (tmp_path / "secret.txt").write_text("root:x:0:0:root:/root:/bin/bash\n", encoding="utf-8")
    (tmp_path / "part.stl").symlink_to(tmp_path / "secret.txt")
    with open(tmp_path / "huge.stl", "wb") as f:
        f.truncate(getattr(_scene_arms, "MESH_BYTES_LIMIT", 64_000_000) + 1)  # sparse: no disk used
    (tmp_path / "good.stl").write_text(_STL, encoding="utf-8")
    (tmp_path / "passwd").write_text("root:x:0:0\n", encoding="utf-8")
    joints = [f"joint_{k}" for k in range(1, 7)]
    for name, kind in (("part.stl", "box"), ("huge.stl", "box"), ("passwd", "box"), ("good.stl", "mesh")):
        visuals = load_visuals(_urdf_with_mesh(tmp_path, name), joints)
        drawn, notes = drawable(visuals.visuals)
        (link_1,) = [v for v in drawn if v.name == "link_1_0"]
        assert link_1.kind == kind, (name, link_1)
        assert (kind == "mesh") == (not any(name in n for n in notes)), (name, notes)


def test_view_urdf_draws_the_corrected_arm_with_the_urdfs_relative_meshes(data: Path, tmp_path):
    robot = tmp_path / "robot"
    robot.mkdir()
    (robot / "good.stl").write_text(_STL, encoding="utf-8")
    urdf = _urdf_with_mesh(robot, "good.stl")
    out, html = tmp_path / "calib", tmp_path / "scene.html"
    chain = ("--urdf", urdf, "--base-frame", "base_link")
    code, _, err = run("identify", *chain, "--tip-frame", "flange", "--data", data, "--out", out, "--no-report", "-q")
    assert code == 0, err
    code, _, err = run("view", "--calibration", out / "calibration.yaml", "--data", data, *chain, "--html", html)
    assert code == 0, err
    page = html.read_text(encoding="utf-8")
    assert "good.stl not found" not in page and "note (details)" not in page
