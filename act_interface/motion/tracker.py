"""The Cartesian path tracker: Gauss-Newton onto the path pose at ``u``, on the kind's task.

The planner solves every path sample with :meth:`PathTracker.track`; the executor applies one
correction step per cycle (:meth:`PathTracker.__call__`, the motion's ``corrector``) so the
control point stays on the exact path.  Only the components the robot keeps are corrected
(:attr:`Kinematics.task <act_interface.kinematics.Kinematics.task>`, the same task the IK
uses), in the arm base frame; the step is the least-squares (minimum-norm) one, so a redundant
arm's swivel is left alone.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from act_interface import geometry
from act_interface.geometry import FloatArray
from act_interface.motion.arm import ArmKinematics
from act_interface.motion.batch import BatchKinematics, solve_many

if TYPE_CHECKING:
    from act_interface.motion.path import ArcPath, LinePath

__all__ = ['BATCH_ITERS', 'TRACK_ACCEPT_ERR', 'TRACK_ITERS', 'TRACK_STEP', 'TRACK_TOL',
           'PathTracker']

#: the planner's path tracker: Gauss-Newton iterations and tolerance (m | rad per component)
TRACK_ITERS = 8
TRACK_TOL = 1e-10
TRACK_STEP = 1e-4
#: an inner sample is accepted after a step that leaves this kept error (FK check; m | rad):
#: the spline check and the executor's correction step make the path exact
TRACK_ACCEPT_ERR = 1e-8
#: Gauss-Newton iterations of the batched tracker (seeds within ~1 mm of the path)
BATCH_ITERS = 5


class PathTracker:
    """Gauss-Newton steps from joints ``q`` onto the Cartesian path pose at ``u``.

    :param kin: the robot's :class:`~act_interface.kinematics.Kinematics`.
    :param cart_path: the Cartesian path (robot frame).
    :param robot_in_base: 4x4 or ``None`` (identity); :param tcp_in_flange: likewise.
    :param batch: the arm's :class:`~act_interface.motion.batch.BatchKinematics` (made here
        if not given).
    """

    def __init__(self, kin: ArmKinematics, cart_path: LinePath | ArcPath,
                 robot_in_base: FloatArray | None = None, tcp_in_flange: FloatArray | None = None,
                 batch: BatchKinematics | None = None) -> None:
        self.kin = kin
        assert kin.task is not None              # a path to track keeps some component
        self.task = kin.task
        self.cart_path = cart_path
        self.robot_in_base = robot_in_base
        self.tcp_in_flange = tcp_in_flange
        self.batch = batch if batch is not None else BatchKinematics(kin)

    def target(self, u: float) -> FloatArray:
        """The path pose at ``u`` in the base frame (the rotation only where it is kept)."""
        cart_path = self.cart_path
        R = cart_path.rotation(u) if self.task.keeps_rotation else None
        T = geometry.transform(R, cart_path.position(u))
        return T if self.robot_in_base is None else self.robot_in_base @ T

    def error_and_jacobian(self, q: FloatArray, target: FloatArray
                           ) -> tuple[FloatArray, FloatArray]:
        """The kept error to a base-frame target and its Jacobian at ``q``."""
        T, Jv, Jw = self.kin.control_point(q, self.tcp_in_flange)
        return self.task.residual(T, target, Jv, Jw, self.robot_in_base)

    def jacobian(self, q: FloatArray, u: float) -> FloatArray:
        """The task Jacobian at ``q`` (for the singularity check)."""
        return self.error_and_jacobian(q, self.target(u))[1]

    def fk_error(self, q: FloatArray, target: FloatArray) -> float:
        """Largest kept-error component at ``q`` by FK only (no Jacobian; m | rad)."""
        T = self.kin.tcp_in_base(q, self.tcp_in_flange)
        return float(np.max(np.abs(self.task.error(T, target, self.robot_in_base))))

    @staticmethod
    def solve(J: FloatArray, e: FloatArray) -> FloatArray:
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

    def __call__(self, q: FloatArray, u: float) -> FloatArray:
        """One correction step onto the path at ``u`` (the executor's, once per cycle)."""
        e, J = self.error_and_jacobian(q, self.target(u))
        return q + self.solve(J, e)

    def track(self, seed: npt.ArrayLike, u: float, iters: int = TRACK_ITERS,
              accept_step: float = TRACK_STEP, accept_err: float = TRACK_ACCEPT_ERR
              ) -> tuple[FloatArray, FloatArray] | tuple[None, None]:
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

    # ---------------------------------------------------------------- many samples at once
    def targets(self, us: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The path poses at many ``u`` in the base frame: positions ``(N, 3)`` and
        rotations ``(N, 3, 3)`` (identity where the kind keeps no rotation)."""
        cart_path = self.cart_path
        p = cart_path.positions(us)
        R = cart_path.rotations(us) if self.task.keeps_rotation else np.broadcast_to(
            np.eye(3), (len(p), 3, 3))
        robot_in_base = self.robot_in_base
        if robot_in_base is None:
            return p, R
        return p @ robot_in_base[:3, :3].T + robot_in_base[:3, 3], robot_in_base[:3, :3] @ R

    def positions_in_base(self, us: FloatArray) -> FloatArray:
        """The path positions at many ``u`` in the base frame ``(N, 3)``."""
        p = self.cart_path.positions(us)
        robot_in_base = self.robot_in_base
        return p if robot_in_base is None else p @ robot_in_base[:3, :3].T + robot_in_base[:3, 3]

    def track_many(self, seeds: FloatArray, us: FloatArray, iters: int = BATCH_ITERS
                   ) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
        """Gauss-Newton from each row of ``seeds`` onto the path pose at its ``u``, all
        samples at once (the same steps as :meth:`track`).

        :returns: ``(Q, J, converged)``: the joints, each sample's task Jacobian (at the
            solution or one tiny step before) and whether it converged.
        """
        Q = np.array(seeds, dtype=float)
        N = len(Q)
        p_t, R_t = self.targets(us)
        J_out = None
        converged = np.zeros(N, dtype=bool)
        act = np.arange(N)
        bk, tcp_in_flange, robot_in_base = self.batch, self.tcp_in_flange, self.robot_in_base
        for _ in range(iters):
            p, R, Jv, Jw = bk.control_point(Q[act], tcp_in_flange)
            e, J = bk.residual(p, R, Jv, Jw, p_t[act], R_t[act], robot_in_base)
            if J_out is None:
                J_out = np.empty((N,) + J.shape[1:])
            J_out[act] = J
            done = np.max(np.abs(e), axis=1) <= TRACK_TOL
            converged[act[done]] = True
            act, e, J = act[~done], e[~done], J[~done]
            if not len(act):
                break
            dq = solve_many(J, e)
            Q[act] += dq
            small = np.max(np.abs(dq), axis=1) <= TRACK_STEP
            converged[act[small]] = True
            act = act[~small]
            if not len(act):
                break
        assert J_out is not None                 # iters >= 1
        return Q, J_out, converged
