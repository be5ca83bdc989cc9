"""7-axis arms without an S-R-S structure: J7 as the parameter, J1-J6 in closed form.

With the flange pose given, the J7 axis and the joint-7 origin are fixed; each value of q7
fixes the pose of the joint-7 frame, which the six-axis closed form of J1-J6
(:class:`~act_interface.kinematics.decomposed.DecomposedSolver`, e.g. the Panda's spherical
shoulder) solves with every branch.  The elbow swivel angle (docs/kinematics.md) is then a
function of q7 along each branch: a given swivel is found by a scan of q7 (10 deg steps) and
secant steps on each bracket, which leave the pose exact and the swivel within 1e-10 rad.
With the swivel free, q7 keeps its current value when a solution there is inside the limits
(the redundancy parameter of the arm, as Franka's own IK), else the nearest q7 that has one
(20 deg scan both ways, refined back towards the current q7 in 5 deg steps).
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


def _wrap(a):
    return (a + math.pi) % TWO_PI - math.pi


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
        self._T = np.eye(4)

    def bind(self, swivel, model) -> None:
        """Give the swivel function ``swivel(q) -> rad`` (the posture's elbow angle) and the
        arm model (:class:`~act_interface.kinematics.model.ArmModel`, for Newton steps)."""
        self._swivel = swivel
        self._model = model

    def newton(self, T_flange, psi: float, q0, iters: int = 10):
        """Newton steps on the pose and the swivel together (7 equations, 7 unknowns), for
        the samples where the branch is too steep in q7 to bracket (near singular)."""
        q = np.array(q0, dtype=float)
        Rt, pt = T_flange[:3, :3], T_flange[:3, 3]
        for _ in range(iters):
            T, Jv, Jw = self._model.control_point(q)
            e = np.concatenate([pt - T[:3, 3], geo.log_so3(Rt @ T[:3, :3].T)])
            s0 = self._swivel(q)
            f = _wrap(s0 - psi)
            if abs(f) < PSI_TOL and float(np.abs(e).max()) < 1e-11:
                return q
            h = 1e-7
            grad = np.empty(7)
            for i in range(7):
                qh = q.copy()
                qh[i] += h
                grad[i] = _wrap(self._swivel(qh) - s0) / h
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
        T = self._T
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
        samples = []
        miss = math.inf
        for q7 in grid:
            Q, m = self.at(T_flange, float(q7))
            miss = min(miss, m)
            samples.append([(q, self._psi_err(q, psi)) for q in Q])
        if not any(samples):
            return [], miss
        out = []
        tried = []
        for k in range(n):
            nxt = samples[(k + 1) % n]
            for q, f in samples[k]:
                if abs(f) < PSI_TOL:
                    out.append(q)
                    continue
                if not nxt:
                    continue
                d = [np.abs(_wrap(q2[:6] - q[:6])).max() for q2, _ in nxt]
                j = int(np.argmin(d))
                if d[j] > TRACK_JUMP:
                    continue
                q2, f2 = nxt[j]
                if (f > 0) != (f2 > 0) and abs(f - f2) < math.pi:
                    qb = q2.copy()
                    if k == n - 1:
                        qb[6] += TWO_PI             # across the +-pi seam of the scan
                    r = self._root(T_flange, psi, q, qb, f, f2)
                    if r is None:
                        r = self.newton(T_flange, psi, q if abs(f) < abs(f2) else q2)
                        tried.append(k)
                    if r is not None:
                        r = r.copy()
                        r[6] = _wrap(r[6])
                        out.append(r)
        if not out:
            # no bracket held: Newton from the samples nearest the swivel (steep branches)
            flat = sorted((abs(f), k, i) for k, smp in enumerate(samples)
                          for i, (_, f) in enumerate(smp))
            for _, k, i in flat[:6]:
                r = self.newton(T_flange, psi, samples[k][i][0])
                if r is not None:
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
