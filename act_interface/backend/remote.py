"""A remote arm (ros2_control): the :class:`~act_interface.backend.Backend` the core sees,
fed by ROS subscriptions and clients that live in ``act_interface/ros/ros2_control.py``.

ROS-free: the rclpy side is a :class:`Transport` (it publishes and sends what this object asks
for, and calls back :meth:`RemoteArm.on_joint_state`, :meth:`RemoteArm.goal_ended`,
:meth:`RemoteArm.gripper_ended`, :meth:`RemoteArm.set_controller_problem` from its threads).

Two command modes, as the arm's joint_trajectory_controller (JTC) takes commands:

- ``stream``: every cycle one JointTrajectory (which replaces the controller's, as MoveIt Servo
  streams): the executor's next :data:`STREAM_POINTS` setpoints one cycle apart, then the rest
  of the running segment every :data:`TAIL_CYCLES` to its end at rest (what JTC accepts by
  default), then that rest again :data:`REST_TAIL_S` later; a pause or stop brakes along the
  path from the next message on;
- ``goal``: every new segment of the executor (a motion, a pause's brake, a resume) as one
  FollowJointTrajectory goal with its setpoints every command cycle to its end; the next goal
  replaces the running one (JTC preempts).

Both are stamped on the controller's clock (estimated from its joint_states,
:mod:`~act_interface.backend.timebase`; one offset while the arm moves, so that successive
messages agree in time and the controller is on the same plan whichever it takes when; taken
anew while it stands; stamp 0, "on receipt", while the clock is not known), and every change
of plan is announced ``command_lead_s`` ahead (the executor's lead, ``executor/deferred.py``)
for a controller that takes new trajectories late.

The gripper is a GripperCommand action: one goal per gripper segment (its end and force).
Nothing is sent while the core does not command (servo off, alarm, e-stop) or while the
feedback is stale; when commanding stops the controller is told to hold: in ``stream`` mode a
trajectory of one point at rest at the last commanded position :data:`HOLD_CYCLES` ahead (JTC
refuses an empty trajectory on its topic), in ``goal`` mode a cancel (JTC holds on cancel).
Like a servo-off on the simulation, that stops at once, not along the path (pause and stop
brake along the path).
"""

from __future__ import annotations

import collections
import threading
import time
from typing import Protocol

import numpy as np

from act_interface.backend.interface import Feedback, GripperOutcome, JointCommand
from act_interface.backend.timebase import ClockOffset
from act_interface.backend.watchdog import JointFeedback
from act_interface.errors import StatusError

__all__ = ['CHECK_PERIOD_S', 'COMMAND_MODES', 'CONNECT_GRACE_S', 'HOLD_CYCLES',
           'MAX_GOAL_POINTS', 'MAX_TAIL_POINTS', 'REST_TAIL_S', 'RemoteArm', 'STREAM_POINTS',
           'TAIL_CYCLES', 'Transport']

COMMAND_MODES = ('stream', 'goal')
#: how often (node time) the controllers are looked up in the ROS graph
CHECK_PERIOD_S = 0.1
#: setpoints per streamed JointTrajectory (the executor's next ones, one command cycle apart),
#: followed by the rest of the segment every TAIL_CYCLES (at most MAX_TAIL_POINTS, farther
#: apart for a long one: the controller interpolates between exact states): a late message
#: costs nothing, a lost ACT node lets the arm finish the segment it runs and stop at its end
STREAM_POINTS = 5
TAIL_CYCLES = 4
MAX_TAIL_POINTS = 60
#: points of one FollowJointTrajectory goal at most (a slow motion's are farther apart)
MAX_GOAL_POINTS = 300
#: the rest at the end of a streamed trajectory is repeated this long after it (s), so that a
#: late message is never one that "ended in the past"
REST_TAIL_S = 0.25

#: the arm runs the plan this long after our executor (s): the stamps lie that far ahead, so
#: that a cycle of ours that runs late (a loaded machine) still commands the arm ahead of
#: time, and the arm never gets ahead of the commands we have checked it against
STAMP_DELAY_S = 0.02
#: cycles over which our clock at a cycle is read (the least late reading is the anchor): a
#: few, so that a loop that dropped time (fell too far behind) is soon anchored anew (an
#: anchor of before the drop would stamp the plan in the past; a late one only delays it)
ANCHOR_CYCLES = 8
#: a cycle this much later than the least late of the window (s) is a stall: the window
#: starts anew from it (the node's loop drops what it cannot catch up, over 0.5 s; a stamp
#: that comes late only delays the arm, one early makes its controller jump or refuse)
STALL_S = 0.25

