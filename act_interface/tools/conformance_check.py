"""What every conformance check shares: its result record, how it fails or is skipped, the
robot kind of an axis count and the angle between two rotations.

A module of its own so the runner (:mod:`conformance`) and the check modules it loads
(``conformance_basic``, ``_motion``, ``_settings``, ``_edges``) import it, not each other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ['Check', 'CheckFailed', 'CheckSkipped', 'angle_deg']


@dataclass
class Check:
    name: str
    passed: bool | None   # None = skipped (allowed)
    detail: str = ''
    id: str = ''


class CheckFailed(Exception):
    pass


class CheckSkipped(Exception):
    pass


def angle_deg(R0, R1) -> float:
    """The angle between two rotations (deg)."""
    c = (np.trace(np.asarray(R0).T @ np.asarray(R1)) - 1.0) / 2.0
    return math.degrees(math.acos(max(-1.0, min(1.0, float(c)))))
