"""Writing the pictures: GIF and PNG with Pillow, MP4 through an ffmpeg encoder when one is
installed; every file written beside its final name and renamed onto it at the end, so a
failure leaves nothing half-written.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import subprocess
import tempfile
from collections.abc import Iterable, Iterator

import numpy as np
from PIL import Image

from act_interface.tools.render.errors import RenderError

__all__ = ['atomic_output', 'find_ffmpeg', 'gif_durations_ms', 'write_gif', 'write_mp4',
           'write_png']

_NO_ENCODER_FIX = ('install one: `pip install imageio-ffmpeg` (into the venv; it ships an ffmpeg '
                   'binary) or `apt-get install ffmpeg`; or write a .gif instead')


@contextlib.contextmanager
def atomic_output(final) -> Iterator[str]:
    """A new file beside ``final`` to write; renamed onto ``final`` when the block ends
    normally, removed when it raises. Created at once, so an unwritable place is refused
    before any work."""
    final = os.path.abspath(os.fspath(final))
    folder, base = os.path.split(final)
    if not os.path.isdir(folder):
        raise RenderError(f'output folder {folder} does not exist', 'create it first')
    tmp = os.path.join(folder, f'.{base}.{os.getpid()}.{secrets.token_hex(3)}.partial')
    try:
        with open(tmp, 'xb'):
            pass
    except OSError as exc:
        raise RenderError(f'cannot write into {folder}: {exc.strerror}',
                          'choose another output folder') from None
    try:
        yield tmp
        os.replace(tmp, final)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)


def gif_durations_ms(n: int, frame_s: float) -> list[int]:
    """Per-frame GIF delays (whole 1/100 s, the format's unit) whose running sum stays within
    5 ms of ``k * frame_s``: 1/15 s frames get 70, 60, 70, 70, 60... ms, so the animation
    keeps real time instead of running 10 % fast."""
    ends = np.round(np.arange(1, n + 1) * frame_s * 100.0).astype(int)
    return [int(v) * 10 for v in np.diff(np.r_[0, ends]).clip(min=1)]


def write_gif(frames: Iterable[Image.Image], path: str, durations_ms: list[int],
              palette_probe: Image.Image) -> None:
    """An endlessly looping GIF. Every frame uses the one palette made from
    ``palette_probe`` (without dithering), so what stands still is pixel-identical from frame
    to frame (and GIF's frame differencing keeps the file small)."""
    palette = palette_probe.convert('RGB').quantize(colors=256,
                                                    method=Image.Quantize.MEDIANCUT)

    def indexed(img):
        return img.convert('RGB').quantize(palette=palette, dither=Image.Dither.NONE)

    it = iter(frames)
    first = indexed(next(it))
    first.save(path, format='GIF', save_all=True, append_images=(indexed(f) for f in it),
               duration=durations_ms, loop=0, optimize=False)


def write_png(img: Image.Image, path: str) -> None:
    img.save(path, format='PNG')


def find_ffmpeg() -> str:
    """The ffmpeg program: imageio-ffmpeg's if that package is installed, else ``ffmpeg`` on
    PATH.

    :raises RenderError: neither is there.
    """
    try:
        import imageio_ffmpeg  # noqa: PLC0415 (optional)
        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        pass
    exe = shutil.which('ffmpeg')
    if exe is None:
        raise RenderError('writing .mp4 needs an ffmpeg encoder, and neither the Python package '
                          'imageio-ffmpeg nor an ffmpeg program on PATH is installed',
                          _NO_ENCODER_FIX)
    return exe


def _codec_args(exe: str) -> list[str]:
    """H.264 when this ffmpeg has it (builds without GPL parts lack it), else MPEG-4 part 2."""
    try:
        encoders = subprocess.run([exe, '-hide_banner', '-encoders'], capture_output=True,
                                  text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError) as exc:
        raise RenderError(f'the ffmpeg program {exe} does not run ({exc})', _NO_ENCODER_FIX) \
            from None
    if ' libx264 ' in encoders:
        return ['-c:v', 'libx264', '-crf', '20', '-preset', 'medium']
    return ['-c:v', 'mpeg4', '-q:v', '3']


def write_mp4(frames: Iterable[Image.Image], path: str, frame_s: float,
              size_px: tuple[int, int], exe: str) -> None:
    """An MP4 (yuv420p, so every player shows it; odd sizes padded by one pixel) from RGB
    frames piped to ffmpeg."""
    w, h = size_px
    cmd = [exe, '-hide_banner', '-loglevel', 'error', '-y', '-f', 'rawvideo',
           '-pix_fmt', 'rgb24', '-s', f'{w}x{h}', '-framerate', f'{1.0 / frame_s:.6f}',
           '-i', '-', '-vf', 'pad=ceil(iw/2)*2:ceil(ih/2)*2', *_codec_args(exe),
           '-pix_fmt', 'yuv420p', '-movflags', '+faststart', '-f', 'mp4', path]
    with tempfile.TemporaryFile() as err:       # a file, not a pipe: ffmpeg never blocks on it
        proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                stderr=err)
        try:
            for f in frames:
                proc.stdin.write(f.convert('RGB').tobytes())
        except BrokenPipeError:
            pass                                # ffmpeg stopped; its message is in err
        finally:
            with contextlib.suppress(BrokenPipeError):
                proc.stdin.close()
            rc = proc.wait()
        if rc != 0:
            err.seek(0)
            text = err.read().decode('utf-8', 'replace').strip().splitlines()
            raise RenderError(f'ffmpeg failed (exit {rc}): {" / ".join(text[-3:]) or "no message"}',
                              'check the ffmpeg install, or write a .gif')
