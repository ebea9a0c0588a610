"""The command line's errors about its flags: :class:`OptionError`, and a library option named by its flag.

Light (it imports no library stage): ``main`` needs it before any command runs.
"""

from __future__ import annotations

from ..exceptions import MdhcalError, OptionsError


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
FLAGS |= {"robot": "--model", "temperature_c": "--temp-c", "nominal_urdf": "--urdf"}
FLAGS |= {"n_outliers": "--outliers", "orientation_sigma": "--sigma-deg", "mass_factors": "--mass-factor"}  # simulate
FLAGS |= {"temperature_range_c": "--temp-range-c", "validation_temperature_c": "--validation-temp-c"}
FLAGS |= {"thermal_lengths": "--thermal-ppm-k", "thermal_joints": "--thermal-urad-k"}
# Where one command's flag differs from the others' for an option of the same name.
COMMAND_FLAGS = {
    "simulate": {"scale": "--scale-ppm", "harmonic": "--harmonic-urad", "noise": "--noise-mm"},
    "example": {"folder": "DIR"},
    "plan-poses": {"sigma": "--sigma-mm"},
}
COMMAND_FLAGS["simulate"] |= {"payloads_kg": "--payloads", "transform_tracker_to_base": "--tracker-mm"}


def flag(option: str, command: str = "") -> str:
    """The command-line flag of a library option: ``payload_com`` -> ``--payload-com-mm``."""
    mine = COMMAND_FLAGS.get(command, {})
    return mine.get(option) or FLAGS.get(option, "--" + option.replace("_", "-"))


def option_error(err: OptionsError, command: str = "") -> OptionError:
    """A library :class:`~mdhcal.exceptions.OptionsError` in command-line words (its options as ``command``'s flags)."""
    return OptionError(flag(err.option, command), err.worded(lambda option: flag(option, command)))
