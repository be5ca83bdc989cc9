"""What ``render`` needs to know about a URDF before PyBullet loads it.

PyBullet ignores ``<mimic>`` and would look for mesh files on this machine; both are handled
here, from the XML: meshes are refused (``render`` draws primitive shapes only), mimic joints
are followed when joint_states does not carry them.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET

from act_interface.tools.render.errors import RenderError

__all__ = ['MOVABLE_TYPES', 'TIP_LINK_NAMES', 'Mimic', 'UrdfFacts', 'read_urdf', 'tip_link_of']

MOVABLE_TYPES = ('revolute', 'continuous', 'prismatic')
TIP_LINK_NAMES = ('tool0', 'tcp', 'flange')     # ROS-Industrial names, in order of preference


@dataclasses.dataclass(frozen=True)
class Mimic:
    """``joint = multiplier * leader + offset`` (URDF ``<mimic>``)."""

    leader: str
    multiplier: float = 1.0
    offset: float = 0.0


@dataclasses.dataclass
class UrdfFacts:
    """The parts of a URDF ``render`` uses."""

    name: str
    movable: list[str]                       # movable joints, in file order
    mimics: dict[str, Mimic]                 # mimic joint -> its rule
    links: list[str]
    leaf_links: list[str]                    # links that are no joint's parent


def read_urdf(text: str) -> UrdfFacts:
    """Parse the URDF text.

    :raises RenderError: not URDF XML, or it names mesh files.
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise RenderError(f'the robot_description is not valid XML ({exc})',
                          'record the URDF text itself on robot_description') from None
    if root.tag != 'robot':
        raise RenderError(f'the robot_description is not a URDF (root element <{root.tag}>, '
                          f'not <robot>)', 'record the URDF text itself on robot_description')
    meshes = sorted({m.get('filename', '?') for m in root.iter('mesh')})
    if meshes:
        shown = ', '.join(meshes[:3]) + (f' and {len(meshes) - 3} more' if len(meshes) > 3 else '')
        raise RenderError(f'the robot_description names mesh files ({shown}): render draws '
                          f'primitive shapes only (box, cylinder, sphere), with nothing else '
                          f'installed', 'use a URDF made of primitive shapes, as '
                          'config/urdf/*.urdf are')
    movable, mimics, parents = [], {}, set()
    for j in root.findall('joint'):
        parent = j.find('parent')
        if parent is not None:
            parents.add(parent.get('link'))
        if j.get('type') not in MOVABLE_TYPES:
            continue
        movable.append(j.get('name'))
        m = j.find('mimic')
        if m is not None and m.get('joint'):
            mimics[j.get('name')] = Mimic(m.get('joint'), float(m.get('multiplier', 1.0)),
                                          float(m.get('offset', 0.0)))
    links = [link.get('name') for link in root.findall('link')]
    if not links:
        raise RenderError('the robot_description URDF has no <link>', 'record a complete URDF')
    return UrdfFacts(root.get('name', ''), movable, mimics, links,
                     [n for n in links if n not in parents])


def tip_link_of(facts: UrdfFacts, wanted: str | None = None) -> str:
    """The link whose origin draws the control point's path.

    :param wanted: a link name (``--tip-link``); default: ``tool0``, ``tcp``, ``flange``, else
        the last leaf link of the file.
    :raises RenderError: ``wanted`` is not a link of the URDF.
    """
    if wanted is not None:
        if wanted not in facts.links:
            raise RenderError(f'--tip-link {wanted!r} is not a link of the URDF '
                              f'{facts.name!r}', f'its links: {", ".join(facts.links)}')
        return wanted
    for name in TIP_LINK_NAMES:
        if name in facts.links:
            return name
    return facts.leaf_links[-1] if facts.leaf_links else facts.links[-1]

