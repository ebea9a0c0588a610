"""What every subcommand shares: argument types, option helpers, progress lines, notes."""

from __future__ import annotations

import argparse
import math
import sys

from ..model.loading import RobotModel, load_model, widen_limits
from ..model.mdh import MdhTable

METHODS = ("damped", "ls", "gd")
LOSSES = ("linear", "huber", "cauchy")
FRAMES = ("base", "tracker")

EXIT_CODES = """exit codes:
  0  success
  1  bad input data, or a calibration that cannot be done (one line on stderr)
  2  usage error (unknown option, bad option value)"""


# --- argument types -------------------------------------------------------------


def _numbers(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.replace(" ", "").split(",")]
    except ValueError:
        return []
    return values if all(math.isfinite(v) for v in values) else []


def mm_triple(text: str) -> tuple[float, float, float]:
    """``X,Y,Z`` in mm."""
    values = _numbers(text)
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
    values = _numbers(text)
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
    values = _numbers(text)
    if len(values) != 1:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}")
    return values[0]


# --- parser helpers -------------------------------------------------------------


def subparser(sub, common, name: str, help: str, description: str, epilog: str) -> argparse.ArgumentParser:
    """A subcommand whose epilog ends with the exit codes."""
    return sub.add_parser(
        name,
        parents=[common],
        help=help,
        description=description,
        epilog=f"{epilog}\n\n{EXIT_CODES}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )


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


def reading_table(table: MdhTable, args: argparse.Namespace) -> MdhTable:
    """The table to read the measurement file with: the limits widened by ``--limit-margin-*`` (noted)."""
    if not (args.limit_margin_deg or args.limit_margin_mm):
        return table
    note(f"joint limits widened by {args.limit_margin_deg:g} deg / {args.limit_margin_mm:g} mm for reading the data")
    return widen_limits(table, args.limit_margin_deg, args.limit_margin_mm)


# --- output ---------------------------------------------------------------------


class Progress:
    """Progress lines ``[k/n] message ...`` on stderr."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.total, self.enabled, self.step = total, enabled, 0

    def __call__(self, message: str) -> None:
        self.step += 1
        if self.enabled:
            print(f"[{self.step}/{self.total}] {message} ...", file=sys.stderr, flush=True)


def note(text: str) -> None:
    print(f"mdhcal: note: {text}", file=sys.stderr)


def load_model_noted(path: str | None) -> RobotModel:
    """:func:`._model.load_model`, its remarks printed as notes."""
    model = load_model(path)
    for text in model.notes:
        note(text)
    return model
