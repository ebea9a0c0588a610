"""Kinematics in Pinocchio: FK of frames and points, frame Jacobians, gravity.

:class:`Robot` wraps any serial URDF. :class:`MdhRobot` adds the calibration
layer: it knows the MD-H table the URDF was made from and maps a (corrected)
table onto Pinocchio's joint placements in place, without reparsing XML.

Pinocchio's ``oMi``/``oMf`` ("placement of i in the world") appear only here.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from functools import cached_property
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .._text import read_text
from ..exceptions import InputError, ModelError, clipped
from . import _batch_kinematics as batch_kinematics
from ._urdf_tree import read_urdf_xml
from .mdh import MdhTable
from .urdf_layout import FLANGE_FRAME, FLANGE_JOINT, POINT_FRAME, POINT_JOINT, joint_origins, table_urdf_text

Array = npt.NDArray[np.float64]

_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
STANDARD_GRAVITY = 9.80665  # [m/s^2]


def _batch(q: npt.ArrayLike, nq: int) -> Array:
    """Joint values as shape (N, nq), with a clear error on the wrong size."""
    q = np.asarray(q, dtype=float)
    if q.ndim == 1:
        q = q[None, :]
    if q.ndim != 2 or q.shape[1] != nq:
        raise ValueError(f"expected joint values of shape (N, {nq}), got {q.shape}")
    return q


class Robot:
    """A serial robot in Pinocchio.

    Attributes:
        model: The Pinocchio model (do not change it while the robot is in use).
        data: Pinocchio data for ``model``.
    """

    def __init__(self, model: pin.Model) -> None:
        self.model = model
        self.data = model.createData()

    @classmethod
    def from_urdf(cls, path: str | Path) -> Robot:
        """Load a URDF file (meshes are not needed).

        Raises:
            InputError: as :meth:`from_urdf_string`, naming the file.
        """
        path = Path(path)
        if not path.is_file():
            raise InputError("URDF file not found", path=path)
        return cls.from_urdf_string(read_text(path), source=str(path))

    @classmethod
    def from_urdf_string(cls, xml: str, source: str = "<string>") -> Robot:
        """Build from URDF XML text.

        The text is parsed strictly and checked to be a tree with finite joint
        origins and axes (:func:`mdhcal.model._urdf_tree.read_urdf_xml`) before
        Pinocchio reads it.

        Raises:
            InputError: for XML that is not well-formed or a robot that is not a tree.
            ModelError: when Pinocchio cannot build the model.
        """
        read_urdf_xml(xml.encode("utf-8"), source)
        try:
            model = pin.buildModelFromXML(xml)
        except (RuntimeError, ValueError) as err:
            raise ModelError(f"{source}: Pinocchio cannot build the model: {err}") from err
        return cls(model)

    # --- model facts ------------------------------------------------------

    @property
    def nq(self) -> int:
        return int(self.model.nq)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the moving joints, in the order of q."""
        return tuple(self.model.names[1:])

    @cached_property  # the joints' kinds are the model's (placements change, kinds do not)
    def batched(self) -> bool:
        """Whether many configurations are taken at once with numpy (every joint a one-axis joint), not one at a
        time through Pinocchio's loop and this robot's one ``pin.Data`` (which two threads cannot share)."""
        return batch_kinematics.one_axis_joints(self.model)

    @property
    def lower_limits(self) -> Array:
        return np.array(self.model.lowerPositionLimit, dtype=float)

    @property
    def upper_limits(self) -> Array:
        return np.array(self.model.upperPositionLimit, dtype=float)

    def frame_id(self, frame: str) -> int:
        """Pinocchio id of a frame, or a ModelError listing the known frames."""
        if not self.model.existFrame(frame):
            names = ", ".join(f.name for f in self.model.frames)
            raise ModelError(f"model has no frame '{clipped(frame)}' (frames: {names})")
        return int(self.model.getFrameId(frame))

    def joint_id(self, joint: str) -> int:
        if not self.model.existJointName(joint):
            raise ModelError(f"model has no joint '{clipped(joint)}' (joints: {', '.join(self.joint_names)})")
        return int(self.model.getJointId(joint))

    def configurations(self, joints: npt.ArrayLike, names: Sequence[str]) -> Array:
        """Full configurations (M, nq): the named joints set to ``joints`` (M, len(names)) [rad, m], the others neutral.

        Raises:
            ModelError: for a name that is not one of the model's joints.
        """
        joints = np.atleast_2d(np.asarray(joints, dtype=float))
        out = np.tile(pin.neutral(self.model), (len(joints), 1))
        for k, name in enumerate(names):
            out[:, self.model.joints[self.joint_id(name)].idx_q] = joints[:, k]
        return out

    def joint_axes(self, q: npt.ArrayLike) -> Array:
        """Unit axis of every joint in the base frame, shape (M, nv, 3), from Pinocchio's joint Jacobians."""
        qs = _batch(q, self.nq)
        data = self.model.createData()
        out = np.empty((len(qs), self.model.nv, 3))
        for k, qk in enumerate(qs):
            jac = pin.computeJointJacobians(self.model, data, qk)  # (6, nv), world frame: linear, then angular
            angular = np.linalg.norm(jac[3:], axis=0) > 0.5
            axis = np.where(angular, jac[3:], jac[:3])
            out[k] = (axis / np.linalg.norm(axis, axis=0)).T
        return out

    # --- forward kinematics -----------------------------------------------

    def frame_placements(self, q: npt.ArrayLike, frame: str) -> Array:
        """Placement of ``frame`` in the base for each configuration.

        Args:
            q: Joint values [rad or m], shape (nq,) or (N, nq).
            frame: Frame name.

        Returns:
            Homogeneous transforms, shape (N, 4, 4).
        """
        fid = self.frame_id(frame)
        qs = _batch(q, self.nq)
        batched = batch_kinematics.frame_placements(self.model, qs, fid)  # all at once: one-axis joints
        if batched is not None:
            return batched
        out = np.empty((len(qs), 4, 4))
        for k, qk in enumerate(qs):
            pin.forwardKinematics(self.model, self.data, qk)
            out[k] = pin.updateFramePlacement(self.model, self.data, fid).homogeneous
        return out

    def frame_placement(self, q: npt.ArrayLike, frame: str) -> Array:
        """Placement of ``frame`` in the base at one configuration, shape (4, 4)."""
        return self.frame_placements(q, frame)[0]

    def point_positions(self, q: npt.ArrayLike, frame: str, offset: Sequence[float] = (0.0, 0.0, 0.0)) -> Array:
        """Base-frame position of a point fixed in ``frame``.

        Args:
            q: shape (nq,) or (N, nq).
            frame: Frame that carries the point.
            offset: Point in that frame [m], shape (3,).

        Returns:
            Positions [m], shape (N, 3).
        """
        placements = self.frame_placements(q, frame)
        return placements[:, :3, 3] + placements[:, :3, :3] @ np.asarray(offset, dtype=float)

    def joint_placements(self, q: npt.ArrayLike) -> Array:
        """Placement of every moving joint's frame (after its motion), shape (N, njoints, 4, 4)."""
        qs = _batch(q, self.nq)
        batched = batch_kinematics.joint_placements(self.model, qs)  # all at once: one-axis joints
        if batched is not None:
            return batched
        n = self.model.njoints - 1
        out = np.empty((len(qs), n, 4, 4))
        for k, qk in enumerate(qs):
            pin.forwardKinematics(self.model, self.data, qk)
            for j in range(n):
                out[k, j] = self.data.oMi[j + 1].homogeneous
        return out

    def joint_frames(self, q: npt.ArrayLike, last_only: bool = False) -> tuple[Array, Array]:
        """:meth:`joint_placements` component-major: rotations (njoints, 3, 3, N) and origins [m] (njoints, 3, N);
        with ``last_only`` the last joint's alone (first axis of size 1)."""
        qs = _batch(q, self.nq)
        batched = batch_kinematics.joint_frames(self.model, qs, last_only)  # all at once: one-axis joints
        if batched is not None:
            return batched
        placements = self.joint_placements(qs)[:, -1:] if last_only else self.joint_placements(qs)
        return np.moveaxis(placements[:, :, :3, :3], 0, -1).copy(), np.moveaxis(placements[:, :, :3, 3], 0, -1).copy()

    # --- Jacobians --------------------------------------------------------

    def frame_jacobians(self, q: npt.ArrayLike, frame: str) -> Array:
        """Frame Jacobians in LOCAL_WORLD_ALIGNED (linear rows first), shape (N, 6, nv).

        Rows 0-2 map joint velocities to the frame origin's velocity in base
        axes, rows 3-5 to the angular velocity in base axes.
        """
        fid = self.frame_id(frame)
        qs = _batch(q, self.nq)
        out = np.empty((len(qs), 6, self.model.nv))
        for k, qk in enumerate(qs):
            out[k] = pin.computeFrameJacobian(self.model, self.data, qk, fid, _WORLD_ALIGNED)
        return out

    def frame_placements_and_jacobians(self, q: npt.ArrayLike, frame: str) -> tuple[Array, Array]:
        """:meth:`frame_placements` and :meth:`frame_jacobians` together, shapes (N, 4, 4) and (N, 6, nv).

        All configurations at once for one-axis joints (one forward pass serves both), else Pinocchio's.
        """
        fid = self.frame_id(frame)
        qs = _batch(q, self.nq)
        batched = batch_kinematics.frame_placements_and_jacobians(self.model, qs, fid)
        return batched if batched is not None else (self.frame_placements(qs, frame), self.frame_jacobians(qs, frame))

    def frame_jacobian(self, q: npt.ArrayLike, frame: str) -> Array:
        """Frame Jacobian at one configuration, shape (6, nv)."""
        return self.frame_jacobians(q, frame)[0]

    def point_jacobians(self, q: npt.ArrayLike, frame: str, offset: Sequence[float] = (0.0, 0.0, 0.0)) -> Array:
        """d(point position)/dq of a point fixed in ``frame``, base axes, shape (N, 3, nv)."""
        qs = _batch(q, self.nq)
        jac = self.frame_jacobians(qs, frame)
        placements = self.frame_placements(qs, frame)
        lever = placements[:, :3, :3] @ np.asarray(offset, dtype=float)  # (N, 3)
        # v_p = v_o + w x r = v_o - r x w
        return jac[:, :3, :] - np.cross(lever[:, :, None], jac[:, 3:, :], axis=1)

    # --- gravity ----------------------------------------------------------

    def gravity_torques(
        self,
        q: npt.ArrayLike,
        payload_kg: npt.ArrayLike = 0.0,
        payload_frame: str | None = None,
        payload_com: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> Array:
        """Joint torques that hold the arm and a payload against gravity.

        ``computeGeneralizedGravity`` with the URDF inertias, plus a point-mass
        payload at ``payload_com`` in ``payload_frame``: tau += J_p^T (m g).

        Args:
            q: shape (nq,) or (N, nq).
            payload_kg: Payload mass [kg], scalar or shape (N,).
            payload_frame: Frame that carries the payload (needed if a payload is given).
            payload_com: Payload centre of mass in that frame [m], shape (3,).

        Returns:
            Torques [N m] (forces [N] for prismatic joints), shape (N, nv).
        """
        qs = _batch(q, self.nq)
        masses = np.broadcast_to(np.asarray(payload_kg, dtype=float), (len(qs),))
        out = np.empty((len(qs), self.model.nv))
        for k, qk in enumerate(qs):
            out[k] = pin.computeGeneralizedGravity(self.model, self.data, qk)
        if np.any(masses != 0.0):
            if payload_frame is None:
                raise ValueError("a payload needs payload_frame")
            jac = self.point_jacobians(qs, payload_frame, payload_com)  # (N, 3, nv)
            weight = -np.asarray(self.model.gravity.linear)  # m g points up, as a holding force
            out += masses[:, None] * np.einsum("kij,i->kj", jac, weight)
        return out


class MdhRobot(Robot):
    """A robot built from an MD-H table: the calibration layer.

    The URDF is :func:`mdhcal.model.urdf_layout.table_urdf_text`; :meth:`with_table`
    maps another table (e.g. nominal plus identified errors) onto the joint
    origins of a copy of the Pinocchio model. Joints may be revolute or
    prismatic; the table's ``base`` is the first joint's placement and its
    ``tool`` is inside the flange placement, so the flange frame is the tip and
    the base frame is the URDF root (``base_link``).

    Attributes:
        table: The MD-H table the joint placements currently hold.
        target_offset: The measured point (``smr``) in the flange frame [m], read-only, shape (3,).
    """

    def __init__(self, model: pin.Model, table: MdhTable, target_offset: Sequence[float]) -> None:
        super().__init__(model)
        self.table = table
        offset = np.array(target_offset, dtype=float).reshape(3)
        offset.setflags(write=False)
        self.target_offset = offset
        self._joint_ids = [self.joint_id(name) for name in table.joint_names]
        if self._joint_ids != list(range(1, table.n_joints + 1)) or self.nq != table.n_joints:
            raise ModelError("the MD-H joints must be the model's joints, in chain order")
        for jid, link in zip(self._joint_ids, table.links, strict=True):
            kind = self.model.joints[jid].shortname()  # JointModelRZ, JointModelPZ, ...
            if kind.startswith("JointModelP") != link.is_prismatic:
                raise ModelError(
                    f"joint '{clipped(link.joint_name)}' is {kind} in the model but {link.joint_type} in the table"
                )
        self._tool_frames = self._frames_after_flange()

    @classmethod
    def from_table(cls, table: MdhTable, target_offset: Sequence[float] = (0.0, 0.0, 0.0)) -> MdhRobot:
        """Generate the URDF of ``table`` and load it into Pinocchio.

        Pinocchio gives a URDF ``continuous`` joint two coordinates (cos, sin);
        here every joint has one, so a continuous joint is built as a revolute
        one (Pinocchio's own limits are not used).
        """
        one_angle = replace(
            table,
            links=tuple(
                replace(link, q_min=-np.pi, q_max=np.pi) if link.is_continuous else link for link in table.links
            ),
        )
        xml = table_urdf_text(one_angle, target_offset)
        model = pin.buildModelFromXML(xml)
        return cls(model, table, target_offset)

    def _frames_after_flange(self) -> dict[int, pin.SE3]:
        """Frames at or after the flange joint, with their placement relative to it."""
        flange_joint_frame = self.frame_id(FLANGE_JOINT)
        reference = self.model.frames[flange_joint_frame].placement
        tool = {}
        for fid, frame in enumerate(self.model.frames):
            ancestor = fid
            while ancestor != 0 and ancestor != flange_joint_frame:
                ancestor = self.model.frames[ancestor].parentFrame
            if ancestor == flange_joint_frame:
                tool[fid] = reference.actInv(frame.placement)
        return tool

    def with_table(self, table: MdhTable) -> MdhRobot:
        """A copy whose joint placements are those of ``table`` (same joints and names)."""
        robot = MdhRobot(pin.Model(self.model), self.table, self.target_offset)
        robot.assign_table(table)
        return robot

    def assign_table(self, table: MdhTable) -> None:
        """Put ``table`` into this robot's joint placements, in place.

        Every MD-H parameter, ``base`` and ``tool`` included, may change; the
        joint names and types may not. For solvers that own a private working copy (from :meth:`with_table`);
        everyone else should use :meth:`with_table`.
        """
        if table.joint_names != self.table.joint_names:
            raise ModelError(f"table joints {table.joint_names} differ from {self.table.joint_names}")
        if table.joint_types != self.table.joint_types:
            raise ModelError(f"table joint types {table.joint_types} differ from {self.table.joint_types}")
        origins = joint_origins(table)
        for jid, name in zip(self._joint_ids, table.joint_names, strict=True):
            self.model.jointPlacements[jid] = pin.SE3(origins[name])
        flange = pin.SE3(origins[FLANGE_JOINT])
        for fid, relative in self._tool_frames.items():
            self.model.frames[fid].placement = flange * relative
        self.table = table

    def with_target_offset(self, target_offset: Sequence[float]) -> MdhRobot:
        """A copy with the measured point at ``target_offset`` [m] in the flange frame."""
        model = pin.Model(self.model)
        flange = model.frames[self.frame_id(FLANGE_JOINT)].placement
        point = flange * pin.SE3(np.eye(3), np.asarray(target_offset, dtype=float).reshape(3))
        for name in (POINT_JOINT, POINT_FRAME):
            model.frames[self.frame_id(name)].placement = point
        return MdhRobot(model, self.table, target_offset)

    def flange_poses(self, q: npt.ArrayLike) -> Array:
        """Flange placement in the base, shape (N, 4, 4)."""
        return self.frame_placements(q, FLANGE_FRAME)

    def measured_points(self, q: npt.ArrayLike) -> Array:
        """Position of the measured point (target sphere) in the base [m], shape (N, 3)."""
        return self.point_positions(q, FLANGE_FRAME, self.target_offset)