#: a hold (stream mode): at rest at the last commanded position this many cycles ahead (the
#: arm lags its command by a few cycles: it stops where it was commanded to be, not behind)
HOLD_CYCLES = 4
#: wall-clock time after start before missing feedback or a missing controller is an alarm
#: (discovery of the arm's topics and actions takes a moment: a wall-clock matter)
CONNECT_GRACE_S = 5.0


class Transport(Protocol):
    """What the ROS side sends for a :class:`RemoteArm` (joint order: the robot config's)."""

    def send_stream(self, stamp_ns: int, times_s: np.ndarray, q: np.ndarray, qd: np.ndarray,
                    qdd: np.ndarray) -> None:
        """One JointTrajectory on the controller's topic: its time 0 ``stamp_ns`` on the
        controller's clock (0: when the controller takes it)."""

    def hold(self, q: np.ndarray, time_s: float) -> None:
        """Tell the controller to stop: one point, ``q`` at rest, ``time_s`` from now."""

    def send_goal(self, serial: int, stamp_ns: int, times_s: np.ndarray, q: np.ndarray,
                  qd: np.ndarray, qdd: np.ndarray) -> None:
        """One FollowJointTrajectory goal, its time 0 ``stamp_ns`` (as ``send_stream``); its
        end is told back by :meth:`RemoteArm.goal_ended` with ``serial``."""

    def cancel_goal(self) -> None:
        """Cancel the running FollowJointTrajectory goal (the controller holds)."""

    def send_gripper(self, serial: int, position_m: float, max_effort_n: float) -> None:
        """One GripperCommand goal; its end: :meth:`RemoteArm.gripper_ended`."""

    def cancel_gripper(self) -> None:
        """Cancel the running GripperCommand goal."""

    def controller_problem(self) -> str:
        """'' when the controllers are in the ROS graph, else what is missing (called from
        the control loop every :data:`CHECK_PERIOD_S`: it must be quick)."""


