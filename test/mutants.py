"""Mutants of the node for test_mutants.py: each drops one effect and keeps every answer.

A mutant is applied to a running node's :class:`~act_interface.core.ActCore` in the test's
own process (the node under test runs in-process, ``ros_helpers.NodeUnderTest``): it replaces
one operation in the core's dispatch table, or one part the operations use, so that bad input
and wrong states are refused exactly as before and the operation answers OK otherwise, but
does not do what it says.  The product holds no mutant code: everything is here.

Kinds of mutants:
- a *no-op*: the operation answers as the real one (its checks run) and does nothing (for a
  motion: a motion of no length is queued, so its action still ends as usual);
- a *lying setter*: the setter runs, then its SI value goes back to the previous one (its
  getter still reads what was given: only the effect is gone);
- a *broken rule*: a unit or a rule of the contract replaced by a wrong one.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from act_interface.core.types import Answer
from act_interface.core.validation import ratio_reasons
from act_interface.errors import ActValueError, NotServoOnError, NotSupportedError, StatusError

__all__ = ['MUTANTS', 'Mutant']


@dataclass(frozen=True)
class Mutant:
    """One mutant: where it runs, what it breaks, which kit checks must fail on it."""

    name: str
    robot: str
    must_fail: tuple[str, ...]
    apply: object          # (core) -> None
    what: str


# ------------------------------------------------------------------ no-ops

def _stop_noop(core) -> None:
    def op_stop():
        with core._lock:
            if not core.servo_on or core.alarms:
                return Answer('servo off or alarm active: nothing to stop (ignored)')
            if not core.executor.moving and not core.executor.queue_length:
                return Answer('no motion (ignored)')
            return Answer('stopping: decelerating along the path, queue discarded')
    core._ops['stop'] = op_stop


def _pause_noop(core) -> None:
    def op_pause():
        with core._lock:
            if not core.executor.moving or core.executor.paused:
                return Answer('no motion to pause (ignored)')
            return Answer('pausing: decelerating along the path')
    core._ops['pause'] = op_pause


def _resume_noop(core) -> None:
    def op_resume():
        with core._lock:
            if not core.executor.paused:
                return Answer('not paused (ignored)')
            if not core.servo_on:
                raise NotServoOnError('resume needs the servos on (servoON)')
            if core.alarms:
                raise StatusError('resume refused while an alarm is active (clearAlarms)')
            return Answer('resumed')
    core._ops['resume'] = op_resume


def _go_home_noop(core) -> None:
    def op_goHome():
        return core.queue.queue('goHome', lambda q0, g0, s: core.planner.ptp.plan(q0, q0, s),
                                'joint_speed_ratio')
    core._ops['goHome'] = op_goHome


def _gripper_noop(idl: str):
    def apply(core) -> None:
        def op(angle_ratio=None):
            if core.cfg.gripper is None:
                raise NotSupportedError(f'{idl}: this robot has no gripper')
            if angle_ratio is not None:
                reasons = ratio_reasons('angle_ratio', angle_ratio)
                if reasons:
                    raise ActValueError(reasons[0])
            return core.queue.queue(
                idl, lambda q0, g0, s: core.planner.gripper.plan(g0, g0, q_hold=q0), None)
        core._ops[idl] = op if idl == 'moveGripper' else (lambda: op())
    return apply


# ------------------------------------------------------------------ lying setters

def _lying(idl: str, *fields: str):
    """The setter runs (answers, its getter reads the new value), then the SI settings
    ``fields`` go back to what they were: the setting never takes effect."""
    def apply(core) -> None:
        real = core._ops[idl]

        def op(**kw):
            before = {f: getattr(core.settings_ops.current, f) for f in fields}
            ans = real(**kw)
            core.settings_ops._replace(**before)
            return ans
        core._ops[idl] = op
    return apply


def _ratio_unscaled(field: str):
    """The ratio is stored (0 % still refuses motion) but plans run at 100 %."""
    def apply(core) -> None:
        real = core.queue._planner_settings

        def planner_settings():
            s = real()
            return dataclasses.replace(s, **{field: 1.0}) if getattr(s, field) > 0 else s
        core.queue._planner_settings = planner_settings
    return apply


# ------------------------------------------------------------------ broken rules

class _Proxy:
    def __init__(self, inner):
        self._inner = inner

    def __getattr__(self, name):
        return getattr(self._inner, name)


def _centimetres(core) -> None:
    """The translation of Cartesian motion commands read in cm instead of mm."""
    class Units(_Proxy):
        def carpos_to_si(self, *args, **kw):
            T, elbow = self._inner.carpos_to_si(*args, **kw)
            T = np.array(T)
            T[:3, 3] *= 10.0
            return T, elbow
    core.motions.targets.robot_units = Units(core.motions.targets.robot_units)


def _via_validated(core) -> None:
    """The via point's rotation and elbow checked as a target's (NaN there refused)."""
    targets = core.motions.targets
    real = targets.validate
    targets.validate = lambda cp, name, use_rotation=None, via=False: real(cp, name,
                                                                            use_rotation)


def _relative_rotation_kept(core) -> None:
    """A relative rotation composed whole: its ignored components are no longer dropped."""
    class Spec(_Proxy):
        def target_rotation(self, R, R_ref, relative):
            if relative:
                return np.asarray(R) @ np.asarray(R_ref)
            return self._inner.target_rotation(R, R_ref, relative)
    core.motions.targets.spec = Spec(core.motions.targets.spec)


MUTANTS = (
    Mutant('stop', 'cartesian_1axis', ('stop',), _stop_noop, 'stop answers, halts nothing'),
    Mutant('pause', 'cartesian_1axis', ('pause_resume',), _pause_noop,
           'pause answers, the motion goes on'),
    Mutant('resume', 'cartesian_1axis', ('pause_resume',), _resume_noop,
           'resume answers, the arm stays paused'),
    Mutant('goHome', 'cartesian_1axis', ('home',), _go_home_noop,
           'goHome queues a motion of no length'),
    Mutant('setHome', 'cartesian_2axis', ('home',), _lying('setHome', 'home'),
           'setHome: getHome reads it, goHome goes to the old home'),
    Mutant('closeGripper', 'cartesian_1axis', ('gripper',), _gripper_noop('closeGripper'),
           'closeGripper queues a gripper motion to where it stands'),
    Mutant('openGripper', 'cartesian_1axis', ('gripper',), _gripper_noop('openGripper'),
           'openGripper queues a gripper motion to where it stands'),
    Mutant('moveGripper', 'cartesian_1axis', ('gripper',), _gripper_noop('moveGripper'),
           'moveGripper queues a gripper motion to where it stands'),
    Mutant('setSpeedJoint', 'cartesian_1axis', ('speed_joint',),
           _ratio_unscaled('joint_speed_ratio'), 'the joint ratio gates motion, PTP runs 100 %'),
    Mutant('setSpeedCartesian', 'cartesian_2axis', ('speed_cartesian',),
           _ratio_unscaled('cart_speed_ratio'), 'the Cartesian ratio gates, paths run 100 %'),
    Mutant('setMaxSpeedJoint', 'cartesian_1axis', ('max_speed_joint',),
           _lying('setMaxSpeedJoint', 'joint_max_speed'), 'read back, not applied'),
    Mutant('setMaxSpeedCartesian', 'cartesian_2axis', ('max_speed_cartesian',),
           _lying('setMaxSpeedCartesian', 'cart_max_speed'), 'read back, not applied'),
    Mutant('setMinAccelTimeJoint', 'cartesian_1axis', ('accel_joint',),
           _lying('setMinAccelTimeJoint', 'joint_min_accel_time', 'joint_accel_time'),
           'read back, not applied'),
    Mutant('setAccelTimeCartesian', 'cartesian_2axis', ('accel_cartesian',),
           _lying('setAccelTimeCartesian', 'cart_accel_time'), 'answers, not applied'),
    Mutant('setSoftLimitJoint', 'cartesian_1axis', ('soft_limit_joint',),
           _lying('setSoftLimitJoint', 'joint_soft_limits'), 'read back, not applied'),
    Mutant('setSoftLimitCartesian', 'cartesian_2axis', ('soft_limit_cartesian',),
           _lying('setSoftLimitCartesian', 'cart_soft_limits'), 'read back, not applied'),
    Mutant('setBaseOffset', 'cartesian_2axis', ('base_offset',),
           _lying('setBaseOffset', 'robot_in_base'), 'read back, not applied'),
    Mutant('setControlPointOffset', 'cartesian_1axis', ('control_point_offset',),
           _lying('setControlPointOffset', 'tcp_in_flange'), 'answers, not applied'),
    Mutant('cm', 'cartesian_2axis', ('circular',), _centimetres,
           'Cartesian command translations in cm, not mm'),
    Mutant('via', 'scara_4axis', ('ignored_fields',), _via_validated,
           "the via point's unused rotation and elbow validated (NaN refused)"),
    Mutant('relative', 'scara_4axis', ('relative_rotation',), _relative_rotation_kept,
           'relative rotations composed whole (Rx, Ry kept on a SCARA)'),
)
