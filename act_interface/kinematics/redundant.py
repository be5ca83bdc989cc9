"""7-axis arms without an S-R-S structure: J7 as the parameter, J1-J6 in closed form.

With the flange pose given, the J7 axis and the joint-7 origin are fixed; each value of q7
fixes the pose of the joint-7 frame, which the six-axis closed form of J1-J6
(:class:`~act_interface.kinematics.decomposed.DecomposedSolver`, e.g. the Panda's spherical
shoulder) solves with every branch.  The elbow swivel angle (docs/kinematics.md) is then a
function of q7 along each branch: a given swivel is found by a scan of q7 (10 deg steps) and
secant steps on each bracket, which leave the pose exact and the swivel within 1e-10 rad.
With the swivel free, q7 keeps its current value when a solution there is inside the limits
(the redundancy parameter of the arm, as Franka's own IK), else the nearest q7 that has one
(20 deg scan both ways, refined back towards the current q7 in 5 deg steps; a full 5 deg scan
catches feasible windows narrower than 20 deg).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from act_interface.geometry import FloatArray, VectorLike
from act_interface.kinematics import rot3
from act_interface.kinematics.analytic import Branches, Geometry, GeometryMismatch
from act_interface.kinematics.decomposed import DecomposedSolver
from act_interface.kinematics.swivel import newton_pose_swivel

if TYPE_CHECKING:
    from act_interface.kinematics.model import ArmModel

__all__ = ['LockedJointSolver']

TWO_PI = 2.0 * math.pi
#: the q7 scan (rad) and the swivel tolerance of a root (rad)
SCAN_STEP = math.radians(10.0)
FREE_STEP = math.radians(5.0)
COARSE_STEP = math.radians(20.0)
PSI_TOL = 1e-10
#: a branch continues between scan samples when no joint jumps by more than this (rad)
TRACK_JUMP = 0.6
#: Newton seeds per call for the steep branches, and the largest swivel error of a seed (rad)
NEWTON_SEEDS = 8
SEED_SWIVEL = 1.0


def _wrap(a):
    return (a + math.pi) % TWO_PI - math.pi


def _near(q1, q2, tol: float) -> bool:
    """Whether two joint vectors differ by less than ``tol`` in every joint (mod 2 pi)."""
    return all(abs(_wrap(a - b)) < tol for a, b in zip(q1, q2))


def _spherical_shoulder(g: Geometry) -> bool:
    """Whether J1-J3 cross in one point with J1 parallel to J3 and J2 perpendicular to
    both: then ``(q1 + pi, -q2, q3 + pi)`` turns link 3 exactly as ``(q1, q2, q3)`` (every
    solution has this twin)."""
    a, p = g.axis, g.point
    if abs(abs(float(a[0] @ a[2])) - 1.0) > 1e-12 or abs(float(a[0] @ a[1])) > 1e-12:
        return False
    c = p[1] + float((p[0] - p[1]) @ a[1]) * a[1]       # J2's point nearest J1's line
    return all(float(np.linalg.norm(np.cross(c - p[i], a[i]))) < 1e-12 for i in range(3))


def _cross_rows(a, b) -> np.ndarray:
    """Row-wise cross products of (N, 3) arrays (or a 3-vector and rows); np.cross's
    overhead dominates at these sizes."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _swivel_many(S, E, W) -> np.ndarray:
    """:func:`~act_interface.kinematics.analytic.swivel_angle` of (N, 3) point rows."""
    sw = W - S
    L = np.linalg.norm(sw, axis=1)
    u = sw / np.maximum(L, 1e-300)[:, None]
    e = E - S
    e = e - np.sum(e * u, axis=1)[:, None] * u
    v0 = np.array([0.0, 0.0, 1.0]) - u[:, 2:3] * u
    nv = np.linalg.norm(v0, axis=1)
    vertical = nv < 1e-9
    if vertical.any():
        v0[vertical] = np.array([1.0, 0.0, 0.0]) - u[vertical, 0:1] * u[vertical]
        nv[vertical] = np.linalg.norm(v0[vertical], axis=1)
    v0 = v0 / nv[:, None]
    out = np.arctan2(np.sum(_cross_rows(v0, e) * u, axis=1), np.sum(v0 * e, axis=1))
    out[(L < 1e-10) | (np.linalg.norm(e, axis=1) < 1e-9)] = 0.0
    return out