class RemoteArm:
    """One ros2_control arm behind the core (implements
    :class:`~act_interface.backend.Backend`).

    :param cfg: the robot config (joint names, gripper).
    :param transport: the ROS side (:class:`Transport`).
    :param now_ns: the node's clock (ns; simulated time when the node runs on one).
    :param mode: ``'stream'`` or ``'goal'``.
    :param feedback_timeout_s: feedback older than this is stale (alarm 0x404).
    :param joint_states_topic: the feedback topic (named in the reasons).
    :param controller: the controller's action or topic (named in the reasons).
    :param has_gripper: a GripperCommand action is connected.
    :param arrival_tolerance_rad: a motion has ended once each revolute joint is this close
        to its end (rad); :param arrival_tolerance_m: prismatic joints (m).
    :param arrival_timeout_s: the time the arm may take to get there (then alarm 0x400).
    :param tracking_window_s: how far the arm may lag its command (the transport's and the
        controller's delay, a goal's acceptance): the measured joints are checked against the
        commands of this window before the measurement (default: ``feedback_timeout_s``).
    :param command_lead_s: how far ahead a change of plan is announced (the executor's lead:
        a controller that plans and checks every new trajectory takes it that late).
    :param stream_every: ``stream`` mode: a message every this many cycles (1: every cycle,
        as JTC takes them), and at once when the plan changes (a new segment).
    :param grace_clock_ns: the clock of the start's grace (:data:`CONNECT_GRACE_S`; default
        the wall clock: discovery takes wall-clock time whatever the node's time scale).
    """

    name = 'ros2_control'
    immediate_feedback = False

    def __init__(self, cfg, transport: Transport, now_ns, mode: str, feedback_timeout_s: float,
                 joint_states_topic: str, controller: str, has_gripper: bool = False,
                 arrival_tolerance_rad: float = 1e-5, arrival_tolerance_m: float = 1e-6,
                 arrival_timeout_s: float = 2.0, tracking_window_s: float | None = None,
                 command_lead_s: float = 0.0, grace_clock_ns=time.monotonic_ns,
                 stream_every: int = 1):
        if mode not in COMMAND_MODES:
            raise ValueError(f'command_mode must be one of {", ".join(COMMAND_MODES)}, '
                             f'not {mode!r}')
        self.cfg = cfg
        self.transport = transport
        self.now_ns = now_ns
        self.mode = mode
        self.controller = controller
        self.n = int(cfg.axis_num)
        self.dt = float(cfg.cmd_cycle_s)
        self.has_gripper = bool(has_gripper and cfg.gripper is not None)
        self.tracking_window_s = float(feedback_timeout_s if tracking_window_s is None
                                       else tracking_window_s)
        self.feedback_timeout_s = float(feedback_timeout_s)
        self.arrival_tolerance_rad = float(arrival_tolerance_rad)
        self.arrival_tolerance_m = float(arrival_tolerance_m)
        self.arrival_timeout_s = float(arrival_timeout_s)
        self.command_lead_s = float(command_lead_s)
        self.stream_every = max(1, int(stream_every))
        self._since_stream = 0       # cycles since the last streamed message
        self._stream_key = None      # the segment of the last one
        gripper_joint = cfg.gripper.joints[0] if self.has_gripper else None
        self.joints = JointFeedback(cfg.joint_names, gripper_joint, feedback_timeout_s,
                                    joint_states_topic)
        #: the controller's clock, from the stamps of its joint_states
        self.their_clock = ClockOffset()
        self._lock = threading.Lock()
        self._grace_clock = grace_clock_ns
        self._started_ns = int(grace_clock_ns())
        self._servo = False
        self._estop = False
        self._cmd: JointCommand | None = None
        self._commanding = False
        self._last_q = None          # the last commanded joints (where a hold stops)
        self._anchor = None          # the controller's clock offset of this session (ns)
        self._sent = None            # the segment of the last goal (kept: its key's law lives)
        self._serial = 0             # of goals sent (arm and gripper share the count)
        self._goal_motion: dict[int, int] = {}     # goal serial -> motion id
        self._goal_latest = 0        # the serial whose end matters (older ones were replaced)
        self._gripper_key = None
        self._gripper_latest = 0
        self._gripper_target = None
        self._gripper_motion = None
        self._gripper_outcomes: dict[int, GripperOutcome] = {}
        self._stalled = False
        self._failures: list[tuple[int, str]] = []
        self._controller_problem = ''
        self._controller_since_ns = self._started_ns
        self._controller_seen = False
        self.check_every = max(1, round(CHECK_PERIOD_S / self.dt))
        self._steps = 0
        self._cycle_clock: collections.deque = collections.deque(maxlen=ANCHOR_CYCLES)
        # figures for diagnostics and tests
        self.stream_messages = 0
        self.goals_sent = 0
        self.goals_refused = 0
        self.gripper_goals_sent = 0
        self.holds_sent = 0

    # ------------------------------------------------------------------ inputs (ROS threads)

    def on_joint_state(self, names, positions, velocities, efforts, stamp_ns: int = 0) -> str:
        """A joint_states message (stamped ``stamp_ns`` on the arm's clock), now; '' or why
        it was refused."""
        now = self.now_ns()
        why = self.joints.update(names, positions, velocities, efforts, now)
        if not why:
            self.their_clock.add(stamp_ns, now)
        return why

    def goal_ended(self, serial: int, accepted: bool, succeeded: bool, reason: str) -> None:
        """A FollowJointTrajectory goal ended (or was refused at its goal response)."""
        with self._lock:
            mid = self._goal_motion.pop(serial, None)
            if mid is None:
                return
            if not accepted:
                self.goals_refused += 1
                self._failures.append((mid, f'the controller {self.controller} rejected the '
                                            f'trajectory{": " + reason if reason else ""}'))
            elif not succeeded and serial == self._goal_latest:
                self._failures.append((mid, f'the controller {self.controller} aborted the '
                                            f'trajectory: {reason}'))

    def gripper_ended(self, serial: int, accepted: bool, ok: bool, reason: str,
                      stalled: bool = False) -> None:
        """A GripperCommand goal ended (or was refused)."""
        with self._lock:
            mid = self._goal_motion.pop(serial, None)
            if mid is None:
                return
            if serial != self._gripper_latest:
                return   # replaced by a later command of the gripper (a pause, a resume)
            self._stalled = bool(stalled)
            if not accepted:
                why = f': {reason}' if reason else ''
                self._gripper_outcomes[mid] = GripperOutcome(
                    False, f'the gripper controller rejected the command{why}')
            else:
                self._gripper_outcomes[mid] = GripperOutcome(ok, reason, stalled)

    def set_controller_problem(self, problem: str) -> None:
        """'' while the controller (and gripper controller) are there; else what is missing."""
        now = int(self.now_ns())   # before the lock: the clock may take the core's
        with self._lock:
            if bool(problem) != bool(self._controller_problem):
                self._controller_since_ns = now
            if not problem:
                self._controller_seen = True
            self._controller_problem = problem

    # ------------------------------------------------------------------ Backend: state

    def start(self, q, gripper) -> None:
        """A real arm stays where it is: the placeholders until its first feedback."""
        with self._lock:
            self._started_ns = int(self._grace_clock())
        seed = list(np.asarray(q, dtype=float))
        if self.has_gripper:
            seed.append(float(gripper if gripper is not None else self.cfg.gripper.open))
        self.joints.seed(seed)

    def set_servo(self, on: bool) -> None:
        if on:
            why = self.fault() or self.joints.stale_reason(self.now_ns())
            if why:
                raise StatusError(f'the arm cannot be commanded: {why}')
            if self._estop:
                raise StatusError('emergency stop active: release it, then clearAlarms')
        self._servo = bool(on)

    def fault(self) -> str:
        now = int(self.now_ns())
        in_grace = self._grace_clock() - self._started_ns < CONNECT_GRACE_S * 1e9
        stale = self.joints.stale_reason(now)
        if stale and (self.joints.ever or not in_grace):
            return stale
        with self._lock:
            problem, since = self._controller_problem, self._controller_since_ns
            seen = self._controller_seen
        if problem:
            if not seen and not in_grace:
                return problem
            if seen and now - since > self.feedback_timeout_s * 1e9:
                return problem
        return ''

    def feedback(self) -> Feedback:
        now = int(self.now_ns())
        pos, vel, eff, oldest_ns = self.joints.state()
        stale = self.joints.stale_reason(now)
        n = self.n
        grip = dict(gripper=float(pos[n]), gripper_velocity=float(vel[n]),
                    gripper_force=float(eff[n]), gripper_blocked=self._stalled) \
            if self.has_gripper else {}
        return Feedback(q=pos[:n], qd=vel[:n], effort=eff[:n], stamp_ns=max(oldest_ns, 0),
                        fresh=not stale, stale_reason=stale, **grip)

    def motion_failures(self) -> list[tuple[int, str]]:
        with self._lock:
            out, self._failures = self._failures, []
        return out

    def gripper_outcome(self, motion_id: int) -> GripperOutcome | None:
        with self._lock:
            return self._gripper_outcomes.pop(motion_id, None)

    def contacts(self) -> list:
        return []

    @property
    def emergency_stop_active(self) -> bool:
        return self._estop

    def press_emergency_stop(self) -> None:
        """The e-stop input: nothing more is sent and the controller is told to hold at the
        next cycle (a software stop: the arm's own e-stop circuit is the safety function)."""
        self._estop = True

    def release_emergency_stop(self) -> None:
        self._estop = False

    def clear_alarms(self) -> bool:
        return True

    def close(self) -> None:
        self._servo = False

    # ------------------------------------------------------------------ Backend: the cycle

    def command_setpoint(self, cmd: JointCommand) -> None:
        self._cmd = cmd

    def set_gripper_force(self, force_n: float | None) -> None:
        """Taken from each cycle's command (the next GripperCommand goal carries it)."""

    def step(self) -> None:
        """Send this cycle's command, or hold when there is none (or it may not be sent)."""
        if self._steps % self.check_every == 0:
            self.set_controller_problem(self.transport.controller_problem())
        self._steps += 1
        reading = int(self.now_ns()) - int(round(self._steps * self.dt * 1e9))
        if self._cycle_clock and reading - min(self._cycle_clock) > STALL_S * 1e9:
            # the loop stalled (and may have dropped that time): the readings of before
            # would anchor the next plan that far in the past, where the arm cannot be
            self._cycle_clock.clear()
        self._cycle_clock.append(reading)
        cmd, self._cmd = self._cmd, None
        allowed = (cmd is not None and self._servo and not self._estop
                   and not self.joints.stale_reason(self.now_ns()))
        if not allowed:
            if self._commanding:
                self._stop_commanding()
            return
        self._commanding = True
        self._last_q = cmd.q
        seg = cmd.segment
        if self.mode == 'stream':
            if seg is None or seg.kind == 'gripper':
                # the arm stands where the last message brought it to rest, and the controller
                # holds the end of its trajectory: nothing to send (a message would only keep
                # the arm's controller busy with a hold while the gripper's moves)
                self._anchor = None
                self._stream_key = None
            elif (self._since_stream + 1 >= self.stream_every
                  or seg.key != self._stream_key):
                if seg.key != self._stream_key:
                    self._new_segment(seg)
                self._since_stream = 0
                self._stream_key = seg.key
                self._stream(cmd)
            else:
                self._since_stream += 1
        elif seg is None:
            self._anchor = None          # idle: the next goal's time base is taken anew
        elif seg.kind != 'gripper' and (self._sent is None or seg.key != self._sent.key):
            self._send_goal(cmd, seg)
        if seg is not None and seg.kind == 'gripper' and self.has_gripper:
            self._gripper(cmd, seg)

    def _new_segment(self, seg) -> None:
        """Before the first message of a new segment: one that starts from rest takes the
        time base anew (the arm stands where the last plan ended: nothing to keep in time,
        and an anchor held from before would stamp it as late as this loop runs behind the
        clock; after a stall, its start would be past)."""
        if seg.law.at(0.0)[1] == 0.0:
            self._anchor = None

    def _stamp(self) -> int:
        """This cycle on the controller's clock (ns; 0: unstamped, "when taken").

        Counted in command cycles from an anchor (the controller's clock then, from its
        joint_states), not read off our clock each time: every message places the executor's
        plan on the same time base, however late our loop ran the cycle that sent it (a
        controller that takes over from its own state at a time of the new message finds
        that state on the new message's path).  The anchor is taken anew (``None``) only
        while the executor is idle (nothing to keep in time; our cycles and the clock may have
        parted since) and when commanding (re)starts."""
        if self._anchor is None:
            estimate = self.their_clock.offset_ns()
            # our clock at cycle 0: the least late of the recent cycles (a late cycle's
            # reading would put the whole plan that much later)
            self._anchor = 'unstamped' if estimate is None else \
                min(self._cycle_clock) + estimate
        if self._anchor == 'unstamped':
            return 0
        return self._anchor + int(round((self._steps * self.dt + STAMP_DELAY_S) * 1e9))

    def _stream(self, cmd: JointCommand) -> None:
        """The next setpoints, the rest of the segment to rest, and that rest held (a
        trajectory that ends at rest within the joints' limits: what JTC accepts by default;
        where the arm stops if no message follows)."""
        seg = cmd.segment
        k = STREAM_POINTS
        times = self.dt * np.arange(1, k + 1)
        # every point the joint spline's state of its time (the setpoint of time dt is the
        # law's state now: time tau is the law's tau - dt), the Cartesian correction left
        # out (within the planner's 20 um of the path): positions and their derivatives
        # agree, and every message lies on one path, so the controller taking over from a
        # state of the last one at any time finds it on the new one
        _, q_head, qd_head, qdd_head, _ = seg.samples(self.dt, k, corrected=False, first=0)
        times_list, q_list, qd_list, qdd_list = [times], [q_head], [qd_head], [qdd_head]
        left = seg.remaining_s - (k - 1) * self.dt
        if left > 1e-9:
            step = max(TAIL_CYCLES * self.dt, left / MAX_TAIL_POINTS)
            t_tail, q_tail, qd_tail, qdd_tail, _ = seg.later((k - 1) * self.dt, step)
            times_list.append(t_tail + k * self.dt)
            q_list.append(q_tail)
            qd_list.append(qd_tail)
            qdd_list.append(qdd_tail)
        times = np.concatenate(times_list)
        q, qd, qdd = np.vstack(q_list), np.vstack(qd_list), np.vstack(qdd_list)
        times = np.append(times, times[-1] + REST_TAIL_S)
        q = np.vstack([q, q[-1:]])
        qd = np.vstack([qd, np.zeros((1, qd.shape[1]))])
        qdd = np.vstack([qdd, np.zeros((1, qdd.shape[1]))])
        self.transport.send_stream(self._stamp(), times, q, qd, qdd)
        self.stream_messages += 1

    def _send_goal(self, cmd: JointCommand, seg) -> None:
        self._new_segment(seg)
        # every cycle for a short segment, farther apart for a long one (at most
        # MAX_GOAL_POINTS: the controller plans every point), and at the time law's breaks
        step = max(self.dt, seg.remaining_s / MAX_GOAL_POINTS)
        # the joint spline's states, as the stream's (the correction would not match its
        # velocities: the controller's interpolation would turn it into accelerations)
        times, q, qd, qdd, _ = seg.later(0.0, step)
        _, q0, qd0, qdd0, _ = seg.samples(self.dt, 1, corrected=False, first=0)
        times = np.concatenate([[self.dt], times + self.dt])
        q = np.vstack([q0, q])
        qd = np.vstack([qd0, qd])
        qdd = np.vstack([qdd0, qdd])
        with self._lock:
            self._serial += 1
            serial = self._goal_latest = self._serial
            self._goal_motion[serial] = seg.motion_id
        self._sent = seg
        # stamped as the stream (not 0, "when taken"): a goal that replaces a running one at
        # speed (a pause's brake, announced ahead) continues it at the same time of the plan
        # whatever the transport's and the controller's delay before it takes it
        self.transport.send_goal(serial, self._stamp(), times, q, qd, qdd)
        self.goals_sent += 1

    def _gripper(self, cmd: JointCommand, seg) -> None:
        if self._gripper_key == seg.key:
            return
        self._gripper_key = seg.key
        target = seg.gripper_end
        if target is None or (self._gripper_target is not None
                              and abs(target - self._gripper_target) < 1e-9
                              and seg.motion_id == self._gripper_motion):
            return
        with self._lock:
            self._serial += 1
            serial = self._gripper_latest = self._serial
            self._goal_motion[serial] = seg.motion_id
            self._stalled = False
        self._gripper_target = target
        self._gripper_motion = seg.motion_id
        force = cmd.gripper_force if cmd.gripper_force is not None else 0.0
        self.transport.send_gripper(serial, target, float(force))
        self.gripper_goals_sent += 1

    def _stop_commanding(self) -> None:
        """Commanding ends (servo off, alarm, e-stop, stale feedback): the controller holds."""
        self._commanding = False
        self._anchor = None
        self._stream_key = None
        self._since_stream = 0
        with self._lock:
            self._goal_latest = 0          # the ends of the goals cancelled now do not matter
            self._gripper_latest = 0
            self._goal_motion.clear()
        self._sent = None
        self._gripper_key = None
        self._gripper_target = None
        self._gripper_motion = None
        if self.mode == 'stream':
            self.transport.hold(self._last_q, HOLD_CYCLES * self.dt)
        else:
            self.transport.cancel_goal()
        if self.has_gripper:
            self.transport.cancel_gripper()
        self.holds_sent += 1

    # ------------------------------------------------------------------ diagnostics

    def status(self) -> dict:
        """What diagnostics shows of the connection (plain values)."""
        now = int(self.now_ns())
        age = self.joints.age_s(now)
        with self._lock:
            problem = self._controller_problem
        return {'mode': self.mode, 'controller': self.controller,
                'joint_states topic': self.joints.topic,
                'feedback age (s)': 'none yet' if age == float('inf') else f'{age:.4f}',
                'feedback timeout (s)': f'{self.feedback_timeout_s:g}',
                'feedback problem': self.joints.stale_reason(now) or 'none',
                'controller problem': problem or 'none',
                'joint_states taken': str(self.joints.messages),
                'joint_states refused': str(self.joints.refused),
                'commanding': str(self._commanding),
                'stream messages': str(self.stream_messages), 'goals sent': str(self.goals_sent),
                'goals rejected': str(self.goals_refused),
                'gripper goals sent': str(self.gripper_goals_sent),
                'holds sent': str(self.holds_sent), 'fault': self.fault() or 'none'}
