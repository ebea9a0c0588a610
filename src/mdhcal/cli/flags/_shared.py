"""What the commands' flags share: argument types, the flags of several commands, and help text.

Argument types turn one flag's text into a value or an ``argparse`` usage
error (exit 2); the ``add_*`` helpers add a flag several commands take, with
one help text. Nothing here imports the library.
"""

from __future__ import annotations

import argparse
import math

METHODS = ("damped", "ls", "gd")
LOSSES = ("linear", "huber", "cauchy")
FRAMES = ("base", "tracker")

SET_RULE = (
    "One run writes one set: the files are written beside DIR, each with the run's id ('mdhcal run:'),\n"
    "and replace DIR as a whole when complete; an earlier mdhcal result in DIR is replaced (a note says\n"
    "so), and anything else in DIR (a file mdhcal did not write, a link) makes the run refuse. DIR's\n"
    "manifest.yaml holds the SHA-256 of each file: a reader refuses one edited by hand since."
)
EXIT_CODES = """exit codes:
  0  success
  1  bad input data, or a calibration that cannot be done (one line on stderr)
  2  usage error (unknown option, bad option value)"""


# --- argument types -------------------------------------------------------------


def numbers(text: str) -> list[float]:
    """``1, 2.5,3``: finite numbers separated by commas (spaces ignored); [] for anything else."""
    try:
        values = [float(v) for v in text.replace(" ", "").split(",")]
    except ValueError:
        return []
    return values if all(math.isfinite(v) for v in values) else []


def mm_triple(text: str) -> tuple[float, float, float]:
    """``X,Y,Z`` in mm."""
    values = numbers(text)
    if len(values) != 3:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z in mm, got {text!r}")
    return values[0], values[1], values[2]


def joint_list(text: str) -> tuple[int, ...]:
    """``2,3``: 1-based joint numbers."""
    try:
        joints = tuple(int(v) for v in text.replace(" ", "").split(","))
    except ValueError:
        joints = ()
    if not joints or min(joints) < 1:
        raise argparse.ArgumentTypeError(f"expected joint numbers such as 2,3, got {text!r}")
    return joints


def payload_list(text: str) -> tuple[float, ...]:
    """``0,105,210``: payloads in kg, each >= 0."""
    values = numbers(text)
    if not values or min(values) < 0.0:
        raise argparse.ArgumentTypeError(f"expected payloads >= 0 in kg such as 0,105,210, got {text!r}")
    return tuple(values)


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def count(text: str) -> int:
    """An integer >= 0."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return value


seed = count


def non_negative(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not 0.0 <= value < float("inf"):
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return value


def positive(text: str) -> float:
    try:
        value = non_negative(text)
    except argparse.ArgumentTypeError:
        value = 0.0  # '-1', 'nan', 'inf': the same message as '0'
    if value == 0.0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def fraction(text: str) -> float:
    """A number in [0, 1)."""
    value = non_negative(text)
    if value >= 1.0:
        raise argparse.ArgumentTypeError(f"expected a fraction in [0, 1), got {text!r}")
    return value


def finite(text: str) -> float:
    values = numbers(text)
    if len(values) != 1:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}")
    return values[0]


# --- parser helpers -------------------------------------------------------------


def describe(p: argparse.ArgumentParser, description: str, epilog: str) -> None:
    """A subcommand's description, and its epilog ended with the exit codes."""
    p.description = description
    p.epilog = f"{epilog}\n\n{EXIT_CODES}"


def add_model(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--model",
        metavar="M",
        help="nominal model: an MD-H table (robot.mdh.yaml), or a URDF with its "
        "table beside it (robot.urdf + robot.mdh.yaml); default: the heavy-load arm shipped with mdhcal",
    )


def add_package_dir(p: argparse.ArgumentParser) -> None:
    """``--package-dir DIR`` (repeatable): where the scene finds the meshes of ``package://`` URIs."""
    p.add_argument(
        "--package-dir",
        metavar="DIR",
        action="append",
        default=[],
        help="folder holding ROS packages, for the scene's package:// meshes; repeatable; searched before "
        "ROS_PACKAGE_PATH and the robots of example-robot-data",
    )


def add_offset(p: argparse.ArgumentParser, default: str) -> None:
    p.add_argument(
        "--target-offset-mm",
        metavar="X,Y,Z",
        type=mm_triple,
        action="append",
        help=f"target-sphere centre in the flange frame [mm]; repeat once per sphere; {default}",
    )


def add_json(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument(
        "--json", action="store_true", help=f"print {what} as JSON on stdout (human-readable text goes to stderr)"
    )


def add_limit_margin(p: argparse.ArgumentParser) -> None:
    """``--limit-margin-deg`` / ``--limit-margin-mm``: a tolerance for reading the measurement file."""
    p.add_argument(
        "--limit-margin-deg",
        type=non_negative,
        default=0.0,
        metavar="A",
        help="read joint values up to A deg past the revolute limits (default 0: refuse them); "
        "the model keeps its limits",
    )
    p.add_argument(
        "--limit-margin-mm",
        type=non_negative,
        default=0.0,
        metavar="L",
        help="read joint values up to L mm past the prismatic limits (default 0)",
    )


ACCEPT_UNTRUSTED = "--accept-untrusted"


def add_accept_untrusted(p: argparse.ArgumentParser, what: str) -> None:
    """``--accept-untrusted``: write a result that is not trustworthy, marked as such."""
    p.add_argument(
        ACCEPT_UNTRUSTED,
        action="store_true",
        help=f"write the calibration even when it is not trustworthy ({what}); its problems are then "
        "recorded in calibration.yaml, the report, the printed WARNING lines and the JSON",
    )