class _SewPoints:
    """Shoulder, elbow and wrist points of many joint vectors at once, by the product of
    exponentials of the joints before each (the same points as the model's sew frames)."""

    def __init__(self, model, g: Geometry):
        q0 = np.zeros(g.n)
        self.points = [np.asarray(p, dtype=float) for p in model.sew_points(q0)]
        self.upto: list[int] = []
        for p in self.points:
            # the number of joints that move the point: the first k whose motion moves it
            k = 0
            for i in range(g.n):
                q = q0.copy()
                q[i] = 0.5
                if np.linalg.norm(model.sew_points(q)[len(self.upto)] - p) > 1e-12:
                    k = i + 1
            self.upto.append(k)
        self.axis, self.point = g.axis, g.point

    def __call__(self, Q) -> list[np.ndarray]:
        Q = np.atleast_2d(Q)
        out = []
        for P0, k in zip(self.points, self.upto):
            P = np.repeat(P0[None, :], len(Q), axis=0)
            for i in range(k - 1, -1, -1):
                a, c = self.axis[i], self.point[i]
                v = P - c
                cs, sn = np.cos(Q[:, i])[:, None], np.sin(Q[:, i])[:, None]
                P = c + v * cs + _cross_rows(a, v) * sn + (v @ a)[:, None] * a * (1.0 - cs)
            out.append(P)
        return out


