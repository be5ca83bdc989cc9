"""An unbuffered output file: what the recorder's crash safety rests on."""

from __future__ import annotations

import os

__all__ = ['DirectFile']


class DirectFile:
    """A write-only file whose writes go straight to the OS (no user-space buffer).

    The mcap writer buffers each record group itself and writes it whole, so at every chunk
    end the chunk and its message indexes are in the kernel: a killed process loses nothing
    the writer had finished.
    """

    def __init__(self, path: str, fsync: bool):
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        self._pos = 0
        self._fsync = fsync

    def write(self, data) -> int:
        view = memoryview(data)
        while view:
            n = os.write(self._fd, view)
            view = view[n:]
            self._pos += n
        return len(data)

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        if self._fsync:
            os.fsync(self._fd)

    def close(self) -> None:
        if self._fd >= 0:
            fd, self._fd = self._fd, -1
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
