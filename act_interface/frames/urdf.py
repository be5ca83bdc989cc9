"""The URDF as the frames code reads it: links, joints, the root and rigid (fixed) poses.

Parsing only (SI: m, rad); the description the node publishes is built by
:mod:`act_interface.frames.description`.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from act_interface import geometry
from act_interface.errors import ActValueError

__all__ = ['MOVABLE_TYPES', 'UrdfJoint', 'fixed_pose', 'joint_origin', 'parse_joints',
           'parse_links', 'root_link']

MOVABLE_TYPES = ('revolute', 'continuous', 'prismatic')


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


def joint_origin(joint: UrdfJoint) -> np.ndarray:
    """The 4x4 of a joint's ``<origin>`` (the child frame in the parent at joint value 0)."""
    return geometry.transform(geometry.rpy_to_matrix(*joint.rpy), joint.xyz)


def root_link(links: list[str], joints: list[UrdfJoint]) -> str:
    """The one link that is no joint's child.

    :raises ActValueError: none or several (a URDF is one tree).
    """
    children = {j.child for j in joints}
    roots = [name for name in links if name not in children]
    if len(roots) != 1:
        raise ActValueError(f'URDF: {len(roots)} root links ({", ".join(roots) or "none"}); a '
                            f'URDF is one tree with one root: join them with a fixed joint')
    return roots[0]


def _rigid_root(link: str, by_child: dict[str, UrdfJoint]) -> tuple[str, np.ndarray]:
    """(the top of ``link``'s rigid group, ``link``'s pose in it) up the fixed joints."""
    pose = np.eye(4)
    while link in by_child and by_child[link].type == 'fixed':
        joint = by_child[link]
        pose = joint_origin(joint) @ pose
        link = joint.parent
    return link, pose


def fixed_pose(joints: list[UrdfJoint], frame: str, link: str) -> np.ndarray | None:
    """The pose (4x4) of ``link`` in ``frame`` when fixed joints alone join them, else ``None``
    (a movable joint between them, or not one tree)."""
    by_child = {j.child: j for j in joints}
    top_a, frame_in_top = _rigid_root(frame, by_child)
    top_b, link_in_top = _rigid_root(link, by_child)
    if top_a != top_b:
        return None
    return geometry.inv_transform(frame_in_top) @ link_in_top
