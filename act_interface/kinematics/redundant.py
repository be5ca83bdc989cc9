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

import numpy as np

from act_interface import geometry as geo
from act_interface.kinematics.analytic import Geometry, GeometryMismatch, _rot_axis
from act_interface.kinematics.decomposed import DecomposedSolver

__all__ = ['LockedJointSolver']

TWO_PI = 2.0 * math.pi
#: the q7 scan (rad) and the swivel tolerance of a root (rad)
SCAN_STEP = math.radians(10.0)
FREE_STEP = math.radians(5.0)
COARSE_STEP = math.radians(20.0)
PSI_TOL = 1e-10
#: a branch continues between scan samples when no joint jumps by more than this (rad)
TRACK_JUMP = 0.6
#: Newton seeds per call for the steep branches
NEWTON_SEEDS = 8


def _wrap(a):
    return (a + math.pi) % TWO_PI - math.pi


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
        self.upto = []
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

    def __init__(self, g: Geometry):
        if g.n != 7 or g.kinds != ['R'] * 7:
            raise GeometryMismatch('not a 7-axis revolute arm')
        R0 = g.F0[:3, :3]
        tip = np.eye(4)
        tip[:3, :3] = R0
        tip[:3, 3] = g.point[6]
        self.inner = DecomposedSolver(g, tip)
        self.h7_local = R0.T @ g.axis[6]            # J7 axis in the flange frame at q = 0
        self.c = R0.T @ (g.F0[:3, 3] - g.point[6])  # joint-7 origin -> flange, flange frame
        self._swivel = None

    def bind(self, swivel, model) -> None:
        """Give the swivel function ``swivel(q) -> rad`` (the posture's elbow angle) and the
        arm model (:class:`~act_interface.kinematics.model.ArmModel`, for Newton steps)."""
        self._swivel = swivel
        self._model = model
        self._sew = _SewPoints(model, model.geometry)

    def swivels(self, Q) -> np.ndarray:
        """Swivel angles (rad) of the rows of ``Q`` (vectorised)."""
        return _swivel_many(*self._sew(Q))

    def newton(self, T_flange, psi: float, q0, iters: int = 10):
        """Newton steps on the pose and the swivel together (7 equations, 7 unknowns), for
        the samples where the branch is too steep in q7 to bracket (near singular)."""
        q = np.array(q0, dtype=float)
        Rt, pt = T_flange[:3, :3], T_flange[:3, 3]
        for _ in range(iters):
            T, Jv, Jw = self._model.control_point(q)
            e = np.concatenate([pt - T[:3, 3], geo.log_so3(Rt @ T[:3, :3].T)])
            h = 1e-7
            sw = self.swivels(np.vstack([q, q + h * np.eye(7)]))
            s0 = float(sw[0])
            f = _wrap(s0 - psi)
            if abs(f) < PSI_TOL and float(np.abs(e).max()) < 1e-11:
                return q
            grad = _wrap(sw[1:] - s0) / h
            J = np.vstack([Jv, Jw, grad])
            try:
                dq = np.linalg.solve(J, np.append(e, -f))
            except np.linalg.LinAlgError:
                return None
            big = float(np.abs(dq).max())
            q += dq * (min(1.0, 0.5 / big) if big > 0 else 1.0)
        return None

    # ------------------------------------------------------------------ one q7
    def at(self, T_flange, q7: float):
        """All joint vectors reaching ``T_flange`` with J7 = ``q7``: ``((m, 7) array, miss)``."""
        T = np.eye(4)       # per call: the solver is shared by the node's threads
        Rl = _rot_axis(self.h7_local, q7)
        R = T_flange[:3, :3]
        T[:3, :3] = R @ Rl.T
        T[:3, 3] = T_flange[:3, 3] - R @ self.c
        Q, miss = self.inner.solve_tip(T)
        if len(Q) == 0:
            return np.empty((0, 7)), miss
        return np.column_stack([Q, np.full(len(Q), q7)]), miss

    # ------------------------------------------------------------------ swivel free
    def solve_free(self, T_flange, seed, accept):
        """Swivel free: q7 kept at the seed's, else the nearest q7 with an accepted solution.

        :param accept: ``accept(candidates) -> q or None`` (the branch and limit selection).
        :returns: ``(candidates, miss)``.
        """
        q7 = float(seed[6])
        Q, miss = self.at(T_flange, q7)
        if len(Q) and accept(list(Q)) is not None:
            return list(Q), 0.0
        first = list(Q)
        # coarse scan of the whole range, then back towards the seed's q7 in fine steps
        best = None
        for k in range(1, int(math.pi / COARSE_STEP) + 1):
            for sgn in (1.0, -1.0):
                Qk, m = self.at(T_flange, _wrap(q7 + sgn * k * COARSE_STEP))
                miss = min(miss, m)
                if len(Qk) and accept(list(Qk)) is not None:
                    best = (k, sgn, Qk)
                    break
                if len(Qk) and not first:
                    first = list(Qk)        # reached, but not in the limits or the branch
            if best:
                break
        if best:
            k, sgn, Qk = best
            fine = int(round(COARSE_STEP / FREE_STEP))
            for j in range(1, fine):
                Qj, _ = self.at(T_flange, _wrap(q7 + sgn * (k * COARSE_STEP - j * FREE_STEP)))
                if not len(Qj) or accept(list(Qj)) is None:
                    break
                Qk = Qj
            return list(Qk), 0.0
        # a feasible window narrower than the coarse step: the whole range in fine steps
        for k in range(1, int(math.pi / FREE_STEP) + 1):
            if k % int(round(COARSE_STEP / FREE_STEP)) == 0:
                continue                        # seen by the coarse scan
            hits = []
            for sgn in (1.0, -1.0):
                Qk, m = self.at(T_flange, _wrap(q7 + sgn * k * FREE_STEP))
                if len(Qk) and accept(list(Qk)) is not None:
                    hits.extend(Qk)
            if hits:
                return hits, 0.0
        return first, (0.0 if first else miss)

    # ------------------------------------------------------------------ swivel given
    def _psi_err(self, q, psi):
        return _wrap(self._swivel(q) - psi)

    def _follow(self, T_flange, q7, q_ref):
        """The solution at q7 nearest ``q_ref`` (the same branch), or ``None``."""
        Q, _ = self.at(T_flange, q7)
        if not len(Q):
            return None
        d = np.abs(_wrap(Q - q_ref)).max(axis=1)
        i = int(np.argmin(d))
        return Q[i] if d[i] < 2 * TRACK_JUMP else None

    def _root(self, T_flange, psi, qa, qb, fa, fb):
        """Secant / bisection on q7 between two samples of one branch (errors fa, fb)."""
        a7, b7 = float(qa[6]), float(qb[6])
        q_ref = qa
        for _ in range(40):
            t = fa / (fa - fb) if fa != fb else 0.5
            t = min(0.95, max(0.05, t)) if abs(b7 - a7) > 1e-6 else t
            m7 = a7 + t * (b7 - a7)
            qm = self._follow(T_flange, m7, q_ref)
            if qm is None:
                return None
            fm = self._psi_err(qm, psi)
            if abs(fm) < PSI_TOL:
                return qm
            if (fm > 0) == (fa > 0):
                a7, fa, q_ref = m7, fm, qm
            else:
                b7, fb = m7, fm
        return None

    def solve(self, T_flange, psi: float, seed):
        """Every solution found with the swivel ``psi``: ``(candidates, miss)``."""
        n = int(round(TWO_PI / SCAN_STEP))
        grid = -math.pi + (np.arange(n) + 0.5) * (TWO_PI / n)
        samples = []          # per q7: (Q (m, 7), swivel errors (m,))
        miss = math.inf
        for q7 in grid:
            Q, m = self.at(T_flange, float(q7))
            miss = min(miss, m)
            f = _wrap(self.swivels(Q) - psi) if len(Q) else np.empty(0)
            samples.append((Q, f))
        if not any(len(Q) for Q, _ in samples):
            return [], miss
        out = []
        for k in range(n):
            Q, F = samples[k]
            Qn, Fn = samples[(k + 1) % n]
            for i in np.flatnonzero(np.abs(F) < PSI_TOL):
                out.append(Q[i])
            if not len(Q) or not len(Qn):
                continue
            # follow each branch to the next sample: the nearest solution there
            D = np.abs(_wrap(Q[:, None, :6] - Qn[None, :, :6])).max(axis=2)
            J = np.argmin(D, axis=1)
            for i, j in enumerate(J):
                f, f2 = float(F[i]), float(Fn[j])
                if D[i, j] > TRACK_JUMP or (f > 0) == (f2 > 0) or abs(f - f2) >= math.pi \
                        or abs(f) < PSI_TOL:
                    continue
                qb = Qn[j].copy()
                if k == n - 1:
                    qb[6] += TWO_PI             # across the +-pi seam of the scan
                r = self._root(T_flange, psi, Q[i], qb, f, f2)
                if r is None:
                    r = self.newton(T_flange, psi, Q[i] if abs(f) < abs(f2) else Qn[j])
                if r is not None:
                    r = r.copy()
                    r[6] = _wrap(r[6])
                    out.append(r)
        # Newton from the samples nearest the swivel that no root found so far is close to
        # (branches too steep in q7 to bracket: near singular)
        flat = sorted((abs(float(f)), k, i) for k, (_, F) in enumerate(samples)
                      for i, f in enumerate(F))
        tries = 0
        for _, k, i in flat:
            if tries >= NEWTON_SEEDS:
                break
            q0 = samples[k][0][i]
            if any(np.abs(_wrap(r - q0)).max() < 0.3 for r in out):
                continue
            tries += 1
            r = self.newton(T_flange, psi, q0)
            if r is not None:
                r = r.copy()
                r[6] = _wrap(r[6])
                out.append(r)
        return out, 0.0

    def solve_near(self, T_flange, psi: float, seed):
        """The solution of the seed's branch with the swivel ``psi`` (path following), by
        secant steps on q7 from the seed's q7; ``None`` when they do not converge."""
        q7 = float(seed[6])
        q = self._follow(T_flange, q7, seed)
        if q is None:
            return None
        f = self._psi_err(q, psi)
        if abs(f) < PSI_TOL:
            return q
        h = 1e-4
        for _ in range(12):
            q2 = self._follow(T_flange, q7 + h, q)
            if q2 is None:
                return None
            f2 = self._psi_err(q2, psi)
            slope = (f2 - f) / h
            if abs(slope) < 1e-9:
                return None
            step = -f / slope
            step = max(-0.3, min(0.3, step))
            q7 += step
            qn = self._follow(T_flange, q7, q)
            if qn is None:
                return None
            q, f = qn, self._psi_err(qn, psi)
            if abs(f) < PSI_TOL:
                q = q.copy()
                return q
            h = max(1e-7, min(1e-4, abs(step) * 0.1))
        return None
