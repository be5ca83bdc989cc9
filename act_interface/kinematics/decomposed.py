"""Closed-form IK of general 6R chains by subproblem decomposition (EAIK), and URDF rounding.

:class:`DecomposedSolver` hands the chain's joint axes and points (product of exponentials at
q = 0, :class:`~act_interface.kinematics.analytic.Geometry`) to EAIK, which finds a
decomposition into Paden-Kahan subproblems where one exists (spherical wrist at either end
with two parallel or intersecting axes, three parallel axes as on UR arms, ...) and returns
every branch.  EAIK detects the structure to 1e-13 / 1e-9, so a URDF written with rounded
angles (``rpy="-1.5708 0 0"``: axes 3.7e-6 rad off) would have none: :func:`snap_geometry`
first makes axes parallel / perpendicular to the base axes or to each other, and axis lines
intersecting or coincident, when they are within a tolerance (1e-4 rad, 0.1 mm).  The
candidates then solve the snapped chain exactly and the real one to about the snapping
distance; :class:`~act_interface.kinematics.ik.IkSolver` refines the selected one by Newton
steps on the real (Pinocchio) model, so what is returned meets the real FK to 1e-10.

A 7R chain whose first six axes decompose (the Panda: spherical shoulder, offset elbow and
wrist) is solved with joint 7 as the parameter: for a value of q7 the pose of the joint-7
frame is known and the six-axis closed form gives J1-J6
(:mod:`act_interface.kinematics.redundant`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import eaik.pybindings.EAIK as eaik
import numpy as np

from act_interface.geometry import FloatArray, VectorLike
from act_interface.kinematics.analytic import Branches, Geometry, GeometryMismatch

__all__ = ['SNAP_M', 'SNAP_RAD', 'DecomposedSolver', 'spherical_wrist_approximation',
           'snap_geometry']

#: structure within these counts as exact (rounded URDF angles and lengths)
SNAP_RAD = 1e-4
SNAP_M = 1e-4
#: a least-squares answer of EAIK this close (m, rad) is a candidate (plus 20 x the snapping)
LS_ACCEPT = 1e-6
#: a chain snapped by less than this is solved as it is (float noise of the URDF parse)
EXACT = 1e-9


def _line_distance(p1, a1, p2, a2) -> tuple[float, np.ndarray]:
    """Distance of two lines and the shortest vector from line 1 to line 2."""
    w = p2 - p1
    c = np.cross(a1, a2)
    nc = float(np.linalg.norm(c))
    if nc < 1e-12:                               # parallel
        d = w - (w @ a1) * a1
        return float(np.linalg.norm(d)), d
    n = c / nc
    return abs(float(w @ n)), -(w @ n) * n


def snap_geometry(g: Geometry, tol_rad: float = SNAP_RAD,
                  tol_m: float = SNAP_M) -> tuple[Geometry, float]:
    """The chain with near-exact structure made exact.

    Axis components below ``tol_rad`` become 0; axes within ``tol_rad`` of parallel become
    parallel; point coordinates below ``tol_m`` become 0; consecutive axis lines (and the
    lines two apart, as in a spherical wrist) closer than ``tol_m`` are made to intersect or
    coincide by moving the later line.

    :returns: ``(snapped geometry, deviation)``: the largest change of an axis (rad) or of a
        line (m); 0.0 when the chain was exact already.
    """
    H = np.array(g.axis, dtype=float)
    pts = np.array(g.point, dtype=float)
    rev = [k == 'R' for k in g.kinds]
    H[np.abs(H) < tol_rad] = 0.0
    H /= np.linalg.norm(H, axis=1)[:, None]
    n = len(H)
    for j in range(n):
        for i in range(j):
            d = float(H[i] @ H[j])
            if 1.0 - abs(d) < tol_rad * tol_rad / 2 and 1.0 - abs(d) > 0.0:
                H[j] = math.copysign(1.0, d) * H[i]
                break
    pts[np.abs(pts) < tol_m] = 0.0
    for gap in (1, 2):
        for i in range(n - gap):
            j = i + gap
            if not (rev[i] and rev[j]):
                continue
            dist, v = _line_distance(pts[i], H[i], pts[j], H[j])
            if 0.0 < dist < tol_m:
                if gap == 2:
                    # a spherical triple: move line j through the crossing of i and i + 1
                    d1, v1 = _line_distance(pts[i], H[i], pts[i + 1], H[i + 1])
                    if d1 > 1e-15 or np.linalg.norm(np.cross(H[i], H[i + 1])) < 1e-12:
                        continue
                    c = _crossing(pts[i], H[i], pts[i + 1], H[i + 1])
                    w = c - pts[j]
                    pts[j] = pts[j] + (w - (w @ H[j]) * H[j])
                else:
                    pts[j] = pts[j] - v
    dev = max(float(np.abs(H - g.axis).max()),
              max(_line_distance(pts[i], H[i], g.point[i], H[i])[0] for i in range(n)))
    if dev < EXACT:
        return g, 0.0
    return Geometry(H, pts, g.kinds, g.F0), dev


def spherical_wrist_approximation(g: Geometry) -> Geometry | None:
    """The chain with its last three axis lines moved through one point (the point of the
    J4 axis nearest the J5 axis): a spherical wrist near the real one, whose closed-form
    branches seed the numerical IK of an arm without a closed form (as the xArm6's J5-J6
    offset).  ``None`` when J4 and J5 are parallel."""
    if g.n != 6:
        return None
    a, p = g.axis, np.array(g.point, dtype=float)
    if np.linalg.norm(np.cross(a[3], a[4])) < 1e-6:
        return None
    W = _crossing(p[3], a[3], p[4], a[4])
    for j in (4, 5):
        w = W - p[j]
        p[j] = p[j] + (w - (w @ a[j]) * a[j])
    return Geometry(g.axis, p, g.kinds, g.F0)


def _poe(g: Geometry, tip, q) -> np.ndarray:
    """End frame of the first six axes at ``q`` (product of exponentials, 4x4)."""
    T = np.eye(4)
    for i in range(6):
        R = _rodrigues(g.axis[i], q[i])
        M = np.eye(4)
        M[:3, :3] = R
        M[:3, 3] = g.point[i] - R @ g.point[i]
        T = T @ M
    return T @ tip


def _rodrigues(a, t):
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(t) * K + (1.0 - math.cos(t)) * (K @ K)


def _close(robot, g: Geometry, tip, samples: int = 12) -> bool:
    """Whether the snapped chain's branches land near the real chain's configurations: the
    real FK of seeded random q, solved on the snapped chain, finds q within 1e-2 rad (a
    snapping that changed the structure more than it should is refused)."""
    rng = np.random.default_rng(0)
    R0T = tip[:3, :3].T
    for q in rng.uniform(-math.pi, math.pi, size=(samples, 6)):
        T = _poe(g, tip, q)
        T[:3, :3] = T[:3, :3] @ R0T
        Q = robot.calculate_IK(T).Q
        if not len(Q):
            return False
        d = np.abs(np.remainder(Q - q + math.pi, 2 * math.pi) - math.pi).max(axis=1)
        if d.min() > 1e-2:
            return False
    return True


def _crossing(p1, a1, p2, a2) -> np.ndarray:
    """The point of line 1 nearest line 2 (their crossing when they intersect)."""
    w = p1 - p2
    b = a1 @ a2
    den = 1.0 - b * b
    t = (b * (a2 @ w) - (a1 @ w)) / den
    return p1 + t * a1


class DecomposedSolver:
    """Every closed-form branch of a 6R chain (EAIK), from its product of exponentials.

    :param g: the chain's geometry (the first ``6`` revolute axes are used).
    :param tip: the end frame at q = 0 (4x4, base frame); default the flange ``g.F0``.
    :raises GeometryMismatch: not six revolute axes, or no known decomposition even with the
        structure snapped.
    :ivar family: EAIK's name of the decomposition (e.g. ``6R-THREE_INNER_PARALLEL``).
    :ivar deviation: how far the chain was snapped (0.0: solved as it is).
    """

    def __init__(self, g: Geometry, tip: np.ndarray | None = None):
        if g.n < 6 or g.kinds[:6] != ['R'] * 6:
            raise GeometryMismatch('not six revolute axes')
        tip = g.F0 if tip is None else np.asarray(tip, dtype=float)
        robot, dev = None, 0.0
        for snap in (False, True):
            gg, dev = snap_geometry(g) if snap else (g, 0.0)
            H, pts = gg.axis[:6], gg.point[:6]
            P = np.vstack([pts[0], np.diff(pts, axis=0), tip[:3, 3] - pts[-1]])
            robot = eaik.Robot(H.T.copy(), P.T.copy(), np.eye(3), [], True)
            if robot.has_known_decomposition() and (not snap or _close(robot, g, tip)):
                break
            robot = None
        if robot is None:
            raise GeometryMismatch('no subproblem decomposition of J1-J6 is known (EAIK), '
                                   'even with the axes snapped to 1e-4 rad / 0.1 mm')
        self._robot = robot
        self.family = str(robot.get_kinematic_family())
        self.deviation = dev
        self.exact = dev == 0.0
        # a pose of the real chain may be a least-squares one of the snapped chain, off by
        # about the snapping times the reach: such answers are refined on the real model
        self.ls_accept = LS_ACCEPT + 20.0 * dev
        self.R0T = tip[:3, :3].T.copy()
        self._R0T4 = np.eye(4)          # T_tip @ this = EAIK's end frame (rotation R R0^T)
        self._R0T4[:3, :3] = self.R0T
        self._R0T_rows = self.R0T.tolist()

    def solve_tip(self, T_tip: np.ndarray, least_squares: bool = False) -> Branches:
        """Every branch placing the end frame at ``T_tip`` (4x4, base frame).

        :param least_squares: also return EAIK's least-squares answers (seeds of a search).

        :returns: ``(Q, miss)``: a list of joint vectors (lists of 6 floats), and the
            position miss (m) of the best least-squares answer when there is no exact one
            (0.0 otherwise).
        """
        return self.solve_eaik(T_tip @ self._R0T4, least_squares)   # a new array per call

    def eaik_frame(self, R_tip: Sequence[VectorLike], p_tip: VectorLike) -> FloatArray:
        """EAIK's end frame (4x4) of an end frame given as rotation rows and a position."""
        (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = self._R0T_rows
        return np.array([[r[0] * a0 + r[1] * b0 + r[2] * c0, r[0] * a1 + r[1] * b1 + r[2] * c1,
                          r[0] * a2 + r[1] * b2 + r[2] * c2, p] for r, p in zip(R_tip, p_tip)]
                        + [[0.0, 0.0, 0.0, 1.0]])

    def solve_eaik(self, T: np.ndarray, least_squares: bool = False) -> Branches:
        """:meth:`solve_tip` of EAIK's end frame ``T`` (:meth:`eaik_frame`)."""
        sol = self._robot.calculate_IK(T)
        Q = sol.Q.tolist()
        if not Q:
            return [], math.inf
        ls = sol.is_LS
        if least_squares or not any(ls):
            return Q, 0.0
        keep, miss = [], math.inf
        t0, t1, t2, _ = T.tolist()
        fwd = self._robot.fwdkin
        for q, is_ls in zip(Q, ls.tolist()):
            if not is_ls:
                keep.append(q)
                continue
            f0, f1, f2, _ = fwd(q).tolist()
            pe = math.sqrt((f0[3] - t0[3]) ** 2 + (f1[3] - t1[3]) ** 2 + (f2[3] - t2[3]) ** 2)
            miss = min(miss, pe)
            if pe >= self.ls_accept:
                continue
            # rotation miss from |R_f - R_t| (Frobenius: 2 sqrt(2) sin(angle / 2))
            fro = math.sqrt(sum((a - b) ** 2 for fr, tr in ((f0, t0), (f1, t1), (f2, t2))
                                for a, b in zip(fr[:3], tr[:3])))
            if 2.0 * math.asin(min(1.0, fro / math.sqrt(8.0))) < self.ls_accept:
                keep.append(q)
        return keep, (0.0 if keep else miss)

    def tip_pose(self, q: VectorLike) -> FloatArray:
        """End frame of the (snapped / approximated) chain at ``q`` (4x4, base frame)."""
        T = self._robot.fwdkin(np.asarray(q, dtype=float)[:6])
        T[:3, :3] = T[:3, :3] @ self.R0T.T
        return T

    def solve6(self, T_flange: FloatArray, seed: VectorLike,
               least_squares: bool = False) -> Branches:
        """Candidates of a flange pose (the :class:`~act_interface.kinematics.analytic.
        PlanarArmSolver` interface): ``(list of joint vectors, miss_m)``."""
        return self.solve_tip(T_flange, least_squares)
