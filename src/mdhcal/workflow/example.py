"""``mdhcal example``: the files the documentation's sessions use, written into a folder.

After ``pip install mdhcal`` there is no checkout, so the shipped arm, a model file
with a controller map and a real measurement set (the TIAGo arm's public
motion-capture data) come from the package itself. A file that exists already is
left alone when it holds the same bytes, and refused otherwise: the example never
replaces a file.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .._output_file import make_output_dir, staged_output_file
from .._set_manifest import set_folder_of
from ..exceptions import OptionsError, OutputError
from ..resources import DATA_DIR

EXAMPLES_DIR = DATA_DIR / "examples"

# (file name, where it comes from in the package, what it is)
EXAMPLE_FILES: tuple[tuple[str, Path, str], ...] = (
    ("kr210_r2700.urdf", DATA_DIR / "kr210_r2700.urdf", "the shipped heavy-load arm's URDF"),
    ("kr210_r2700.mdh.yaml", DATA_DIR / "kr210_r2700.mdh.yaml", "its MD-H table (mm, deg)"),
    (
        "kr210_r2700_controller.mdh.yaml",
        EXAMPLES_DIR / "kr210_r2700_controller.mdh.yaml",
        "the same arm with a controller map (joint 3 counted from joint 2)",
    ),
    ("tiago_48_schunk.urdf", EXAMPLES_DIR / "tiago_48_schunk.urdf", "the TIAGo robot's URDF"),
    (
        "tiago_2021-11-30.csv",
        EXAMPLES_DIR / "tiago_2021-11-30.csv",
        "real motion-capture data of the TIAGo arm, 37 poses, 4 markers",
    ),
    ("tiago_2021-11-26.csv", EXAMPLES_DIR / "tiago_2021-11-26.csv", "the same arm on another day, 62 poses"),
    ("tiago_2021-11-26_BL.csv", EXAMPLES_DIR / "tiago_2021-11-26_BL.csv", "that day's marker BL alone"),
    ("targets.csv", EXAMPLES_DIR / "targets.csv", "two joint targets of the shipped arm, one at the wrist singularity"),
    (
        "targets_payload.csv",
        EXAMPLES_DIR / "targets_payload.csv",
        "joint targets of the shipped arm at 0 and 210 kg (mdhcal compensate --targets)",
    ),
    (
        "drifted.yaml",
        EXAMPLES_DIR / "drifted.yaml",
        "an errors file: the paper's Table 5 with dtheta2 and da2 drifted (mdhcal simulate --errors)",
    ),
    (
        "leica_export.csv",
        EXAMPLES_DIR / "leica_export.csv",
        "a Leica tracker export of a 6-DoF probe, 25 poses (Latin-1, semicolons, decimal commas)",
    ),
    ("robot_joints.csv", EXAMPLES_DIR / "robot_joints.csv", "the controller's joint values of those 25 poses"),
    (
        "line_tcp.csv",
        EXAMPLES_DIR / "line_tcp.csv",
        "a 200 mm straight line of TCP poses at 10 mm spacing, at 32 deg C (mdhcal compensate --poses --path)",
    ),
    (
        "program_tcp.csv",
        EXAMPLES_DIR / "program_tcp.csv",
        "TCP poses of the shipped arm, one out of reach (mdhcal compensate --poses)",
    ),
)


@dataclass(frozen=True)
class ExampleFile:
    """One example file: where it is, what it is, and whether this call wrote it (else it was there)."""

    path: Path
    what: str
    written: bool


def write_example(folder: str | Path) -> list[ExampleFile]:
    """Write the example files into ``folder`` (created if needed).

    Args:
        folder: The folder to write into.

    Returns:
        The files, in the order of :data:`EXAMPLE_FILES`.

    Raises:
        OptionsError: ``folder`` is ``-`` (standard output).
        OutputError: the folder of a set; a file of the same name with other content (nothing is written
            then), a link, or a folder that cannot be created.
    """
    if str(folder) == "-":  # not a folder named '-': the name stands for standard output, which holds one file
        raise OptionsError(
            "folder",
            "'-' stands for standard output, but the example is a folder of several files: give a folder "
            "(./- for a folder of that name)",
        )
    folder = Path(folder)
    if folder.is_symlink() or (folder.exists() and not folder.is_dir()):
        raise OutputError("is not a folder (the example writes its files into a folder)", path=folder)
    if folder.is_dir() and (found := set_folder_of(folder / EXAMPLE_FILES[0][0])) is not None:
        raise OutputError(  # nothing joins a set's files: its next run could no longer replace it
            f"is the folder of the mdhcal set {found[0].name}/, which holds the set's own files only "
            "(choose another folder)",
            path=folder,
        )
    planned = []
    for name, source, what in EXAMPLE_FILES:
        target, content = folder / name, source.read_bytes()
        if target.is_symlink() or (target.exists() and not target.is_file()):
            raise OutputError("exists and is not a regular file; the example never replaces it", path=target)
        same = target.is_file() and target.read_bytes() == content
        if target.exists() and not same:
            raise OutputError(
                f"exists with other content than mdhcal's {name}; the example never replaces a file "
                "(choose an empty folder)",
                path=target,
            )
        planned.append((target, content, what, not same))
    make_output_dir(folder)
    for target, content, _, write in planned:
        if write:
            with staged_output_file(target) as tmp:
                tmp.write_bytes(content)
    return [ExampleFile(target, what, write) for target, _, what, write in planned]


__all__ = ["EXAMPLE_FILES", "ExampleFile", "write_example"]
