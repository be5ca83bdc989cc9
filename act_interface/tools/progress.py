"""actctl's progress bars, drawn by ``tqdm``: a live bar on stderr, or the bar as text.

Fractions are 0..1 (clamped); the bar reads ``[#####-----]  50.0 %``.
"""

from __future__ import annotations

import sys
from typing import TextIO

from tqdm import tqdm

__all__ = ['ProgressBar', 'bar_text']

_ASCII = '-#'      # empty, full: plain ASCII, readable in any terminal and log file


def _format(width: int) -> str:
    return '[{bar:' + str(width) + '}] {percentage:5.1f} %{postfix}'


def _clamp(fraction: float) -> float:
    return min(max(float(fraction), 0.0), 1.0)


def bar_text(fraction: float, width: int = 20) -> str:
    """The bar of ``fraction`` (0..1) as one line of text, ``width`` characters between the
    brackets (the status view)."""
    return tqdm.format_meter(_clamp(fraction), 1.0, 0.0, bar_format=_format(width), ascii=_ASCII)


class ProgressBar:
    """A bar redrawn in place on ``file`` (stderr) as :meth:`show` is called; :meth:`close`
    ends its line.

    :param width: characters between the brackets.
    """

    def __init__(self, file: TextIO | None = None, width: int = 30):
        self._file, self._width = file, width
        self._bar = None          # drawn from the first show() on: no news, no bar
        self.fraction = 0.0

    def show(self, fraction: float, note: str = '') -> None:
        """Draw ``fraction`` (0..1), ``note`` after the percentage."""
        if self._bar is None:
            self._bar = tqdm(total=1.0, file=self._file or sys.stderr, ascii=_ASCII,
                             bar_format=_format(self._width), mininterval=0.0, leave=True)
        self.fraction = _clamp(fraction)
        self._bar.n = self.fraction
        self._bar.postfix = note or None
        self._bar.refresh()

    @property
    def shown(self) -> bool:
        """Whether anything was drawn."""
        return self._bar is not None

    def close(self) -> None:
        """End the bar's line (nothing when nothing was drawn)."""
        if self._bar is not None:
            self._bar.close()

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
