"""Posture: the struct_flag of a joint vector, a requested struct_flag, the elbow swivel.

The bits and which of them a kind uses are in :mod:`act_interface.robot.kinds`; what each bit
means geometrically per family is here (docs/kinematics.md).
"""

from __future__ import annotations

import math

import numpy as np

from act_interface.errors import ActValueError
from act_interface.geometry import VectorLike
from act_interface.kinematics.analytic import (
    ClosedFormSolver,
    Geometry,
    PlanarArmSolver,
    ScaraSolver,
    cross,
    swivel_angle,
)
from act_interface.kinematics.model import ArmModel
from act_interface.kinematics.rot3 import dot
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

__all__ = ['ArmPlane', 'Postures', 'axis_sense', 'posture_mask']

_Y = np.array([0.0, 1.0, 0.0])


def axis_sense(axis: VectorLike) -> float:
    """+1 / -1: the sign of the axis's largest base component at q = 0 (a joint turning about
    -y counts as turning about +y with its value negated)."""
    a = np.asarray(axis, dtype=float)
    return 1.0 if a[int(np.argmax(np.abs(a)))] >= 0 else -1.0


def _nearest_on(p, a, p_other, a_other) -> np.ndarray:
    """The point of line (p, a) nearest line (p_other, a_other) (p itself when parallel)."""
    w = p - p_other
    b = float(a @ a_other)
    den = 1.0 - b * b
    if den < 1e-12:
        # parallel: the foot of the perpendicular from p_other
        return p + float((p_other - p) @ a) * a
    t = (b * float(a_other @ w) - float(a @ w)) / den
    return p + t * a


