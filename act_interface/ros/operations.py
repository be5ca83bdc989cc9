"""The 44 ACT operations: IDL name, ROS service (and action) name, interface type name.

This registry is what the node's endpoints, the client, actctl, rerun and the conformance kit
iterate over: ROS users all (the bag reader and writer need no operation table), so it lives in
the ROS layer.  Request and response fields come from the generated interface types.
"""

from __future__ import annotations

import difflib
import importlib
from dataclasses import dataclass

__all__ = ['BY_IDL', 'BY_SERVICE', 'MOTION_OPERATIONS', 'OPERATIONS', 'Operation',
           'action_class', 'lookup', 'srv_class']


@dataclass(frozen=True)
class Operation:
    """One ACT operation.

    :ivar idl: the IDL name (``movePTPJointAbs``).
    :ivar service: the ROS service name, snake_case, relative to the node namespace.
    :ivar type_name: the interface type name in ``act_interface_msgs`` (srv, and action when
        ``motion``).
    :ivar group: ``'common'`` (ManipulatorCommonInterface_Common) or ``'middle'``.
    :ivar motion: queued motion operation, also offered as an action of the same name.
    :ivar doc: one line on what it does.
    """

    idl: str
    service: str
    type_name: str
    group: str
    motion: bool
    doc: str

    @property
    def srv_type(self) -> str:
        return f'act_interface_msgs/srv/{self.type_name}'

    @property
    def action_type(self) -> str | None:
        return f'act_interface_msgs/action/{self.type_name}' if self.motion else None


