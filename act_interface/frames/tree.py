"""The TF tree of one arm: static transforms (fixed joints, ACT offsets) and moving ones.

The tree (every frame id with the arm's prefix; link names those of the published
description, :mod:`~act_interface.frames.description`)::

    [world_frame] -> base_link -> (URDF joints) ... -> flange_plate -> gripper_body -> fingers
                     base_link -> base -> robot     (robot = base after setBaseOffset)
                     base_link -> base_link_inertia
                                  flange_plate -> flange -> tool0   (tool0 = the ACT flange)
                                                  flange -> tcp     (the ACT control point)

Static: every fixed joint of the description, ``base -> robot`` (the base offset),
``flange -> tcp`` (the control point offset, composed with ``tool0`` in ``flange``) and, with a
world frame, ``world -> base_link``.  Moving: every movable joint, from the measured joint
values (a mimic joint from the joint it follows), computed in plain floats (it runs in the
control loop).  It is what robot_state_publisher with ``frame_prefix`` publishes from
``robot_description`` and ``joint_states``, plus the ACT frames and the world placement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from act_interface import geometry
from act_interface.errors import ActValueError
from act_interface.frames.description import ros_description
from act_interface.frames.names import FrameNameError, FrameNames
from act_interface.robot.urdf import UrdfJoint, parse_urdf

__all__ = ['FrameTree', 'Transform']

_IDENTITY_QUAT = (0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class Transform:
    """``child`` in ``parent``: translation (m) and unit quaternion ``(x, y, z, w)``."""

    parent: str
    child: str
    xyz: tuple[float, float, float]
    quat: tuple[float, float, float, float]

    @classmethod
    def of_matrix(cls, parent: str, child: str, T) -> Transform:
        T = np.asarray(T, dtype=float)
        return cls(parent, child, tuple(float(v) for v in T[:3, 3]),
                   geometry.matrix_to_quat(T[:3, :3]))


def _qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)


@dataclass(frozen=True)
class _Moving:
    """What a movable joint needs each cycle: its origin, axis and the source of its value."""

    parent: str
    child: str
    xyz: tuple
    quat: tuple
    axis: tuple            # unit axis in the joint frame
    axis_in_parent: tuple  # the origin's rotation applied to it (prismatic joints)
    revolute: bool
    source: str            # the joint whose value drives it (itself unless a mimic)
    multiplier: float = 1.0
    offset: float = 0.0


class FrameTree:
    """The frames of one arm.

    :param cfg: the :class:`~act_interface.robot.RobotConfig`.
    :param prefix: the frame prefix (checked).
    :param world_frame: the parent of ``base_link`` (``''``: none, ``base_link`` is a root).
    :param base_link_in_world: ``[x, y, z, roll, pitch, yaw]`` (m, rad) of ``base_link`` in it.
    :raises FrameNameError: an unusable prefix.  :raises ActValueError: a URDF joint the node
        cannot drive (movable, neither an arm joint, the gripper axis nor a mimic).
    """

    def __init__(self, cfg, prefix: str = '', world_frame: str = '',
                 base_link_in_world=(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)):
        gripper = tuple(cfg.gripper.joints) if cfg.gripper is not None else ()
        mimics = {j: gripper[0] for j in gripper[1:]}
        model = ros_description(cfg.urdf_path.read_text(), cfg.base_link, cfg.flange_link,
                                mimics)
        #: The URDF published on ``robot_description`` (no prefix).
        self.description = model.text
        self.names = FrameNames(prefix, model.root)
        self.world_frame = world_frame
        self._world = np.asarray(base_link_in_world, dtype=float)
        # The ACT offsets are relative to the ACT base and flange links; TF hangs robot on
        # base and tcp on flange (REP 199: tool frames are children of flange).
        self._act_base_in_base = geometry.inv_transform(model.base_in_act_base)
        self._act_flange_in_flange = geometry.inv_transform(model.flange_in_act_flange)
        #: The joints of the description (link names without prefix).
        self.joints: list[UrdfJoint] = list(parse_urdf(self.description).joints.values())
        own = {prefix + j.child for j in self.joints} | {self.names.base_link, self.names.robot,
                                                         self.names.tcp}
        if world_frame in own:
            raise FrameNameError('world_frame', world_frame, [
                'it is a frame of this arm (the tree would loop): name the cell\'s frame, '
                "e.g. 'world'"])
        #: The joints whose values come from the robot: the arm's, then the gripper axis.
        self.driven = [j.name for j in cfg.joints] + list(gripper[:1])
        self._moving = [self._moving_of(j) for j in self.joints if j.movable]

    def _moving_of(self, j: UrdfJoint) -> _Moving:
        if j.name in self.driven:
            source, mult, off = j.name, 1.0, 0.0
        elif j.mimic is not None and j.mimic[0] in self.driven:
            source, mult, off = j.mimic
        else:
            raise ActValueError(f'URDF joint {j.name!r} ({j.type}) is neither an arm joint, '
                                f'the gripper axis nor a mimic of one: nothing drives it '
                                f'(make it fixed, or a <mimic> of a driven joint)')
        R = geometry.rpy_to_matrix(*j.rpy)
        a = np.asarray(j.axis, dtype=float)
        a = a / np.linalg.norm(a)
        return _Moving(self.names.link(j.parent), self.names.link(j.child), j.xyz,
                       geometry.matrix_to_quat(R),
                       tuple(float(v) for v in a), tuple(float(v) for v in R @ a),
                       j.type != 'prismatic', source, mult, off)

    # ------------------------------------------------------------------ static -------------

    def static_transforms(self, robot_in_base, tcp_in_flange) -> list[Transform]:
        """Every static transform, the ACT offsets (4x4, SI; relative to the ACT base and
        flange links) as they are set now."""
        n = self.names
        out = []
        if self.world_frame:
            x, y, z, roll, pitch, yaw = (float(v) for v in self._world)
            out.append(Transform(self.world_frame, n.base_link, (x, y, z),
                                 geometry.matrix_to_quat(geometry.rpy_to_matrix(roll, pitch,
                                                                                yaw))))
        for j in self.joints:
            if j.type == 'fixed':
                out.append(Transform(n.link(j.parent), n.link(j.child), j.xyz,
                                     geometry.matrix_to_quat(geometry.rpy_to_matrix(*j.rpy))))
        out.append(Transform.of_matrix(n.base, n.robot, self._act_base_in_base @ robot_in_base))
        out.append(Transform.of_matrix(n.flange, n.tcp,
                                       self._act_flange_in_flange @ tcp_in_flange))
        return out

    # ------------------------------------------------------------------ moving -------------

    def joint_values(self, q, gripper_q) -> dict[str, float]:
        """``{driven joint: value}`` from the arm's joint values and the gripper's (m)."""
        values = dict(zip(self.driven, (float(v) for v in q)))
        if len(self.driven) > len(q):
            values[self.driven[-1]] = float(gripper_q[0]) if len(gripper_q) else 0.0
        return values

    def moving_transforms(self, values: dict[str, float]) -> list[Transform]:
        """The transform of every movable joint at ``values`` (:meth:`joint_values`)."""
        out = []
        for m in self._moving:
            v = values[m.source] * m.multiplier + m.offset
            if m.revolute:
                s = math.sin(0.5 * v)
                turn = (m.axis[0] * s, m.axis[1] * s, m.axis[2] * s, math.cos(0.5 * v))
                out.append(Transform(m.parent, m.child, m.xyz, _qmul(m.quat, turn)))
            else:
                a = m.axis_in_parent
                out.append(Transform(m.parent, m.child, (m.xyz[0] + v * a[0],
                                                         m.xyz[1] + v * a[1],
                                                         m.xyz[2] + v * a[2]), m.quat))
        return out