class LockedJointSolver:
    """Every closed-form branch of a 7R chain at a given q7, and the q7 of a swivel angle.

    :param g: the chain's geometry (seven revolute axes).
    :raises GeometryMismatch: J1-J6 (ending at the joint-7 frame) have no decomposition.
    """

    def __init__(self, g: Geometry) -> None:
        if g.n != 7 or g.kinds != ['R'] * 7:
            raise GeometryMismatch('not a 7-axis revolute arm')
        R0 = g.F0[:3, :3]
        tip = np.eye(4)
        tip[:3, :3] = R0
        tip[:3, 3] = g.point[6]
        self.inner = DecomposedSolver(g, tip)
        self.h7_local = R0.T @ g.axis[6]            # J7 axis in the flange frame at q = 0
        self.c = R0.T @ (g.F0[:3, 3] - g.point[6])  # joint-7 origin -> flange, flange frame
        self._twin = _spherical_shoulder(g)
        self._h7 = tuple(float(v) for v in self.h7_local)
        self._c = tuple(float(v) for v in self.c)
        self._swivel: Callable[[VectorLike], float] | None = None

    def bind(self, swivel: Callable[[VectorLike], float], model: ArmModel) -> None:
        """Give the swivel function ``swivel(q) -> rad`` (the posture's elbow angle) and the
        arm model (:class:`~act_interface.kinematics.model.ArmModel`, for Newton steps)."""
        self._swivel = swivel
        self._model = model
        self._sew = _SewPoints(model, model.geometry)

    def swivels(self, Q: FloatArray) -> FloatArray:
        """Swivel angles (rad) of the rows of ``Q`` (vectorised)."""
        return _swivel_many(*self._sew(Q))

    def newton(self, T_flange: FloatArray, psi: float, q0: VectorLike,
               iters: int = 10) -> FloatArray | None:
        """Newton steps on the pose and the swivel together (7 equations, 7 unknowns), for
        the samples where the branch is too steep in q7 to bracket (near singular)."""
        return newton_pose_swivel(self._model, T_flange, psi, q0, iters)

    # ------------------------------------------------------------------ one q7
    def _joint7(self, T_flange):
        """The flange rotation rows and the joint-7 origin of a flange pose (fixed for every
        q7): the input of :meth:`_at`."""
        R, p = rot3.pose_rows(T_flange)
        c = rot3.times(R, self._c)
        return R, (p[0] - c[0], p[1] - c[1], p[2] - c[2])

    def _at(self, R, p7, q7: float):
        """:meth:`at` from :meth:`_joint7`'s rotation rows and joint-7 origin."""
        # the joint-7 frame turned back by q7 about its axis: R Rot(h7, -q7)
        R7 = rot3.matmul(R, rot3.rot_axis(self._h7, -q7))
        Q, miss = self.inner.solve_eaik(self.inner.eaik_frame(R7, p7))
        for q in Q:
            q.append(q7)
        return Q, miss

    def at(self, T_flange: FloatArray, q7: float) -> Branches:
        """All joint vectors reaching ``T_flange`` with J7 = ``q7``: ``(list of 7-lists,
        miss)``."""
        R, p7 = self._joint7(T_flange)
        return self._at(R, p7, float(q7))

    # ------------------------------------------------------------------ swivel free
    def solve_free(self, T_flange: FloatArray, seed: VectorLike,
                   accept: Callable[[list[list[float]]], object]) -> Branches:
        """Swivel free: q7 kept at the seed's, else the nearest q7 with an accepted solution.

        :param accept: ``accept(candidates) -> q or None`` (the branch and limit selection).
        :returns: ``(candidates, miss)``.
        """
        R, p7 = self._joint7(T_flange)
        q7 = float(seed[6])
        Q, miss = self._at(R, p7, q7)
        if Q and accept(Q) is not None:
            return Q, 0.0
        first = Q
        # coarse scan of the whole range, then back towards the seed's q7 in fine steps
        best = None
        for k in range(1, int(math.pi / COARSE_STEP) + 1):
            for sgn in (1.0, -1.0):
                Qk, m = self._at(R, p7, _wrap(q7 + sgn * k * COARSE_STEP))
                miss = min(miss, m)
                if Qk and accept(Qk) is not None:
                    best = (k, sgn, Qk)
                    break
                if Qk and not first:
                    first = Qk              # reached, but not in the limits or the branch
            if best:
                break
        if best:
            k, sgn, Qk = best
            fine = int(round(COARSE_STEP / FREE_STEP))
            for j in range(1, fine):
                Qj, _ = self._at(R, p7, _wrap(q7 + sgn * (k * COARSE_STEP - j * FREE_STEP)))
                if not Qj or accept(Qj) is None:
                    break
                Qk = Qj
            return Qk, 0.0
        # a feasible window narrower than the coarse step: the whole range in fine steps
        for k in range(1, int(math.pi / FREE_STEP) + 1):
            if k % int(round(COARSE_STEP / FREE_STEP)) == 0:
                continue                        # seen by the coarse scan
            hits = []
            for sgn in (1.0, -1.0):
                Qk, m = self._at(R, p7, _wrap(q7 + sgn * k * FREE_STEP))
                if Qk and accept(Qk) is not None:
                    hits.extend(Qk)
            if hits:
                return hits, 0.0
        return first, (0.0 if first else miss)

    # ------------------------------------------------------------------ swivel given
    def _psi_err(self, q, psi):
        return _wrap(self._swivel(q) - psi)

    def _follow(self, R, p7, q7, q_ref):
        """The solution at q7 nearest ``q_ref`` (the same branch), or ``None``."""
        Q, _ = self._at(R, p7, q7)
        best, best_d = None, 2 * TRACK_JUMP
        ref = q_ref[:6]
        for q in Q:
            d = max(abs(_wrap(a - b)) for a, b in zip(q, ref))
            if d < best_d:
                best, best_d = q, d
        return best

    def _root(self, R, p7, psi, qa, qb, fa, fb):
        """The root of the swivel error on q7 between two samples of one branch (errors
        ``fa``, ``fb`` of opposite signs): regula falsi with the Illinois step (superlinear,
        and the bracket is kept), the branch followed from the last point on ``qa``'s side."""
        a7, b7 = float(qa[6]), float(qb[6])
        q_ref = qa
        side = 0
        for _ in range(40):
            m7 = (a7 * fb - b7 * fa) / (fb - fa) if fb != fa else 0.5 * (a7 + b7)
            qm = self._follow(R, p7, m7, q_ref)
            if qm is None:
                return None
            fm = self._psi_err(qm, psi)
            if abs(fm) < PSI_TOL:
                return qm
            if (fm > 0) == (fa > 0):
                a7, fa, q_ref = m7, fm, qm
                if side == -1:
                    fb *= 0.5                   # Illinois: the stale end's weight halved
                side = -1
            else:
                b7, fb = m7, fm
                if side == 1:
                    fa *= 0.5
                side = 1
            if abs(b7 - a7) < 1e-13:
                return None
        return None

    def solve(self, T_flange: FloatArray, psi: float, seed: VectorLike) -> Branches:
        """Every solution found with the swivel ``psi``: ``(candidates, miss)``."""
        R, p7 = self._joint7(T_flange)
        n = int(round(TWO_PI / SCAN_STEP))
        grid = [-math.pi + (k + 0.5) * (TWO_PI / n) for k in range(n)]
        samples = []
        miss = math.inf
        for q7 in grid:
            Q, m = self._at(R, p7, q7)
            miss = min(miss, m)
            samples.append(Q)
        counts = [len(Q) for Q in samples]
        width = max(counts)
        if not width:
            return [], miss
        # every sample in one padded array (missing solutions NaN): the swivels and the
        # branch following between neighbouring samples are then a few array operations
        A = np.full((n, width, 7), np.nan)
        for k, Q in enumerate(samples):
            if Q:
                A[k, :len(Q)] = Q
        flat = A.reshape(-1, 7)
        have = ~np.isnan(flat[:, 0])
        F: FloatArray = np.full(len(flat), np.nan)
        F[have] = np.remainder(self.swivels(flat[have]) - psi + math.pi, TWO_PI) - math.pi
        F = F.reshape(n, width)
        out = [A[k, i].tolist() for k, i in zip(*np.nonzero(np.abs(F) < PSI_TOL))]
        # follow each branch to the next sample: the nearest solution there
        B, Fb = np.roll(A, -1, axis=0), np.roll(F, -1, axis=0)
        D = np.abs(np.remainder(A[:, :, None, :6] - B[:, None, :, :6] + math.pi, TWO_PI)
                   - math.pi).max(axis=3)
        D = np.where(np.isnan(D), np.inf, D)
        J = np.argmin(D, axis=2)
        Dj = np.take_along_axis(D, J[:, :, None], axis=2)[:, :, 0]
        F2 = np.take_along_axis(Fb, J, axis=1)
        with np.errstate(invalid='ignore'):
            cross_zero = ((Dj <= TRACK_JUMP) & ((F > 0) != (F2 > 0)) & (np.abs(F - F2) < math.pi)
                          & (np.abs(F) >= PSI_TOL) & (np.abs(F2) >= PSI_TOL))
        for k, i in zip(*np.nonzero(cross_zero)):
            qa, qb = A[k, i].tolist(), B[k, J[k, i]].tolist()
            f, f2 = float(F[k, i]), float(F2[k, i])
            if k == n - 1:
                qb[6] += TWO_PI                 # across the +-pi seam of the scan
            # Newton from the linear interpolation at the secant root (a close seed), the
            # bracket's regula falsi when it does not converge there
            t = f / (f - f2)
            seed = [a + t * _wrap(b - a) for a, b in zip(qa, qb)]
            r = self.newton(T_flange, psi, seed, iters=6)
            if r is None:
                r = self._root(R, p7, psi, qa, qb, f, f2)
            if r is not None and not any(_near(r, x, 1e-6) for x in out):
                self._add(out, r)
        # Newton from the samples where a branch could not be followed to a neighbour (it
        # ends there, or turns too fast in q7: near singular), nearest the swivel first,
        # skipping those next to a root found or a start tried
        broken = ~(Dj <= TRACK_JUMP)            # no continuation at the next sample
        reached = np.zeros_like(broken)         # continued from the previous sample
        kk, ii = np.nonzero(~broken)
        reached[(kk + 1) % n, J[kk, ii]] = True
        ends = (broken | ~reached) & np.isfinite(F) & (np.abs(F) < SEED_SWIVEL)
        cand = np.flatnonzero(ends.ravel())
        cand = cand[np.argsort(np.abs(F.ravel()[cand]))]
        tried: list[FloatArray] = []
        for idx in cand:
            if len(tried) >= NEWTON_SEEDS:
                break
            q0 = flat[idx]
            if any(_near(r, q0, 0.3) for r in out + tried):
                continue
            tried.append(q0.tolist())
            r = self.newton(T_flange, psi, q0)
            if r is not None and not any(_near(r, x, 1e-6) for x in out):
                self._add(out, r)
        return out, 0.0

    def _add(self, out, r) -> None:
        """Add a root (and its shoulder twin, the same elbow and wrist) to ``out``."""
        r = list(r)
        r[6] = _wrap(r[6])
        out.append(r)
        if self._twin:
            out.append([_wrap(r[0] + math.pi), -r[1], _wrap(r[2] + math.pi)] + r[3:])

    def solve_near(self, T_flange: FloatArray, psi: float,
                   seed: VectorLike) -> FloatArray | None:
        """The solution of the seed's branch with the swivel ``psi`` (path following): Newton
        on pose and swivel from the seed (no branch to follow, so a shoulder or wrist near
        its singularity does not stop it), else secant steps on q7 from the seed's q7;
        ``None`` when neither converges."""
        q = self.newton(T_flange, psi, seed, iters=6)
        if q is not None:
            return q
        R, p7 = self._joint7(T_flange)
        q7 = float(seed[6])
        q = self._follow(R, p7, q7, seed)
        if q is None:
            return None
        f = self._psi_err(q, psi)
        if abs(f) < PSI_TOL:
            return np.array(q)
        h = 1e-4
        for _ in range(12):
            q2 = self._follow(R, p7, q7 + h, q)
            if q2 is None:
                return None
            f2 = self._psi_err(q2, psi)
            slope = (f2 - f) / h
            if abs(slope) < 1e-9:
                return None
            step = -f / slope
            step = max(-0.3, min(0.3, step))
            q7 += step
            qn = self._follow(R, p7, q7, q)
            if qn is None:
                return None
            q, f = qn, self._psi_err(qn, psi)
            if abs(f) < PSI_TOL:
                return np.array(q)
            h = max(1e-7, min(1e-4, abs(step) * 0.1))
        return None
