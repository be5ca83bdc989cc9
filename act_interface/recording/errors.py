"""The two errors of the recording package, both :class:`act_interface.errors.ActError`."""

from __future__ import annotations

from act_interface.errors import ActError

__all__ = ['BagError', 'RecorderError']


class RecorderError(ActError):
    """The recorder cannot do what was asked (closed, unknown topic, I/O failure), or a type's
    definition is not installed."""


class BagError(ActError):
    """The file is not a readable bag (not MCAP, no such file, undecodable type...)."""
