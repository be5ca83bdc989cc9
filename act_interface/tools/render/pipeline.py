"""``render``: a bag's arm as an animation (.gif, .mp4) or a strip of key frames (.png).

The fixed steps: the encoder and the output file first (refused before any work) -> the arm
from the bag (:mod:`.bagdata`) -> its URDF checked (:mod:`.urdf`) and loaded into PyBullet
(:mod:`.scene`) -> the control point's path by forward kinematics -> the camera framed on the
arm's reach over the run (:mod:`.camera`) -> each frame rendered, path and time drawn over it
(:mod:`.draw`) -> written beside the output and renamed onto it (:mod:`.output`).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from PIL import Image

from act_interface.tools.render.bagdata import ArmRun, load_run
from act_interface.tools.render.camera import Camera, frame_camera
from act_interface.tools.render.draw import LABEL_BG, LABEL_FG, PATH_RGB, TIP_RGB, overlay
from act_interface.tools.render.errors import RenderError
from act_interface.tools.render.options import RenderOptions
from act_interface.tools.render.output import (
    atomic_output,
    find_ffmpeg,
    gif_durations_ms,
    write_gif,
    write_mp4,
    write_png,
)
from act_interface.tools.render.scene import ArmScene
from act_interface.tools.render.urdf import read_urdf, tip_link_of

__all__ = ['STRIP_GAP_PX', 'RenderResult', 'animation_times', 'render']

MAX_PATH_POINTS = 4000      # FK samples of the path (a long 1 kHz run is subsampled)
REACH_SAMPLES = 60          # poses whose link boxes frame the default camera
STRIP_GAP_PX = 3            # grey gap between the key frames of a .png strip
_GAP_RGB = (200, 200, 205)


@dataclasses.dataclass
class RenderResult:
    """What :func:`render` wrote."""

    output: str
    kind: str                     # 'gif' | 'mp4' | 'png'
    frames: int                   # animation frames, or key frames in the strip
    size_px: tuple[int, int]      # of the picture (a strip: all its key frames)
    namespace: str
    duration_s: float             # of the run (first to last joint_states message)
    frame_s: float                # picture seconds per animation frame
    tip_link: str
    joints: list[str]             # joint_states names that pose the model
    ignored_joints: list[str]     # joint_states names the URDF has no movable joint for
    camera: Camera
    seconds: float                # wall time of the whole render

    def __str__(self) -> str:
        w, h = self.size_px
        what = (f'{self.frames} frames at {1.0 / self.frame_s:.3g} fps' if self.kind != 'png'
                else f'{self.frames} key frames')
        return (f'{self.kind}, {w}x{h} px, {what}, run of {self.duration_s:.2f} s in '
                f'{self.namespace}, path of {self.tip_link}, rendered in {self.seconds:.1f} s')


def animation_times(duration_s: float, fps: float, speed: float,
                    max_frames: int) -> tuple[np.ndarray, float]:
    """(bag times of the frames, picture seconds per frame): one frame every ``speed / fps``
    bag seconds; beyond ``max_frames``, that many spread over the whole run, each shown
    longer, so the animation still lasts ``duration_s / speed``."""
    step = speed / fps
    n = int(np.floor(duration_s / step + 1e-9)) + 1
    if n <= max_frames:
        return np.arange(n) * step, 1.0 / fps
    return np.linspace(0.0, duration_s, max_frames), duration_s / speed / max(max_frames - 1, 1)


def render(bag_path, options: RenderOptions) -> RenderResult:
    """Draw the arm of ``bag_path`` into ``options.output`` (see :class:`RenderOptions`).

    :raises BagError: the bag cannot be read.
    :raises RenderError: nothing to draw (no robot_description, no joint_states, a URDF with
        meshes, joint names that do not match...), no MP4 encoder, an unwritable output.
    """
    t0 = time.perf_counter()
    exe = find_ffmpeg() if options.kind == 'mp4' else None
    with atomic_output(options.output) as tmp:
        run = load_run(bag_path, options.namespace)
        parsed = read_urdf(run.urdf)
        tip = tip_link_of(parsed, options.tip_link)
        joints = [n for n in run.joint_names if n in parsed.movable_joints]
        if not joints:
            raise RenderError(f'no joint_states name ({", ".join(run.joint_names)}) is a movable '
                              f'joint of the URDF {parsed.robot_name!r} '
                              f'({", ".join(parsed.movable_joints)})',
                              'record joint_states and robot_description from the same node')
        with ArmScene(run.urdf, parsed, tip) as scene:
            path_t, path_xyz = _tip_path(scene, run)
            lower, upper = _reach(scene, run, path_xyz)
            camera = frame_camera(options.camera, lower, upper, options.size_px)
            scene.add_floor(lower, upper)
            draw = _Drawer(scene, run, camera, path_t, path_xyz)
            if options.kind == 'png':
                frames, frame_s, size = _strip(draw, run, options, tmp)
            else:
                frames, frame_s, size = _animation(draw, run, options, tmp, exe)
    return RenderResult(options.output, options.kind, frames, size, run.namespace,
                        run.duration_s, frame_s, tip, joints,
                        [n for n in run.joint_names if n not in parsed.movable_joints], camera,
                        time.perf_counter() - t0)


def _tip_path(scene: ArmScene, run: ArmRun) -> tuple[np.ndarray, np.ndarray]:
    """(times, (N, 3) positions) of the tip link over the run, by FK, at most
    MAX_PATH_POINTS samples."""
    rows = np.unique(np.linspace(0, len(run.t_s) - 1, min(len(run.t_s), MAX_PATH_POINTS))
                     .round().astype(int))
    xyz = np.empty((len(rows), 3))
    for k, r in enumerate(rows):
        scene.set_joints(run.positions_at(run.t_s[r]))
        xyz[k] = scene.tip_position()
    return run.t_s[rows], xyz


def _reach(scene: ArmScene, run: ArmRun, path_xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The box around every link over the run (REACH_SAMPLES poses) and the whole path."""
    lows, highs = [path_xyz.min(axis=0)], [path_xyz.max(axis=0)]
    for t in np.linspace(0.0, run.duration_s, REACH_SAMPLES):
        scene.set_joints(run.positions_at(t))
        lo, hi = scene.bounds()
        lows.append(lo)
        highs.append(hi)
    return np.min(lows, axis=0), np.max(highs, axis=0)


