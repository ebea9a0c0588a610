"""What the commands' flags share: argument types, the flag groups of several commands, and help text.

An argument type turns one flag's text into a value or an ``argparse`` usage
error (exit 2); an ``add_*`` function adds a group of flags that several
commands take, with one help text. Nothing here imports numpy or Pinocchio.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import TypeVar

FRAMES = ("base", "tracker")
ACCEPT_UNTRUSTED = "--accept-untrusted"

SET_RULE = (
    "One run writes one set: the files are written beside DIR, each with the run's id ('mdhcal run:'),\n"
    "and replace DIR as a whole when complete; an earlier mdhcal result in DIR is replaced (a note says\n"
    "so), and anything else in DIR (a file mdhcal did not write, a link) makes the run refuse. DIR's\n"
    "manifest.yaml holds the SHA-256 of each file: a reader refuses one edited by hand since."
)
FILE_RULE = "An existing FILE is only replaced when mdhcal wrote it (or with --force); a symbolic link never is."
STDOUT_RULE = "-o -: the CSV goes to standard output, the other lines to stderr."
EXIT_CODES = """exit codes:
  0  success
  1  bad input data, or a calibration that cannot be done (one line on stderr)
  2  usage error (unknown option, bad option value)"""

Value = TypeVar("Value")


# --- argument types -------------------------------------------------------------


def checked(parse: Callable[[str], Value], ok: Callable[[Value], bool], expected: str) -> Callable[[str], Value]:
    """The argument type ``parse(text)`` when the value is ``ok``; else ``expected <expected>, got 'text'``."""

    def convert(text: str) -> Value:
        try:
            value = parse(text)
        except (ValueError, TypeError):
            value = None
        if value is None or not ok(value):
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")
        return value

    return convert


def numbers(text: str) -> tuple[float, ...]:
    """``1, 2.5,3``: finite numbers separated by commas (spaces ignored); () for anything else."""
    try:
        values = tuple(float(v) for v in text.replace(" ", "").split(","))
    except ValueError:
        return ()
    return values if all(math.isfinite(v) for v in values) else ()


def _integers(text: str) -> tuple[int, ...]:
    return tuple(int(v) for v in text.replace(" ", "").split(","))


def _one_number(text: str) -> float | None:
    values = numbers(text)
    return values[0] if len(values) == 1 else None


mm_triple = checked(numbers, lambda v: len(v) == 3, "X,Y,Z in mm")
joint_list = checked(_integers, lambda j: len(j) > 0 and min(j) >= 1, "joint numbers such as 2,3")
payload_list = checked(numbers, lambda v: len(v) > 0 and min(v) >= 0.0, "payloads >= 0 in kg such as 0,105,210")
positive_int = checked(int, lambda v: v >= 1, "a positive integer")
count = seed = checked(int, lambda v: v >= 0, "an integer >= 0")
non_negative = checked(float, lambda v: 0.0 <= v < math.inf, "a number >= 0")
positive = checked(float, lambda v: 0.0 < v < math.inf, "a number > 0")
fraction = checked(non_negative, lambda v: v < 1.0, "a fraction in [0, 1)")
finite = checked(_one_number, lambda v: True, "a number")


def _floats(text: str) -> tuple[float, ...]:
    return tuple(float(v) for v in text.replace(" ", "").split(","))


def temperature(text: str) -> float:
    """A temperature a robot works at [deg C]."""
    from ...units import temperature_problem  # the library's bounds, imported once a command is chosen

    value = checked(float, lambda v: True, "a temperature in deg C such as 32")(text)
    problem = temperature_problem(value)
    if problem:
        raise argparse.ArgumentTypeError(problem)
    return value


def low_high(kind: str, example: str, check: Callable[[float], str | None] = lambda v: None):
    """The argument type of ``LOW,HIGH``: two finite numbers, low <= high, each passing ``check``."""
    pair = checked(_floats, lambda v: len(v) == 2, f"two {kind} low,high such as {example}")

    def parse(text: str) -> tuple[float, float]:
        low, high = pair(text)
        if not (math.isfinite(low) and math.isfinite(high)) or low > high:
            raise argparse.ArgumentTypeError(f"expected finite {kind} low <= high such as {example}, got {text!r}")
        for problem in (check(low), check(high)):
            if problem:
                raise argparse.ArgumentTypeError(problem)
        return low, high

    return parse


# --- flag groups ----------------------------------------------------------------


def describe(p: argparse.ArgumentParser, description: str, epilog: str) -> None:
    """A subcommand's description, and its epilog ended with the exit codes."""
    p.description = description
    p.epilog = f"{epilog}\n\n{EXIT_CODES}"


