"""The camera: PyBullet's view and projection matrices, the default framing, and projecting
world points to pixels (the control point's path is drawn with the same matrices the picture
was rendered with, so it sits on the arm)."""

from __future__ import annotations

import dataclasses

import numpy as np

from act_interface.tools.render.options import CameraSpec
from act_interface.tools.render.scene import pybullet_module

__all__ = ['Camera', 'frame_camera']

_FILL = 0.86        # the arm's box fills this much of the frame's half-width or half-height


@dataclasses.dataclass(frozen=True)
class Camera:
    """A fixed camera; matrices as PyBullet takes them (16 floats, column-major)."""

    view: list[float]
    projection: list[float]
    size_px: tuple[int, int]
    target_m: tuple[float, float, float]
    distance_m: float
    yaw_deg: float
    pitch_deg: float

    @classmethod
    def make(cls, target_m, distance_m: float, yaw_deg: float, pitch_deg: float,
             size_px: tuple[int, int], fov_deg: float, depth_m: float) -> Camera:
        """:param depth_m: how far beyond the target the scene reaches (sets the far plane)."""
        pb = pybullet_module()
        w, h = size_px
        view = pb.computeViewMatrixFromYawPitchRoll(list(target_m), distance_m, yaw_deg,
                                                    pitch_deg, 0.0, 2)
        near = max(0.005, 0.01 * distance_m)
        proj = pb.computeProjectionMatrixFOV(fov_deg, w / h, near,
                                             max(10.0, 4.0 * (distance_m + depth_m)))
        return cls(list(view), list(proj), (w, h), tuple(float(v) for v in target_m),
                   float(distance_m), float(yaw_deg), float(pitch_deg))

    def ndc(self, points_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) world points -> (normalised device coordinates (N, 3), in front of the camera
        (N,) bool)."""
        pts = np.atleast_2d(np.asarray(points_m, dtype=float))
        m = (np.asarray(self.projection).reshape(4, 4).T
             @ np.asarray(self.view).reshape(4, 4).T)
        clip = np.c_[pts, np.ones(len(pts))] @ m.T
        w = clip[:, 3]
        front = w > 1e-9
        return clip[:, :3] / np.where(front, w, 1.0)[:, None], front

    def project(self, points_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) world points -> (pixel x y (N, 2), in front of the camera (N,) bool)."""
        ndc, front = self.ndc(points_m)
        w, h = self.size_px
        px = np.c_[(ndc[:, 0] + 1.0) * 0.5 * w, (1.0 - ndc[:, 1]) * 0.5 * h]
        return px, front


def frame_camera(spec: CameraSpec, lower: np.ndarray, upper: np.ndarray,
                 size_px: tuple[int, int]) -> Camera:
    """The camera of ``spec``; what it leaves out (target, distance) framed on the box
    ``lower``..``upper`` (the arm over the whole run): aimed at its centre, at the shortest
    distance at which all of its corners are inside the frame."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    target = np.asarray(spec.target_m if spec.target_m is not None else (lower + upper) / 2)
    radius = max(float(np.linalg.norm(upper - lower)) / 2, 0.05)
    depth = radius + float(np.linalg.norm(target - (lower + upper) / 2))

    def camera(distance):
        return Camera.make(target, distance, spec.yaw_deg, spec.pitch_deg, size_px,
                           spec.fov_deg, depth)

    if spec.distance_m is not None:
        return camera(spec.distance_m)
    corners = np.array([[x, y, z] for x in (lower[0], upper[0]) for y in (lower[1], upper[1])
                        for z in (lower[2], upper[2])])

    def fits(distance):
        ndc, front = camera(distance).ndc(corners)
        return bool(front.all() and np.abs(ndc[:, :2]).max() <= _FILL)

    near, far = 0.1 * radius, 2.0 * depth
    for _ in range(40):               # a target far off the box's centre: back off further
        if fits(far):
            break
        near, far = far, far * 2.0
    for _ in range(30):               # bisection: the fit only improves with distance
        mid = (near + far) / 2
        near, far = (near, mid) if fits(mid) else (mid, far)
    return camera(far)
