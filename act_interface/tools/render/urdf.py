"""What ``render`` requires of a URDF before PyBullet loads it, and the link it draws.

The URDF is read by :func:`act_interface.robot.urdf.parse_urdf`, like every other URDF of the
package.  PyBullet ignores ``<mimic>`` and would look for mesh files on this machine: meshes
are refused here (``render`` draws primitive shapes only); mimic joints are followed by the
scene when joint_states does not carry them.
"""

from __future__ import annotations

from act_interface.robot.urdf import UrdfError, UrdfTree, parse_urdf
from act_interface.tools.render.errors import RenderError

__all__ = ['TIP_LINK_NAMES', 'read_urdf', 'tip_link_of']

TIP_LINK_NAMES = ('tool0', 'tcp', 'flange')     # ROS-Industrial names, in order of preference


def read_urdf(text: str) -> UrdfTree:
    """Parse and check the recorded URDF text.

    :raises RenderError: not a URDF, or it names mesh files.
    """
    try:
        urdf = parse_urdf(text, 'robot_description')
    except UrdfError as exc:
        raise RenderError(f'the robot_description is not a valid URDF: {exc.reason}',
                          'record the URDF text itself on robot_description') from None
    meshes = sorted({m.filename or '?' for m in urdf.meshes})
    if meshes:
        shown = ', '.join(meshes[:3]) + (f' and {len(meshes) - 3} more' if len(meshes) > 3 else '')
        raise RenderError(f'the robot_description names mesh files ({shown}): render draws '
                          f'primitive shapes only (box, cylinder, sphere), with nothing else '
                          f'installed', 'use a URDF made of primitive shapes, as '
                          'config/urdf/*.urdf are')
    return urdf


def tip_link_of(urdf: UrdfTree, wanted: str | None = None) -> str:
    """The link whose origin draws the control point's path.

    :param wanted: a link name (``--tip-link``); default: ``tool0``, ``tcp``, ``flange``, else
        the last leaf link of the file.
    :raises RenderError: ``wanted`` is not a link of the URDF.
    """
    if wanted is not None:
        if wanted not in urdf.links:
            raise RenderError(f'--tip-link {wanted!r} is not a link of the URDF '
                              f'{urdf.robot_name!r}', f'its links: {", ".join(urdf.links)}')
        return wanted
    for name in TIP_LINK_NAMES:
        if name in urdf.links:
            return name
    return urdf.leaf_links[-1] if urdf.leaf_links else urdf.links[-1]
