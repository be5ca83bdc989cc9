"""Posture: the struct_flag of a joint vector, a requested struct_flag, the elbow swivel.

The bits and which of them a kind uses are in :mod:`act_interface.robot.kinds`; what each bit
means geometrically per family is here (docs/kinematics.md).
"""

from __future__ import annotations

import math

import numpy as np

from act_interface.errors import ActValueError
from act_interface.kinematics.analytic import PlanarArmSolver, swivel_angle
from act_interface.kinematics.model import ArmModel
from act_interface.robot.kinds import (
    ABOVE,
    ALL_BITS,
    BELOW,
    ELBOW_FREE,
    FLIP,
    LEFTY,
    NOFLIP,
    POSTURE_PAIRS,
    RIGHTY,
    KindSpec,
)

__all__ = ['Postures', 'posture_mask']

_Y = np.array([0.0, 1.0, 0.0])


def posture_mask(want: int) -> int:
    """Both bits of every posture pair that ``want`` selects (the bits a solution must match)."""
    mask = 0
    for a, b, _ in POSTURE_PAIRS:
        if want & (a | b):
            mask |= a | b
    return mask


class Postures:
    """struct_flag bits and swivel angle of the joint vectors of one arm.

    :param analytic: the arm's closed-form solver or ``None`` (its structure defines the
        branches where it exists).
    """

    def __init__(self, model: ArmModel, spec: KindSpec, analytic=None):
        self.model = model
        self.spec = spec
        self.analytic = analytic

    def posture(self, q) -> int:
        """struct_flag bits of ``q``: one bit of each pair meaningful for the kind.

        Definitions (docs/kinematics.md): SCARA righty = J2 turned counter-clockwise
        (seen from above, J2 >= 0 about +z); 5/6-axis righty = wrist point in front of the J1
        axis, above = elbow on the upper side of the shoulder-wrist line in the arm plane,
        no-flip = J5 >= 0 (6-axis) / cos J5 >= 0 (5-axis); 7-axis: the signs of J2, J4, J6
        (rotation about +y: J2 >= 0 righty, -J4 >= 0 above, J6 >= 0 no-flip).
        """
        q = np.asarray(q, dtype=float)
        a = self.analytic
        spec = self.spec
        if not spec.posture_bits:
            return 0
        if spec.kind == 'scara':
            s2 = a.s[1] if a is not None else 1.0
            return RIGHTY if s2 * q[1] >= 0 else LEFTY
        g = self.model.geometry
        if spec.swivel:
            sg = [float(np.dot(g.axis[i], _Y)) for i in (1, 3, 5)]
            bits = RIGHTY if sg[0] * q[1] >= 0 else LEFTY
            bits |= ABOVE if sg[1] * q[3] >= 0 else BELOW
            bits |= NOFLIP if sg[2] * q[5] >= 0 else FLIP
            return bits
        if isinstance(a, PlanarArmSolver):
            bits = RIGHTY if a.wrist_forward(q) >= 0 else LEFTY
            bits |= ABOVE if a.elbow_side(q) > 0 else BELOW
        else:
            S, E, W = self.model.sew_points(q)
            f = np.array([math.cos(q[0]), math.sin(q[0])])
            ws = (f @ (W - S)[:2], (W - S)[2])
            es = (f @ (E - S)[:2], (E - S)[2])
            bits = RIGHTY if ws[0] >= 0 else LEFTY
            bits |= ABOVE if ws[0] * es[1] - ws[1] * es[0] > 0 else BELOW
        if spec.axis_num == 6:
            s5 = float(np.dot(g.axis[4], _Y)) or 1.0
            bits |= NOFLIP if s5 * q[4] >= 0 else FLIP
        else:
            bits |= NOFLIP if math.cos(q[4]) >= 0 else FLIP
        return bits

    def elbow_angle(self, q) -> float:
        """Swivel angle of the elbow (rad, 7-axis; 0 for other kinds)."""
        if not self.spec.swivel or not self.model.has_sew_frames:
            return 0.0
        S, E, W = self.model.sew_points(q)
        return swivel_angle(S, E, W)

    def check_flag(self, struct_flag) -> tuple[int, bool]:
        """Validate a requested struct_flag.

        :returns: ``(want, swivel_free)``: the posture bits meaningful for the kind, and
            whether bit 0x40 frees the swivel (7-axis only).
        :raises ActValueError: not an integer of the bits, or both bits of a pair set.
        """
        if isinstance(struct_flag, bool) or int(struct_flag) != struct_flag or struct_flag < 0 \
                or struct_flag > ALL_BITS:
            raise ActValueError(f'struct_flag {struct_flag!r} is not valid: use 0 (nearest) or '
                                'bits 0x01 righty, 0x02 lefty, 0x04 above, 0x08 below, 0x10 '
                                'no-flip, 0x20 flip, 0x40 elbow free')
        struct_flag = int(struct_flag)
        for a, b, name in POSTURE_PAIRS:
            if struct_flag & a and struct_flag & b:
                raise ActValueError(f'struct_flag 0x{struct_flag:02x} sets both bits of the '
                                    f'{name} pair (0x{a:02x} and 0x{b:02x}); set one or neither')
        return (struct_flag & self.spec.posture_bits,
                bool(struct_flag & ELBOW_FREE) and self.spec.swivel)
