"""A joint_trajectory_controller on the real simulation, in-process, for the backend's tests.

:class:`SimController` is a :class:`~act_interface.backend.Transport`: what a
:class:`~act_interface.backend.RemoteArm` sends reaches it ``latency`` cycles later (as over
DDS), it plays the trajectory it holds into a real :class:`~act_interface.sim.Simulation`
(linear interpolation between the points, as a position-controlled JTC samples them each
update), and its measured joints come back to the arm ``latency`` cycles later as joint_states.
The test steps both, one cycle each, on one clock (:attr:`now_ns`): no ROS, no threads, every
timing exact in cycles.  The ROS path itself is tested against the project's own node over
real DDS (``test_ros2_control.py``).
"""

from __future__ import annotations

import collections

import numpy as np

from act_interface.sim import Simulation

__all__ = ['SimController']


class SimController:
    """The arm's controller and joint_state_broadcaster (a test's transport).

    :param cfg: the robot config. :param latency: cycles from a send to the controller, and
        from a measurement to the arm's feedback.
    """

    def __init__(self, cfg, latency: int = 1):
        self.cfg = cfg
        self.dt = cfg.cmd_cycle_s
        self.latency = int(latency)
        self.sim = Simulation(cfg)
        self.sim.set_servo(True)
        self.cycle = 0
        self.arm = None                    # the RemoteArm (set by the test)
        self.alive = True                  # False: nothing is published any more (killed)
        self.problem = ''                  # what controller_problem() answers
        self.refuse_goals = ''             # a reason: goals are rejected with it
        self.drop_joint = None             # a joint left out of joint_states
        self._inbox = collections.deque()  # (due cycle, what)
        self._outbox = collections.deque()  # (due cycle, names, q, qd, effort)
        self._traj = None                  # (start cycle, times, q)
        self._goal = None                  # (serial, end cycle)
        self._gripper = None               # (serial, end cycle)
        self.sent = collections.Counter()
        self._q_target = np.array(self.sim.feedback().q)
        self._gripper_target = cfg.gripper.open if cfg.gripper is not None else None

    def now_ns(self) -> int:
        return int(round(self.cycle * self.dt * 1e9))

    # ------------------------------------------------------------------ Transport

    def _deliver(self, what) -> None:
        self._inbox.append((self.cycle + self.latency, what))

    def send_stream(self, stamp_ns, times_s, q, qd, qdd) -> None:
        self.sent['stream'] += 1
        self._deliver(('traj', None, np.array(times_s), np.array(q), np.array(qd), stamp_ns))

    def hold(self, q, time_s) -> None:
        self.sent['hold'] += 1
        self._deliver(('traj', None, np.array([time_s]), np.array([q]),
                       np.zeros((1, len(q))), 0))

    def send_goal(self, serial, stamp_ns, times_s, q, qd, qdd) -> None:
        self.sent['goal'] += 1
        self._deliver(('traj', serial, np.array(times_s), np.array(q), np.array(qd), stamp_ns))

    def cancel_goal(self) -> None:
        self.sent['cancel'] += 1
        self._deliver(('hold',))

    def send_gripper(self, serial, position_m, max_effort_n) -> None:
        self.sent['gripper'] += 1
        self._deliver(('gripper', serial, float(position_m)))

    def cancel_gripper(self) -> None:
        self.sent['cancel_gripper'] += 1

    def controller_problem(self) -> str:
        return self.problem

    # ------------------------------------------------------------------ one cycle

    def step(self) -> None:
        """One controller update: take what arrived, command, step the physics, publish."""
        while self._inbox and self._inbox[0][0] <= self.cycle:
            self._take(self._inbox.popleft()[1])
        self._command()
        self.sim.step()
        self.cycle += 1
        fb = self.sim.feedback()
        names = list(self.cfg.joint_names)
        q, qd, eff = list(fb.q), list(fb.qd), list(fb.effort)
        if self.cfg.gripper is not None:
            names.append(self.cfg.gripper.joints[0])
            q.append(fb.gripper)
            qd.append(fb.gripper_velocity)
            eff.append(fb.gripper_force)
        if self.drop_joint is not None:
            k = names.index(self.drop_joint)
            for seq in (names, q, qd, eff):
                del seq[k]
        if self.alive:
            self._outbox.append((self.cycle + self.latency - 1, names, q, qd, eff,
                                 self.now_ns()))
        while self._outbox and self._outbox[0][0] <= self.cycle:
            _, *msg = self._outbox.popleft()
            if self.arm is not None:
                self.arm.on_joint_state(*msg)
        self._end_goals()

    def _take(self, what) -> None:
        kind = what[0]
        if kind == 'hold':   # as JTC: hold where the arm is
            self._traj = None
            self._q_target = np.array(self.sim.feedback().q)
            if self._goal is not None and self.arm is not None:
                self.arm.goal_ended(self._goal[0], True, False, 'cancelled')
            self._goal = None
            return
        if kind == 'gripper':
            _, serial, pos = what
            self._gripper = (serial, self.cycle + int(round(0.3 / self.dt)))
            self._gripper_target = pos
            return
        _, serial, times, q, qd, stamp_ns = what
        if serial is not None and self.refuse_goals:
            self.arm.goal_ended(serial, False, False, self.refuse_goals)
            return
        if self._goal is not None and serial is not None and self.arm is not None:
            self.arm.goal_ended(self._goal[0], True, False, 'preempted')
        # time 0: the stamp on this controller's clock (in cycles), or now (stamp 0)
        start = self.cycle if not stamp_ns else stamp_ns / (self.dt * 1e9)
        # as JTC: from the state it holds now (the time it takes the trajectory) to the first
        # point when that is still ahead; once past it, among the trajectory's own points
        now_s = (self.cycle - start) * self.dt
        if now_s < times[0]:
            zero = np.zeros((1, q.shape[1]))
            times = np.concatenate([[now_s], times])
            q, qd = np.vstack([self._q_target[None, :], q]), np.vstack([zero, qd])
        self._traj = (start, times, q, qd)
        self._goal = None if serial is None else (
            serial, self.cycle + int(round(times[-1] / self.dt)))

    def _command(self) -> None:
        qd = None
        if self._traj is not None:
            self._q_target, qd = self._sample()
        self.sim.command(self._q_target, qd, self._gripper_target)

    def _sample(self) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity (feed-forward) of the trajectory after this update."""
        start, times, q, qd = self._traj
        t = (self.cycle + 1 - start) * self.dt
        if t <= times[0]:
            return q[0], qd[0]
        if t >= times[-1]:
            return q[-1], np.zeros_like(q[-1])
        k = int(np.searchsorted(times, t))
        w = (t - times[k - 1]) / (times[k] - times[k - 1])
        return q[k - 1] + w * (q[k] - q[k - 1]), qd[k - 1] + w * (qd[k] - qd[k - 1])

    def _end_goals(self) -> None:
        if self.arm is None:
            return
        if self._goal is not None and self.cycle >= self._goal[1]:
            self.arm.goal_ended(self._goal[0], True, True, '')
            self._goal = None
        if self._gripper is not None and self.cycle >= self._gripper[1]:
            fb = self.sim.feedback()
            self.arm.gripper_ended(self._gripper[0], True, True, '', bool(fb.gripper_blocked))
            self._gripper = None

    def close(self) -> None:
        self.sim.close()
