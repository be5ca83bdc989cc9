"""The elbow swivel angle as an equation: its gradient, and Newton on pose and swivel.

A 7-axis target is a flange pose and a swivel angle (docs/kinematics.md, "The elbow swivel
angle"): seven equations in seven joints.  Where no closed form meets both at once (a chain
snapped from rounded URDF values, the Panda's steep branches) Newton steps on the 7 x 7
system finish the job.  The swivel's row of the Jacobian is the gradient of
:func:`~act_interface.kinematics.analytic.swivel_angle` with respect to the shoulder, elbow
and wrist points (by differences on those three points: cheap, and free of the joint
structure) times their position Jacobians.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from act_interface import geometry as geo
from act_interface.geometry import FloatArray, VectorLike
from act_interface.kinematics import lapack, rot3
from act_interface.kinematics.analytic import swivel_angle

if TYPE_CHECKING:
    from act_interface.kinematics.model import ArmModel

__all__ = ['newton_pose_swivel', 'swivel_gradient']

TWO_PI = 2.0 * math.pi
#: step of the point differences (m)
_H = 1e-7


def swivel_gradient(S: VectorLike, E: VectorLike, W: VectorLike) -> tuple[float, FloatArray]:
    """The swivel angle and its gradient ``(dpsi/dS, dpsi/dE, dpsi/dW)`` (rad/m, (9,)).

    With ``u`` the unit S -> W vector, ``v0`` the reference, ``w0 = u x v0`` and
    ``e = E - S``: ``psi = atan2(w0 . e, v0 . e)``; E enters through ``e`` only, W through
    ``u`` (and with it ``v0``, ``w0``), and moving all three points together changes
    nothing, so ``dpsi/dS = -(dpsi/dE + dpsi/dW)``.  Where the reference switches to the base
    X axis (S -> W vertical) or the swivel is undefined, differences on the points instead.
    """
    S, E, W = (tuple(float(x) for x in v) for v in (S, E, W))
    sw = (W[0] - S[0], W[1] - S[1], W[2] - S[2])
    L = math.sqrt(rot3.dot(sw, sw))
    e = (E[0] - S[0], E[1] - S[1], E[2] - S[2])
    if L > 1e-9:
        u = (sw[0] / L, sw[1] / L, sw[2] / L)
        zu = u[2]
        nn = math.sqrt(max(0.0, 1.0 - zu * zu))      # |z - (z . u) u|
        if nn > 1e-6:
            v0 = (-zu * u[0] / nn, -zu * u[1] / nn, (1.0 - zu * zu) / nn)
            w0 = rot3.cross(u, v0)
            x, y = rot3.dot(v0, e), rot3.dot(w0, e)
            r2 = x * x + y * y
            if r2 > 1e-18:
                eu = rot3.dot(e, u)
                ve, exu = rot3.cross(v0, e), rot3.cross(e, u)
                # d(v0 . e) / du and d(w0 . e) / du (du perpendicular to u)
                ax = [(-eu * (k == 2) - zu * e[k] + x * zu * v0[k]) / nn for k in range(3)]
                ay = [ve[k] + zu * (y * v0[k] - exu[k]) / nn for k in range(3)]
                gu = [(x * ay[k] - y * ax[k]) / r2 for k in range(3)]
                gp = rot3.dot(gu, u)
                gW = [(gu[k] - gp * u[k]) / L for k in range(3)]
                gE = [(x * w0[k] - y * v0[k]) / r2 for k in range(3)]
                grad = np.array([-(gE[0] + gW[0]), -(gE[1] + gW[1]), -(gE[2] + gW[2]),
                                 *gE, *gW])
                return math.atan2(y, x), grad
    return _swivel_gradient_differences(S, E, W)


def _swivel_gradient_differences(S, E, W) -> tuple[float, np.ndarray]:
    """:func:`swivel_gradient` by forward differences on E and W."""
    psi = swivel_angle(S, E, W)
    grad = np.empty(9)
    for k in range(3):
        for j, P in ((1, E), (2, W)):
            Ph = list(P)
            Ph[k] += _H
            args = (S, tuple(Ph), W) if j == 1 else (S, E, tuple(Ph))
            grad[3 * j + k] = math.remainder(swivel_angle(*args) - psi, TWO_PI) / _H
    grad[:3] = -(grad[3:6] + grad[6:])
    return psi, grad


def newton_pose_swivel(model: ArmModel, T_flange: FloatArray, psi: float, q0: VectorLike,
                       iters: int = 8, tol: float = 1e-10,
                       max_step: float = 0.5) -> FloatArray | None:
    """Newton steps on the flange pose and the swivel together (7 x 7).

    :param model: the arm model (:meth:`~act_interface.kinematics.model.ArmModel.
        sew_jacobians`).
    :param T_flange: the flange target (4x4, base frame); ``psi``: the swivel (rad).
    :param q0: the start (7,); ``max_step``: the largest joint step (rad).
    :returns: the joints meeting the pose to 1e-11 and the swivel to ``tol``, or ``None``.
    """
    q = np.array(q0, dtype=float)
    Rt, pt = T_flange[:3, :3], T_flange[:3, 3]
    rhs = np.empty(7)
    for _ in range(iters + 1):
        T, J, pts, Jp = model.sew_jacobians(q)
        rhs[:3] = pt - T[:3, 3]
        rhs[3:6] = geo.log_so3(Rt @ T[:3, :3].T)
        s0, g = swivel_gradient(*pts)
        f = math.remainder(s0 - psi, TWO_PI)
        if abs(f) < tol and float(np.abs(rhs[:6]).max()) < 1e-11:
            return q
        rhs[6] = -f
        A = np.vstack([J, g @ np.vstack(Jp)])
        try:
            dq = lapack.solve(A, rhs)
        except lapack.SingularMatrix:
            return None
        big = float(np.abs(dq).max())
        q += dq * (min(1.0, max_step / big) if big > 0 else 1.0)
    return None
