"""Closed-form inverse kinematics of the arm families of act_interface.

Each solver is built from the Pinocchio model at q = 0 (joint axes and points in the base
frame), checks that the model has the structure it assumes (raises :class:`GeometryMismatch`
otherwise, and :class:`~act_interface.kinematics.kinematics.Kinematics` then falls back to the
numerical solver), and returns *all* candidate joint vectors of a flange target (lists of
floats: the solvers run on Python floats, :mod:`~act_interface.kinematics.rot3`); the caller
selects the branch, wraps angles into the limits and checks them.

Families (docs/kinematics.md):
- :class:`ScaraSolver`: R, R, P, R with all axes vertical.
- :class:`PlanarArmSolver`: J1 vertical, J2 / J3 parallel and horizontal, no lateral offsets
  (the shoulder on the J1 axis), and either a spherical wrist J4-J6 (6-axis) or a pitch J4 plus
  a roll J5 about the approach axis (5-axis).
- :class:`SrsSolver`: 7-axis S-R-S (spherical shoulder J1-J3, elbow J4, spherical wrist
  J5-J7), parametrised by the elbow swivel angle.

All angles in rad, lengths in m; rotations about fixed base axes use geometry.rot_*.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, TypeAlias

import numpy as np
import numpy.typing as npt

from act_interface.geometry import FloatArray, VectorLike
from act_interface.kinematics import rot3

if TYPE_CHECKING:
    from act_interface.kinematics.decomposed import DecomposedSolver
    from act_interface.kinematics.redundant import LockedJointSolver

__all__ = ['Branches', 'ClosedFormSolver', 'Geometry', 'GeometryMismatch', 'PlanarArmSolver',
           'ScaraSolver', 'SrsSolver', 'cross', 'swivel_angle']

#: what a closed form returns: every candidate joint vector (lists of floats) and the
#: geometric miss (m) when there is none
Branches = tuple[list[list[float]], float]

TWO_PI = 2.0 * math.pi
EPS_GEOM = 1e-9     # structure checks (m, rad)
EPS_SING = 1e-10    # singular configurations: a free angle is taken from the seed


class GeometryMismatch(Exception):
    """The model does not have the structure an analytic solver assumes."""


def _rot_axis(a: np.ndarray, t: float) -> np.ndarray:
    """Rotation about the unit axis ``a`` by ``t`` (Rodrigues)."""
    x, y, z = a
    c, s = math.cos(t), math.sin(t)
    C = 1.0 - c
    return np.array([[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
                     [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
                     [z * x * C - y * s, z * y * C + x * s, c + z * z * C]])


def _ry2(v, t):
    """Ry(t) acting on the (x, z) components of a vector of the arm plane."""
    c, s = math.cos(t), math.sin(t)
    return (v[0] * c + v[1] * s, -v[0] * s + v[1] * c)


def cross(a: VectorLike, b: VectorLike) -> FloatArray:
    """3-vector cross product (np.cross is slow on single vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _cross2(a, b) -> float:
    return a[0] * b[1] - a[1] * b[0]


class Geometry:
    """Joint axes and points of a serial chain at q = 0, in the base frame.

    :ivar axis: (n, 3) unit axes; :ivar point: (n, 3) points on the axes (joint origins);
    :ivar kinds: 'R' or 'P'; :ivar F0: flange pose (4x4) at q = 0.
    """

    def __init__(self, axes: npt.ArrayLike, points: npt.ArrayLike, kinds: Sequence[str],
                 F0: npt.ArrayLike):
        self.axis = np.asarray(axes, dtype=float)
        self.point = np.asarray(points, dtype=float)
        self.kinds = list(kinds)
        self.F0 = np.asarray(F0, dtype=float)
        self.n = len(self.kinds)

    def parallel(self, i: int, v: VectorLike, tol: float = EPS_GEOM) -> float:
        """Sign (+1/-1) of the axis of joint ``i`` along ``v``; GeometryMismatch if not parallel."""
        d = float(np.dot(self.axis[i], v))
        if abs(abs(d) - 1.0) > tol:
            raise GeometryMismatch(f'joint {i + 1} axis {self.axis[i]} is not parallel to {v}')
        return 1.0 if d > 0 else -1.0


def _euler_aba(M, sigma: float, seed_first: float):
    """Solve ``N = exp(a q1) exp(b q2) exp(sigma a q3)`` from ``M = P^T N P`` (rows), with
    ``P = [a, b, a x b]``, so that ``M = Rx(q1) Ry(q2) Rx(sigma q3)``.

    :returns: two (q1, q2, q3) solutions (sin q2 >= 0 and <= 0); at the singular q2 = 0 the
        first angle is the seed's.
    """
    m0, m1, m2 = M
    cb = max(-1.0, min(1.0, m0[0]))
    sb = math.sqrt(max(0.0, 1.0 - cb * cb))
    if sb < EPS_SING:
        # q2 = 0 (or pi): only q1 + q3 (or q1 - q3) is determined: keep q1 at the seed.
        beta = 0.0 if cb > 0 else math.pi
        tot = math.atan2(m2[1], m1[1])    # Rx(q1 +- q3) part
        a1 = float(seed_first)
        a3 = (tot - a1) if cb > 0 else (a1 - tot)
        return [(a1, beta, sigma * a3)]
    b = math.atan2(sb, cb)
    return [(math.atan2(m1[0], -m2[0]), b, sigma * math.atan2(m0[1], m0[2])),
            (math.atan2(-m1[0], m2[0]), -b, sigma * math.atan2(-m0[1], -m0[2]))]


def _wrist(PT, A, cz: float, sz: float, cy: float, sy: float, sigma: float, seed_first):
    """:func:`_euler_aba` of ``M = P^T Ry(ty)^T Rz(tz)^T A`` (``A = R R0^T P``; cosines and
    sines of tz, ty given): the wrist angles behind an arm whose last two rotations are
    Rz(tz) Ry(ty), in one pass on floats (the closed forms' innermost step)."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = A
    # Y = Ry(ty)^T Rz(tz)^T A, row by row
    x0, x1, x2 = cz * a00 + sz * a10, cz * a01 + sz * a11, cz * a02 + sz * a12
    y10, y11, y12 = cz * a10 - sz * a00, cz * a11 - sz * a01, cz * a12 - sz * a02
    y00, y01, y02 = cy * x0 - sy * a20, cy * x1 - sy * a21, cy * x2 - sy * a22
    y20, y21, y22 = sy * x0 + cy * a20, sy * x1 + cy * a21, sy * x2 + cy * a22
    (p0, p1, p2), (u0, u1, u2), (w0, w1, w2) = PT
    m00 = p0 * y00 + p1 * y10 + p2 * y20
    m01 = p0 * y01 + p1 * y11 + p2 * y21
    m02 = p0 * y02 + p1 * y12 + p2 * y22
    m10 = u0 * y00 + u1 * y10 + u2 * y20
    m20 = w0 * y00 + w1 * y10 + w2 * y20
    cb = max(-1.0, min(1.0, m00))
    sb = math.sqrt(max(0.0, 1.0 - cb * cb))
    if sb < EPS_SING:
        m11 = u0 * y01 + u1 * y11 + u2 * y21
        m21 = w0 * y01 + w1 * y11 + w2 * y21
        return _euler_aba(((m00, m01, m02), (m10, m11, 0.0), (m20, m21, 0.0)), sigma,
                          seed_first)
    b = math.atan2(sb, cb)
    return [(math.atan2(m10, -m20), b, sigma * math.atan2(m01, m02)),
            (math.atan2(-m10, m20), -b, sigma * math.atan2(-m01, -m02))]


def _frame_P(a, b):
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return np.column_stack([a, b, np.cross(a, b)])


# ---------------------------------------------------------------------------------------

class ScaraSolver:
    """R, R, P, R SCARA, all axes vertical."""

    def __init__(self, g: Geometry) -> None:
        if g.kinds != ['R', 'R', 'P', 'R']:
            raise GeometryMismatch('not R, R, P, R')
        z = np.array([0.0, 0.0, 1.0])
        self.s = [g.parallel(i, z) for i in range(4)]
        p1, p2, p4 = g.point[0], g.point[1], g.point[3]
        if abs(p1[0]) > EPS_GEOM or abs(p1[1]) > EPS_GEOM:
            raise GeometryMismatch('J1 axis not through the base origin')
        F0 = g.F0
        if abs(p2[1]) > EPS_GEOM or abs(F0[1, 3]) > EPS_GEOM or abs(p4[0] - F0[0, 3]) > EPS_GEOM \
                or abs(p4[1] - F0[1, 3]) > EPS_GEOM:
            raise GeometryMismatch('SCARA with lateral offsets')
        self.a1 = float(p2[0])
        self.a2 = float(F0[0, 3] - p2[0])
        if self.a1 <= 0 or self.a2 <= 0:
            raise GeometryMismatch('SCARA arm lengths not positive along +x')
        self.z0 = float(F0[2, 3])
        self.R0 = F0[:3, :3].copy()

    def reach(self) -> tuple[float, float]:
        return abs(self.a1 - self.a2), self.a1 + self.a2

    def solve(self, p_flange: VectorLike, phi: float,
              seed: VectorLike) -> tuple[list[list[float]], float]:
        """Flange position ``p_flange`` and flange yaw angle ``phi`` (R = Rz(phi) R0).

        :returns: (candidates, planar_miss_m)
        """
        x, y = float(p_flange[0]), float(p_flange[1])
        phi = float(phi)
        r2 = x * x + y * y
        a1, a2 = self.a1, self.a2
        k = (r2 - a1 * a1 - a2 * a2) / (2 * a1 * a2)
        rmin, rmax = self.reach()
        r = math.sqrt(r2)
        miss = max(0.0, r - rmax, rmin - r)
        if miss > EPS_GEOM:
            return [], miss
        k = max(-1.0, min(1.0, k))
        s1, s2, s3, s4 = self.s
        out = []
        e2 = math.acos(k)
        for t2 in ((e2, -e2) if e2 > EPS_SING else (0.0,)):
            if r < EPS_SING:
                t1 = s1 * seed[0]
            else:
                t1 = math.atan2(y, x) - math.atan2(a2 * math.sin(t2), a1 + a2 * math.cos(t2))
            q3 = s3 * (float(p_flange[2]) - self.z0)
            t4 = phi - t1 - t2
            out.append([s1 * t1, s2 * t2, q3, s4 * t4])
        return out, 0.0


class PlanarArmSolver:
    """5- or 6-axis arm whose J1 is vertical and J2, J3 (and J4 for 5 axes) are parallel.

    Shoulder S = J2 point on the J1 axis; elbow E = J3 point; wrist W = the centre of the
    spherical wrist (6-axis) or the J4 point (5-axis); the wrist point is fixed in the flange
    frame, ``W = p_F + R_F c_f``.
    """

    def __init__(self, g: Geometry) -> None:
        n = g.n
        if n not in (5, 6) or g.kinds != ['R'] * n:
            raise GeometryMismatch('not a 5/6-axis revolute arm')
        z = np.array([0.0, 0.0, 1.0])
        yv = np.array([0.0, 1.0, 0.0])
        self.n = n
        self.s1 = g.parallel(0, z)
        self.s2 = g.parallel(1, yv)
        self.s3 = g.parallel(2, yv)
        if abs(g.point[0][0]) > EPS_GEOM or abs(g.point[0][1]) > EPS_GEOM:
            raise GeometryMismatch('J1 axis not through the base origin')
        S = g.point[1].copy()
        S[1] = 0.0  # any point of the J2 axis in the x-z plane
        if abs(S[0]) > EPS_GEOM:
            raise GeometryMismatch('shoulder offset (J2 axis does not cross the J1 axis)')
        E = g.point[2].copy()
        F0 = g.F0
        W = self._spherical_wrist(g) if n == 6 else self._pitch_roll_wrist(g, yv)
        for v in (E, W):
            if abs(v[1]) > EPS_GEOM:
                raise GeometryMismatch('lateral offset in the arm')
        self.S = S
        self.u0 = (float(E[0] - S[0]), float(E[2] - S[2]))
        self.f0 = (float(W[0] - E[0]), float(W[2] - E[2]))
        self.R0 = F0[:3, :3].copy()
        self.c_f = self.R0.T @ (W - F0[:3, 3])
        # the same as Python floats for the solve (rot3)
        self._S = tuple(float(v) for v in S)
        self._cf = tuple(float(v) for v in self.c_f)
        self._s = (float(self.s1), float(self.s2), float(self.s3))
        if n == 6:
            self._B = (self.R0.T @ self.P).tolist()     # R0^T P: the wrist's target frame
            self._PT = self.P.T.tolist()
        else:
            self._R0c = tuple(float(v) for v in self.R0 @ self.c_f)
            self._a5 = tuple(float(v) for v in self.a5)
        ux, uz = self.u0
        fx, fz = self.f0
        A = ux * fx + uz * fz
        B = ux * fz - uz * fx
        self.Rr = math.hypot(A, B)
        self.gam = math.atan2(B, A)
        self.L2 = ux * ux + uz * uz + fx * fx + fz * fz
        lu, lf = math.hypot(ux, uz), math.hypot(fx, fz)
        self.rmin, self.rmax = abs(lu - lf), lu + lf

    def _spherical_wrist(self, g: Geometry) -> np.ndarray:
        """6-axis: J4-J6 intersect in the wrist point (returned); J4 perpendicular to J5."""
        a4, a5, a6 = g.axis[3], g.axis[4], g.axis[5]
        if abs(np.dot(a4, a5)) > EPS_GEOM:
            raise GeometryMismatch('J4 not perpendicular to J5')
        self.sig6 = float(np.dot(a6, a4))
        if abs(abs(self.sig6) - 1.0) > EPS_GEOM:
            raise GeometryMismatch('J6 not parallel to J4 at zero')
        W = _closest_point_on_axis(g.point[4], a5, g.point[3], a4)
        if _dist_point_axis(W, g.point[5], a6) > EPS_GEOM or \
                _dist_point_axis(W, g.point[3], a4) > EPS_GEOM:
            raise GeometryMismatch('wrist axes do not intersect')
        self.P = _frame_P(a4, a5)
        return W

    def _pitch_roll_wrist(self, g: Geometry, yv) -> np.ndarray:
        """5-axis: pitch J4 parallel to J2, J3, roll J5 about the approach axis through the J4
        point (the wrist point, returned); tool X perpendicular to J5, in the arm plane."""
        self.s4 = g.parallel(3, yv)
        a5 = g.axis[4]
        W = g.point[3].copy()
        if _dist_point_axis(W, g.point[4], a5) > EPS_GEOM:
            raise GeometryMismatch('J4 point not on the J5 axis')
        if abs(a5[1]) > EPS_GEOM:
            raise GeometryMismatch('J5 axis not in the arm plane at zero')
        self.a5 = a5.copy()
        x0 = g.F0[:3, 0]
        if abs(np.dot(x0, a5)) > EPS_GEOM:
            raise GeometryMismatch('tool X not perpendicular to J5')
        self.x0 = x0.copy()
        self.b0 = np.cross(a5, x0)
        if abs(abs(self.b0[1]) - 1.0) > EPS_GEOM:
            raise GeometryMismatch('tool X not in the arm plane at zero')
        return W

    # posture helpers (pure functions of q) -------------------------------------------
    def wrist_forward(self, q: VectorLike) -> float:
        """x of W - S along the arm's forward direction (>= 0: righty)."""
        th = self.s3 * q[2]
        f = _ry2(self.f0, th)
        K = (self.u0[0] + f[0], self.u0[1] + f[1])
        return _ry2(K, self.s2 * q[1])[0]

    def elbow_side(self, q: VectorLike) -> float:
        """cross(W - S, E - S) in the arm plane (> 0: elbow above)."""
        return _cross2(_ry2(self.f0, self.s3 * q[2]), self.u0)

    def _arm(self, W, seed, t1s=None):
        """q1, q2, q3 candidates placing the wrist point at W; returns (list, miss).

        :param t1s: the J1 angles to try (default: both that put W in the arm plane).
        """
        S = self._S
        wx, wy, wz = W
        rxy = math.hypot(wx, wy)
        out = []
        if t1s is not None:
            pass
        elif rxy < EPS_SING:
            t1s = [self.s1 * float(seed[0])]
        else:
            az = math.atan2(wy, wx)
            t1s = [az, az + math.pi if az <= 0 else az - math.pi]
        miss = math.inf
        u0x, u0z = self.u0
        f0x, f0z = self.f0
        for t1 in t1s:
            c, s = math.cos(t1), math.sin(t1)
            dx, dz = c * wx + s * wy - S[0], wz - S[2]
            d2 = dx * dx + dz * dz
            d = math.sqrt(d2)
            m = max(0.0, d - self.rmax, self.rmin - d)
            miss = min(miss, m)
            if m > EPS_GEOM:
                continue
            k = max(-1.0, min(1.0, (d2 - self.L2) / (2 * self.Rr)))
            e = math.acos(k)
            for th in ((self.gam + e, self.gam - e) if e > EPS_SING else (self.gam,)):
                if d < EPS_SING:
                    t2 = self.s2 * float(seed[1])
                else:
                    ct, st = math.cos(th), math.sin(th)
                    # K = u0 + Ry(th) f0 in the arm plane; t2 turns D onto K
                    kx, kz = u0x + f0x * ct + f0z * st, u0z - f0x * st + f0z * ct
                    t2 = math.atan2(kz, kx) - math.atan2(dz, dx)
                out.append((t1, t2, th))
        return out, (0.0 if out else miss)

    def solve6(self, T_flange: FloatArray,
               seed: VectorLike) -> tuple[list[list[float]], float]:
        """Every branch of a flange pose (4x4): ``(list of joint lists, miss_m)``."""
        R, p = rot3.pose_rows(T_flange)
        cf = self._cf
        W = rot3.times(R, cf)
        arms, miss = self._arm((p[0] + W[0], p[1] + W[1], p[2] + W[2]), seed)
        A = rot3.matmul(R, self._B)            # R R0^T P
        s1, s2, s3 = self._s
        sig, PT, seed4 = self.sig6, self._PT, seed[3]
        out = []
        for t1, t2, th in arms:
            phi = t2 + th
            # the wrist's M = P^T R3^T R R0^T P with R3 = Rz(t1) Ry(t2 + th)
            for q4, q5, q6 in _wrist(PT, A, math.cos(t1), math.sin(t1), math.cos(phi),
                                     math.sin(phi), sig, seed4):
                out.append([s1 * t1, s2 * t2, s3 * th, q4, q5, q6])
        return out, miss

    def solve5(self, p_flange: VectorLike, x_dir: VectorLike,
               seed: VectorLike) -> tuple[list[list[float]], float]:
        """Flange position and the direction of the flange X axis (rotation about it free)."""
        out = []
        px, py, pz = (float(v) for v in p_flange)
        xd = tuple(float(v) for v in x_dir)
        rxy = math.hypot(px, py)
        if rxy < EPS_SING:
            t1s = [self.s1 * float(seed[0])]
        else:
            az = math.atan2(py, px)
            t1s = [az, az + math.pi if az <= 0 else az - math.pi]
        miss = math.inf
        by = float(self.b0[1])
        x0x, x0z = float(self.x0[0]), float(self.x0[2])
        s1, s2, s3 = self._s
        s4 = float(self.s4)
        theta_seed = s2 * float(seed[1]) + s3 * float(seed[2]) + s4 * float(seed[3])
        for t1 in t1s:
            c1, sn1 = math.cos(t1), math.sin(t1)
            d = (c1 * xd[0] + sn1 * xd[1], c1 * xd[1] - sn1 * xd[0], xd[2])   # Rz(-t1) x
            s5 = max(-1.0, min(1.0, d[1] * by))
            c5a = math.sqrt(max(0.0, 1.0 - s5 * s5))
            for c5 in ((c5a, -c5a) if c5a > EPS_SING else (0.0,)):
                q5 = math.atan2(s5, c5)
                if math.hypot(d[0], d[2]) < EPS_SING:
                    theta = theta_seed
                else:
                    theta = math.atan2(c5 * x0z, c5 * x0x) - math.atan2(d[2], d[0])
                # W = p + Rz(t1) Ry(theta) Rot(a5, q5) R0 c_f
                v = rot3.rot_axis_apply(self._a5, math.cos(q5), math.sin(q5), self._R0c)
                ct, st = math.cos(theta), math.sin(theta)
                v = (ct * v[0] + st * v[2], v[1], ct * v[2] - st * v[0])
                W = (px + c1 * v[0] - sn1 * v[1], py + sn1 * v[0] + c1 * v[1], pz + v[2])
                arms, m = self._arm(W, seed, t1s=[t1])
                miss = min(miss, m)
                for _, t2, th in arms:
                    out.append([s1 * t1, s2 * t2, s3 * th, s4 * (theta - t2 - th), q5])
        return out, (0.0 if out else miss)


class SrsSolver:
    """7-axis S-R-S arm parametrised by the swivel angle of the elbow."""

    def __init__(self, g: Geometry) -> None:
        if g.n != 7 or g.kinds != ['R'] * 7:
            raise GeometryMismatch('not a 7-axis revolute arm')
        z = np.array([0.0, 0.0, 1.0])
        yv = np.array([0.0, 1.0, 0.0])
        self.s1 = g.parallel(0, z)
        self.s2 = g.parallel(1, yv)
        self.s3 = g.parallel(2, z)
        self.s4 = g.parallel(3, yv)
        a = g.axis
        S, E, W = g.point[1].copy(), g.point[3].copy(), g.point[5].copy()
        for v, name in ((S, 'shoulder'), (E, 'elbow'), (W, 'wrist')):
            if abs(v[0]) > EPS_GEOM or abs(v[1]) > EPS_GEOM:
                raise GeometryMismatch(f'{name} point not on the J1 axis at zero')
        if _dist_point_axis(S, g.point[0], a[0]) > EPS_GEOM or \
                _dist_point_axis(S, g.point[2], a[2]) > EPS_GEOM:
            raise GeometryMismatch('shoulder axes do not intersect')
        if _dist_point_axis(W, g.point[4], a[4]) > EPS_GEOM or \
                _dist_point_axis(W, g.point[6], a[6]) > EPS_GEOM:
            raise GeometryMismatch('wrist axes do not intersect')
        if abs(np.dot(a[4], a[5])) > EPS_GEOM:
            raise GeometryMismatch('J5 not perpendicular to J6')
        self.sig7 = float(np.dot(a[6], a[4]))
        if abs(abs(self.sig7) - 1.0) > EPS_GEOM:
            raise GeometryMismatch('J7 not parallel to J5 at zero')
        self.P = _frame_P(a[4], a[5])
        self.S = S
        self.dse = float(E[2] - S[2])
        self.dew = float(W[2] - E[2])
        if self.dse <= 0 or self.dew <= 0:
            raise GeometryMismatch('arm not pointing up at zero')
        F0 = g.F0
        self.R0 = F0[:3, :3].copy()
        self.c_f = self.R0.T @ (W - F0[:3, 3])
        self.rmin, self.rmax = abs(self.dse - self.dew), self.dse + self.dew
        # the same as Python floats for the solve (rot3)
        self._S = tuple(float(v) for v in S)
        self._cf = tuple(float(v) for v in self.c_f)
        self._s = (float(self.s1), float(self.s2), float(self.s3), float(self.s4))
        self._B = (self.R0.T @ self.P).tolist()     # R0^T P: the wrist's target frame
        self._PT = self.P.T.tolist()

    @staticmethod
    def reference(u: VectorLike) -> FloatArray:
        """Swivel reference: the upward direction perpendicular to the unit S->W vector ``u``.

        Zero swivel = the elbow in the vertical plane through S->W, on its upper side.  When
        S->W is vertical the base X axis (made perpendicular) is the reference instead.
        """
        return np.array(_reference(u))

    def solve(self, T_flange: FloatArray, psi: float,
              seed: VectorLike) -> tuple[list[list[float]], float]:
        """All (up to 8) joint vectors of a flange pose at swivel ``psi``; returns (list, miss)."""
        R, p = rot3.pose_rows(T_flange)
        W = rot3.times(R, self._cf)
        W = (p[0] + W[0], p[1] + W[1], p[2] + W[2])
        S = self._S
        sw = (W[0] - S[0], W[1] - S[1], W[2] - S[2])
        D = math.sqrt(sw[0] * sw[0] + sw[1] * sw[1] + sw[2] * sw[2])
        miss = max(0.0, D - self.rmax, self.rmin - D)
        if miss > EPS_GEOM or D < EPS_SING:
            return [], max(miss, EPS_SING if D < EPS_SING else 0.0)
        u = (sw[0] / D, sw[1] / D, sw[2] / D)
        dse, dew = self.dse, self.dew
        c4 = max(-1.0, min(1.0, (D * D - dse * dse - dew * dew) / (2 * dse * dew)))
        ca = max(-1.0, min(1.0, (dse * dse + D * D - dew * dew) / (2 * dse * D)))
        sa = math.sqrt(max(0.0, 1.0 - ca * ca))
        v0 = _reference(u)
        n0 = rot3.cross(u, v0)
        cp, sp = math.cos(psi), math.sin(psi)
        # unit vectors shoulder -> elbow and elbow -> wrist
        s_hat = tuple(ca * u[i] + sa * (cp * v0[i] + sp * n0[i]) for i in range(3))
        w_hat = tuple((W[i] - S[i] - dse * s_hat[i]) / dew for i in range(3))
        s1, s2, s3, s4 = self._s
        out = []
        b2 = math.acos(max(-1.0, min(1.0, s_hat[2])))
        sh = []
        if b2 < EPS_SING:
            sh.append((s1 * float(seed[0]), 0.0))
        else:
            t1 = math.atan2(s_hat[1], s_hat[0])
            sh.append((t1, b2))
            sh.append((t1 + math.pi if t1 <= 0 else t1 - math.pi, -b2))
        b4 = math.acos(c4)
        A = rot3.matmul(R, self._B)            # R R0^T P
        sig, PT, seed5 = self.sig7, self._PT, seed[4]
        for t1, t2 in sh:
            c1, sn1, c2, sn2 = math.cos(t1), math.sin(t1), math.cos(t2), math.sin(t2)
            # v = R2^T w_hat with R2 = Rz(t1) Ry(t2)
            x, y = c1 * w_hat[0] + sn1 * w_hat[1], c1 * w_hat[1] - sn1 * w_hat[0]
            v = (c2 * x - sn2 * w_hat[2], y)
            A2 = rot3.ry_t(c2, sn2, rot3.rz_t(c1, sn1, A))      # R2^T R R0^T P
            elb = []
            if b4 < EPS_SING:
                elb.append((s3 * float(seed[2]), 0.0))
            else:
                t3 = math.atan2(v[1], v[0])
                elb.append((t3, b4))
                elb.append((t3 + math.pi if t3 <= 0 else t3 - math.pi, -b4))
            for t3, t4 in elb:
                # the wrist's M = P^T R4^T R R0^T P with R4 = R2 Rz(t3) Ry(t4)
                for q5, q6, q7 in _wrist(PT, A2, math.cos(t3), math.sin(t3), math.cos(t4),
                                         math.sin(t4), sig, seed5):
                    out.append([s1 * t1, s2 * t2, s3 * t3, s4 * t4, q5, q6, q7])
        return out, 0.0


def _reference(u) -> tuple[float, float, float]:
    """:meth:`SrsSolver.reference` on Python floats."""
    vx, vy, vz = -u[2] * u[0], -u[2] * u[1], 1.0 - u[2] * u[2]
    nv = math.sqrt(vx * vx + vy * vy + vz * vz)
    if nv < 1e-9:
        vx, vy, vz = 1.0 - u[0] * u[0], -u[0] * u[1], -u[0] * u[2]
        nv = math.sqrt(vx * vx + vy * vy + vz * vz)
    return (vx / nv, vy / nv, vz / nv)


def _dist_point_axis(x, p, a) -> float:
    d = np.asarray(x, dtype=float) - p
    return float(np.linalg.norm(d - (d @ a) * a))


def _closest_point_on_axis(p, a, p_other, a_other):
    """Point of the line (p, a) closest to the line (p_other, a_other)."""
    w = p - p_other
    b = a @ a_other
    den = 1.0 - b * b
    if den < 1e-12:
        return np.asarray(p, dtype=float)
    t = (b * (a_other @ w) - (a @ w)) / den
    return p + t * a


def swivel_angle(S: VectorLike, E: VectorLike, W: VectorLike) -> float:
    """Swivel angle (rad) of the elbow E about the line S -> W (see SrsSolver.reference)."""
    sx, sy, sz = (float(v) for v in S)
    sw = (float(W[0]) - sx, float(W[1]) - sy, float(W[2]) - sz)
    L = math.sqrt(sw[0] * sw[0] + sw[1] * sw[1] + sw[2] * sw[2])
    if L < EPS_SING:
        return 0.0
    u = (sw[0] / L, sw[1] / L, sw[2] / L)
    e = (float(E[0]) - sx, float(E[1]) - sy, float(E[2]) - sz)
    k = rot3.dot(e, u)
    e = (e[0] - k * u[0], e[1] - k * u[1], e[2] - k * u[2])
    if math.sqrt(rot3.dot(e, e)) < 1e-9:
        return 0.0   # arm straight: the swivel is undefined, report 0
    v0 = _reference(u)
    return math.atan2(rot3.dot(rot3.cross(v0, e), u), rot3.dot(v0, e))


#: any closed-form solver an arm can get (:func:`~act_interface.kinematics.kinematics.
#: choose_solver`); a string, as the last two are built on this module
ClosedFormSolver: TypeAlias = ('ScaraSolver | PlanarArmSolver | SrsSolver | DecomposedSolver'
                               ' | LockedJointSolver')
