"""The URDF the node publishes on ``robot_description``: REP 199 frames, no prefix.

The robot config names two links of its URDF: ``frames.base_link``, the ACT arm base frame
(the frame the kinematics and the ACT Cartesian values are in), and ``frames.flange_link``, the
ACT flange frame (z out of the flange, the frame the control point offset is relative to).
From them the published description gets, by one rule for every URDF (the shipped models and
third-party ones alike), what the URDF lacks and nothing it has:

- ``<root>_inertia``: when the URDF root link carries an ``<inertial>`` (KDL, hence
  robot_state_publisher and MoveIt, warn and drop it), the inertial moves to this new link on a
  fixed joint ``<root>-<root>_inertia`` (identity), as UR's ``base_link_inertia``; geometry stays;
- ``base`` (REP 199: the controller's Cartesian base frame): a fixed child of the ACT base link
  (identity: the ACT base is this controller's frame);
- ``flange`` (REP 199: X+ out of the flange, no geometry): a fixed child of the ACT flange link,
  turned so that its X is the ACT flange's z (``rpy 0 -pi/2 0``);
- ``tool0`` (REP 199: the all-zeros tool, Z+ out): a fixed child of ``flange`` that coincides
  with the ACT flange frame.

A URDF that has a ``base``, ``flange`` or ``tool0`` keeps it, checked: rigidly fixed to the ACT
base / flange link, ``flange``'s X along the ACT flange's z, ``tool0`` equal to the ACT flange
frame; anything else is refused with the fix.  The gripper's mirrored fingers become
``<mimic>`` joints of the gripper axis (``joint_states`` carries the axis alone).  Link and
joint names stay as they are: the frame prefix belongs to TF (robot_state_publisher's
``frame_prefix``), so an SRDF written for the URDF matches the description in any namespace.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from act_interface import geometry
from act_interface.errors import ActValueError
from act_interface.robot.urdf import UrdfTree, parse_urdf
from act_interface.units import MM_PER_M

__all__ = ['AXIS_TOLERANCE', 'RosDescription', 'ros_description']

#: How far (rad, m) an existing REP frame may be off the ACT frame it must match.
AXIS_TOLERANCE = 1e-6
_FLANGE_IN_ACT_FLANGE = geometry.transform(geometry.rot_y(-math.pi / 2))


@dataclass(frozen=True)
class RosDescription:
    """The published description and where its REP 199 frames sit.

    :ivar text: the URDF text published on ``robot_description`` (no prefix).
    :ivar root: the URDF root link (the ``base_link`` of REP 199 and of TF).
    :ivar base_in_act_base: the pose (4x4) of ``base`` in the ACT base link.
    :ivar flange_in_act_flange: the pose (4x4) of ``flange`` in the ACT flange link.
    :ivar added: the links the description added, in order.
    """

    text: str
    root: str
    base_in_act_base: np.ndarray
    flange_in_act_flange: np.ndarray
    added: tuple[str, ...]


def _origin_attrs(pose: np.ndarray) -> dict[str, str]:
    xyz = ' '.join(repr(float(v) + 0.0) for v in pose[:3, 3])
    rpy = ' '.join(repr(float(v) + 0.0) for v in geometry.matrix_to_rpy(pose[:3, :3]))
    return {'xyz': xyz, 'rpy': rpy}


def _add_fixed(root: ET.Element, joint: str, parent: str, child: str, pose: np.ndarray) -> None:
    ET.SubElement(root, 'link', name=child)
    el = ET.SubElement(root, 'joint', name=joint, type='fixed')
    ET.SubElement(el, 'parent', link=parent)
    ET.SubElement(el, 'child', link=child)
    ET.SubElement(el, 'origin', **_origin_attrs(pose))


def _rotation_angle(R: np.ndarray) -> float:
    return float(np.linalg.norm(geometry.log_so3(R)))


def _rigid(urdf: UrdfTree, frame: str, link: str, key: str, what: str) -> np.ndarray:
    pose = urdf.fixed_pose(frame, link)
    if pose is None:
        raise ActValueError(f'URDF: its link {link!r} ({what}) is not fixed to the config\'s '
                            f'{key} {frame!r} (a movable joint between them, or another tree): '
                            f'fix it rigidly to {frame!r}, or rename it and let the node add it')
    return pose


def _check_flange(urdf: UrdfTree, act_flange: str) -> np.ndarray:
    """The pose of the URDF's own ``flange`` in the ACT flange, checked (X+ out)."""
    if act_flange == 'flange':
        raise ActValueError(
            "URDF: the config's frames.flange_link is named 'flange', but the ACT flange frame "
            "has z out of the flange and REP 199's 'flange' has X out: rename that link (the "
            "shipped models call it 'flange_plate') or name a z-out link such as 'tool0'")
    pose = _rigid(urdf, act_flange, 'flange', 'frames.flange_link', "REP 199's flange")
    off = math.acos(max(-1.0, min(1.0, float(pose[:3, 0] @ np.array([0.0, 0.0, 1.0])))))
    if off > AXIS_TOLERANCE:
        raise ActValueError(f"URDF: its 'flange' X axis is {math.degrees(off):.3g} deg off the "
                            f"z axis of {act_flange!r} (REP 199: X+ out of the flange): turn "
                            f"it, or rename it and let the node add 'flange'")
    return pose


