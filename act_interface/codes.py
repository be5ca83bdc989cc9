"""The ACT bit and code constants, in one place: state bits, alarm codes, alarm types.

ReturnId codes live with the errors that produce them (:mod:`act_interface.errors`); the
struct_flag posture bits with the per-kind table (:mod:`act_interface.robot.kinds`).
"""

from __future__ import annotations

__all__ = [
    'ALARMED', 'ALARM_BACKEND_FAULT', 'ALARM_CARTESIAN_SOFT_LIMIT', 'ALARM_COLLISION',
    'ALARM_EMERGENCY_STOP', 'ALARM_JOINT_SOFT_LIMIT', 'ALARM_OVERLOAD', 'ALARM_OVERSPEED',
    'ALARM_RECORDER_FAULT', 'ALARM_SIMULATION_FAULT',
    'ALARM_TRACKING_ERROR', 'BUFFER_FULL', 'FAULT', 'MOVING', 'PAUSED', 'SERVO_ON',
    'STATE_BIT_NAMES', 'UNKNOWN', 'WARNING', 'state_names',
]

# State bits (getState, the status topic).
SERVO_ON = 0x01
MOVING = 0x02
ALARMED = 0x04
BUFFER_FULL = 0x08
PAUSED = 0x10  # the spec's table has it; the IDL has no constant
STATE_BIT_NAMES = ((SERVO_ON, 'SERVO_ON'), (MOVING, 'MOVING'), (ALARMED, 'ALARM'),
                   (BUFFER_FULL, 'BUFFER_FULL'), (PAUSED, 'PAUSED'))

# Alarm codes (act_interface_msgs/msg/Alarm): the spec's, then the project's from 0x400.
ALARM_EMERGENCY_STOP = 0x1
ALARM_OVERLOAD = 0x2
ALARM_OVERSPEED = 0x3
ALARM_JOINT_SOFT_LIMIT = 0x4
ALARM_CARTESIAN_SOFT_LIMIT = 0x5
ALARM_TRACKING_ERROR = 0x400
ALARM_COLLISION = 0x401
ALARM_SIMULATION_FAULT = 0x402  # a fault of the control loop or the simulation
# The node's recording failed (disk full...): a WARNING on the status topic only; the arm
# is not halted and getActiveAlarm does not list it (it is no fault of the robot).
ALARM_RECORDER_FAULT = 0x403
# The arm's backend cannot be commanded: its feedback is stale (older than
# feedback_timeout_s), lacks a joint, or never came, or its controller is missing (a
# ros2_control arm).  A FAULT: nothing is commanded, motions end; clearAlarms once it is back.
ALARM_BACKEND_FAULT = 0x404

# Alarm types.
FAULT, WARNING, UNKNOWN = 0, 1, 2


def state_names(state: int) -> list[str]:
    """The names of the bits set in a getState value."""
    return [name for bit, name in STATE_BIT_NAMES if state & bit]
