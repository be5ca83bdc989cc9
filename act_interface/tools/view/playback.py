"""``actctl view BAG.mcap``: a recording on the page, from the bag's own robot model, with a
timeline (Play, Pause, a time slider to scrub, a speed).

The arm and its joint motion are read as ``actctl render`` reads them
(:func:`act_interface.tools.render.load_run`: the bag's ``robot_description`` and
``joint_states``); besides, ``tcp_pose`` (the control point and its trail), ``status`` (the
panel) and ``/tf_static`` (where ``robot`` is) when the bag has them.  No ROS is started.
"""

from __future__ import annotations

import bisect
import dataclasses
import threading
import time

import numpy as np

from act_interface.tools.view.errors import ViewError
from act_interface.tools.view.frames import frame_prefix, resolve_frames
from act_interface.tools.view.tf_tree import TfTree, matrix_from_xyz_quat

__all__ = ['SPEEDS', 'BagView', 'Recording', 'load_recording']

SPEEDS = ('1', '0.25', '0.5', '2', '4', '10')
_TICK_S = 1.0 / 30.0


@dataclasses.dataclass
class Recording:
    """One arm of a bag, over the bag's time (s since its first joint_states message)."""

    run: object                      # render.ArmRun: urdf, joint names, t_s, positions
    tcp_t_s: list[float]
    tcp_in_robot: list[np.ndarray]
    tcp_frame: str | None
    status_t_s: list[float]
    status: list
    tf: TfTree                       # /tf_static of the bag (the newest of each frame)


def load_recording(path: str, namespace: str | None = None) -> Recording:
    """Read the arm of a bag.

    :raises ViewError: not a bag, no arm, no robot model (the reason and the fix).
    """
    from act_interface.recording import bag
    from act_interface.recording.errors import BagError
    from act_interface.tools.render.bagdata import load_run
    from act_interface.tools.render.errors import RenderError
    try:
        run = load_run(path, namespace)
        topics = bag.topics_of(path)
    except (RenderError, BagError) as exc:
        raise ViewError(str(exc)) from None
    ns = '' if run.namespace == '/' else run.namespace
    wanted = {f'{ns}/tcp_pose': 'tcp', f'{ns}/status': 'status', '/tf_static': 'tf'}
    present = [t for t in wanted if t in topics]
    tree = TfTree()
    rec = Recording(run, [], [], None, [], [], tree)
    if not present:
        return rec
    decoder = bag.Decoder(topics)
    for raw in bag.read_messages(path, present):
        msg = decoder.decode(raw)
        t_s = (raw.log_time_ns - run.start_ns) / 1e9
        kind = wanted[raw.topic]
        if kind == 'tcp':
            p, q = msg.pose.position, msg.pose.orientation
            rec.tcp_t_s.append(t_s)
            rec.tcp_in_robot.append(matrix_from_xyz_quat((p.x, p.y, p.z), (q.x, q.y, q.z, q.w)))
            rec.tcp_frame = msg.header.frame_id
        elif kind == 'status':
            rec.status_t_s.append(t_s)
            rec.status.append(msg)
        else:
            for t in msg.transforms:
                tr, rot = t.transform.translation, t.transform.rotation
                tree.set(t.header.frame_id, t.child_frame_id, (tr.x, tr.y, tr.z),
                         (rot.x, rot.y, rot.z, rot.w))
    return rec


def _at(times: list[float], values: list, t_s: float):
    i = bisect.bisect_right(times, t_s) - 1
    return values[max(i, 0)] if values else None


