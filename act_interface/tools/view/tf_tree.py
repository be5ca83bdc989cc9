"""A small TF buffer for the page: the latest transform of every frame, composed to its root.

No tf2 on this machine (ROS from PyPI wheels): the page needs only the newest pose of a few
frames (``base_link`` in the world, ``robot``, ``tcp``), so this keeps the newest transform
per child frame, from ``/tf_static`` and ``/tf`` alike, and walks up to the root.  ROS-free:
the ROS side hands in ``(parent, child, xyz m, quaternion x y z w)``.
"""

from __future__ import annotations

import threading

import numpy as np

from act_interface.geometry import matrix_to_quat

__all__ = ['TfTree', 'matrix_from_xyz_quat', 'wxyz_of']

_MAX_DEPTH = 64


def matrix_from_xyz_quat(xyz, quat_xyzw) -> np.ndarray:
    """A 4x4 transform from a translation (m) and a unit quaternion (x, y, z, w)."""
    x, y, z, w = (float(v) for v in quat_xyzw)
    n = x * x + y * y + z * z + w * w
    s = 2.0 / n if n > 0 else 0.0
    T = np.eye(4)
    T[:3, :3] = [[1 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)],
                 [s * (x * y + z * w), 1 - s * (x * x + z * z), s * (y * z - x * w)],
                 [s * (x * z - y * w), s * (y * z + x * w), 1 - s * (x * x + y * y)]]
    T[:3, 3] = [float(v) for v in xyz]
    return T


def wxyz_of(rotation: np.ndarray) -> tuple[float, float, float, float]:
    """The unit quaternion (w, x, y, z) of a 3x3 rotation matrix (viser's order; the
    project's :func:`~act_interface.geometry.matrix_to_quat`, whose w >= 0)."""
    x, y, z, w = matrix_to_quat(rotation)
    return w, x, y, z


class TfTree:
    """The newest transform of every child frame; thread-safe (the ROS callbacks write, the
    page's update loop reads)."""

    def __init__(self):
        self._lock = threading.Lock()
        self._parent_of: dict[str, tuple[str, np.ndarray]] = {}

    def set(self, parent: str, child: str, xyz, quat_xyzw) -> None:
        """Store ``child``'s pose in ``parent`` (m, quaternion x y z w)."""
        T = matrix_from_xyz_quat(xyz, quat_xyzw)
        with self._lock:
            self._parent_of[child.lstrip('/')] = (parent.lstrip('/'), T)

    def frames(self) -> set[str]:
        with self._lock:
            return set(self._parent_of) | {p for p, _ in self._parent_of.values()}

    def in_root(self, frame: str) -> tuple[str, np.ndarray] | None:
        """``(root frame, frame's pose in it)``; ``None`` for a frame TF never named."""
        frame = frame.lstrip('/')
        T = np.eye(4)
        seen = 0
        with self._lock:
            if frame not in self._parent_of and not any(
                    p == frame for p, _ in self._parent_of.values()):
                return None
            while frame in self._parent_of and seen < _MAX_DEPTH:   # a loop ends somewhere
                parent, T_parent_child = self._parent_of[frame]
                T = T_parent_child @ T
                frame = parent
                seen += 1
        return frame, T

    def lookup(self, target: str, source: str) -> np.ndarray | None:
        """``source``'s pose in ``target`` (4x4), when both lie in one tree; else ``None``."""
        a, b = self.in_root(target), self.in_root(source)
        if a is None or b is None or a[0] != b[0]:
            return None
        return np.linalg.inv(a[1]) @ b[1]
