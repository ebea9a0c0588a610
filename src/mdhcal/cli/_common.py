"""What the commands' runs share: the model and the data as read, progress lines, notes.

The flags and their types are :mod:`mdhcal.cli.flags`'.
"""

from __future__ import annotations

import argparse
import sys

from ..exceptions import InputError
from ..model.loading import RobotModel, load_robot, widen_limits
from ..model.mdh import MdhTable
from ._model import OptionError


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


def load_model_noted(path: str | None, base_frame: str | None = None, tip_frame: str | None = None) -> RobotModel:
    """:func:`mdhcal.load_robot`, its remarks printed as notes."""
    model = load_robot(path, base_frame=base_frame, tip_frame=tip_frame)
    for text in model.notes:
        note(text)
    return model


def load_model_of(args: argparse.Namespace) -> RobotModel:
    """The nominal model of ``--model``, or the chain of ``--urdf`` from ``--base-frame`` to ``--tip-frame``, noted."""
    if not args.urdf:
        return load_model_noted(args.model)
    if args.model:
        raise OptionError("--urdf", "give either --model or --urdf, not both")
    if not args.base_frame or not args.tip_frame:
        raise OptionError("--urdf", "needs --base-frame and --tip-frame")
    try:
        return load_model_noted(args.urdf, args.base_frame, args.tip_frame)
    except InputError as err:
        if err.field != "base_frame/tip_frame":
            raise
        raise InputError(err.reason, path=err.path, field="--base-frame/--tip-frame") from err
