"""One arm in the page's 3D scene: its links, the frames ``robot`` and ``tcp``, the Cartesian
soft-limit box and the path the control point took.

Scene paths (viser's tree, ``/`` separated): ``/arms/<key>`` is the arm's URDF root link (placed
in the world from TF), its link shapes flat under ``/arms/<key>/links`` (each posed in the root
link's frame, so one update is one message per shape), ``/arms/<key>/robot`` the ACT robot
frame with the box and ``tcp`` under it, ``/arms/<key>/trail`` the path in the root link's
frame.  Every update of one arm is sent as one batch (``server.atomic()``).
"""

from __future__ import annotations

import numpy as np

from act_interface.tools.view.model import ArmModel
from act_interface.tools.view.tf_tree import wxyz_of

__all__ = ['TRAIL_POINTS', 'ArmScene', 'box_edges', 'frame_camera', 'scene_key']

#: Points of the trail kept (the oldest go first); one is added per millimetre moved.
TRAIL_POINTS = 3000
_TRAIL_STEP_M = 0.001
_TRAIL_COLOUR = (230, 120, 20)
_BOX_COLOUR = (40, 140, 220)
_FALLBACK_COLOUR = (180, 180, 186)


def scene_key(namespace: str) -> str:
    """A scene-path-safe name of a namespace (``/demo/arm1`` -> ``demo_arm1``, root -> ``root``)."""
    return namespace.strip('/').replace('/', '_') or 'root'


def box_edges(lower_m, upper_m) -> np.ndarray:
    """The 12 edges of an axis-aligned box, (12, 2, 3), from its corners (m)."""
    lo, hi = np.asarray(lower_m, dtype=float), np.asarray(upper_m, dtype=float)
    corners = np.array([[hi[0] if i & 1 else lo[0], hi[1] if i & 2 else lo[1],
                         hi[2] if i & 4 else lo[2]] for i in range(8)])
    pairs = [(a, a | bit) for a in range(8) for bit in (1, 2, 4) if not a & bit]
    return np.array([[corners[a], corners[b]] for a, b in pairs])


def frame_camera(server, centre_m, reach_m: float) -> None:
    """Look at an arm (its root at ``centre_m``, its reach ``reach_m``) from the front right,
    above; a floor grid under it.  New pages start there, open ones are moved there."""
    centre = np.asarray(centre_m, dtype=float)
    look_at = centre + (0.0, 0.0, 0.35 * reach_m)
    position = centre + np.array([1.3, -1.0, 0.8]) * reach_m
    server.initial_camera.position = tuple(position)
    server.initial_camera.look_at = tuple(look_at)
    for client in server.get_clients().values():
        client.camera.position = tuple(position)
        client.camera.look_at = tuple(look_at)
    size = float(np.ceil(4 * reach_m))
    server.scene.add_grid('/grid', width=size, height=size, cell_size=0.1,
                          section_size=0.5, position=(float(centre[0]), float(centre[1]), 0.0))


def _colour_of(mesh) -> tuple[int, int, int]:
    visual = getattr(mesh, 'visual', None)
    try:
        colour = visual.main_color
        return int(colour[0]), int(colour[1]), int(colour[2])
    except (AttributeError, IndexError, TypeError, ValueError):
        return _FALLBACK_COLOUR


