"""The arm of a URDF, posed from joint values, in an offscreen PyBullet client (no display, no
GPU: ``pybullet.DIRECT`` and the CPU ``ER_TINY_RENDERER``), on a chequered floor.

PyBullet computes the forward kinematics (link poses, the tip's path) and the link bounding
boxes the default camera is framed from; the URDF's ``<mimic>`` rules are applied here, since
PyBullet ignores them.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
import tempfile

import numpy as np

from act_interface.robot.urdf import UrdfTree
from act_interface.tools.render.errors import RenderError

__all__ = ['ArmScene', 'pybullet_module']

_FLOOR_LIGHT = (0.93, 0.93, 0.90, 1.0)
_FLOOR_DARK = (0.78, 0.80, 0.84, 1.0)
_LIGHT_DIRECTION = (1.0, -0.5, 2.0)      # world frame: from above, front right
_LIBC = ctypes.CDLL(None)
_NICE_TILES_M = (0.01, 0.02, 0.025, 0.05, 0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 5.0)


@contextlib.contextmanager
def _silenced(*fds: int):
    """Keep the C library's prints (the build banner on stderr at import, URDF loader notes on
    stdout) off these file descriptors, which carry only actctl's own lines."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(fd) for fd in fds]
    try:
        with open(os.devnull, 'w') as null:
            for fd in fds:
                os.dup2(null.fileno(), fd)
        yield
    finally:
        _LIBC.fflush(None)        # what C stdio still buffers goes to /dev/null, now
        for fd, keep in zip(fds, saved):
            os.dup2(keep, fd)
            os.close(keep)


def pybullet_module():
    """``pybullet``, imported quietly."""
    if 'pybullet' not in sys.modules:
        with _silenced(1, 2):
            import pybullet  # noqa: F401, PLC0415 (heavy; only rendering needs it)
    return sys.modules['pybullet']


class ArmScene:
    """One arm in its own PyBullet DIRECT client; :meth:`close` it (or use ``with``).

    :param urdf: the URDF text (primitive shapes only: checked by
        :func:`~act_interface.tools.render.urdf.read_urdf` before).
    :param parsed: the URDF as read (:func:`~act_interface.tools.render.urdf.read_urdf`).
    :param tip_link: the link whose origin is the control point (one of ``parsed.links``).
    :raises RenderError: PyBullet cannot load the URDF.
    """

    def __init__(self, urdf: str, parsed: UrdfTree, tip_link: str):
        self._pb = pb = pybullet_module()
        self.parsed = parsed
        self.client = pb.connect(pb.DIRECT)
        try:
            self.body = self._load(urdf)
        except BaseException:
            pb.disconnect(self.client)
            raise
        self.joint_index: dict[str, int] = {}
        link_index = {}
        for i in range(pb.getNumJoints(self.body, physicsClientId=self.client)):
            info = pb.getJointInfo(self.body, i, physicsClientId=self.client)
            self.joint_index[info[1].decode()] = i
            link_index[info[12].decode()] = i
        self._links = [-1, *link_index.values()]
        self.tip_index = link_index.get(tip_link, -1)    # -1: the root link
        self._movable = [(n, self.joint_index[n]) for n in parsed.movable_joints
                         if n in self.joint_index]

    def _load(self, urdf: str) -> int:
        pb = self._pb
        with tempfile.TemporaryDirectory(prefix='act_render_') as d:
            path = os.path.join(d, 'robot.urdf')
            with open(path, 'w', encoding='utf-8') as f:
                f.write(urdf)
            try:
                with _silenced(1):
                    return pb.loadURDF(path, useFixedBase=True, physicsClientId=self.client)
            except pb.error as exc:
                raise RenderError(f'PyBullet cannot load the robot_description URDF ({exc})',
                                  'check the URDF (`check_urdf` of liburdfdom, if installed)') \
                    from None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self) -> None:
        if self.client is not None:
            self._pb.disconnect(self.client)
            self.client = None

    # -- posing -------------------------------------------------------------------------------

    def set_joints(self, values: dict[str, float]) -> None:
        """Pose every movable joint: from ``values`` (rad | m, by name), else by its mimic
        rule from its leader's value, else 0."""
        pb = self._pb
        for name, i in self._movable:
            v = values.get(name)
            if v is None:
                rule = self.parsed.mimics.get(name)
                lead = values.get(rule.leader) if rule is not None else None
                v = rule.multiplier * lead + rule.offset if lead is not None else 0.0
            pb.resetJointState(self.body, i, v, physicsClientId=self.client)

    def joint_values(self) -> dict[str, float]:
        """The pose of every movable joint now (rad | m, by name)."""
        return {n: float(self._pb.getJointState(self.body, i, physicsClientId=self.client)[0])
                for n, i in self._movable}

    def tip_position(self) -> np.ndarray:
        """The tip link's frame origin in the world (= URDF root) frame, m."""
        pb = self._pb
        if self.tip_index < 0:
            return np.asarray(pb.getBasePositionAndOrientation(
                self.body, physicsClientId=self.client)[0])
        state = pb.getLinkState(self.body, self.tip_index, computeForwardKinematics=True,
                                physicsClientId=self.client)
        return np.asarray(state[4])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) corners of the box around every link at the current pose, m."""
        boxes = np.array([self._pb.getAABB(self.body, link, physicsClientId=self.client)
                          for link in self._links])
        return boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)

    # -- drawing ------------------------------------------------------------------------------

    def add_floor(self, lower: np.ndarray, upper: np.ndarray, tiles_per_side: int = 12) -> None:
        """A chequered floor under the box ``lower``..``upper`` (its top at z = min(0, lower z)),
        a third wider than the box on each side."""
        pb = self._pb
        centre = (lower[:2] + upper[:2]) / 2
        span = float(max(upper[0] - lower[0], upper[1] - lower[1], 0.05)) * 1.7
        tile = next((t for t in _NICE_TILES_M if span / t <= tiles_per_side), span / 10)
        n = max(2, int(np.ceil(span / tile)))
        z_top = min(0.0, float(lower[2])) - 1e-4
        half = [tile / 2, tile / 2, 5e-4]
        shapes = [pb.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=c,
                                       physicsClientId=self.client)
                  for c in (_FLOOR_LIGHT, _FLOOR_DARK)]
        # one body per tile: the tiny renderer drops shapes of a visual-shape array
        for i in range(n):
            for j in range(n):
                xy = centre + (np.array([i, j]) - (n - 1) / 2) * tile
                pb.createMultiBody(0, -1, shapes[(i + j) % 2], basePosition=[*xy, z_top - 5e-4],
                                   physicsClientId=self.client)

    def image(self, view: list[float], projection: list[float],
              size_px: tuple[int, int]) -> np.ndarray:
        """An RGB picture (H, W, 3) uint8 from the camera matrices (PyBullet's, column-major)."""
        pb = self._pb
        w, h = size_px
        _, _, rgba, _, _ = pb.getCameraImage(
            w, h, viewMatrix=view, projectionMatrix=projection, renderer=pb.ER_TINY_RENDERER,
            shadow=1, lightDirection=_LIGHT_DIRECTION, physicsClientId=self.client)
        return np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3].copy()
