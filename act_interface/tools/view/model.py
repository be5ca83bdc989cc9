"""One arm's robot model for the page: its shapes and meshes, and the poses of its links for
given joint values (forward kinematics of the URDF itself).

The URDF is the text of ``robot_description`` (live) or of the bag's; ``yourdfpy`` parses it
and loads its meshes (STL, OBJ, DAE, ... through trimesh), whose files
:class:`~act_interface.tools.view.meshes.MeshResolver` finds.  The forward kinematics is this
module's own (the joints' origins, axes and ``<mimic>`` rules composed with numpy): yourdfpy's
scene-graph update cost 1.5 ms per pose here, this one 0.2-0.6 ms.  Link names are kept
as the URDF has them, prefixed or not: the page places the URDF's root link from TF when TF
names it (with or without the arm's frame prefix), else at the world origin.
"""

from __future__ import annotations

import dataclasses
import io
import logging

import numpy as np

from act_interface.geometry import exp_so3
from act_interface.tools.view.errors import ViewError
from act_interface.tools.view.meshes import MeshResolver

__all__ = ['ArmModel', 'LinkShape', 'TIP_LINK_NAMES']

#: The link whose path is the trail when no tcp_pose arrives (ROS-Industrial names, in order).
TIP_LINK_NAMES = ('tcp', 'tool0', 'flange')


@dataclasses.dataclass
class LinkShape:
    """One visual geometry: its mesh (trimesh, in its link's frame) and its link."""

    name: str                 # unique, usable in a scene path
    link: str
    mesh: object              # trimesh.Trimesh, already placed in the link frame


class ArmModel:
    """The arm of one URDF text.

    :param urdf_text: the URDF (XML).
    :param resolver: finds the mesh files (``package://`` ...).
    :raises ViewError: not URDF XML, no link, or a URDF yourdfpy cannot read (the reason).
    :ivar missing_meshes: mesh names of the URDF no file was found for (not drawn).
    """

    def __init__(self, urdf_text: str, resolver: MeshResolver | None = None):
        import yourdfpy  # noqa: PLC0415 (heavy: only the page needs it)
        self.resolver = resolver or MeshResolver()
        if '<robot' not in urdf_text:
            raise ViewError('the robot_description is not a URDF (no <robot> element)',
                            'publish or record the URDF text itself on robot_description')
        self.missing_meshes = self.resolver.missing(urdf_text)
        quiet = logging.getLogger('yourdfpy')
        level = quiet.level
        quiet.setLevel(logging.ERROR)   # its missing-mesh warnings: reported by us, once
        try:
            self.urdf = yourdfpy.URDF.load(
                io.StringIO(urdf_text), build_scene_graph=True, load_meshes=True,
                build_collision_scene_graph=False, load_collision_meshes=False,
                filename_handler=lambda fname: self.resolver.resolve(fname) or fname)
        except Exception as exc:  # noqa: BLE001 - lxml, KeyError, ValueError...: one message
            raise ViewError(f'the robot_description URDF cannot be read ({type(exc).__name__}: '
                            f'{exc})', 'check it with check_urdf (liburdfdom) if installed') \
                from None
        finally:
            quiet.setLevel(level)
        if not self.urdf.link_map:
            raise ViewError('the robot_description URDF has no <link>', 'publish a complete URDF')
        self.root_link: str = self.urdf.base_link
        self.joint_names: list[str] = list(self.urdf.actuated_joint_names)
        self.shapes = self._shapes()
        self.links = list(self.urdf.link_map)
        self._chain = self._joint_chain()
        self._values = dict.fromkeys(self.joint_names, 0.0)
        self._poses = self._forward()

    def _shapes(self) -> list[LinkShape]:
        scene = self.urdf.scene
        shapes = []
        for name, mesh in scene.geometry.items():
            link = scene.graph.transforms.parents[name]
            placed = mesh.copy()
            placed.apply_transform(self.urdf.get_transform(name, link))
            shapes.append(LinkShape(name, link, placed))
        return shapes

    def _joint_chain(self) -> list[tuple]:
        """The joints from the root outwards: (name, type, parent, child, origin 4x4, unit
        axis, mimic or None)."""
        by_parent: dict[str, list] = {}
        for joint in self.urdf.robot.joints:
            by_parent.setdefault(joint.parent, []).append(joint)
        chain, frontier = [], [self.root_link]
        while frontier:
            parent = frontier.pop(0)
            for joint in by_parent.get(parent, ()):
                axis = np.asarray(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0),
                                  dtype=float)
                norm = float(np.linalg.norm(axis))
                origin = np.eye(4) if joint.origin is None else np.asarray(joint.origin, float)
                mimic = joint.mimic
                chain.append((joint.name, joint.type, parent, joint.child, origin,
                              axis / norm if norm > 0 else axis,
                              None if mimic is None else (mimic.joint, float(mimic.multiplier or
                                                          1.0), float(mimic.offset or 0.0))))
                frontier.append(joint.child)
        return chain

    def _forward(self) -> dict[str, np.ndarray]:
        poses = {self.root_link: np.eye(4)}
        values = self._values
        for name, kind, parent, child, origin, axis, mimic in self._chain:
            T = poses[parent] @ origin
            if kind in ('revolute', 'continuous', 'prismatic'):
                q = values.get(name, 0.0) if mimic is None else (
                    mimic[1] * values.get(mimic[0], 0.0) + mimic[2])
                values[name] = q
                motion = np.eye(4)
                if kind == 'prismatic':
                    motion[:3, 3] = axis * q
                else:
                    motion[:3, :3] = exp_so3(axis * q)
                T = T @ motion
            poses[child] = T
        return poses

    def tip_link(self) -> str:
        """The link whose origin is the control point when no tcp_pose tells it: ``tcp``,
        ``tool0``, ``flange`` (prefixed or not), else the last link of the file."""
        for wanted in TIP_LINK_NAMES:
            for link in self.links:
                if link == wanted or link.endswith('/' + wanted) or link.endswith('_' + wanted):
                    return link
        return self.links[-1]

    def set_joints(self, values: dict[str, float]) -> None:
        """Pose the arm: actuated joints from ``values`` (rad | m, by name); a joint ``values``
        does not name keeps its last value (0 at first); names of no joint are ignored."""
        for name in self.joint_names:
            v = values.get(name)
            if v is not None and np.isfinite(v):
                self._values[name] = float(v)
        self._poses = self._forward()

    def link_pose(self, link: str) -> np.ndarray:
        """A link's pose in the URDF root link's frame (4x4, m) at the current joints."""
        return self._poses.get(link, np.eye(4))

    def link_poses(self) -> dict[str, np.ndarray]:
        """The pose of every link that carries a shape, in the root link's frame."""
        return {s.link: self._poses.get(s.link, np.eye(4)) for s in self.shapes}

    def reach_m(self) -> float:
        """A rough size of the arm: the largest distance of a link origin from the root (m) at
        the current joints, at least 0.2 m (for the camera and the grid)."""
        far = max((float(np.linalg.norm(self.link_pose(link)[:3, 3])) for link in self.links),
                  default=0.0)
        return max(far, 0.2)