class _Drawer:
    """One picture of the arm at a bag time, with the path and a label drawn over it."""

    def __init__(self, scene: ArmScene, run: ArmRun, camera: Camera, path_t: np.ndarray,
                 path_xyz: np.ndarray):
        self.scene, self.run, self.camera = scene, run, camera
        px, front = camera.project(path_xyz)
        self.path_t, self.path_px = path_t[front], px[front]   # points behind it: left out

    def picture(self, t_s: float, label: str, whole_path: bool) -> Image.Image:
        """The arm at ``t_s``; the path up to ``t_s`` (``whole_path``: all of it)."""
        self.scene.set_joints(self.run.positions_at(t_s))
        rgb = self.scene.image(self.camera.view, self.camera.projection, self.camera.size_px)
        tip_px, front = self.camera.project(self.scene.tip_position())
        tip = tip_px[0] if front[0] else None
        if whole_path:
            pts = self.path_px
        else:
            pts = self.path_px[:int(np.searchsorted(self.path_t, t_s, side='right'))]
            if tip is not None:      # the path reaches the arm where it is now
                pts = np.vstack([pts, tip])
        return overlay(rgb, pts, tip, label)


def _animation(draw: _Drawer, run: ArmRun, options: RenderOptions, tmp: str,
               exe: str | None) -> tuple[int, float, tuple[int, int]]:
    times, frame_s = animation_times(run.duration_s, options.fps, options.speed,
                                     options.max_frames)
    total = run.duration_s

    def frames():
        for t in times:
            yield draw.picture(float(t), f't = {t:.2f} s / {total:.2f} s', whole_path=False)

    if options.kind == 'mp4':
        write_mp4(frames(), tmp, frame_s, options.size_px, exe)
    else:
        probe = _palette_probe(draw, total)
        write_gif(frames(), tmp, gif_durations_ms(len(times), frame_s), probe)
    return len(times), frame_s, options.size_px


def _palette_probe(draw: _Drawer, total_s: float) -> Image.Image:
    """The first and last pictures (the last with the whole path) and swatches of the drawn
    colours: what every GIF frame's colours are taken from."""
    a = draw.picture(0.0, f't = {0.0:.2f} s / {total_s:.2f} s', whole_path=False)
    b = draw.picture(total_s, f't = {total_s:.2f} s / {total_s:.2f} s', whole_path=True)
    swatch = 24
    probe = Image.new('RGB', (a.width * 2 + swatch, a.height), LABEL_BG)
    probe.paste(a, (0, 0))
    probe.paste(b, (a.width, 0))
    for i, c in enumerate((PATH_RGB, TIP_RGB, LABEL_FG, LABEL_BG)):
        probe.paste(c, (2 * a.width, i * swatch, 2 * a.width + swatch, (i + 1) * swatch))
    return probe


def _strip(draw: _Drawer, run: ArmRun, options: RenderOptions,
           tmp: str) -> tuple[int, float, tuple[int, int]]:
    w, h = options.size_px
    n = options.frames
    strip = Image.new('RGB', (n * w + (n - 1) * STRIP_GAP_PX, h), _GAP_RGB)
    for i, t in enumerate(np.linspace(0.0, run.duration_s, n)):
        strip.paste(draw.picture(float(t), f't = {t:.2f} s', whole_path=True),
                    (i * (w + STRIP_GAP_PX), 0))
    write_png(strip, tmp)
    return n, run.duration_s / max(n - 1, 1), strip.size
