"""The one interface between the ACT core and whatever moves the arm.

:class:`Backend` is what :class:`act_interface.core.ActCore` commands and reads, once per
command cycle, from the control thread: the PyBullet simulation
(:class:`act_interface.sim.Simulation`) is one implementation, a ros2_control arm
(:class:`act_interface.backend.RemoteArm`, fed by ``act_interface/ros/ros2_control.py``)
another.  Values are SI (rad | m, s, N m | N), numpy arrays in the robot config's joint order.

A cycle of the core::

    fault = backend.fault()              # '' or why the arm cannot be commanded (alarm 0x404)
    backend.command_setpoint(cmd)        # only while the core commands (servo on, no alarm)
    backend.step()                       # simulation: physics; remote arm: send the command
    fb = backend.feedback()              # what the arm measures (fb.fresh: not stale)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ['Backend', 'Feedback', 'GripperOutcome', 'JointCommand', 'Segment']


@dataclass(frozen=True)
class Feedback:
    """What the arm measures (SI), as the core reads it once per cycle.

    :ivar q: joint positions (rad | m), ``axis_num`` values.
    :ivar qd: joint velocities (rad/s | m/s); zeros where the arm reports none.
    :ivar effort: joint torques / forces (N m | N); zeros where the arm reports none.
    :ivar gripper: gripper axis position (m), ``None`` without a gripper (or none measured).
    :ivar gripper_velocity: m/s, ``None`` without a gripper.
    :ivar gripper_force: N in the closing direction, ``None`` without a gripper.
    :ivar gripper_blocked: the fingers stopped short of their target on an object.
    :ivar stamp_ns: node time (ns) at which this was measured (a remote arm: received).
    :ivar fresh: not older than the backend's feedback timeout; a stale feedback is the last
        one received (never commanded from: the core raises alarm 0x404 and stops).
    :ivar stale_reason: why it is not fresh ('' when it is), naming the topic and joints.
    """

    q: np.ndarray
    qd: np.ndarray
    effort: np.ndarray
    gripper: float | None = None
    gripper_velocity: float | None = None
    gripper_force: float | None = None
    gripper_blocked: bool = False
    stamp_ns: int = 0
    fresh: bool = True
    stale_reason: str = ''


class Segment(Protocol):
    """The execution the executor runs now: one motion on one time law (a pause's brake, a
    resume, a blend are new segments).  A backend that sends whole trajectories (a
    FollowJointTrajectory goal) sends one per new ``key``."""

    motion_id: int
    kind: str            # 'ptp' | 'linear' | 'circular' | 'gripper' | 'sampled' | 'blend'

    @property
    def key(self) -> tuple: ...

    def samples(self, dt_s: float, count: int | None = None,
                corrected: bool = True) -> tuple[np.ndarray, ...]:
        """``(times_s, q, qd, qdd, gripper)`` from one ``dt_s`` after now on, every ``dt_s``
        (``count`` of them, or up to the end of the segment, its end included);
        ``corrected=False``: a Cartesian path's joint spline without the correction step."""
        ...

    def later(self, after_s: float, step_s: float) -> tuple[np.ndarray, ...]:
        """The rest of the segment from ``after_s`` from now, every ``step_s`` to its end:
        ``(times_s from after_s, q, qd, qdd, gripper)``."""
        ...


@dataclass(frozen=True)
class JointCommand:
    """The setpoint of one command cycle (SI).

    :ivar q: joint positions the arm should reach ``time_s`` from now (the end of the cycle).
    :ivar qd: joint velocities there (feed-forward). :ivar qdd: accelerations there.
    :ivar time_s: when, s from now (one command cycle).
    :ivar gripper: gripper axis position (m) at that time, ``None`` without a gripper.
    :ivar gripper_force: the fingers' force limit (N), ``None``: the gripper's maximum.
    :ivar segment: the running segment (``None`` while idle or held by a pause).
    """

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    time_s: float
    gripper: float | None = None
    gripper_force: float | None = None
    segment: Segment | None = None


