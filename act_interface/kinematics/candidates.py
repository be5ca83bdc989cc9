"""Closed-form IK candidates of one target per arm family (every branch, before selection).

:func:`closed_form` turns the control point target of an
:class:`~act_interface.kinematics.ik.IkTarget` into the flange problem each analytic solver of
:mod:`act_interface.kinematics.analytic` solves: the SCARA yaw, the 5-axis tool X direction
(with a control point offset: the free roll first), the 6-axis pose, the 7-axis pose at a
swivel (or the nearest feasible swivel when it is free).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from act_interface import geometry as geo
from act_interface.errors import ActValueError
from act_interface.geometry import none_if_identity
from act_interface.kinematics.analytic import Branches, PlanarArmSolver, SrsSolver
from act_interface.kinematics.decomposed import DecomposedSolver
from act_interface.kinematics.redundant import LockedJointSolver

if TYPE_CHECKING:
    from act_interface.kinematics.ik import IkSolver, IkTarget

__all__ = ['SWIVEL_STEP', 'closed_form', 'needs_numeric']

TWO_PI = 2.0 * math.pi
SWIVEL_STEP = math.radians(5.0)

# g(alpha) sampled at 5 angles -> Fourier coefficients (A0, A1, B1, A2, B2)
_AL5 = np.arange(5) * (TWO_PI / 5)
_F5 = np.linalg.inv(np.column_stack([np.ones(5), np.cos(_AL5), np.sin(_AL5),
                                     np.cos(2 * _AL5), np.sin(2 * _AL5)]))


def _yaw_only(T_rb) -> bool:
    return abs(T_rb[2, 2] - 1.0) < 1e-12


def needs_numeric(solver: IkSolver, pb: IkTarget) -> bool:
    """Whether the closed form does not cover this offset combination exactly."""
    if solver.spec.kind == 'scara':
        return not _yaw_only(pb.T_rb)
    return False


def closed_form(solver: IkSolver, pb: IkTarget) -> Branches:
    """Every closed-form candidate of the target: ``(candidates, geometric_miss_m)``."""
    a = solver.analytic
    if a is None:
        return [], math.nan
    n = solver.n
    if solver.spec.kind == 'scara':
        return _scara(a, pb)
    if n == 5:
        assert isinstance(a, PlanarArmSolver)     # the only 5-axis closed form
        if none_if_identity(pb.T_tf) is None:
            return a.solve5(pb.T_ft[:3, 3], pb.T_ft[:3, 0], pb.q_cur)
        return _five_axis_offset(solver, pb)
    if n == 6:
        assert isinstance(a, PlanarArmSolver | DecomposedSolver)
        return a.solve6(pb.T_ft, pb.q_cur)
    assert isinstance(a, SrsSolver | LockedJointSolver)
    # 7-axis
    if not pb.free:
        assert pb.elbow is not None             # IkSolver.target: no elbow frees the swivel
        return a.solve(pb.T_ft, float(pb.elbow), pb.q_cur)
    if isinstance(a, LockedJointSolver):      # J7 the parameter
        return a.solve_free(pb.T_ft, pb.q_cur, lambda c: solver.select(
            c, pb.q_cur, pb.lim, pb.want, pb.mask)[0])
    return _swivel_search(solver, pb)


def _scara(a, pb):
    T_rb, T_tf, T_t, T_ft = pb.T_rb, pb.T_tf, pb.T_t, pb.T_ft
    if not _yaw_only(T_rb):
        return a.solve(T_ft[:3, 3], math.atan2(T_ft[1, 0], T_ft[0, 0]), pb.q_cur)
    # yaw of the control point (robot frame) -> flange yaw angle phi
    M = a.R0 @ (np.eye(3) if T_tf is None else T_tf[:3, :3])
    if M[0, 0] ** 2 + M[1, 0] ** 2 < 1e-12:
        raise ActValueError('the tool X axis is vertical: the yaw of a SCARA is '
                            'undefined (check the control point offset)')
    beta = math.atan2(T_rb[1, 0], T_rb[0, 0])
    Rr = T_rb[:3, :3].T @ T_t[:3, :3]
    c_t = math.atan2(Rr[1, 0], Rr[0, 0])
    phi = c_t + beta - math.atan2(M[1, 0], M[0, 0])
    t_f = np.zeros(3) if T_tf is None else T_tf[:3, 3]
    p_f = T_t[:3, 3] - geo.rot_z(phi) @ a.R0 @ t_f
    return a.solve(p_f, phi, pb.q_cur)


def _roll_roots(g, A0, A1, B1, A2, B2) -> list[float]:
    """The rolls where ``g`` (a trigonometric polynomial of degree 2) is zero, refined."""
    c1, c2 = (A1 - 1j * B1) / 2, (A2 - 1j * B2) / 2
    roots = np.roots([c2, c1, A0, np.conj(c1), np.conj(c2)])
    alphas = []
    for z in roots:
        if abs(abs(z) - 1.0) < 1e-4:
            al = math.atan2(z.imag, z.real)
            for _ in range(4):     # Newton on the exact g
                d = (-A1 * math.sin(al) + B1 * math.cos(al)
                     - 2 * A2 * math.sin(2 * al) + 2 * B2 * math.cos(2 * al))
                if abs(d) < 1e-14:
                    break
                al -= g(al) / d
            alphas.append(al)
    return alphas


def _five_axis_offset(solver, pb):
    """5-axis arm with a control point offset: solve for the free roll first.

    The control point keeps position and tool X direction; its roll ``alpha`` about X is
    free.  For each alpha the flange pose is fixed, and the arm reaches it only if the
    flange position and the J5 (approach) axis lie in one vertical plane through the J1
    axis: ``g(alpha) = z . (p_F x a_F) = 0``.  ``p_F`` and ``a_F`` are linear in
    (cos alpha, sin alpha), so g is a trigonometric polynomial of degree 2: its roots are
    those of a quartic on the unit circle.  Each root gives a flange pose for the closed form.
    """
    a = solver.analytic
    T_t, T_tf = pb.T_t, pb.T_tf
    R_t, p_t = T_t[:3, :3], T_t[:3, 3]
    x_t, y0, z0 = R_t[:, 0], R_t[:, 1], R_t[:, 2]
    R_tf, t_tf = T_tf[:3, :3], T_tf[:3, 3]
    m = R_tf.T @ (a.R0.T @ a.a5)       # J5 axis in the control point frame
    nv = R_tf.T @ t_tf                 # flange origin = p - R_tcp nv

    def rtcp(al):
        c, s = math.cos(al), math.sin(al)
        return np.column_stack([x_t, c * y0 + s * z0, -s * y0 + c * z0])

    def g(al):
        R = rtcp(al)
        pf, af = p_t - R @ nv, R @ m
        return pf[0] * af[1] - pf[1] * af[0]

    co = _F5 @ np.array([g(al) for al in _AL5])
    scale = max(1e-300, float(np.abs(co).max()))
    if scale < 1e-14:
        alphas = [0.0]                 # every roll works (e.g. offset along tool X only)
    else:
        alphas = _roll_roots(g, *co)
    cands = []
    miss = math.inf
    for al in alphas:
        R = rtcp(al)
        R_f = R @ R_tf.T
        p_f = p_t - R @ nv
        c, ms = a.solve5(p_f, R_f[:, 0], pb.q_cur)
        miss = min(miss, ms)
        # solve5 matches the flange position and X axis; keep the ones whose whole flange
        # pose (hence the control point) is right
        for q in c:
            F = solver.model.flange_in_base(q)
            if np.abs(F[:3, :3] - R_f).max() < 1e-7 and np.abs(F[:3, 3] - p_f).max() < 1e-7:
                cands.append(q)
    if not alphas:
        # no roll puts the flange in an arm plane: miss = closest approach over a grid
        grid = np.linspace(0, TWO_PI, 73)
        miss = min(abs(g(al)) for al in grid)
    return cands, (0.0 if cands else miss)


def _swivel_search(solver, pb):
    """Elbow free: the current swivel if it works, else the nearest one that does.

    Scans the swivel away from the current one in 30 deg steps (both senses), refines the
    first feasible one back towards the current swivel in 5 deg steps; a full 5 deg scan
    catches feasible windows narrower than the coarse step.
    """
    a = solver.analytic
    q_cur, T_ft = pb.q_cur, pb.T_ft
    psi0 = solver.postures.elbow_angle(q_cur)
    cands, miss = a.solve(T_ft, psi0, q_cur)
    if not cands:
        return cands, miss

    def feasible(psi):
        c, _ = a.solve(T_ft, psi, q_cur)
        return solver.select(c, q_cur, pb.lim, pb.want, pb.mask)[0]

    q = solver.select(cands, q_cur, pb.lim, pb.want, pb.mask)[0]
    if q is not None:
        return [q], 0.0
    coarse = 6
    for k in range(1, coarse + 1):
        hits = []
        for sgn in (1.0, -1.0):
            psi = psi0 + sgn * k * coarse * SWIVEL_STEP
            q = feasible(psi)
            if q is not None:
                # refine towards psi0: the nearest feasible swivel on this side
                for j in range(1, coarse):
                    qf = feasible(psi - sgn * j * SWIVEL_STEP)
                    if qf is None:
                        break
                    q = qf
                hits.append(q)
        if hits:
            return hits, 0.0
    hits = []
    for k in range(1, 37):
        if k % coarse == 0:
            continue
        for sgn in (1.0, -1.0):
            q = feasible(psi0 + sgn * k * SWIVEL_STEP)
            if q is not None:
                hits.append(q)
        if hits:
            return hits, 0.0
    return cands, 0.0   # every branch leaves the limits: report from the current swivel