def _check_tool0(urdf: UrdfTree, act_flange: str) -> None:
    if act_flange == 'tool0':
        return
    pose = _rigid(urdf, act_flange, 'tool0', 'frames.flange_link', "REP 199's tool0")
    off_m = float(np.linalg.norm(pose[:3, 3]))
    off_rad = _rotation_angle(pose[:3, :3])
    if off_m > AXIS_TOLERANCE or off_rad > AXIS_TOLERANCE:
        raise ActValueError(f"URDF: its 'tool0' is {off_m * MM_PER_M:.3g} mm and "
                            f"{math.degrees(off_rad):.3g} deg off {act_flange!r}, the ACT "
                            f"flange frame (REP 199's tool0 is the all-zeros tool, the same "
                            f"frame): set frames.flange_link to 'tool0'")


def _move_root_inertia(tree: ET.Element, root: str, links: set[str]) -> str | None:
    link_el = next(el for el in tree.findall('link') if el.get('name') == root)
    inertial = link_el.find('inertial')
    if inertial is None:
        return None
    name = f'{root}_inertia'
    if name in links:
        raise ActValueError(f'URDF: the root link {root!r} carries an <inertial> and a link '
                            f'{name!r} exists already: move the inertial into {name!r}')
    link_el.remove(inertial)
    _add_fixed(tree, f'{root}-{name}', root, name, np.eye(4))
    next(el for el in tree.findall('link') if el.get('name') == name).append(inertial)
    return name


def _add_mimics(tree: ET.Element, mimics: dict[str, str]) -> None:
    joints = {el.get('name'): el for el in tree.findall('joint')}
    for mimic, leader in mimics.items():
        if mimic not in joints or leader not in joints:
            raise ActValueError(f'URDF: no joint {mimic!r} or {leader!r} (gripper joints)')
        if joints[mimic].find('mimic') is None:
            ET.SubElement(joints[mimic], 'mimic', joint=leader, multiplier='1', offset='0')


def ros_description(text: str, act_base: str, act_flange: str,
                    mimics: dict[str, str]) -> RosDescription:
    """The description published on ``robot_description`` (the rule: the module's docstring).

    :param text: the robot config's URDF.
    :param act_base: the config's ``frames.base_link`` (the ACT arm base frame).
    :param act_flange: the config's ``frames.flange_link`` (the ACT flange frame, z out).
    :param mimics: ``{mimic joint: joint it follows}`` (the gripper's mirrored fingers).
    :raises ActValueError: a URDF :func:`~act_interface.robot.urdf.parse_urdf` refuses
        (:class:`~act_interface.robot.urdf.UrdfError`), a link named here missing, or an
        existing REP 199 frame that is not what the REP says (each message names the fix).
    """
    urdf = parse_urdf(text, keep_comments=True)
    tree = urdf.element
    links = set(urdf.links)
    for key, needed in (('frames.base_link', act_base), ('frames.flange_link', act_flange)):
        if needed not in links:
            raise ActValueError(f'URDF: no link {needed!r} (the config\'s {key})')
    root = urdf.root
    added = []
    inertia = _move_root_inertia(tree, root, links)
    if inertia:
        added.append(inertia)
    if 'base' in links:
        base_pose = _rigid(urdf, act_base, 'base', 'frames.base_link', "REP 199's base")
    else:
        base_pose = np.eye(4)
        _add_fixed(tree, f'{act_base}-base', act_base, 'base', base_pose)
        added.append('base')
    if 'flange' in links:
        flange_pose = _check_flange(urdf, act_flange)
    else:
        flange_pose = _FLANGE_IN_ACT_FLANGE
        _add_fixed(tree, f'{act_flange}-flange', act_flange, 'flange', flange_pose)
        added.append('flange')
    if 'tool0' in links:
        _check_tool0(urdf, act_flange)
    else:
        _add_fixed(tree, 'flange-tool0', 'flange', 'tool0', geometry.inv_transform(flange_pose))
        added.append('tool0')
    _add_mimics(tree, mimics)
    mimic_note = ' and the mirrored gripper fingers as mimic joints' if mimics else ''
    note = (' Published by act_interface (robot_description): the config URDF with the REP 199 '
            f'frames it lacked ({", ".join(added) or "none"}){mimic_note}; no frame prefix '
            '(TF has it). ')
    tree.insert(0, ET.Comment(note))
    ET.indent(tree, space='  ')
    out = '<?xml version="1.0"?>\n' + ET.tostring(tree, encoding='unicode') + '\n'
    return RosDescription(out, root, base_pose, flange_pose, tuple(added))
