"""One live arm on the page: its feed (topics), its caller (services), and, once its
robot_description has come, its 3D scene and its panel, updated by :meth:`LiveArm.update`.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from act_interface.tools.view.errors import ViewError
from act_interface.tools.view.frames import frame_prefix, resolve_frames
from act_interface.tools.view.model import ArmModel
from act_interface.tools.view.panel import ArmPanel
from act_interface.tools.view.scene import ArmScene, frame_camera, scene_key
from act_interface.tools.view.status_text import status_markdown

__all__ = ['SLOW_PERIOD_S', 'LiveArm', 'wait_described']

#: The status text and the trail are sent at most this often (they change slowly or grow).
SLOW_PERIOD_S = 0.2


class LiveArm:
    """:param feed: the arm's :class:`~act_interface.tools.view.live.ArmFeed`.
    :param caller: its :class:`~act_interface.tools.view.caller.Caller`.
    :param resolver: finds mesh files.
    :param frame: point the camera at this arm once its model has come.
    """

    def __init__(self, server, feed, caller, resolver, frame: bool = False):
        self.frame = frame
        self.server = server
        self.feed = feed
        self.caller = caller
        self.resolver = resolver
        self.namespace = feed.namespace
        self.scene: ArmScene | None = None
        self.panel: ArmPanel | None = None
        self.model: ArmModel | None = None
        self.error: str | None = None
        self._seq = -1
        self._joints: dict | None = None
        self._slow_due = 0.0
        self._tip = None

    def _build(self, description: str) -> None:
        try:
            self.model = ArmModel(description, self.resolver)
        except ViewError as exc:
            self.error = str(exc)
            print(f'actctl view: {self.namespace or "/"}: {exc}', file=sys.stderr)
            self.panel = ArmPanel(self.server, self.namespace or '/', None)
            self.panel.set_status(f'**{self.namespace or "/"}**: {exc}')
            return
        if self.model.missing_meshes:
            print(f'actctl view: {self.namespace or "/"}: mesh files not found, not drawn: '
                  f'{", ".join(self.model.missing_meshes)} (searched {self.resolver.searched()}; '
                  f'add the folder with --package-path)', file=sys.stderr)
        self.scene = ArmScene(self.server, scene_key(self.namespace), self.model,
                              self.namespace or '/')
        self.panel = ArmPanel(self.server, self.namespace or '/', self.caller,
                              on_show_arm=self.scene.set_visible,
                              on_clear_trail=self.scene.clear_trail)
        self._tip = self.model.tip_link()
        if self.frame:
            frame_camera(self.server, (0.0, 0.0, 0.0), self.model.reach_m())

    def update(self, tf, now: float) -> bool:
        """Bring the page up to date; True when new joint values were sent."""
        snap = self.feed.snapshot()
        if self.scene is None and self.panel is None:
            if snap.description is None:
                return False
            with self.server.atomic():
                self._build(snap.description)
        if self.scene is None:
            return False
        facts = self.caller.facts
        if snap.status is not None:
            facts.units = snap.status.units
        scale = 1.0 if facts.units == 'si' else 0.001
        moved = snap.joint_seq != self._seq and self._changed(snap.joints)
        self._seq = snap.joint_seq
        with self.server.atomic():
            if moved:
                self._joints = snap.joints
                self.scene.set_joints(snap.joints)
                self.panel.set_stamp(snap.joint_stamp_ns)
            base = None
            if facts.base_offset is not None:
                base = facts.base_offset.copy()
                base[:, 3] *= scale
            frames = resolve_frames(tf, self.model.root_link, frame_prefix(snap.tcp_frame),
                                    snap.tcp_in_robot, base,
                                    self.model.link_pose(self._tip) if snap.tcp_in_robot is None
                                    else None)
            self.scene.set_root(frames.root_in_world)
            self.scene.set_frames(frames.robot_in_root, frames.tcp_in_robot)
            if now >= self._slow_due:
                self._slow_due = now + SLOW_PERIOD_S
                self._slow_update(snap, facts, frames, scale)
        return moved

    def _changed(self, joints: dict) -> bool:
        """New joint values differ from those on screen (an arm at rest is not re-sent)."""
        last = self._joints
        return (last is None or last.keys() != joints.keys() or
                any(abs(joints[k] - v) > 1e-9 for k, v in last.items()))

    def _slow_update(self, snap, facts, frames, scale: float) -> None:
        self.panel.set_stamp(snap.joint_stamp_ns)   # the newest, at rest too
        if facts.box_lower_upper is not None:
            lo, hi = (np.asarray(v, dtype=float) * scale for v in facts.box_lower_upper)
            self.scene.set_box(lo, hi)
        if facts.axis_num is not None and snap.joints:
            names = list(snap.joints)[:facts.axis_num]
            joint_map = self.model.urdf.joint_map
            self.panel.add_joint_jogs(facts.axis_num, tuple(
                name in joint_map and joint_map[name].type == 'prismatic' for name in names))
        self.scene.send_trail()
        self.panel.set_status(status_markdown(self.namespace, snap.status, facts,
                                              frames.tcp_in_tool0,
                                              connected=facts.axis_num is not None))
        self.panel.set_answers()

    def close(self) -> None:
        self.caller.stop()


def wait_described(arms, timeout_s: float) -> list:
    """The arms whose robot_description has not come within ``timeout_s`` (to say so)."""
    t_end = time.monotonic() + timeout_s
    for arm in arms:
        arm.feed.description_event.wait(max(0.0, t_end - time.monotonic()))
    return [arm for arm in arms if not arm.feed.description_event.is_set()]
