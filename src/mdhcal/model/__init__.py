"""What the arm is: MD-H links and tables, their files, URDF, joint maps, the Pinocchio robot, gravity.

The first stage: nothing here knows measurements or parameters.
"""

from __future__ import annotations

from .compliance import DEFAULT_PAYLOAD_COM, SIMULATOR_COMPLIANCE, deflection, deflection_function, gravity_torques
from .extract import MdhExtraction, extract_mdh
from .gravity import PAYLOAD_LABELS, gravity_base, regressor_columns, with_mass_factors
from .joints import JointMap
from .loading import RobotModel, load_model, load_robot, load_urdf_chain, widen_limits
from .mdh import PRISMATIC, REVOLUTE, ErrorLimits, LinkInertia, MdhLink, MdhTable, link_transform
from .mdh_yaml import MASS_LIMIT_KG, load_mdh_yaml, mdh_from_dict, mdh_to_dict, save_mdh_yaml
from .packages import find_package_dirs
from .robot import MdhRobot, Robot
from .rotations import (
    exp_so3,
    log_so3,
    log_so3_jacobian,
    matrices_to_rpy,
    matrix_to_rpy,
    right_jacobian_so3,
    rotation_vectors,
    rpy_to_matrices,
    rpy_to_matrix,
    transform_from_xyz_rpy,
    xyz_rpy_from_transform,
)
from .urdf import apply_table, load_urdf, set_target_offset, table_to_urdf, urdf_to_string, write_urdf
from .urdf_correction import corrected_urdf_xml
from .urdf_layout import FLANGE_FRAME, table_urdf_text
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
    # used by the later stages
    "DEFAULT_PAYLOAD_COM",
    "MASS_LIMIT_KG",
    "FLANGE_FRAME",
    "PAYLOAD_LABELS",
    "PRISMATIC",
    "REVOLUTE",
    "SIMULATOR_COMPLIANCE",
    "apply_table",
    "exp_so3",
    "log_so3",
    "log_so3_jacobian",
    "find_package_dirs",
    "gravity_base",
    "load_model",
    "load_urdf_chain",
    "matrices_to_rpy",
    "matrix_to_rpy",
    "mdh_from_dict",
    "mdh_to_dict",
    "regressor_columns",
    "right_jacobian_so3",
    "rotation_vectors",
    "set_target_offset",
    "table_urdf_text",
    "transform_from_xyz_rpy",
    "urdf_to_string",
    "with_mass_factors",
    "xyz_rpy_from_transform",
    "ErrorLimits",
    "rpy_to_matrices",
    "rpy_to_matrix",
]
