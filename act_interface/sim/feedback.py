"""What the simulated sensors measure: read back from the physics, never echoed from the
command."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from act_interface.backend import Feedback as BackendFeedback
from act_interface.sim.drives import ArmDrives
from act_interface.sim.gripper import Gripper

__all__ = ['Feedback', 'measure']


@dataclass(frozen=True)
class Feedback(BackendFeedback):
    """What the simulated sensors measure at the end of the last step (SI): the backend's
    :class:`~act_interface.backend.Feedback` (always fresh, ``stamp_ns`` on the simulated
    clock since the last reset) and what only a simulation knows.

    :ivar time: simulated time, s (number of steps x cycle).
    :ivar q: measured joint positions (rad | m), ``axis_num`` values.
    :ivar qd: measured joint velocities (rad/s | m/s).
    :ivar effort: motor torque / force applied in the last step (N m | N), gravity included.
    :ivar gripper: measured position of the gripper axis (finger joint 0), m; ``None``
        without a gripper.
    :ivar gripper_velocity: m/s (``None`` without a gripper).
    :ivar gripper_force: force of the gripper motor in the closing direction, N (> 0 while
        squeezing; ``None`` without a gripper).
    :ivar gripper_blocked: the fingers are stopped short of their target by an object while
        pushing with (nearly) the full ``max_force``: "closed on an object".
    :ivar servo_on: servo state (False: brakes hold).
    :ivar alarms: active alarm codes raised by the simulation (``ALARM_EMERGENCY_STOP``).
    :ivar saturated: per joint, the motor pushed with its full ``max_effort`` in the last
        step (blocked, overloaded or commanded faster than it can follow); the node may
        raise an overload / tracking alarm from it.
    """

    time: float = 0.0
    servo_on: bool = False
    alarms: tuple[int, ...] = ()
    saturated: np.ndarray | None = None


def measure(time_s: float, drives: ArmDrives, gripper: Gripper | None,
            alarms: tuple[int, ...]) -> Feedback:
    """The feedback after the last step: Bullet's joint states (position, velocity, applied
    motor torque) and the gripper axis."""
    q, qd, eff = drives.measured()
    servo = drives.servo_on
    common = dict(q=q, qd=qd, effort=eff, stamp_ns=int(round(time_s * 1e9)), time=time_s,
                  servo_on=servo, alarms=alarms, saturated=servo & drives.saturated(eff))
    if gripper is None:
        return Feedback(**common)
    gpos, gvel, gforce = gripper.measure()
    return Feedback(gripper=gpos, gripper_velocity=gvel, gripper_force=gforce,
                    gripper_blocked=gripper.blocked(gpos, gforce), **common)