class ArmScene:
    """The scene nodes of one arm.

    :param server: the ``viser.ViserServer``.
    :param key: the arm's scene name (:func:`scene_key`).
    :param model: its :class:`~act_interface.tools.view.model.ArmModel`.
    :param label: the text shown at the arm's base (its namespace).
    """

    def __init__(self, server, key: str, model: ArmModel, label: str):
        self.server = server
        self.model = model
        self.path = f'/arms/{key}'
        scene = server.scene
        self.root = scene.add_frame(self.path, show_axes=False)
        self.links = {}
        for i, shape in enumerate(model.shapes):
            mesh = shape.mesh
            name = f'{self.path}/links/{i}'
            if getattr(getattr(mesh, 'visual', None), 'kind', None) == 'texture':
                handle = scene.add_mesh_trimesh(name, mesh)
            else:
                handle = scene.add_mesh_simple(name, np.asarray(mesh.vertices, dtype=np.float32),
                                               np.asarray(mesh.faces, dtype=np.uint32),
                                               color=_colour_of(mesh))
            self.links.setdefault(shape.link, []).append(handle)
        scene.add_label(f'{self.path}/name', label, position=(0.0, -0.12, 0.0))
        self.robot = scene.add_frame(f'{self.path}/robot', axes_length=0.12, axes_radius=0.004)
        scene.add_label(f'{self.path}/robot/label', 'robot', position=(0.0, 0.0, 0.01))
        self.tcp = scene.add_frame(f'{self.path}/robot/tcp', axes_length=0.06,
                                   axes_radius=0.003)
        scene.add_label(f'{self.path}/robot/tcp/label', 'tcp', position=(0.0, 0.0, 0.01))
        self.box = None
        self._box_limits = None
        self.trail = None
        self._poses: dict[int, np.ndarray] = {}   # id(handle) -> the pose last sent
        self._trail_m: list[np.ndarray] = []
        self._trail_version = 0       # one more per point added or clear
        self._trail_sent = 0

    # -- what changes ------------------------------------------------------------------------

    def set_visible(self, visible: bool) -> None:
        self.root.visible = visible

    def _place(self, handle, pose: np.ndarray) -> None:
        """Send a node's pose, unless it is the one last sent (an arm at rest costs nothing)."""
        last = self._poses.get(id(handle))
        if last is not None and float(np.abs(last - pose).max()) < 1e-9:
            return
        self._poses[id(handle)] = pose.copy()
        handle.position = pose[:3, 3]
        handle.wxyz = wxyz_of(pose[:3, :3])

    def set_root(self, root_in_world: np.ndarray) -> None:
        self._place(self.root, root_in_world)

    def set_joints(self, values: dict[str, float]) -> None:
        """Pose the links (joint values in rad | m, by name)."""
        self.model.set_joints(values)
        for link, pose in self.model.link_poses().items():
            for handle in self.links.get(link, ()):
                self._place(handle, pose)

    def set_frames(self, robot_in_root: np.ndarray | None,
                   tcp_in_robot: np.ndarray | None) -> None:
        """Place the ``robot`` frame (in the root link's frame) and ``tcp`` (in ``robot``); the
        trail gains the control point when it moved a millimetre."""
        if robot_in_root is not None:
            self._place(self.robot, robot_in_root)
        if tcp_in_robot is not None:
            self._place(self.tcp, tcp_in_robot)
            if robot_in_root is not None:
                self.add_trail_point((robot_in_root @ tcp_in_robot)[:3, 3])

    def set_box(self, lower_m, upper_m) -> None:
        """The Cartesian soft-limit box (corners in the robot frame, m); drawn once per change."""
        limits = (tuple(np.round(lower_m, 9)), tuple(np.round(upper_m, 9)))
        if limits == self._box_limits:
            return
        self._box_limits = limits
        if self.box is not None:
            self.box.remove()
        self.box = self.server.scene.add_line_segments(
            f'{self.path}/robot/box', box_edges(lower_m, upper_m), _BOX_COLOUR,
            thickness=2.0, thickness_units='screen')

    def add_trail_point(self, point_in_root_m) -> None:
        p = np.asarray(point_in_root_m, dtype=float)
        if self._trail_m and np.linalg.norm(p - self._trail_m[-1]) < _TRAIL_STEP_M:
            return
        self._trail_m.append(p)
        del self._trail_m[:-TRAIL_POINTS]
        self._trail_version += 1

    def clear_trail(self) -> None:
        self._trail_m.clear()
        self._trail_version += 1

    def send_trail(self) -> None:
        """Send the trail when it changed (a slower rate than the joints: it grows)."""
        if self._trail_version == self._trail_sent:
            return
        self._trail_sent = self._trail_version
        count = len(self._trail_m)
        if self.trail is not None:
            self.trail.remove()
            self.trail = None
        if count >= 2:
            points = np.asarray(self._trail_m, dtype=np.float32)
            segments = np.stack([points[:-1], points[1:]], axis=1)
            self.trail = self.server.scene.add_line_segments(
                f'{self.path}/trail', segments, _TRAIL_COLOUR, thickness=2.0,
                thickness_units='screen')