OPERATIONS: tuple[Operation, ...] = (
    Operation('clearAlarms', 'clear_alarms', 'ClearAlarms', 'common', False,
              'Clear the active alarms once their cause is gone.'),
    Operation('getActiveAlarm', 'get_active_alarm', 'GetActiveAlarm', 'common', False,
              'List the active alarms (empty when none).'),
    Operation('getFeedbackPosJoint', 'get_feedback_pos_joint', 'GetFeedbackPosJoint', 'common',
              False, 'Measured joint positions.'),
    Operation('getManipInfo', 'get_manip_info', 'GetManipInfo', 'common', False,
              'Manufacturer, type, axis count, command cycle, gripper.'),
    Operation('getSoftLimitJoint', 'get_soft_limit_joint', 'GetSoftLimitJoint', 'common', False,
              'Joint soft limits.'),
    Operation('getState', 'get_state', 'GetState', 'common', False, 'State bits.'),
    Operation('servoOFF', 'servo_off', 'ServoOFF', 'common', False,
              'Servo off; during motion the arm stops at once and the queue is emptied.'),
    Operation('servoON', 'servo_on', 'ServoON', 'common', False, 'Servo on.'),
    Operation('setSoftLimitJoint', 'set_soft_limit_joint', 'SetSoftLimitJoint', 'common', False,
              'Set the joint soft limits.'),
    Operation('closeGripper', 'close_gripper', 'CloseGripper', 'middle', True,
              'Close the gripper fully (angle ratio 0).'),
    Operation('getBaseOffset', 'get_base_offset', 'GetBaseOffset', 'middle', False,
              'Pose of the robot coordinate system in the arm base frame.'),
    Operation('getFeedbackPosCartesian', 'get_feedback_pos_cartesian', 'GetFeedbackPosCartesian',
              'middle', False, 'Measured control point pose in the robot coordinate system.'),
    Operation('getMaxSpeedCartesian', 'get_max_speed_cartesian', 'GetMaxSpeedCartesian', 'middle',
              False, 'Maximum Cartesian speed.'),
    Operation('getMaxSpeedJoint', 'get_max_speed_joint', 'GetMaxSpeedJoint', 'middle', False,
              'Maximum joint speeds.'),
    Operation('getMinAccelTimeCartesian', 'get_min_accel_time_cartesian',
              'GetMinAccelTimeCartesian', 'middle', False, 'Minimum Cartesian accel time.'),
    Operation('getMinAccelTimeJoint', 'get_min_accel_time_joint', 'GetMinAccelTimeJoint', 'middle',
              False, 'Minimum joint accel time.'),
    Operation('getSoftLimitCartesian', 'get_soft_limit_cartesian', 'GetSoftLimitCartesian',
              'middle', False, 'Cartesian soft limit box of the control point.'),
    Operation('moveGripper', 'move_gripper', 'MoveGripper', 'middle', True,
              'Move the gripper to an opening ratio.'),
    Operation('moveLinearCartesianAbs', 'move_linear_cartesian_abs', 'MoveLinearCartesianAbs',
              'middle', True, 'Cartesian linear interpolation to an absolute target.'),
    Operation('moveLinearCartesianRel', 'move_linear_cartesian_rel', 'MoveLinearCartesianRel',
              'middle', True, 'Cartesian linear interpolation to a relative target.'),
    Operation('movePTPCartesianAbs', 'move_ptp_cartesian_abs', 'MovePTPCartesianAbs', 'middle',
              True, 'Joint-space interpolation to an absolute Cartesian target.'),
    Operation('movePTPCartesianRel', 'move_ptp_cartesian_rel', 'MovePTPCartesianRel', 'middle',
              True, 'Joint-space interpolation to a relative Cartesian target.'),
    Operation('movePTPJointAbs', 'move_ptp_joint_abs', 'MovePTPJointAbs', 'middle', True,
              'Joint-space interpolation to absolute joint values.'),
    Operation('movePTPJointRel', 'move_ptp_joint_rel', 'MovePTPJointRel', 'middle', True,
              'Joint-space interpolation by relative joint values.'),
    Operation('openGripper', 'open_gripper', 'OpenGripper', 'middle', True,
              'Open the gripper fully (angle ratio 100).'),
    Operation('pause', 'pause', 'Pause', 'middle', False,
              'Decelerate along the path and hold; keep the rest of the motion and the queue.'),
    Operation('resume', 'resume', 'Resume', 'middle', False,
              'Continue the paused motion on the same path.'),
    Operation('stop', 'stop', 'Stop', 'middle', False,
              'Decelerate along the path, discard the motion and the queue.'),
    Operation('setAccelTimeCartesian', 'set_accel_time_cartesian', 'SetAccelTimeCartesian',
              'middle', False, 'Cartesian accel (and decel) time.'),
    Operation('setAccelTimeJoint', 'set_accel_time_joint', 'SetAccelTimeJoint', 'middle', False,
              'Joint accel (and decel) time.'),
    Operation('setBaseOffset', 'set_base_offset', 'SetBaseOffset', 'middle', False,
              'Set the base offset.'),
    Operation('setControlPointOffset', 'set_control_point_offset', 'SetControlPointOffset',
              'middle', False, 'Set the control point (tool centre point) offset.'),
    Operation('setMaxSpeedCartesian', 'set_max_speed_cartesian', 'SetMaxSpeedCartesian', 'middle',
              False, 'Set the maximum Cartesian speed.'),
    Operation('setMaxSpeedJoint', 'set_max_speed_joint', 'SetMaxSpeedJoint', 'middle', False,
              'Set the maximum joint speeds.'),
    Operation('setMinAccelTimeCartesian', 'set_min_accel_time_cartesian',
              'SetMinAccelTimeCartesian', 'middle', False, 'Set the minimum Cartesian accel time.'),
    Operation('setMinAccelTimeJoint', 'set_min_accel_time_joint', 'SetMinAccelTimeJoint', 'middle',
              False, 'Set the minimum joint accel time.'),
    Operation('setSoftLimitCartesian', 'set_soft_limit_cartesian', 'SetSoftLimitCartesian',
              'middle', False, 'Set the Cartesian soft limit box.'),
    Operation('setSpeedCartesian', 'set_speed_cartesian', 'SetSpeedCartesian', 'middle', False,
              'Cartesian speed ratio.'),
    Operation('setSpeedJoint', 'set_speed_joint', 'SetSpeedJoint', 'middle', False,
              'Joint speed ratio.'),
    Operation('moveCircularCartesianAbs', 'move_circular_cartesian_abs', 'MoveCircularCartesianAbs',
              'middle', True,
              'Cartesian circular interpolation through a via point to a target (absolute).'),
    Operation('moveCircularCartesianRel', 'move_circular_cartesian_rel', 'MoveCircularCartesianRel',
              'middle', True,
              'Cartesian circular interpolation through a via point to a target (relative).'),
    Operation('setHome', 'set_home', 'SetHome', 'middle', False, 'Set the home position.'),
    Operation('getHome', 'get_home', 'GetHome', 'middle', False, 'Home position.'),
    Operation('goHome', 'go_home', 'GoHome', 'middle', True,
              'Joint-space interpolation to the home position.'),
)

BY_IDL = {op.idl: op for op in OPERATIONS}
BY_SERVICE = {op.service: op for op in OPERATIONS}
MOTION_OPERATIONS = tuple(op for op in OPERATIONS if op.motion)


def lookup(name: str) -> Operation:
    """Find an operation by IDL name, service name or type name (case-insensitive).

    :raises KeyError: naming the closest valid names.
    """
    key = name.replace('-', '_').lower()
    for op in OPERATIONS:
        if key in (op.idl.lower(), op.service, op.type_name.lower()):
            return op
    close = difflib.get_close_matches(name, [op.idl for op in OPERATIONS], n=3)
    hint = f'; did you mean {", ".join(close)}?' if close else ''
    raise KeyError(f'unknown ACT operation {name!r}{hint} (44 operations, see README)')


def srv_class(op: Operation):
    """The generated service class (imports act_interface_msgs lazily)."""
    return getattr(importlib.import_module('act_interface_msgs.srv'), op.type_name)


def action_class(op: Operation):
    """The generated action class of a motion operation."""
    if not op.motion:
        raise KeyError(f'{op.idl} is not a motion operation and has no action')
    return getattr(importlib.import_module('act_interface_msgs.action'), op.type_name)
