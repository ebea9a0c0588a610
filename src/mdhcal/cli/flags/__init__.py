"""What each command accepts: its flags, their types and its help text (argparse only).

One module per command, each with ``add(parser)``. :data:`COMMANDS` names the
commands with the one line ``mdhcal --help`` lists, so that the top-level help
and ``--version`` build no command's flags, and a command builds only its own
(:func:`add`): nothing here imports numpy or Pinocchio before a command is
chosen. The runs are the modules of :mod:`mdhcal.cli` of the same names.
"""

from __future__ import annotations

import argparse
import importlib

# command -> the line 'mdhcal --help' shows for it, in the order it lists them
COMMANDS = {
    "demo": "the paper's experiment, simulated, end to end",
    "simulate": "write simulated laser-tracker data (CSV)",
    "identify": "identify the MD-H errors from tracker data",
    "validate": "accuracy before and after a calibration on measured poses",
    "update": "refresh a calibration with a few new poses",
    "compensate": "corrected joint commands or TCP poses for a nominal controller",
    "export-urdf": "the URDF of a calibration for a payload and region",
    "sensitivity": "Table 8: how far each MD-H error moves the measured point",
    "plan-poses": "plan the measurement poses (D-optimal, or for the least error at the working poses)",
    "view": "3-D scene of a calibration (meshcat)",
    "example": "the documentation's example files, into a folder",
    "import-tracker": "a tracker's export joined with the joint file, as mdhcal's measurement CSV",
}


def module_name(command: str) -> str:
    """The module of a command, here and in :mod:`mdhcal.cli`: ``plan-poses`` -> ``plan_poses``."""
    return command.replace("-", "_")


def add(command: str, parser: argparse.ArgumentParser) -> None:
    """Give ``parser`` the description, epilog and flags of ``command``."""
    importlib.import_module(f"{__name__}.{module_name(command)}").add(parser)


__all__ = ["COMMANDS", "add", "module_name"]