class ArmPlane:
    """Shoulder / elbow / wrist points and the arm plane of any 5- or 6-axis chain.

    S = the point of the J2 axis nearest the J1 axis, E = the point of the J3 axis nearest
    S's line (J2), W = the point of the J4 axis nearest the J5 axis (the wrist centre of a
    spherical wrist, the J4 / J5 crossing of UR and xArm wrists), and the flange-side wrist
    point Wf = the point of the J6 axis nearest the J5 axis (fixed in the flange frame: the
    same for every branch of a pose; = W for a spherical wrist); forward = the J1 rotation of
    the horizontal direction from the J1 axis to W at q = 0 (of J2 x J1 when W is on the J1
    axis).  Righty: Wf in front of the J1 axis; above: E above the S-W line in the arm plane
    (docs/kinematics.md).
    """

    def __init__(self, model: ArmModel, g: Geometry) -> None:
        a, p = g.axis, g.point
        self.h1 = a[0].copy()
        S = _nearest_on(p[1], a[1], p[0], a[0])
        E = _nearest_on(p[2], a[2], S, a[1])
        W = _nearest_on(p[3], a[3], p[4], a[4])
        self.model = model
        pts = [(1, S), (2, E), (3, W)]
        if g.n > 5:
            pts.append((5, _nearest_on(p[5], a[5], p[4], a[4])))
        self.attached = model.attach_points(pts)
        v = W - S
        v = v - (v @ a[0]) * a[0] - (v @ a[1]) * a[1]
        if np.linalg.norm(v) < 1e-3:
            v = np.cross(a[1], a[0])
        self.f0 = v / np.linalg.norm(v)
        self.hf0 = cross(self.h1, self.f0)
        # J5 = q5s makes J6 parallel to J4 (the wrist singularity), usually 0
        h4, h5, h6 = a[3], a[4], a[5] if g.n > 5 else a[4]
        u, w = h6 - (h6 @ h5) * h5, h4 - (h4 @ h5) * h5
        self.q5s = (math.atan2(float(h5 @ np.cross(u, w)), float(u @ w))
                    if np.linalg.norm(u) > 1e-9 and np.linalg.norm(w) > 1e-9 else 0.0)
        if abs(self.q5s) > math.pi / 2:     # J6 antiparallel to J4 at that angle: use it
            self.q5s = math.remainder(self.q5s + math.pi, 2 * math.pi)
        self.s5 = axis_sense(h5)
        self._h, self._f0, self._hf0 = (tuple(float(x) for x in v)
                                        for v in (self.h1, self.f0, self.hf0))

    def bits(self, q: VectorLike) -> int:
        """Righty / lefty and above / below of ``q``."""
        pts = self.model.joint_points(q, self.attached)
        S, E, W = pts[:3]
        c, s = math.cos(q[0]), math.sin(q[0])
        h, f0, hf0 = self._h, self._f0, self._hf0
        # Rodrigues rotation of f0 (perpendicular to h) about h by q1
        f = (f0[0] * c + hf0[0] * s, f0[1] * c + hf0[1] * s, f0[2] * c + hf0[2] * s)
        ws = (W[0] - S[0], W[1] - S[1], W[2] - S[2])
        es = (E[0] - S[0], E[1] - S[1], E[2] - S[2])
        wx, wz, ex, ez = dot(ws, f), dot(ws, h), dot(es, f), dot(es, h)
        front = ws if len(pts) == 3 else \
            (pts[3][0] - S[0], pts[3][1] - S[1], pts[3][2] - S[2])
        bits = RIGHTY if dot(front, f) >= 0 else LEFTY
        bits |= ABOVE if wx * ez - wz * ex > 0 else BELOW
        return bits

    def flip(self, q5: float) -> int:
        """No-flip / flip of a 6-axis J5 value (sign of sin(J5 - q5s), J5's sense)."""
        return NOFLIP if self.s5 * math.sin(q5 - self.q5s) >= 0 else FLIP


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

    def __init__(self, model: ArmModel, spec: KindSpec,
                 analytic: ClosedFormSolver | None = None) -> None:
        self.model = model
        self.spec = spec
        self.analytic = analytic
        g = model.geometry
        self.plane = None
        if spec.kind == 'articulated' and not spec.swivel and not isinstance(
                analytic, PlanarArmSolver):
            self.plane = ArmPlane(model, g)
        #: 7-axis: the senses of J2, J4, J6
        self.senses = [axis_sense(g.axis[i]) for i in (1, 3, 5)] if spec.swivel else None

    def posture(self, q: VectorLike) -> int:
        """struct_flag bits of ``q``: one bit of each pair meaningful for the kind.

        Definitions (docs/kinematics.md): SCARA righty = J2 turned counter-clockwise
        (seen from above, J2 >= 0 about +z); 5/6-axis righty = wrist point in front of the J1
        axis, above = elbow on the upper side of the shoulder-wrist line in the arm plane
        (:class:`ArmPlane` for any geometry), no-flip = J5 >= 0 (6-axis, from the wrist
        singularity) / cos J5 >= 0 (5-axis); 7-axis: the signs of sin J2, sin J4, sin J6 in
        each axis's sense (:func:`axis_sense`: J2 >= 0 righty, -J4 >= 0 above on an arm whose
        J4 turns about -y, J6 >= 0 no-flip).
        """
        # Python floats: the math below is scalar (numpy scalars cost 3x as much)
        q = q.tolist() if isinstance(q, np.ndarray) else [float(x) for x in q]
        a = self.analytic
        spec = self.spec
        if not spec.posture_bits:
            return 0
        if spec.kind == 'scara':
            s2 = a.s[1] if isinstance(a, ScaraSolver) else 1.0
            return RIGHTY if s2 * q[1] >= 0 else LEFTY
        if spec.swivel:
            sg = self.senses
            assert sg is not None                  # set for every swivel arm
            bits = RIGHTY if sg[0] * math.sin(q[1]) >= 0 else LEFTY
            bits |= ABOVE if sg[1] * math.sin(q[3]) >= 0 else BELOW
            bits |= NOFLIP if sg[2] * math.sin(q[5]) >= 0 else FLIP
            return bits
        if self.plane is None:
            assert isinstance(a, PlanarArmSolver)   # the arm plane stands in for any other
            bits = RIGHTY if a.wrist_forward(q) >= 0 else LEFTY
            bits |= ABOVE if a.elbow_side(q) > 0 else BELOW
            if spec.axis_num == 6:
                s5 = float(np.dot(self.model.geometry.axis[4], _Y)) or 1.0
                return bits | (NOFLIP if s5 * q[4] >= 0 else FLIP)
        else:
            bits = self.plane.bits(q)
            if spec.axis_num == 6:
                return bits | self.plane.flip(q[4])
        return bits | (NOFLIP if math.cos(q[4]) >= 0 else FLIP)

    def elbow_angle(self, q: VectorLike) -> float:
        """Swivel angle of the elbow (rad, 7-axis; 0 for other kinds)."""
        if not self.spec.swivel or not self.model.has_sew_frames:
            return 0.0
        S, E, W = self.model.sew_points(q)
        return swivel_angle(S, E, W)

    def check_flag(self, struct_flag: int) -> tuple[int, bool]:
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
