"""The nominal model of a run and the parameters the command line names.

The model loaders are the library's (:func:`mdhcal.load_robot`); here the
command line's errors: :class:`OptionError`, a library option named by its
flag, and the URDF chain's frames named by theirs.
"""

from __future__ import annotations

from pathlib import Path

from ..exceptions import InputError, MdhcalError, OptionsError
from ..model.loading import RobotModel, load_urdf_chain


class OptionError(MdhcalError):
    """A command-line value that is wrong (the command line exits with 2).

    Attributes:
        option: The option, e.g. ``--params``.
    """

    def __init__(self, option: str, reason: str) -> None:
        self.option = option
        super().__init__(f"argument {option}: {reason}")


# The flag of each library option (an option without one here is ``--`` its name with dashes).
FLAGS = {"payload_com": "--payload-com-mm", "target_offsets": "--target-offset-mm", "folds": "--folds"}
FLAGS |= {"n_poses": "--poses", "pool_size": "--pool", "n_working": "--working-poses"}  # the counts


def flag(option: str) -> str:
    """The command-line flag of a library option: ``payload_com`` -> ``--payload-com-mm``."""
    return FLAGS.get(option, "--" + option.replace("_", "-"))


def option_error(err: OptionsError) -> OptionError:
    """A library :class:`~mdhcal.exceptions.OptionsError` in command-line words (its options as flags)."""
    return OptionError(flag(err.option), err.worded(flag))


# --- model --------------------------------------------------------------------


def load_urdf_model(path: str | Path, base_frame: str, tip_frame: str) -> RobotModel:
    """The chain ``base_frame -> tip_frame`` of any URDF (see :func:`mdhcal.model.loading.load_urdf_chain`)."""
    try:
        return load_urdf_chain(path, base_frame, tip_frame)
    except InputError as err:
        if err.field != "base_frame/tip_frame":
            raise
        raise InputError(err.reason, path=err.path, field="--base-frame/--tip-frame") from err