def add_model(p: argparse.ArgumentParser) -> None:
    """``--model``: the nominal model file."""
    p.add_argument(
        "--model",
        metavar="M",
        help="nominal model: an MD-H table (robot.mdh.yaml), or a URDF with its "
        "table beside it (robot.urdf + robot.mdh.yaml); default: the heavy-load arm shipped with mdhcal",
    )


def add_urdf_chain(p: argparse.ArgumentParser, urdf_help: str) -> None:
    """``--urdf``, ``--base-frame``, ``--tip-frame``: any serial robot, the chain of its URDF."""
    p.add_argument("--urdf", metavar="FILE", help=urdf_help)
    p.add_argument("--base-frame", metavar="B", help="with --urdf: the frame the chain starts at (e.g. base_link)")
    p.add_argument("--tip-frame", metavar="T", help="with --urdf: the frame that carries the targets (e.g. tool0)")


def add_output(p: argparse.ArgumentParser, what: str, verb: str = "write") -> None:
    """``-o/--output FILE`` and ``--force``: one file, replaced only when mdhcal wrote it."""
    p.add_argument("-o", "--output", metavar="FILE", required=True, help=what)
    p.add_argument("--force", action="store_true", help=f"replace FILE even if mdhcal did not {verb} it")


def add_solver(p: argparse.ArgumentParser) -> None:
    """``--method`` and ``--loss`` of the identification (the library's choices)."""
    from ...workflow import LOSSES, METHODS  # imported once a command is chosen

    p.add_argument(
        "--method",
        choices=METHODS,
        default="damped",
        help="damped least squares (default), direct least squares (ls), gradient descent (gd)",
    )
    p.add_argument(
        "--loss",
        choices=LOSSES,
        default="linear",
        help="linear least squares (default), or a robust loss that down-weights outlier poses",
    )


def add_set_flags(p: argparse.ArgumentParser, untrusted: str) -> None:
    """``--accept-untrusted``, ``--json``, ``--no-report``, ``--limit-margin-*``: the flags of a run that writes a set.

    Args:
        untrusted: What makes the run's result not trustworthy, in words.
    """
    p.add_argument(
        ACCEPT_UNTRUSTED,
        action="store_true",
        help=f"write the calibration even when it is not trustworthy ({untrusted}); its problems are then "
        "recorded in calibration.yaml, the report, the printed WARNING lines and the JSON",
    )
    add_json(p, "the result")
    p.add_argument("--no-report", action="store_true", help="do not write report.html")
    add_limit_margin(p)


def add_json(p: argparse.ArgumentParser, what: str) -> None:
    """``--json``: ``what`` as JSON on stdout."""
    p.add_argument(
        "--json", action="store_true", help=f"print {what} as JSON on stdout (human-readable text goes to stderr)"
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
    """``--target-offset-mm`` (repeatable): the sphere centres on the flange."""
    p.add_argument(
        "--target-offset-mm",
        metavar="X,Y,Z",
        type=mm_triple,
        action="append",
        help=f"target-sphere centre in the flange frame [mm]; repeat once per sphere; {default}",
    )


def add_tracker(p: argparse.ArgumentParser) -> None:
    """``--tracker-mm``: where the tracker head stands."""
    p.add_argument("--tracker-mm", metavar="X,Y,Z", type=mm_triple, help="tracker head in the base frame [mm]")


def add_payload_com(p: argparse.ArgumentParser, extra: str = "") -> None:
    """``--payload-com-mm``: the payload's centre of mass on the flange."""
    p.add_argument(
        "--payload-com-mm",
        metavar="X,Y,Z",
        type=mm_triple,
        help=f"payload centre of mass in the flange frame [mm]{extra}",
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


def add_thermal(p: argparse.ArgumentParser) -> None:
    """``--temp-range-c``, ``--validation-temp-c``, ``--thermal-ppm-k``, ``--thermal-urad-k``: a warm cell."""
    from ...units import temperature_problem

    temperatures = low_high("temperatures", "18,24", temperature_problem)
    p.add_argument("--temp-range-c", metavar="LOW,HIGH", type=temperatures, help=_TEMP_RANGE_HELP)
    p.add_argument(
        "--validation-temp-c", metavar="T", type=temperature, help="with --split: the validation rows at T [deg C]"
    )
    p.add_argument("--thermal-ppm-k", metavar="LOW,HIGH", type=low_high("coefficients", "8,15"), help=_PPM_K_HELP)
    rate = checked(float, lambda v: 0.0 <= v < math.inf, "a rate >= 0 in urad/K such as 20")
    p.add_argument(
        "--thermal-urad-k", metavar="R", type=rate, help="true joint-offset drift, each uniform in +-R [urad/K]"
    )


_TEMP_RANGE_HELP = "rows carry a temperature uniform in LOW..HIGH [deg C] (temp_c column)"
_PPM_K_HELP = "true thermal expansion of each link length, uniform in LOW..HIGH [ppm/K]"
