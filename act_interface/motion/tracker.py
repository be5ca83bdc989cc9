"""The Cartesian path tracker: Gauss-Newton onto the path pose at ``u``, on the kind's task.

The planner solves every path sample with :meth:`PathTracker.track`; the executor applies one
correction step per cycle (:meth:`PathTracker.__call__`, the motion's ``corrector``) so the
control point stays on the exact path.  Only the components the robot keeps are corrected
(:attr:`Kinematics.task <act_interface.kinematics.Kinematics.task>`, the same task the IK
uses), in the arm base frame; the step is the least-squares (minimum-norm) one, so a redundant
arm's swivel is left alone.
"""

from __future__ import annotations

import numpy as np

from act_interface import geometry

__all__ = ['TRACK_ACCEPT_ERR', 'TRACK_ITERS', 'TRACK_STEP', 'TRACK_TOL', 'PathTracker']

#: the planner's path tracker: Gauss-Newton iterations and tolerance (m | rad per component)
TRACK_ITERS = 8
TRACK_TOL = 1e-10
TRACK_STEP = 1e-4
#: an inner sample is accepted after a step that leaves this kept error (FK check; m | rad):
#: the spline check and the executor's correction step make the path exact
TRACK_ACCEPT_ERR = 1e-8


class PathTracker:
    """Gauss-Newton steps from joints ``q`` onto the Cartesian path pose at ``u``.

    :param kin: the robot's :class:`~act_interface.kinematics.Kinematics`.
    :param cart_path: the Cartesian path (robot frame).
    :param robot_in_base: 4x4 or ``None`` (identity); :param tcp_in_flange: likewise.
    """

    def __init__(self, kin, cart_path, robot_in_base=None, tcp_in_flange=None):
        self.kin = kin
        self.task = kin.task
        self.cart_path = cart_path
        self.robot_in_base = robot_in_base
        self.tcp_in_flange = tcp_in_flange

    def target(self, u) -> np.ndarray:
        """The path pose at ``u`` in the base frame (the rotation only where it is kept)."""
        cp = self.cart_path
        R = cp.rotation(u) if self.task.keeps_rotation else None
        T = geometry.transform(R, cp.position(u))
        return T if self.robot_in_base is None else self.robot_in_base @ T

    def error_and_jacobian(self, q, target):
        """The kept error to a base-frame target and its Jacobian at ``q``."""
        T, Jv, Jw = self.kin.control_point(q, self.tcp_in_flange)
        return self.task.residual(T, target, Jv, Jw, self.robot_in_base)

    def jacobian(self, q, u) -> np.ndarray:
        """The task Jacobian at ``q`` (for the singularity check)."""
        return self.error_and_jacobian(q, self.target(u))[1]

    def fk_error(self, q, target) -> float:
        """Largest kept-error component at ``q`` by FK only (no Jacobian; m | rad)."""
        T = self.kin.tcp_in_base(q, self.tcp_in_flange)
        return float(np.max(np.abs(self.task.error(T, target, self.robot_in_base))))

    @staticmethod
    def solve(J, e):
        """Least-squares / minimum-norm step ``J dq = e`` (square, wide or tall ``J``)."""
        r, n = J.shape
        try:
            if r == n:
                return np.linalg.solve(J, e)
            if r < n:
                return J.T @ np.linalg.solve(J @ J.T, e)
            return np.linalg.solve(J.T @ J, J.T @ e)
        except np.linalg.LinAlgError:
            return np.linalg.lstsq(J, e, rcond=1e-9)[0]

    def __call__(self, q, u):
        """One correction step onto the path at ``u`` (the executor's, once per cycle)."""
        e, J = self.error_and_jacobian(q, self.target(u))
        return q + self.solve(J, e)

    def track(self, seed, u, iters=TRACK_ITERS, accept_step=TRACK_STEP,
              accept_err=TRACK_ACCEPT_ERR):
        """Gauss-Newton from ``seed`` onto the path pose at ``u``.

        Stops when the kept error is below ``TRACK_TOL`` or the last step was below
        ``accept_step`` (quadratic convergence: the error left is of the order of the square
        of that step; the spline check and the executor's correction step take it from there).

        :returns: ``(q, J)`` (J at q or one tiny step before) when converged, else
            ``(None, None)``.
        """
        tgt = self.target(u)
        q = np.array(seed, dtype=float)
        for _ in range(iters):
            e, J = self.error_and_jacobian(q, tgt)
            if np.max(np.abs(e)) <= TRACK_TOL:
                return q, J
            dq = self.solve(J, e)
            q = q + dq
            if np.max(np.abs(dq)) <= accept_step or self.fk_error(q, tgt) <= accept_err:
                return q, J   # J one (small) step old: fine for the singularity check
        return None, None
