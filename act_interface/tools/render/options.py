"""What to draw and how: :class:`RenderOptions`, checked as a whole before the bag is read.

Every value is checked here, so a bad option is refused at once (``ActValueError``, naming the
valid range) and nothing is read or written.
"""

from __future__ import annotations

import dataclasses
import math
import os

from act_interface.errors import ActValueError

__all__ = ['OUTPUT_KINDS', 'CameraSpec', 'RenderOptions', 'output_kind', 'parse_size']

OUTPUT_KINDS = {'.gif': 'gif', '.mp4': 'mp4', '.png': 'png'}
MAX_FPS = 50.0           # GIF delays are in 1/100 s and viewers slow delays under 20 ms down
MAX_SIDE_PX = 4096
MIN_SIDE_PX = 32
MAX_STRIP_FRAMES = 24    # a strip wider than this is no longer readable


def output_kind(path) -> str:
    """``'gif'``, ``'mp4'`` or ``'png'`` from the file name's extension."""
    ext = os.path.splitext(os.fspath(path))[1].lower()
    if ext not in OUTPUT_KINDS:
        raise ActValueError(f'output {os.fspath(path)!r}: unknown extension {ext or "(none)"!r}; '
                            f'use one of {", ".join(OUTPUT_KINDS)} (animation .gif/.mp4, '
                            f'strip of key frames .png)')
    return OUTPUT_KINDS[ext]


def parse_size(text: str) -> tuple[int, int]:
    """``'480x360'`` -> (480, 360) pixels."""
    parts = text.lower().split('x')
    try:
        w, h = (int(p) for p in parts)
    except ValueError:
        raise ActValueError(f'--size {text!r}: expected WIDTHxHEIGHT in pixels, e.g. 480x360') \
            from None
    for name, v in (('width', w), ('height', h)):
        if not MIN_SIDE_PX <= v <= MAX_SIDE_PX:
            raise ActValueError(f'--size {text!r}: {name} {v} px is outside '
                                f'{MIN_SIDE_PX} .. {MAX_SIDE_PX} px')
    return w, h


def _finite(name: str, v: float) -> float:
    if not math.isfinite(v):
        raise ActValueError(f'{name} {v} is not a finite number')
    return float(v)


@dataclasses.dataclass(frozen=True)
class CameraSpec:
    """The camera, as PyBullet's ``computeViewMatrixFromYawPitchRoll`` takes it.

    ``None`` = framed automatically from the arm's reach over the run (distance, target).
    Yaw turns the camera about the world z axis, pitch tilts it (negative: looking down).
    """

    distance_m: float | None = None
    yaw_deg: float = 50.0
    pitch_deg: float = -25.0
    target_m: tuple[float, float, float] | None = None
    fov_deg: float = 40.0

    def __post_init__(self):
        if self.distance_m is not None and _finite('--camera-distance', self.distance_m) <= 0:
            raise ActValueError(f'--camera-distance {self.distance_m} m must be > 0')
        _finite('--camera-yaw', self.yaw_deg)
        if not -89.0 <= _finite('--camera-pitch', self.pitch_deg) <= 89.0:
            raise ActValueError(f'--camera-pitch {self.pitch_deg} deg is outside -89 .. 89 deg '
                                f'(-89: looking straight down)')
        if self.target_m is not None:
            if len(self.target_m) != 3:
                raise ActValueError(f'--camera-target takes X Y Z in m, got {self.target_m}')
            for v in self.target_m:
                _finite('--camera-target', v)
        if not 5.0 <= self.fov_deg <= 120.0:
            raise ActValueError(f'field of view {self.fov_deg} deg is outside 5 .. 120 deg')


@dataclasses.dataclass(frozen=True)
class RenderOptions:
    """Everything :func:`~act_interface.tools.render.render` needs besides the bag."""

    output: str
    fps: float = 15.0                # animation frames per second of the picture
    speed: float = 1.0               # bag seconds per picture second (1.0: real time)
    max_frames: int = 600            # animation cap; beyond it frames spread over the run
    frames: int = 6                  # .png: key frames in the strip
    size_px: tuple[int, int] = (480, 360)
    camera: CameraSpec = CameraSpec()
    namespace: str | None = None     # None: the one namespace holding both topics
    tip_link: str | None = None      # None: tool0, tcp, flange, else the last link

    def __post_init__(self):
        object.__setattr__(self, 'output', os.fspath(self.output))
        output_kind(self.output)
        if not 0.0 < _finite('--fps', self.fps) <= MAX_FPS:
            raise ActValueError(f'--fps {self.fps} is outside 0 .. {MAX_FPS:g} (exclusive of 0)')
        if not _finite('--speed', self.speed) > 0.0:
            raise ActValueError(f'--speed {self.speed} must be > 0 (1.0: real time)')
        if self.max_frames < 1:
            raise ActValueError(f'--max-frames {self.max_frames} must be >= 1')
        if not 1 <= self.frames <= MAX_STRIP_FRAMES:
            raise ActValueError(f'--frames {self.frames} is outside 1 .. {MAX_STRIP_FRAMES}')
        w, h = self.size_px
        if not (MIN_SIDE_PX <= w <= MAX_SIDE_PX and MIN_SIDE_PX <= h <= MAX_SIDE_PX):
            raise ActValueError(f'size {w}x{h} px is outside {MIN_SIDE_PX} .. {MAX_SIDE_PX} px '
                                f'per side')

    @property
    def kind(self) -> str:
        """``'gif'``, ``'mp4'`` or ``'png'``."""
        return output_kind(self.output)
