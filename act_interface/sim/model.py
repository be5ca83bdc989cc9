"""The arm in the physics: the URDF loaded into a world and what it is made of (links, joints,
the config's joints and fingers, mimic joints), checked against the robot config."""

from __future__ import annotations

import pathlib

import numpy as np
import pybullet as pb

from act_interface import errors, units
from act_interface.robot.urdf import parse_urdf
from act_interface.sim.world import pose_matrix

__all__ = ['RobotModel', 'load_robot']

# Bullet joint type of each config joint kind.
_BULLET_JOINT_TYPE = {units.REVOLUTE: pb.JOINT_REVOLUTE, units.PRISMATIC: pb.JOINT_PRISMATIC}


class RobotModel:
    """The loaded URDF body: Bullet indices of its links and joints.

    Bullet numbers a joint and its child link alike (``-1`` = the base link).

    :ivar body: Bullet body id of the arm.
    :ivar num_links: links besides the base (= joints).
    :ivar link_name: ``index -> URDF link name`` (``-1``: the base).
    :ivar link_index: ``URDF link name -> index``.
    :ivar parent: ``index -> parent link index`` (``None`` for the base).
    :ivar joint_type: ``index -> Bullet joint type``.
    :ivar arm_joints: indices of the config's joints, in command order.
    :ivar fingers: indices of the gripper's finger joints, in ``cfg.gripper.joints`` order.
    :ivar finger_mult: per finger, the factor from the gripper axis (finger 0) to its joint.
    :ivar finger_offset: per finger, the offset of that mapping (URDF ``<mimic>``).
    """

    def __init__(self, client: int, body: int):
        self.client = client
        self.body = body
        self.num_links = 0
        self.link_name: dict[int, str] = {}
        self.link_index: dict[str, int] = {}
        self.parent: dict[int, int | None] = {}
        self.joint_type: dict[int, int] = {}
        self.arm_joints: list[int] = []
        self.fingers: list[int] = []
        self.finger_mult = np.ones(0)
        self.finger_offset = np.zeros(0)

    @property
    def links(self) -> list[int]:
        """Every link index, the base (-1) first."""
        return [-1] + list(range(self.num_links))

    @property
    def movable_joints(self) -> list[int]:
        return [j for j in range(self.num_links) if self.joint_type[j] != pb.JOINT_FIXED]

    @property
    def link_names(self) -> list[str]:
        return [self.link_name[k] for k in sorted(self.link_name)]

    def link(self, name: str) -> int:
        """Index of a URDF link; :class:`~act_interface.errors.ActValueError` if unknown."""
        if name not in self.link_index:
            raise errors.ActValueError(f'no link {name!r} (links: {", ".join(self.link_names)})')
        return self.link_index[name]

    def link_in_world(self, name: str) -> np.ndarray:
        """Pose of a URDF link frame (4x4) in the world = the arm's base frame, measured."""
        k = self.link(name)
        if k == -1:
            pos, quat = pb.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        else:
            ls = pb.getLinkState(self.body, k, computeForwardKinematics=True,
                                 physicsClientId=self.client)
            pos, quat = ls[4], ls[5]
        return pose_matrix(pos, quat)

    def link_aabb(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounds (lower, upper corner, m, world frame) of a link's collision
        shapes (Bullet's, so they include its small collision margin)."""
        lo, hi = pb.getAABB(self.body, self.link(name), physicsClientId=self.client)
        return np.array(lo), np.array(hi)


def load_robot(client: int, cfg) -> RobotModel:
    """Load ``cfg.urdf_path`` (fixed base at the world origin, self collision on) and read it.

    :raises errors.ConfigError: the URDF is missing or unreadable, or does not match the config
        (base link, joint names and kinds, finger joints).
    """
    src = str(getattr(cfg, 'source', cfg.name))
    urdf = pathlib.Path(cfg.urdf_path)
    if not urdf.is_file():
        raise errors.ConfigError(src, 'urdf', str(urdf), 'URDF file not found')
    # Implicit cylinders: PyBullet's hulls of them were ~1.5 mm off the exact geometry.
    flags = (pb.URDF_USE_SELF_COLLISION | pb.URDF_USE_INERTIA_FROM_FILE
             | pb.URDF_MAINTAIN_LINK_ORDER | pb.URDF_USE_IMPLICIT_CYLINDER)
    try:
        body = pb.loadURDF(str(urdf), [0, 0, 0], [0, 0, 0, 1], useFixedBase=True,
                           flags=flags, physicsClientId=client)
    except pb.error:
        body = -1
    if body < 0:
        raise errors.ConfigError(src, 'urdf', str(urdf), 'PyBullet could not load the URDF')
    model = RobotModel(client, body)
    joint_index = _read_links(model)
    if cfg.base_link != model.link_name[-1]:
        raise errors.ConfigError(src, 'base_link', cfg.base_link,
                                 f'the URDF root link is {model.link_name[-1]!r}')
    for i, js in enumerate(cfg.joints):
        if js.name not in joint_index:
            raise errors.ConfigError(src, f'joints[{i}].name', js.name,
                                     f'no such joint in {urdf.name} (joints: '
                                     f'{", ".join(sorted(joint_index))})')
        j = joint_index[js.name]
        if model.joint_type[j] != _BULLET_JOINT_TYPE[js.kind]:
            raise errors.ConfigError(src, f'joints[{i}].kind', js.kind,
                                     f'the URDF joint {js.name} is of another type')
        model.arm_joints.append(j)
    if cfg.gripper is not None:
        _read_fingers(model, cfg.gripper.joints, joint_index, urdf, src)
    return model


def _read_links(model: RobotModel) -> dict[str, int]:
    """Fill the link and joint tables from Bullet; returns ``joint name -> index``."""
    pc, r = model.client, model.body
    model.num_links = pb.getNumJoints(r, physicsClientId=pc)
    base_name = pb.getBodyInfo(r, physicsClientId=pc)[0].decode()
    model.link_name = {-1: base_name}
    model.link_index = {base_name: -1}
    model.parent = {-1: None}
    joint_index = {}
    for j in range(model.num_links):
        info = pb.getJointInfo(r, j, physicsClientId=pc)
        name, jtype, link, parent = info[1].decode(), info[2], info[12].decode(), info[16]
        joint_index[name] = j
        model.joint_type[j] = jtype
        model.link_name[j] = link
        model.link_index[link] = j
        model.parent[j] = parent
    return joint_index


def _read_fingers(model: RobotModel, names, joint_index: dict[str, int], urdf: pathlib.Path,
                  src: str) -> None:
    """Finger joints; a finger that mimics finger 0 follows it through its multiplier and
    offset (the others get the same value)."""
    # PyBullet ignores <mimic>: the mirrored finger follows finger 0 by the URDF's rule
    mimic = parse_urdf(urdf.read_text(), urdf.name, urdf).mimics
    mult, off = [], []
    for k, name in enumerate(names):
        if name not in joint_index:
            raise errors.ConfigError(src, f'gripper.joints[{k}]', name,
                                     f'no such joint in {urdf.name}')
        model.fingers.append(joint_index[name])
        rule = mimic.get(name)
        follows = k > 0 and rule is not None and rule.leader == names[0]
        mult.append(rule.multiplier if follows else 1.0)
        off.append(rule.offset if follows else 0.0)
    model.finger_mult = np.array(mult)
    model.finger_offset = np.array(off)
