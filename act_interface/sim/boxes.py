"""Boxes in the simulated cell: fixed obstacles and free parts, world frame = the arm's base
frame.  (The node parameter that lists them is parsed by :mod:`act_interface.sim.scene`.)"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from act_interface import errors
from act_interface.sim.world import FLOOR, pose_matrix

__all__ = ['Box', 'Boxes']


@dataclass(frozen=True)
class Box:
    name: str
    body: int  # Bullet body id


class Boxes:
    """The boxes of one world, by name and by Bullet body."""

    def __init__(self, client: int, gui: bool = False):
        self._client = client
        self._gui = gui
        self._by_name: dict[str, Box] = {}
        self._by_body: dict[int, Box] = {}

    def add(self, size_m, position_m, rpy=(0.0, 0.0, 0.0), mass_kg: float = 0.0,
            name: str | None = None, friction: float = 1.0) -> str:
        """Add a box; see :meth:`act_interface.sim.Simulation.add_box`.  Returns its name."""
        size = np.asarray(size_m, dtype=float).reshape(-1)
        pos = np.asarray(position_m, dtype=float).reshape(-1)
        rpy = np.asarray(rpy, dtype=float).reshape(-1)
        if size.size != 3 or pos.size != 3 or rpy.size != 3:
            raise errors.ActValueError('add_box: size, position and rpy take 3 values each')
        if not (np.all(np.isfinite(size)) and np.all(size > 0)):
            raise errors.ActValueError(f'add_box: size {size.tolist()} m must be finite and > 0')
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(rpy))):
            raise errors.ActValueError('add_box: position and rpy must be finite')
        if not (math.isfinite(mass_kg) and mass_kg >= 0.0):
            raise errors.ActValueError(f'add_box: mass {mass_kg} kg must be >= 0')
        name = name or f'box_{len(self._by_name) + 1}'
        if name in self._by_name or name == FLOOR:
            raise errors.ActValueError(f'add_box: the name {name!r} is taken ({self._listing()})')
        pc = self._client
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=(size / 2).tolist(),
                                      physicsClientId=pc)
        vis = -1
        if self._gui:
            vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=(size / 2).tolist(),
                                       rgbaColor=[0.9, 0.5, 0.1, 1], physicsClientId=pc)
        quat = pb.getQuaternionFromEuler(rpy.tolist())
        body = pb.createMultiBody(float(mass_kg), col, vis, pos.tolist(), quat,
                                  physicsClientId=pc)
        pb.changeDynamics(body, -1, lateralFriction=float(friction), physicsClientId=pc)
        if mass_kg > 0.0:
            # A friction anchor on a free part: its sticking contacts (the jaws, the table) stay
            # where they are; without one, a part held or standing still creeps with time.
            # Not on fixed boxes: Bullet keeps an anchored contact point instead of the new one,
            # which would blur the contact reports of the arm against obstacles
            # (docs/simulation.md, "Friction").
            pb.changeDynamics(body, -1, frictionAnchor=1, physicsClientId=pc)
        box = Box(name, body)
        self._by_name[name] = box
        self._by_body[body] = box
        return name

    def remove(self, name: str) -> None:
        box = self._by_name.pop(name, None)
        if box is None:
            raise errors.ActValueError(f'remove_box: no box {name!r} ({self._listing()})')
        del self._by_body[box.body]
        pb.removeBody(box.body, physicsClientId=self._client)

    def pose(self, name: str) -> np.ndarray:
        """Pose of a box (4x4, base frame)."""
        if name not in self._by_name:
            raise errors.ActValueError(f'no box {name!r} ({self._listing()})')
        pos, quat = pb.getBasePositionAndOrientation(self._by_name[name].body,
                                                     physicsClientId=self._client)
        return pose_matrix(pos, quat)

    def by_body(self, body: int) -> Box | None:
        return self._by_body.get(body)

    def _listing(self) -> str:
        return f'boxes: {", ".join(self._by_name) or "none"}'
