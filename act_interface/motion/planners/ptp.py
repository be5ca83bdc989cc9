"""PTP: one phase-synchronised multi-DoF Ruckig trajectory on the straight joint line.

Each axis gets the limits of the normalised path parameter scaled by its own displacement
(the tightest axis sets them), so phase synchronisation always succeeds and the joint path is
the straight line; this is the time-optimal straight-line joint motion for the per-axis limits
(velocity = max speed x ratio, acceleration = that velocity / accel time, jerk from the
config).  The time law is the trajectory of the axis with the largest displacement.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from act_interface.geometry import FloatArray
from act_interface.motion.arm import ArmKinematics
from act_interface.motion.batch import BatchKinematics
from act_interface.motion.limits import JointLimits
from act_interface.motion.motion import Motion, null_motion
from act_interface.motion.path import JointLine
from act_interface.motion.settings import MotionSettings, check_vector
from act_interface.motion.timing import trajectory
from act_interface.motion.timing.timelaw import TimeLaw
from act_interface.units import REVOLUTE, Units

__all__ = ['BOX_STEP_M', 'BOX_STEP_RAD', 'PtpPlanner']

#: sampling of the joint line for the Cartesian box: per revolute / prismatic joint step
BOX_STEP_RAD = math.radians(1.0)
BOX_STEP_M = 2e-3
BOX_MAX_SAMPLES = 2000


class PtpPlanner:
    """Plans PTP motions of one arm.

    :param joint_limits: the joints' names and error units (the values come with each plan).
    :param units: the ACT units the messages name lengths in (default mm).
    """

    def __init__(self, kin: ArmKinematics | None, n: int, joint_limits: JointLimits,
                 units: Units | None = None) -> None:
        self.kin = kin
        self.n = n
        self.joint_limits = joint_limits
        self.units = units or Units('mm_deg')
        # the Cartesian box is checked along the joint line where the kind has one
        self.batch = (BatchKinematics(kin) if kin is not None and kin.task is not None
                      and kin.spec.has_cartesian else None)
        if kin is not None and self.batch is not None:
            self._box_steps = np.array([BOX_STEP_RAD if k == REVOLUTE else BOX_STEP_M
                                        for k in kin.cfg.joint_kinds])

    def tcp(self, q: FloatArray, settings: MotionSettings) -> FloatArray | None:
        """The control point pose of ``q`` with the settings' frames (``None`` without FK)."""
        if self.kin is None:
            return None
        return self.kin.tcp_in_robot(q, settings.robot_in_base, settings.tcp_in_flange)

    def plan(self, q_start: npt.ArrayLike, q_goal: npt.ArrayLike,
             settings: MotionSettings) -> Motion:
        """A phase-synchronised joint-space motion from ``q_start`` to ``q_goal``.

        :raises ActValueError / StatusError / JointLimitError / TrajectoryError.
        """
        q0 = check_vector('start joints', q_start, self.n)
        q1 = check_vector('target joints', q_goal, self.n)
        settings.soft_joint_limits(self.joint_limits).check(q1, 'target')
        v, a, j = settings.ptp_limits(self.n)
        dq = q1 - q0
        moving = np.abs(dq) > 1e-12
        tcp0 = self.tcp(q0, settings)
        tcp1 = self.tcp(q1, settings)
        if not np.any(moving):
            return null_motion('ptp', q0, tcp0, JointLine(q0, q1))
        self.check_box(q0, q1, settings)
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

    def check_box(self, q0: FloatArray, q1: FloatArray, settings: MotionSettings) -> None:
        """The control point along the joint line against the Cartesian soft-limit box (robot
        frame), sampled every :data:`BOX_STEP_RAD` / :data:`BOX_STEP_M` of the joint that
        moves most (between samples the point strays from the chord by ~r dq^2 / 8, < 0.02 mm
        for a 1 m reach).  A path that starts outside (after an alarm) has the box widened to
        its start (:meth:`MotionSettings.recovering_from`).
        :raises CartesianLimitError: with the place."""
        if self.batch is None:
            return
        dq = np.abs(q1 - q0) / self._box_steps
        k = int(min(max(8, np.ceil(dq.max())), BOX_MAX_SAMPLES))
        us = np.linspace(0.0, 1.0, k + 1)
        p = self.batch.positions(q0 + us[:, None] * (q1 - q0), settings.tcp_in_flange)
        robot_in_base = np.asarray(settings.robot_in_base, dtype=float)
        p = (p - robot_in_base[:3, 3]) @ robot_in_base[:3, :3]   # robot frame: R^T (p - t), by rows
        box = settings.cartesian_box(self.units.length, self.units.length_name)
        bad = np.flatnonzero(box.rows_outside(p))
        if bad.size:
            i = int(bad[0])
            box.check_point(p[i], f'ptp path at {us[i] * 100:.1f} % '
                            f'{self.units.position_text(p[i])}')
