"""What is drawn over a rendered picture (Pillow): the control point's path so far, the
control point now, and the time label.

The path is drawn on top of the arm (not hidden behind it): it is the thing to read.
"""

from __future__ import annotations

import functools

import numpy as np
from PIL import Image, ImageDraw, ImageFont

__all__ = ['LABEL_BG', 'LABEL_FG', 'PATH_RGB', 'TIP_RGB', 'overlay']

PATH_RGB = (230, 70, 20)          # the control point's path
TIP_RGB = (200, 20, 120)          # the control point now
LABEL_FG = (20, 20, 30)
LABEL_BG = (255, 255, 255)


@functools.lru_cache(maxsize=8)
def _font(px: int):
    try:
        return ImageFont.load_default(size=px)
    except TypeError:             # Pillow without FreeType: the fixed bitmap font
        return ImageFont.load_default()


def overlay(rgb: np.ndarray, path_px: np.ndarray, tip_px: np.ndarray | None,
            label: str) -> Image.Image:
    """The picture with the path polyline ``path_px`` ((N, 2) pixels), a dot at ``tip_px``
    and ``label`` in the top left corner."""
    img = Image.fromarray(rgb)
    h = img.height
    d = ImageDraw.Draw(img)
    width = max(2, round(h / 180))
    pts = np.round(np.asarray(path_px, dtype=float).reshape(-1, 2), 1)
    if len(pts) > 1:     # a still arm repeats its point: drawn once, so still frames stay equal
        pts = pts[np.r_[True, np.any(np.diff(pts, axis=0) != 0, axis=1)]]
    if len(pts) > 1:
        d.line([tuple(p) for p in pts], fill=PATH_RGB, width=width, joint='curve')
    if tip_px is not None:
        r = width + 2
        x, y = float(tip_px[0]), float(tip_px[1])
        d.ellipse((x - r, y - r, x + r, y + r), fill=TIP_RGB)
    font = _font(max(11, round(h / 22)))
    pad = max(3, round(h / 90))
    box = d.textbbox((2 * pad, 2 * pad), label, font=font)
    d.rectangle((box[0] - pad, box[1] - pad, box[2] + pad, box[3] + pad), fill=LABEL_BG,
                outline=(170, 170, 180))
    d.text((2 * pad, 2 * pad), label, fill=LABEL_FG, font=font)
    return img
