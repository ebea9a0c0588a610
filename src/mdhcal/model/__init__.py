"""What the arm is: MD-H links and tables, their files, URDF, joint maps, the Pinocchio robot, gravity.

The first stage: nothing here knows measurements or parameters.
"""

from __future__ import annotations

from .compliance import deflection, deflection_function, gravity_torques
from .extract import MdhExtraction, extract_mdh
from .joints import JointMap
from .loading import RobotModel, load_robot, widen_limits
from .mdh import LinkInertia, MdhLink, MdhTable, link_transform
from .mdh_yaml import load_mdh_yaml, save_mdh_yaml
from .robot import MdhRobot, Robot
from .urdf import load_urdf, table_to_urdf, write_urdf
from .urdf_correction import corrected_urdf_xml
from .visuals import RobotVisuals, Visual, load_visuals, magnified_placements

__all__ = [
    "JointMap",
    "LinkInertia",
    "MdhExtraction",
    "MdhLink",
    "MdhRobot",
    "MdhTable",
    "Robot",
    "RobotModel",
    "RobotVisuals",
    "Visual",
    "corrected_urdf_xml",
    "deflection",
    "deflection_function",
    "extract_mdh",
    "gravity_torques",
    "link_transform",
    "load_mdh_yaml",
    "load_robot",
    "load_urdf",
    "load_visuals",
    "magnified_placements",
    "save_mdh_yaml",
    "table_to_urdf",
    "widen_limits",
    "write_urdf",
]
