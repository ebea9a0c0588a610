"""package:// folders and mesh URIs: search order, Pinocchio's rule, example-robot-data, bad folders."""

from __future__ import annotations

import os
from pathlib import Path

import pinocchio as pin
import pytest

from mdhcal import InputError
from mdhcal.model.packages import find_package_dirs, installed_robot_dirs, resolve_mesh

from ..helpers import example_robot_urdf

# one facet: Pinocchio's mesh loader reads it, so its resolution can be compared with ours
_STL = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
_STL += "endsolid t\n"


def _package(root: Path, name: str = "pkg", mesh: str = "meshes/part.stl") -> Path:
    path = root / name / mesh
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(_STL)
    return path


def test_explicit_folders_come_before_ros_package_path(tmp_path: Path) -> None:
    first, second = _package(tmp_path / "a"), _package(tmp_path / "b")
    environ = {"ROS_PACKAGE_PATH": os.pathsep.join([str(tmp_path / "b"), str(tmp_path / "gone")])}
    dirs = find_package_dirs([tmp_path / "a"], environ)
    assert dirs[:2] == (tmp_path / "a", tmp_path / "b")  # the missing entry of the variable is skipped
    assert resolve_mesh("package://pkg/meshes/part.stl", tmp_path, dirs) == first
    assert resolve_mesh("package://pkg/meshes/part.stl", tmp_path, find_package_dirs((), environ)) == second
    # each folder once, where it first came
    again = find_package_dirs([tmp_path / "b", tmp_path / "a"], environ)
    assert again[:2] == (tmp_path / "b", tmp_path / "a") and len(again) == len(set(again))


def test_ament_prefix_path_gives_its_share_folders(tmp_path: Path) -> None:
    mesh = _package(tmp_path / "install" / "share")
    dirs = find_package_dirs((), {"AMENT_PREFIX_PATH": str(tmp_path / "install")})
    assert dirs[0] == tmp_path / "install" / "share"
    assert resolve_mesh("package://pkg/meshes/part.stl", tmp_path, dirs) == mesh


def test_a_missing_explicit_folder_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="package folder does not exist") as info:
        find_package_dirs([tmp_path / "nowhere"], {})
    assert info.value.path == tmp_path / "nowhere"
    (tmp_path / "file").write_text("")
    with pytest.raises(InputError, match="is not a folder"):
        find_package_dirs([tmp_path / "file"], {})


def test_example_robot_data_robots_are_found() -> None:
    robots, share = installed_robot_dirs()
    tiago = example_robot_urdf("tiago_description/robots/tiago.urdf")  # through the distribution's file list
    assert tiago.parents[2] == robots and robots.parent.parent == share
    dirs = find_package_dirs((), {})
    assert dirs[-2:] == (robots, share)
    # the two spellings: TIAGo's own package name, and example-robot-data's URDFs
    arm = robots / "tiago_description" / "meshes" / "arm" / "arm_1.stl"
    assert resolve_mesh("package://tiago_description/meshes/arm/arm_1.stl", Path("/"), dirs) == arm
    assert resolve_mesh("package://example-robot-data/robots/tiago_description/meshes/arm/arm_1.stl", Path("/"), dirs)
    # TIAGo's base meshes are under tiago_description/meshes/pmb2 there, not in a pmb2_description package
    assert resolve_mesh("package://pmb2_description/meshes/base/base.stl", Path("/"), dirs) is None


def test_uri_forms(tmp_path: Path) -> None:
    mesh = _package(tmp_path / "ws")
    urdf_dir = tmp_path / "ws" / "pkg"
    dirs = (tmp_path / "ws",)
    assert resolve_mesh("meshes/part.stl", urdf_dir, ()) == urdf_dir / "meshes" / "part.stl"  # beside the URDF
    assert resolve_mesh("pkg/meshes/part.stl", tmp_path, dirs) == mesh  # then in the package folders, as Pinocchio
    assert resolve_mesh(f"file://{mesh}", tmp_path, ()) == mesh
    assert resolve_mesh("file://meshes/part.stl", urdf_dir, ()) == urdf_dir / "meshes" / "part.stl"
    assert resolve_mesh(str(mesh), tmp_path, ()) == mesh
    assert resolve_mesh("model://pkg/meshes/part.stl", tmp_path, dirs) == mesh
    # a folder that is the package itself
    assert resolve_mesh("package://pkg/meshes/part.stl", tmp_path, (urdf_dir,)) == mesh
    for missing in ("package://pkg/meshes/other.stl", "package://pkg", "package:///x.stl", "http://host/pkg/x.stl"):
        assert resolve_mesh(missing, tmp_path, dirs) is None, missing
    assert resolve_mesh("package://pkg/meshes", tmp_path, dirs) is None  # a folder is not a mesh
    # a package path does not climb out of its package
    (tmp_path / "ws" / "secret.stl").write_text(_STL)
    assert resolve_mesh("package://pkg/../secret.stl", tmp_path, dirs) is None


def test_a_urdf_inside_its_package_or_workspace_finds_its_meshes(tmp_path: Path) -> None:
    mesh = _package(tmp_path / "ws" / "src")
    inside = tmp_path / "ws" / "src" / "pkg" / "urdf"
    beside = tmp_path / "ws" / "src" / "other" / "urdf"
    for urdf_dir in (inside, beside):
        assert resolve_mesh("package://pkg/meshes/part.stl", urdf_dir, ()) == mesh
    # a package folder given comes first
    first = _package(tmp_path / "given")
    assert resolve_mesh("package://pkg/meshes/part.stl", inside, (tmp_path / "given",)) == first
    assert resolve_mesh("package://pkg/meshes/part.stl", tmp_path / "elsewhere", ()) is None


def test_the_same_file_as_pinocchio(tmp_path: Path) -> None:
    """Pinocchio's own resolution of package:// and of a relative path, with the same folders."""
    _package(tmp_path / "a")
    _package(tmp_path / "b", mesh="meshes/only_b.stl")
    _package(tmp_path / "b")
    urdf = tmp_path / "robot.urdf"
    urdf.write_text(
        '<robot name="r"><link name="l">'
        '<visual><geometry><mesh filename="package://pkg/meshes/part.stl"/></geometry></visual>'
        '<visual><geometry><mesh filename="package://pkg/meshes/only_b.stl"/></geometry></visual>'
        '<visual><geometry><mesh filename="pkg/meshes/part.stl"/></geometry></visual>'
        "</link></robot>"
    )
    dirs = find_package_dirs([tmp_path / "a", tmp_path / "b"], {})
    model = pin.buildModelFromUrdf(str(urdf))
    geometry = pin.buildGeomFromUrdf(model, str(urdf), pin.GeometryType.VISUAL, package_dirs=[str(d) for d in dirs])
    theirs = [Path(g.meshPath) for g in geometry.geometryObjects]
    uris = ["package://pkg/meshes/part.stl", "package://pkg/meshes/only_b.stl", "pkg/meshes/part.stl"]
    ours = [resolve_mesh(uri, tmp_path / "elsewhere", dirs) for uri in uris]
    assert ours == theirs
    assert ours[0].parents[2] == tmp_path / "a" and ours[1].parents[2] == tmp_path / "b"
