"""Where a URDF's meshes are: the folders ``package://NAME/...`` is looked up in, and one URI resolved.

The rule is Pinocchio's (``retrieveResourcePath``): a package folder is a
folder that *contains* the package, so ``package://NAME/meshes/a.stl`` is
``DIR/NAME/meshes/a.stl`` for the first ``DIR`` that has it. ROS users often
point at the package itself, so ``DIR/meshes/a.stl`` is also accepted when
``DIR`` is named ``NAME`` (after ``DIR/NAME/...``, in the same folder's turn).
When no package folder has the file, the URDF's folder and those above it are
tried the same way (a URDF inside its package: ``NAME/urdf/robot.urdf``).

:func:`find_package_dirs` orders the folders: the explicit ones first, then
``ROS_PACKAGE_PATH`` and ``AMENT_PREFIX_PATH`` (each entry + ``/share``, as
Pinocchio does), then the robot packages of example-robot-data when it is
installed (its ``robots/`` folder, which holds ``tiago_description``,
``ur_description``, ..., and its ``share/`` folder, which its own URDFs name as
``package://example-robot-data/robots/...``). example-robot-data is found through
its distribution's file list; it is never imported and never required.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

from ..exceptions import InputError

_ERD = "example-robot-data"
_ERD_MARKER = f"share/{_ERD}/package.xml"


def find_package_dirs(explicit: Sequence[str | Path] = (), environ: Mapping[str, str] = os.environ) -> tuple[Path, ...]:
    """The folders ``package://`` URIs are looked up in, first match wins.

    Args:
        explicit: Folders given by the user, searched first, in their order.
        environ: The environment (``ROS_PACKAGE_PATH``, ``AMENT_PREFIX_PATH``; entries
            separated by ``os.pathsep``; entries that are not folders are skipped).

    Returns:
        Existing folders, each once (the first occurrence keeps its place).

    Raises:
        InputError: naming an explicit folder that does not exist or is not a folder.
    """
    found: list[Path] = []
    for entry in explicit:
        path = Path(entry).expanduser()
        if not path.is_dir():
            reason = "package folder is not a folder" if path.exists() else "package folder does not exist"
            raise InputError(reason, path=path)
        found.append(path)
    found += _existing(environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep))
    prefixes = [entry for entry in environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if entry]
    found += _existing(Path(entry) / "share" for entry in prefixes)
    found += installed_robot_dirs()
    unique: dict[Path, Path] = {}
    for path in found:
        unique.setdefault(path.resolve(), path)
    return tuple(unique.values())


def installed_robot_dirs() -> tuple[Path, ...]:
    """(``.../share/example-robot-data/robots``, ``.../share``) of the installed example-robot-data, or ()."""
    from importlib.metadata import PackageNotFoundError, distribution

    try:
        dist = distribution(_ERD)
    except PackageNotFoundError:
        return ()
    for file in dist.files or ():
        if str(file).replace("\\", "/").endswith(_ERD_MARKER):
            package = Path(dist.locate_file(file)).parent
            return tuple(_existing((package / "robots", package.parent)))
    return ()


def resolve_mesh(uri: str, urdf_dir: Path, package_dirs: Sequence[Path]) -> Path | None:
    """The file a URDF mesh ``filename`` names, or None when it is not found.

    * ``package://NAME/rest`` (or Pinocchio's ``model://``): ``DIR/NAME/rest`` for the
      first ``DIR`` of ``package_dirs`` that has it (or ``DIR/rest`` when ``DIR`` is
      named ``NAME``); then the same with ``urdf_dir`` and the folders above it as
      ``DIR``, so that a URDF inside its own package, or beside it in a workspace,
      finds its meshes. A ``rest`` that climbs out of the package (``..``) is not followed.
    * ``file:///abs/path`` and absolute paths: that file.
    * ``file://rel/path`` and relative paths: beside the URDF (``urdf_dir``), then in
      ``package_dirs`` (Pinocchio searches only the latter).
    * any other scheme (``http://``): None.

    Args:
        uri: The mesh's ``filename`` attribute.
        urdf_dir: The folder of the URDF file.
        package_dirs: From :func:`find_package_dirs`.

    Returns:
        An existing regular file, or None.
    """
    scheme, sep, rest = uri.partition("://")
    if not sep:
        scheme, rest = "", uri
    if scheme in ("package", "model"):
        name, _, inner = rest.partition("/")
        if not name or not inner:
            return None
        candidates = []
        for folder in (*package_dirs, *_ancestors(urdf_dir)):
            candidates.append((folder / name, folder / name / inner))
            if folder.name == name:
                candidates.append((folder, folder / inner))
        return _first_file((path for root, path in candidates if _inside(path, root)))
    if scheme not in ("", "file"):
        return None
    path = Path(rest).expanduser()
    if path.is_absolute():
        return _first_file([path])
    return _first_file([urdf_dir / path, *(folder / path for folder in package_dirs)])


def _ancestors(folder: Path) -> list[Path]:
    """``folder`` and the folders above it, nearest first."""
    start = Path(os.path.abspath(folder))
    return [start, *start.parents]


def _existing(paths: Iterable[str | Path]) -> list[Path]:
    return [Path(p) for p in paths if str(p) and Path(p).is_dir()]


def _inside(path: Path, root: Path) -> bool:
    """Whether ``path`` stays inside ``root`` once ``..`` is taken into account (symlinks are followed later)."""
    return os.path.normpath(path).startswith(os.path.normpath(root) + os.sep)


def _first_file(paths: Iterable[Path]) -> Path | None:
    for path in paths:
        if path.is_file():
            return path
    return None


__all__ = ["installed_robot_dirs", "find_package_dirs", "resolve_mesh"]
