"""The ``mdhcal`` command line: ``build_parser()`` and ``main(argv)``.

Exit codes: 0 success; 1 bad data, or a calibration that cannot be done (one
line ``mdhcal: error: ...`` on stderr naming file, line and field; the
traceback only with ``--debug``); 2 usage errors. The jobs live in the library
(:mod:`mdhcal.workflow`). What each command accepts is :mod:`mdhcal.cli.flags`
(argparse and help text, built only for the command chosen); the modules here,
one per command, each with ``run(args)``, turn flags into options, call the job,
and print (the private helpers hold wording, ``-`` for standard input and
output, and the JSON contract). A command's run module, and with it the
library, is imported only when that command runs: ``mdhcal --help`` and
``--version`` load neither numpy nor Pinocchio.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import sys
import traceback
from collections.abc import Sequence

from .._version import __version__
from ..exceptions import InputError, MdhcalError, OptionsError
from . import flags
from ._model import OptionError, option_error
from ._stderr import MESSAGE_LIMIT, library_warnings, one_line
from .flags._shared import EXIT_CODES

# Options whose value may start with '-' (a negative coordinate or angle).
_SIGNED_OPTIONS = ("--target-offset-mm", "--tracker-mm", "--payload-com-mm", "--tracker-yaw-deg", "--tracker-tilt-deg")
_SIGNED_VALUE = re.compile(r"-\.?[0-9][0-9eE.,+\- ]*")
_CLOSED_STDOUT = "standard output is closed; mdhcal prints its results there (redirect it to a file or /dev/null)"
_BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def build_parser() -> argparse.ArgumentParser:
    """The ``mdhcal`` argument parser with its subcommands."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help="show the full traceback of an error"
    )
    common.add_argument(
        "-q", "--quiet", action="store_true", default=argparse.SUPPRESS, help="no progress lines on stderr"
    )
    parser = argparse.ArgumentParser(
        prog="mdhcal",
        description="Kinematic calibration of heavy-load industrial robots: MD-H model with beta, "
        "laser-tracker data, damped least squares, corrected URDF and joint commands.",
        epilog=f"Start with 'mdhcal demo'. 'mdhcal COMMAND --help' describes each command.\n\n{EXIT_CODES}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"mdhcal {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the full traceback of an error")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress lines on stderr")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True, action=_Commands)
    for name, line in flags.COMMANDS.items():
        sub.add_parser(name, parents=[common], help=line, formatter_class=argparse.RawDescriptionHelpFormatter)
    return parser


class _Commands(argparse._SubParsersAction):
    """The subcommands; the one chosen gets its flags and help when it is parsed (:func:`mdhcal.cli.flags.add`)."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)
        self.built: set[str] = set()  # the commands whose flags are added

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Sequence[str],
        option_string: str | None = None,
    ) -> None:
        name = values[0]
        chosen = self._name_parser_map.get(name)
        if chosen is not None and name not in self.built:
            flags.add(name, chosen)
            self.built.add(name)
        super().__call__(parser, namespace, values, option_string)


def _one_blas_thread() -> None:
    """One BLAS thread for the command's process, unless the user set a count or numpy is already loaded.

    mdhcal's matrices have some tens of columns (the Jacobian's blocks, P x P normal matrices), where
    OpenBLAS's threads gain nothing and spin while they wait: ``identify --select cv`` on 50 poses took
    three times the CPU with two threads on a loaded 2-core machine (scripts/bench_select.py).
    """
    if "numpy" not in sys.modules and not any(name in os.environ for name in _BLAS_THREADS):
        os.environ["OPENBLAS_NUM_THREADS"] = "1"


def _run(args: argparse.Namespace) -> int:
    """The chosen command's ``run(args)``, its module (and so the library) imported now."""
    return importlib.import_module(f"{__name__}.{flags.module_name(args.command)}").run(args)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    _one_blas_thread()
    if sys.stdout is None:  # started with standard output closed ('>&-'): every command prints its results there
        print(f"mdhcal: error: {_CLOSED_STDOUT}", file=sys.stderr)
        return 1
    parser = build_parser()
    try:
        args = parser.parse_args(_join_signed_values(sys.argv[1:] if argv is None else list(argv)))
    except SystemExit as stop:  # --help, --version, usage errors
        return stop.code if isinstance(stop.code, int) else 0 if stop.code is None else 2
    try:
        with library_warnings():
            return _run(args)
    except OptionError as err:
        return _fail(args, f"mdhcal {args.command}: error: ", 2, str(err))
    except OptionsError as err:  # a library option: named by its flag
        return _fail(args, f"mdhcal {args.command}: error: ", 2, str(option_error(err, args.command)))
    except MdhcalError as err:
        where, what = _error_parts(err)
        return _fail(args, f"mdhcal: error: {where}", 1, what)
    except BrokenPipeError:  # stdout closed early, e.g. '| head'
        sys.stderr.close()
        return 1
    except OSError as err:
        where = f"{err.filename}: " if err.filename else ""
        return _fail(args, f"mdhcal: error: {where}", 1, str(err.strerror or err))
    except MemoryError as err:  # a count far beyond the machine (--poses, --pool, --working-poses ...)
        detail = one_line("", str(err), MESSAGE_LIMIT - 80)
        return _fail(args, "mdhcal: error: ", 1, f"not enough memory for this run ({detail}); ask for fewer poses")
    except KeyboardInterrupt:
        return _fail(args, "mdhcal: interrupted", 130)
    except Exception as err:  # a bug: say so, keep the traceback for --debug
        detail = one_line(f"{type(err).__name__}: ", str(err), MESSAGE_LIMIT - 80)
        return _fail(args, "mdhcal: internal error: ", 1, f"{detail} (run with --debug for the traceback)")


def _join_signed_values(argv: list[str]) -> list[str]:
    """``--tracker-mm -3759,1368,500`` -> ``--tracker-mm=-3759,1368,500``.

    argparse takes a value that starts with '-' (and is not a plain number) for an option.
    """
    out: list[str] = []
    k = 0
    while k < len(argv):
        if argv[k] in _SIGNED_OPTIONS and k + 1 < len(argv) and _SIGNED_VALUE.fullmatch(argv[k + 1]):
            out.append(f"{argv[k]}={argv[k + 1]}")
            k += 2
        else:
            out.append(argv[k])
            k += 1
    return out


def _fail(args: argparse.Namespace, head: str, code: int, body: str = "") -> int:
    """Print ``head + body`` as one line (:func:`~mdhcal.cli._stderr.one_line`); the traceback first with --debug."""
    if getattr(args, "debug", False):
        traceback.print_exc()
    print(one_line(head, body), file=sys.stderr)
    return code


def _error_parts(err: MdhcalError) -> tuple[str, str]:
    """(where, what): an InputError's ``file, line N, field 'x': `` and its reason; ``("", message)`` else."""
    message = str(err)
    if isinstance(err, InputError) and err.reason and message.endswith(err.reason) and message != err.reason:
        return message[: -len(err.reason)], err.reason
    return "", message


__all__ = ["build_parser", "main"]
