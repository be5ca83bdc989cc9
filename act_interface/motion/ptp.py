"""PTP: one phase-synchronised multi-DoF Ruckig trajectory on the straight joint line.

Each axis gets the limits of the normalised path parameter scaled by its own displacement
(the tightest axis sets them), so phase synchronisation always succeeds and the joint path is
the straight line; this is the time-optimal straight-line joint motion for the per-axis limits
(velocity = max speed x ratio, acceleration = that velocity / accel time, jerk from the
config).  The time law is the trajectory of the axis with the largest displacement.
"""

from __future__ import annotations

import numpy as np

from act_interface.motion import trajectory
from act_interface.motion.limits import JointLimits
from act_interface.motion.motion import Motion, null_motion
from act_interface.motion.path import JointLine
from act_interface.motion.settings import MotionSettings, check_vector
from act_interface.motion.timelaw import TimeLaw

__all__ = ['PtpPlanner']


class PtpPlanner:
    """Plans PTP motions of one arm.

    :param joint_limits: the joints' names and error units (the values come with each plan).
    """

    def __init__(self, kin, n: int, joint_limits: JointLimits):
        self.kin = kin
        self.n = n
        self.joint_limits = joint_limits

    def tcp(self, q, settings):
        """The control point pose of ``q`` with the settings' frames (``None`` without FK)."""
        if self.kin is None:
            return None
        return self.kin.tcp_in_robot(q, settings.robot_in_base, settings.tcp_in_flange)

    def plan(self, q_start, q_goal, settings: MotionSettings) -> Motion:
        """A phase-synchronised joint-space motion from ``q_start`` to ``q_goal``.

        :raises ActValueError / StatusError / JointLimitError / TrajectoryError.
        """
        q0 = check_vector('start joints', q_start, self.n)
        q1 = check_vector('target joints', q_goal, self.n)
        self.joint_limits.with_array(settings.joint_soft_limits).check(q1, 'target')
        v, a, j = settings.ptp_limits(self.n)
        dq = q1 - q0
        moving = np.abs(dq) > 1e-12
        tcp0 = self.tcp(q0, settings)
        tcp1 = self.tcp(q1, settings)
        if not np.any(moving):
            return null_motion('ptp', q0, tcp0, JointLine(q0, q1))
        ad = np.abs(dq[moving])
        # limits of the normalised parameter u: the tightest axis decides each one
        V = float(np.min(v[moving] / ad))
        A = float(np.min(a[moving] / ad))
        Jk = float(np.min(j[moving] / ad))
        # per-axis limits proportional to the displacement: Phase synchronisation is exact
        ad_all = np.where(moving, np.abs(dq), 1.0)
        prof = trajectory.plan_phase_synchronized(q0, q1, V * ad_all, A * ad_all, Jk * ad_all)
        k = int(np.argmax(np.abs(dq)))
        law = TimeLaw(prof, dof=k, offset=float(q0[k]), scale=1.0 / float(dq[k]))
        return Motion('ptp', law, JointLine(q0, q1), prof.duration, (V, A, Jk), q0.copy(),
                      q1.copy(), tcp0, tcp1, info={'profile': prof, 'joint_limits': (v, a, j)})
