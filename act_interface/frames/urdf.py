"""The URDF as the ROS graph sees it: its joints, and the description the node publishes.

The robot configs' URDFs are written for the simulation and the kinematics (no ``<mimic>``,
which PyBullet ignores).  The description published on ``robot_description`` is the same model
with three changes, so that a viewer needs no setting and no other file:

- every link name carries the arm's frame prefix (``arm1/link2``): the TF frames are the link
  names as they stand in the description (Foxglove applies no prefix of its own; RViz's
  RobotModel needs none either); joint names stay as they are (``J1``...), the names of
  ``joint_states``;
- the ROS-Industrial frames ``base`` (on ``base_link``) and ``tool0`` (on the flange) are added
  as links on fixed joints ``base_link-base`` and ``flange-tool0``;
- the gripper's mirrored finger becomes a ``<mimic>`` of the gripper axis (the simulation drives
  it to the same value), so ``joint_states`` carries one gripper joint, as before.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

from act_interface.errors import ActValueError

__all__ = ['MOVABLE_TYPES', 'UrdfJoint', 'parse_joints', 'parse_links', 'published_description']

MOVABLE_TYPES = ('revolute', 'continuous', 'prismatic')
#: The fixed joints the published description adds: (joint name, parent role, child frame).
ADDED_JOINTS = (('base_link-base', 'base_link', 'base'), ('flange-tool0', 'flange', 'tool0'))


@dataclass(frozen=True)
class UrdfJoint:
    """One URDF joint (SI: m, rad); ``mimic`` is ``(joint, multiplier, offset)`` or ``None``."""

    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    mimic: tuple[str, float, float] | None = None

    @property
    def movable(self) -> bool:
        return self.type in MOVABLE_TYPES


def _floats(text: str | None, default: tuple, what: str) -> tuple:
    if text is None:
        return default
    try:
        values = tuple(float(v) for v in text.split())
    except ValueError:
        raise ActValueError(f'URDF: {what} {text!r} is not {len(default)} numbers') from None
    if len(values) != len(default):
        raise ActValueError(f'URDF: {what} {text!r} is not {len(default)} numbers')
    return values


def _root(text: str) -> ET.Element:
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ActValueError(f'URDF: not well-formed XML: {exc}') from None
    if root.tag != 'robot':
        raise ActValueError(f'URDF: the root element is <{root.tag}>, not <robot>')
    return root


def parse_links(text: str) -> list[str]:
    """The link names of a URDF, in file order."""
    return [el.get('name', '') for el in _root(text).findall('link')]


def parse_joints(text: str) -> list[UrdfJoint]:
    """The joints of a URDF, in file order.

    :raises ActValueError: malformed XML or a joint without name, type, parent or child.
    """
    joints = []
    for el in _root(text).findall('joint'):
        name, kind = el.get('name'), el.get('type')
        parent, child = el.find('parent'), el.find('child')
        if not name or not kind or parent is None or child is None:
            raise ActValueError(f'URDF: joint {name!r} lacks a name, type, parent or child')
        origin = el.find('origin')
        axis = el.find('axis')
        mimic = el.find('mimic')
        joints.append(UrdfJoint(
            name=name, type=kind, parent=parent.get('link', ''), child=child.get('link', ''),
            xyz=_floats(None if origin is None else origin.get('xyz'), (0.0, 0.0, 0.0),
                        f'joint {name} origin xyz'),
            rpy=_floats(None if origin is None else origin.get('rpy'), (0.0, 0.0, 0.0),
                        f'joint {name} origin rpy'),
            axis=_floats(None if axis is None else axis.get('xyz'), (1.0, 0.0, 0.0),
                         f'joint {name} axis'),
            mimic=None if mimic is None else (
                mimic.get('joint', ''), float(mimic.get('multiplier', '1')),
                float(mimic.get('offset', '0')))))
    return joints


def published_description(text: str, prefix: str, base_link: str, flange: str,
                          mimics: dict[str, str]) -> str:
    """The URDF published on ``robot_description`` (see the module's docstring).

    :param text: the robot config's URDF.
    :param prefix: the frame prefix (checked by the caller).
    :param base_link: the link ``base`` is fixed to; ``flange``: the link ``tool0`` is fixed to.
    :param mimics: ``{mimic joint: joint it follows}`` (the gripper's mirrored fingers).
    :raises ActValueError: the URDF already has a ``base`` or ``tool0`` link, or lacks a link
        or joint named here.
    """
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    try:
        root = ET.fromstring(text, parser=parser)
    except ET.ParseError as exc:
        raise ActValueError(f'URDF: not well-formed XML: {exc}') from None
    links = {el.get('name') for el in root.findall('link')}
    for _, _, added in ADDED_JOINTS:
        if added in links:
            raise ActValueError(f'URDF: it already has a link {added!r}; the node adds that '
                                f'frame itself: rename the link in the URDF')
    for needed in (base_link, flange):
        if needed not in links:
            raise ActValueError(f'URDF: no link {needed!r}')
    joints = {el.get('name'): el for el in root.findall('joint')}
    for mimic, leader in mimics.items():
        if mimic not in joints or leader not in joints:
            raise ActValueError(f'URDF: no joint {mimic!r} or {leader!r} (gripper joints)')
        if joints[mimic].find('mimic') is None:
            ET.SubElement(joints[mimic], 'mimic', joint=leader, multiplier='1', offset='0')
    for el in root.findall('link'):
        el.set('name', prefix + el.get('name'))
    for el in root.findall('joint'):
        for tag in ('parent', 'child'):
            sub = el.find(tag)
            sub.set('link', prefix + sub.get('link'))
    for joint_name, role, added in ADDED_JOINTS:
        parent = base_link if role == 'base_link' else flange
        ET.SubElement(root, 'link', name=prefix + added)
        j = ET.SubElement(root, 'joint', name=joint_name, type='fixed')
        ET.SubElement(j, 'parent', link=prefix + parent)
        ET.SubElement(j, 'child', link=prefix + added)
        ET.SubElement(j, 'origin', xyz='0 0 0', rpy='0 0 0')
    note = (f' Published by act_interface: link names prefixed {prefix!r}, ROS-Industrial '
            f'frames base and tool0 added, the mirrored gripper finger a mimic joint. ')
    root.insert(0, ET.Comment(note))
    ET.indent(root, space='  ')
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding='unicode') + '\n'