class BagView:
    """The page of one recording: the arm at the slider's time, the trail up to it."""

    def __init__(self, server, recording: Recording, resolver):
        from act_interface.tools.view.model import ArmModel
        from act_interface.tools.view.panel import ArmPanel
        from act_interface.tools.view.scene import ArmScene, frame_camera, scene_key
        self.server = server
        self.rec = recording
        run = recording.run
        self.model = ArmModel(run.urdf, resolver)
        if self.model.missing_meshes:
            raise ViewError(f'mesh files of the bag\'s robot model not found: '
                            f'{", ".join(self.model.missing_meshes)}',
                            'add the folder that holds them with --package-path')
        label = f'{run.namespace} ({run.bag.rsplit("/", 1)[-1]})'
        self.scene = ArmScene(server, scene_key(run.namespace), self.model, run.namespace)
        frame_camera(server, (0.0, 0.0, 0.0), self.model.reach_m())
        self.panel = ArmPanel(server, label, None, on_show_arm=self.scene.set_visible,
                              on_clear_trail=self.scene.clear_trail)
        gui = server.gui
        with gui.add_folder('Timeline'):
            self.slider = gui.add_slider('Time (s)', min=0.0, max=max(run.duration_s, 0.01),
                                         step=0.01, initial_value=0.0)
            self.play = gui.add_button('Play')
            self.pause = gui.add_button('Pause')
            self.speed = gui.add_dropdown('Speed', SPEEDS, initial_value=SPEEDS[0])
            self.loop = gui.add_checkbox('Loop', initial_value=False)
        self._playing = False
        self._lock = threading.Lock()
        self._shown_t = None
        self.play.on_click(lambda _e: self._set_playing(True))
        self.pause.on_click(lambda _e: self._set_playing(False))
        self.slider.on_update(lambda e: self._scrubbed() if e.client is not None else None)
        self._stopping = threading.Event()
        self._thread = threading.Thread(target=self._loop, name='act_view_bag', daemon=True)
        self.show(0.0)

    def _set_playing(self, playing: bool) -> None:
        with self._lock:
            if playing and self.slider.value >= self.rec.run.duration_s:
                self.slider.value = 0.0
            self._playing = playing

    def _scrubbed(self) -> None:
        self.show(float(self.slider.value), rebuild_trail=True)

    def start(self) -> BagView:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stopping.set()
        self._thread.join(timeout=2.0)

    def _trail_until(self, t_s: float) -> None:
        self.scene.clear_trail()
        rec = self.rec
        robot = self._robot_in_root()
        if robot is None:
            return
        end = bisect.bisect_right(rec.tcp_t_s, t_s)
        for T in rec.tcp_in_robot[:end]:
            self.scene.add_trail_point((robot @ T)[:3, 3])

    def _robot_in_root(self):
        frames = resolve_frames(self.rec.tf, self.model.root_link,
                                frame_prefix(self.rec.tcp_frame), None, None, None)
        return frames.robot_in_root

    def show(self, t_s: float, rebuild_trail: bool = False) -> None:
        """Pose everything at bag time ``t_s``."""
        rec = self.rec
        with self._lock, self.server.atomic():
            if rebuild_trail or self._shown_t is None or t_s < self._shown_t:
                self._trail_until(t_s)
            self._shown_t = t_s
            self.scene.set_joints(rec.run.positions_at(t_s))
            self.panel.set_stamp(int(rec.run.start_ns + t_s * 1e9), 'joint_states')
            tcp = _at(rec.tcp_t_s, rec.tcp_in_robot, t_s)
            tip = None if tcp is not None else self.model.link_pose(self.model.tip_link())
            frames = resolve_frames(rec.tf, self.model.root_link, frame_prefix(rec.tcp_frame),
                                    tcp, None, tip)
            self.scene.set_root(frames.root_in_world)
            self.scene.set_frames(frames.robot_in_root, frames.tcp_in_robot)
            self.scene.send_trail()
            self.panel.set_status(self._status_text(t_s, frames))

    def _status_text(self, t_s: float, frames) -> str:
        from act_interface.tools.view.status_text import status_markdown
        status = _at(self.rec.status_t_s, self.rec.status, t_s)
        text = status_markdown(self.rec.run.namespace, status, None, frames.tcp_in_tool0, True)
        return f't = {t_s:.2f} / {self.rec.run.duration_s:.2f} s  \n' + text

    def _loop(self) -> None:
        last = time.monotonic()
        while not self._stopping.wait(_TICK_S):
            now = time.monotonic()
            dt, last = now - last, now
            with self._lock:
                playing = self._playing
            if not playing:
                continue
            t = float(self.slider.value) + dt * float(self.speed.value)
            duration = self.rec.run.duration_s
            if t >= duration:
                if self.loop.value:
                    t = 0.0
                else:
                    t = duration
                    with self._lock:
                        self._playing = False
            self.slider.value = round(t, 2)
            self.show(t)
