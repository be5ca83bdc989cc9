"""What the simulated sensors measure: read back from the physics, never echoed from the
command."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from act_interface.sim.drives import ArmDrives
from act_interface.sim.gripper import Gripper

__all__ = ['Feedback', 'measure']


@dataclass(frozen=True)
class Feedback:
    """What the simulated sensors measure at the end of the last step (SI).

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

    time: float
    q: np.ndarray
    qd: np.ndarray
    effort: np.ndarray
    gripper: float | None = None
    gripper_velocity: float | None = None
    gripper_force: float | None = None
    gripper_blocked: bool = False
    servo_on: bool = False
    alarms: tuple[int, ...] = ()
    saturated: np.ndarray | None = None


def measure(time_s: float, drives: ArmDrives, gripper: Gripper | None,
            alarms: tuple[int, ...]) -> Feedback:
    """The feedback after the last step: Bullet's joint states (position, velocity, applied
    motor torque) and the gripper axis."""
    q, qd, eff = drives.measured()
    servo = drives.servo_on
    saturated = servo & drives.saturated(eff)
    if gripper is None:
        return Feedback(time_s, q, qd, eff, servo_on=servo, alarms=alarms, saturated=saturated)
    gpos, gvel, gforce = gripper.measure()
    return Feedback(time_s, q, qd, eff, gpos, gvel, gforce, gripper.blocked(gpos, gforce),
                    servo, alarms, saturated)
