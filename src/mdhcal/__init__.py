"""mdhcal: kinematic calibration of heavy-load industrial robots.

The data flow, stage by stage::

    mdh -> urdf -> robot -> measurements -> parameters -> jacobian -> identify
        -> compensate / export -> metrics / report -> viz -> cli
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from .exceptions import CompensationError, IdentificationError, InputError, MdhcalError, ModelError
from .mdh import LinkInertia, MdhLink, MdhTable, link_transform
from .mdh_yaml import load_mdh_yaml, save_mdh_yaml
from .robot import MdhRobot, Robot
from .urdf import table_to_urdf, write_urdf

try:
    __version__ = version("mdhcal")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.0.0+local"

DATA_DIR = Path(__file__).parent / "data"


def default_model_path() -> Path:
    """The MD-H table of the heavy-load arm (KR210 R2700 class) shipped with mdhcal."""
    return DATA_DIR / "kr210_r2700.mdh.yaml"


def load_default_table() -> MdhTable:
    """The nominal MD-H table of the heavy-load arm."""
    return load_mdh_yaml(default_model_path())


# The later stages import the ones before them; importing them here, after the
# model layer, keeps the arrows pointing one way.
from .compensate import CompensationResult, corrected_joint_commands  # noqa: E402
from .export import Calibration, export_calibration, load_calibration  # noqa: E402
from .extract import MdhExtraction, corrected_urdf_xml, extract_mdh  # noqa: E402
from .measurements import MeasurementSet, load_measurements, save_measurements  # noqa: E402
from .metrics import Metrics, compute_metrics  # noqa: E402
from .parameters import ParameterSet, apply_errors  # noqa: E402
from .problem import IdentificationProblem, build_identification_problem  # noqa: E402
from .result import IdentificationResult, identify  # noqa: E402
from .update import update_calibration  # noqa: E402

__all__ = [
    "Calibration",
    "CompensationError",
    "CompensationResult",
    "IdentificationProblem",
    "IdentificationResult",
    "MdhExtraction",
    "MeasurementSet",
    "Metrics",
    "ParameterSet",
    "apply_errors",
    "build_identification_problem",
    "compute_metrics",
    "corrected_joint_commands",
    "corrected_urdf_xml",
    "extract_mdh",
    "export_calibration",
    "identify",
    "load_calibration",
    "load_measurements",
    "save_measurements",
    "update_calibration",
    "IdentificationError",
    "InputError",
    "LinkInertia",
    "MdhLink",
    "MdhRobot",
    "MdhTable",
    "MdhcalError",
    "ModelError",
    "Robot",
    "__version__",
    "default_model_path",
    "link_transform",
    "load_default_table",
    "load_mdh_yaml",
    "save_mdh_yaml",
    "table_to_urdf",
    "write_urdf",
]
