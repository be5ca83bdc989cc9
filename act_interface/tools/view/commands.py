"""What the page's controls call: each one an ACT operation through the node's services, so
every rule of the node applies (servo, alarms, speed ratio 0 %, limits, collisions, queue).

Jog steps are ACT values: mm for Cartesian translations and prismatic joints, degrees for
rotations and revolute joints (``units:=si`` nodes get m and rad: :func:`jog_joint` and
:func:`jog_cartesian` convert).  Cartesian jogs are ``moveLinearCartesianRel`` in the robot
frame: the translation adds in the robot frame, the rotation turns about the robot frame's axis
through the control point (spec section 5: ``R_new = R_rel * R_ref``).
"""

from __future__ import annotations

import dataclasses
import math

from act_interface.errors import CODE_NAMES
from act_interface.units import M_PER_MM, RAD_PER_DEG

__all__ = ['CARTESIAN_AXES', 'JOG_STEPS', 'SIMPLE_COMMANDS', 'Answer', 'Command', 'gripper',
           'jog_cartesian', 'jog_joint', 'speed_joint', 'speed_cartesian']

#: The jog step choices (mm | deg), the first the default.
JOG_STEPS = ('5', '1', '0.1', '10', '50')
#: Cartesian jog axes: button name -> (translation index or None, rotation index or None).
CARTESIAN_AXES = {'X': (0, None), 'Y': (1, None), 'Z': (2, None),
                  'RX': (None, 0), 'RY': (None, 1), 'RZ': (None, 2)}


@dataclasses.dataclass(frozen=True)
class Command:
    """One call: the operation (IDL name), its request fields, and the button that asked."""

    button: str
    operation: str
    fields: tuple = ()          # ((name, value), ...): message values

    def kwargs(self) -> dict:
        return dict(self.fields)


@dataclasses.dataclass(frozen=True)
class Answer:
    """A call's answer as the page shows it."""

    button: str
    operation: str
    code: int | None            # None: no answer (the comment says why)
    comment: str
    wall_time_s: float

    def text(self) -> str:
        if self.code is None:
            return f'{self.operation}: no answer - {self.comment}'
        name = CODE_NAMES.get(self.code, str(self.code))
        return f'{self.operation}: {name} ({self.code})' + (f' - {self.comment}'
                                                           if self.comment else '')


#: Buttons without a value: visible name -> operation.
SIMPLE_COMMANDS = {
    'Servo ON': 'servoON', 'Servo OFF': 'servoOFF', 'Clear alarms': 'clearAlarms',
    'Pause': 'pause', 'Resume': 'resume', 'Stop': 'stop', 'Home': 'goHome',
    'Open gripper': 'openGripper', 'Close gripper': 'closeGripper',
}


def _ratio(value: float, what: str) -> int:
    if not math.isfinite(value):
        raise ValueError(f'{what} must be a number')
    return int(round(value))


def speed_joint(ratio_pct: float) -> Command:
    """``setSpeedJoint`` (ratio %, the node refuses above 100)."""
    return Command('Set joint speed', 'setSpeedJoint',
                   (('spd_ratio', _ratio(ratio_pct, 'the joint speed')),))


def speed_cartesian(ratio_pct: float) -> Command:
    """``setSpeedCartesian`` (ratio %)."""
    return Command('Set Cartesian speed', 'setSpeedCartesian',
                   (('spd_ratio', _ratio(ratio_pct, 'the Cartesian speed')),))


def gripper(ratio_pct: float) -> Command:
    """``moveGripper`` (0 = closed, 100 = open)."""
    return Command('Move gripper', 'moveGripper',
                   (('angle_ratio', _ratio(ratio_pct, 'the gripper ratio')),))


def _unit_factors(units: str) -> tuple[float, float]:
    """(length, angle) factors from mm, deg to the node's ACT units."""
    return (M_PER_MM, RAD_PER_DEG) if units == 'si' else (1.0, 1.0)


def jog_joint(index: int, axis_num: int, step: float, sign: int, prismatic: bool,
              units: str = 'mm_deg') -> Command:
    """``movePTPJointRel`` moving joint ``index`` (0-based) by ``sign * step``.

    :param step: mm for a prismatic joint, deg for a revolute one.
    :param units: the node's ``units`` (its status topic says).
    """
    length, angle = _unit_factors(units)
    delta = [0.0] * axis_num
    delta[index] = sign * step * (length if prismatic else angle)
    return Command(f'J{index + 1} {"+" if sign > 0 else "-"}', 'movePTPJointRel',
                   (('joint_points', delta),))


def jog_cartesian(axis: str, step: float, sign: int, units: str = 'mm_deg') -> Command:
    """``moveLinearCartesianRel`` by ``sign * step`` along / about one robot-frame axis.

    :param axis: a key of :data:`CARTESIAN_AXES`.
    :param step: mm for X, Y, Z; deg for RX, RY, RZ.
    """
    from act_interface.ros.client import carpos  # noqa: PLC0415 (message types: rclpy side)
    length, _angle = _unit_factors(units)
    translation, rotation = CARTESIAN_AXES[axis]
    xyz, rpy_deg = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
    if translation is not None:
        xyz[translation] = sign * step * length
    else:
        rpy_deg[rotation] = sign * step   # the matrix is unit-free: always degrees here
    # struct_flag 0: the posture nearest the current joints (a jog never flips the arm)
    return Command(f'{axis} {"+" if sign > 0 else "-"}', 'moveLinearCartesianRel',
                   (('car_point', carpos(xyz, rpy_deg)),))