@dataclass(frozen=True)
class GripperOutcome:
    """How a gripper motion ended on the arm: ``ok`` (reached its target, or stalled on an
    object), else ``error`` says why (the controller's words)."""

    ok: bool
    error: str = ''
    stalled: bool = False


@runtime_checkable
class Backend(Protocol):
    """One arm (and its gripper) under the core.

    :ivar name: ``'simulation'`` | ``'ros2_control'``.
    :ivar immediate_feedback: ``feedback()`` after ``step()`` already measures this cycle's
        command (the simulation).  ``False`` (a remote arm): the feedback lags the command by
        the transport's latency; the core then checks tracking against the commands of the
        last ``tracking_window_s`` and ends a motion once the arm has arrived.
    :ivar tracking_window_s: how far back (s) a measured state may match the command.
    :ivar feedback_timeout_s: how old a fresh feedback may be (s; 0: always of this cycle).
    :ivar command_lead_s: how long before it takes effect a change of plan must be sent (a
        motion's start, a pause's brake, a resume): the controller's delay in taking a new
        trajectory (0: at once; the executor's ``lead_s``, ``executor/deferred.py``).
    :ivar has_gripper: gripper motions can be commanded.
    :ivar arrival_tolerance_rad: (lagging feedback only) a motion has ended once every
        revolute joint is this close to its end (rad); :ivar arrival_tolerance_m: prismatic
        (m); :ivar arrival_timeout_s: how long after the command's end the arm may take to
        get there (then alarm 0x400).
    """

    name: str
    immediate_feedback: bool
    tracking_window_s: float
    feedback_timeout_s: float
    command_lead_s: float
    has_gripper: bool
    arrival_tolerance_rad: float
    arrival_tolerance_m: float
    arrival_timeout_s: float

    def start(self, q: np.ndarray, gripper: float | None) -> None:
        """Once, when the core starts: a simulation places the arm at ``q`` (rad | m) and the
        gripper at ``gripper`` (m); a real arm stays where it is."""

    def set_servo(self, on: bool) -> None:
        """Servo on: commands follow from the measured state.  Off: stop commanding and hold
        (brakes in the simulation).  :raises errors.StatusError: the arm refuses (e-stop)."""

    def command_setpoint(self, cmd: JointCommand) -> None:
        """This cycle's setpoint; not called in a cycle where the core does not command
        (servo off, alarm): the backend then holds."""

    def set_gripper_force(self, force_n: float | None) -> None:
        """The fingers' force limit from now on (N; ``None``: the gripper's maximum)."""

    def step(self) -> None:
        """End of the cycle: the simulation steps its physics; a remote arm sends."""

    def feedback(self) -> Feedback:
        """The latest measured state."""

    def fault(self) -> str:
        """Why the arm cannot be commanded now ('' when it can): stale or missing feedback, a
        missing controller.  The core raises alarm 0x404 with it."""

    def motion_failures(self) -> list[tuple[int, str]]:
        """Motions the arm's controller refused or aborted since the last call:
        ``(motion id, the controller's reason)``."""

    def gripper_outcome(self, motion_id: int) -> GripperOutcome | None:
        """How the gripper motion ``motion_id`` ended on the arm (``None``: not yet)."""

    def contacts(self) -> list:
        """Touching pairs (self, floor, objects) where the backend measures them (the
        simulation); empty otherwise."""

    @property
    def emergency_stop_active(self) -> bool:
        """The e-stop input is pressed."""

    def press_emergency_stop(self) -> None:
        """Latch the e-stop input (any thread); the core switches the servos off."""

    def release_emergency_stop(self) -> None:
        """Release the e-stop input (its alarm stays until cleared)."""

    def clear_alarms(self) -> bool:
        """Clear the backend's own alarms whose cause is gone; True if none remains."""

    def close(self) -> None:
        """Release what the backend holds (idempotent)."""
