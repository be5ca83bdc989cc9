"""Units at the ACT boundary, in one place.

Inside the core everything is SI (m, rad, s).  At the ACT boundary values are in mm and
degree (the spec's revision) or, with the node parameter ``units:=si``, in m and rad.
Joint values depend on the joint: revolute joints in deg (rad), prismatic joints in mm (m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ['DEG_PER_RAD', 'MM_PER_M', 'MS_PER_S', 'M_PER_MM', 'PRISMATIC', 'RAD_PER_DEG',
           'REVOLUTE', 'Units']

# The unit factors, one name each: multiply a value in the unit after PER to get the first.
MM_PER_M = 1000.0
M_PER_MM = 1e-3
DEG_PER_RAD = 180.0 / math.pi
RAD_PER_DEG = math.pi / 180.0
MS_PER_S = 1000.0

REVOLUTE = 'revolute'
PRISMATIC = 'prismatic'


@dataclass(frozen=True)
class Units:
    """Conversion between ACT values and SI.

    :ivar mode: ``'mm_deg'`` (default of the spec's revision) or ``'si'``.
    """

    mode: str = 'mm_deg'

    def __post_init__(self):
        if self.mode not in ('mm_deg', 'si'):
            raise ValueError(f"units must be 'mm_deg' or 'si', not {self.mode!r}")

    @property
    def length(self) -> float:
        """ACT length units per metre (1000 for mm, 1 for m)."""
        return MM_PER_M if self.mode == 'mm_deg' else 1.0

    @property
    def angle(self) -> float:
        """ACT angle units per radian."""
        return DEG_PER_RAD if self.mode == 'mm_deg' else 1.0

    @property
    def length_name(self) -> str:
        return 'mm' if self.mode == 'mm_deg' else 'm'

    @property
    def angle_name(self) -> str:
        return 'deg' if self.mode == 'mm_deg' else 'rad'

    def position_text(self, p_m) -> str:
        """A position (m) as ``(x, y, z) mm`` (or ``m``) for messages, to the micrometre."""
        decimals = 3 if self.mode == 'mm_deg' else 6
        return ('(' + ', '.join(f'{x * self.length:.{decimals}f}' for x in p_m) + ') '
                + self.length_name)

    def joint_scales(self, joint_kinds) -> np.ndarray:
        """ACT units per SI unit for each joint kind (``'revolute'`` / ``'prismatic'``)."""
        return np.array([self.angle if k == REVOLUTE else self.length for k in joint_kinds])

    def joint_unit_names(self, joint_kinds) -> list[str]:
        return [self.angle_name if k == REVOLUTE else self.length_name for k in joint_kinds]

    def joints_to_si(self, values, joint_kinds) -> np.ndarray:
        """ACT joint values (deg / mm) to SI (rad / m)."""
        return np.asarray(values, dtype=float) / self.joint_scales(joint_kinds)

    def joints_from_si(self, values_si, joint_kinds) -> np.ndarray:
        return np.asarray(values_si, dtype=float) * self.joint_scales(joint_kinds)

    def hg_to_si(self, data) -> np.ndarray:
        """ACT HgMatrix (12 values, row-major, translation in ACT length) to a 4x4 in metres."""
        m = np.asarray(data, dtype=float).reshape(3, 4)
        T = np.eye(4)
        T[:3, :3] = m[:, :3]
        T[:3, 3] = m[:, 3] / self.length
        return T

    def hg_from_si(self, T) -> list[float]:
        m = np.array(T, dtype=float)[:3, :4].copy()
        m[:, 3] *= self.length
        return [float(v) for v in m.reshape(12)]
