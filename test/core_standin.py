"""The stand-in robot's own core, in-process: what the stand-in node does with a streamed
trajectory or a goal, without ROS and on one clock stepped by the test.

:class:`CoreStandIn` is a :class:`~act_interface.backend.Transport`: each JointTrajectory a
:class:`~act_interface.backend.RemoteArm` sends reaches the stand-in's ActCore ``latency``
cycles later and goes through the same calls as the node's ``joint_trajectory`` topic and
FollowJointTrajectory action (``core.trajectories.check`` / ``follow``: joint_trajectory_
controller's replacement rules, every limit checked), and the stand-in's measured joints come
back as joint_states stamped on *its* clock (which starts elsewhere than ours).  So the
streamed messages can be checked against the stand-in's rules cycle by cycle, deterministically
(``refused`` lists every message it would not run, with its reason).  With a gripper, each
GripperCommand goal is queued in the stand-in's core as the node's gripper action does, and its
end is told back when that motion ends.
"""

from __future__ import annotations

import collections

import numpy as np

from act_interface.core import ActCore
from act_interface.core.trajectory_goal import TrajectoryGoal, TrajectoryGoalError, TrajectoryPoint
from act_interface.sim import Simulation

__all__ = ['CoreStandIn']

#: the stand-in's clock starts this far from ours (ns): the stamps must be mapped
CLOCK_OFFSET_NS = 123_456_789_000


class CoreStandIn:
    """The stand-in's core as a transport (a test's).

    :param cfg: the robot config. :param latency: cycles each way.
    :param lead_cycles: how many cycles late the stand-in takes a message (its planning).
    """

    def __init__(self, cfg, latency: int = 1):
        self.cfg = cfg
        self.dt = cfg.cmd_cycle_s
        self.latency = int(latency)
        self.sim = Simulation(cfg)
        self.core = ActCore(cfg, self.sim, collision_check=False, now_ns=self.their_ns)
        self.core.trajectories.now_ns = self.their_ns
        self.core.step()
        assert self.core.call('servoON')[0] == 0
        self.core.step()
        self.arm = None
        self.names = list(cfg.joint_names)
        self.gripper_joint = cfg.gripper.joints[0] if cfg.gripper is not None else None
        self._grippers: list = []    # (serial, record) of the gripper goals running
        self._inbox = collections.deque()
        self._outbox = collections.deque()
        self.refused: list[str] = []
        self.taken = 0
        self.sent = collections.Counter()

    def their_ns(self) -> int:
        return CLOCK_OFFSET_NS + int(round(self.core.cycle * self.dt * 1e9))

    def our_ns(self) -> int:
        return int(round(self.core.cycle * self.dt * 1e9))

    # ------------------------------------------------------------------ Transport

    def _goal(self, stamp_ns, times_s, q, qd, qdd) -> TrajectoryGoal:
        points = [TrajectoryPoint(float(t), list(q[i]), list(qd[i]), list(qdd[i]))
                  for i, t in enumerate(times_s)]
        return TrajectoryGoal(self.names, points, start_stamp_ns=int(stamp_ns))

    def send_stream(self, stamp_ns, times_s, q, qd, qdd) -> None:
        self.sent['stream'] += 1
        self._inbox.append((self.core.cycle + self.latency,
                            self._goal(stamp_ns, times_s, q, qd, qdd)))

    def hold(self, q, time_s) -> None:
        self.sent['hold'] += 1
        z = np.zeros((1, len(q)))
        self._inbox.append((self.core.cycle + self.latency,
                            self._goal(0, [time_s], np.array([q]), z, z)))

    def send_goal(self, serial, stamp_ns, times_s, q, qd, qdd) -> None:
        self.send_stream(stamp_ns, times_s, q, qd, qdd)

    def cancel_goal(self) -> None:
        self.sent['cancel'] += 1

    def send_gripper(self, serial, position_m, max_effort_n) -> None:
        self.sent['gripper'] += 1
        self._inbox.append((self.core.cycle + self.latency,
                            ('gripper', serial, float(position_m), float(max_effort_n))))

    def cancel_gripper(self) -> None:
        pass

    def controller_problem(self) -> str:
        return ''

    # ------------------------------------------------------------------ one cycle

    def step(self) -> None:
        while self._inbox and self._inbox[0][0] <= self.core.cycle:
            goal = self._inbox.popleft()[1]
            if isinstance(goal, tuple):
                self._gripper_goal(*goal[1:])
                continue
            traj = self.core.trajectories
            try:
                prepared = traj.check(goal)
            except TrajectoryGoalError as exc:
                self.refused.append(f'cycle {self.core.cycle}: ignored: {exc.message}')
                continue
            run = traj.follow(prepared, source='topic')
            if not run.accepted:
                self.refused.append(f'cycle {self.core.cycle}: cannot run: {run.error_string}')
            else:
                self.taken += 1
        snap = self.core.step()
        for serial, record in [g for g in self._grippers if g[1].done.is_set()]:
            self._grippers.remove((serial, record))
            self.arm.gripper_ended(serial, True, record.code == 0, record.comment)
        names, q, qd, effort = list(self.names), list(snap.q), list(snap.qd), list(snap.effort)
        if self.gripper_joint is not None:
            names.append(self.gripper_joint)
            q.append(float(snap.gripper_q[0]))
            qd.append(float(snap.gripper_qd[0]))
            effort.append(float(snap.gripper_effort[0]))
        self._outbox.append((self.core.cycle + self.latency - 1, names, q, qd, effort,
                             self.their_ns()))
        while self._outbox and self._outbox[0][0] <= self.core.cycle:
            _, *msg = self._outbox.popleft()
            if self.arm is not None:
                self.arm.on_joint_state(*msg)

    def _gripper_goal(self, serial: int, position_m: float, max_effort_n: float) -> None:
        """A GripperCommand goal, queued as the node's gripper action queues it."""
        code, comment, ans = self.core.gripper_command(position_m, max_effort_n)
        if code != 0:
            self.refused.append(f'cycle {self.core.cycle}: gripper: {comment}')
            self.arm.gripper_ended(serial, False, False, comment)
            return
        self._grippers.append((serial, ans.record))

    def close(self) -> None:
        self.core.close()
        self.sim.close()
