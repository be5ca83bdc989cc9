"""The gripper: force-limited fingers that stop on an object, measured on finger 0.

Finger joint 0 is the gripper axis; every other finger gets the same target, mapped through
its URDF ``<mimic>`` (:class:`~act_interface.sim.model.RobotModel` ``finger_mult`` /
``finger_offset``).  Each finger has its own motor limited to ``gripper.max_force``, and the
fingers are geared to finger 0 through that mapping, as the jaws of a parallel gripper are (a
rack and pinion): a held part cannot shift with both fingers along the jaw axis.  The force
limit can be lowered per command (:meth:`Gripper.set_force_limit`, a GripperCommand's
``max_effort``).
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb

from act_interface import errors
from act_interface.sim.model import RobotModel

__all__ = ['COUPLING_ERP', 'COUPLING_FORCE_RATIO', 'FINGER_FRICTION', 'GRIPPER_BLOCKED_ERROR_M',
           'GRIPPER_BLOCKED_FORCE_RATIO', 'Gripper', 'couple_fingers', 'finger_gap']

#: "blocked" = gripper force >= this fraction of max_force and target not reached ...
GRIPPER_BLOCKED_FORCE_RATIO = 0.8
#: ... and the finger stands further than this (m) from its target.
GRIPPER_BLOCKED_ERROR_M = 2e-4
#: lateral (Coulomb) friction of the finger pads (Bullet multiplies it with the part's)
FINGER_FRICTION = 1.5
#: the finger gear's position error removed per step (Bullet's constraint ``erp``)
COUPLING_ERP = 0.5
#: the finger gear's force limit, in multiples of ``max_force`` (a linkage, not a motor: it
#: must carry both motors' force when one finger stops on an off-centre object)
COUPLING_FORCE_RATIO = 10.0


class Gripper:
    """The finger motors of ``spec`` (a :class:`~act_interface.robot.config.GripperSpec`) and
    their setpoint (a position of the gripper axis, m).

    :param dt: command cycle, s.
    :param kp: position gain of the finger motors.
    """

    def __init__(self, model: RobotModel, spec, dt: float, kp: float):
        self._model = model
        self.spec = spec
        self.dt = dt
        self.kp = kp
        # closing direction of the axis: +1 if closing increases the joint value.
        self.close_sign = 1.0 if spec.closed > spec.open else -1.0
        self.target = float(spec.open)
        self._last_cmd = float(spec.open)
        self._velocity = 0.0  # feed-forward of the current cycle, m/s
        self.force_limit = float(spec.max_force)  # N, each finger motor's
        # The finger motor call's constant arguments, built once (it runs every cycle).
        k = len(model.fingers)
        self._forces = [self.force_limit] * k
        self._gains = [kp] * k
        self._ones = [1.0] * k
        # Rubber-like finger pads: Bullet's default (0.5, times the part's 1.0) let a held
        # part slide and tilt in the jaws while carried.  (The friction anchor that keeps a
        # held part from creeping is the part's, act_interface/sim/boxes.py.)
        for link in model.fingers:
            pb.changeDynamics(model.body, link, lateralFriction=FINGER_FRICTION,
                              physicsClientId=model.client)
        couple_fingers(model, float(spec.max_force))

    def set_force_limit(self, force_n: float | None) -> None:
        """Each finger motor's force limit (N): ``None`` = ``max_force``; at most that."""
        f = self.spec.max_force if force_n is None else float(force_n)
        if not (math.isfinite(f) and f > 0.0):
            raise errors.ActValueError(f'gripper force limit must be a positive number '
                                       f'(got {force_n!r})')
        self.force_limit = min(f, float(self.spec.max_force))
        self._forces = [self.force_limit] * len(self._forces)

    def clamp(self, value, what: str) -> float:
        """``value`` within the gripper's travel; :class:`errors.ActValueError` if not
        finite."""
        v = float(value)
        if not math.isfinite(v):
            raise errors.ActValueError(f'{what}: gripper position must be finite')
        lo, hi = sorted((self.spec.closed, self.spec.open))
        return min(max(v, lo), hi)

    def reset(self, position: float) -> None:
        """Teleport the fingers to ``position`` (already clamped) at rest, setpoint there."""
        m = self._model
        for j, mult, off in zip(m.fingers, m.finger_mult, m.finger_offset):
            pb.resetJointState(m.body, j, float(mult * position + off), 0.0,
                               physicsClientId=m.client)
        self.target = float(position)
        self._last_cmd = float(position)
        self._velocity = 0.0

    def command(self, position: float) -> None:
        """New setpoint (clamped); its feed-forward velocity is the difference to the previous
        command, within ``max_speed``."""
        vmax = self.spec.max_speed
        self._velocity = float(np.clip((position - self._last_cmd) / self.dt, -vmax, vmax))
        self.target = self._last_cmd = position

    def stop(self) -> None:
        """No feed-forward (it belongs to one cycle only; the executor sends the next)."""
        self._velocity = 0.0

    def apply(self, servo_on: bool) -> None:
        """Finger motor targets for the next step.  Servo off: the gripper holds its last
        setpoint (a self-locking gripper keeps squeezing what it holds, a free one stops
        within one cycle)."""
        m = self._model
        vel = self._velocity if servo_on else 0.0
        pb.setJointMotorControlArray(
            m.body, m.fingers, pb.POSITION_CONTROL,
            targetPositions=(m.finger_mult * (self.target - vel * self.dt)
                             + m.finger_offset).tolist(),
            targetVelocities=(m.finger_mult * vel).tolist(),
            forces=self._forces, positionGains=self._gains, velocityGains=self._ones,
            physicsClientId=m.client)

    def measure(self) -> tuple[float, float, float]:
        """Measured position (m), velocity (m/s) and force in the closing direction (N) of
        the gripper axis (finger 0)."""
        m = self._model
        s = pb.getJointState(m.body, m.fingers[0], physicsClientId=m.client)
        mult, off = m.finger_mult[0], m.finger_offset[0]
        return (float((s[0] - off) / mult), float(s[1] / mult),
                float(self.close_sign * s[3] * mult))

    def blocked(self, position: float, force: float) -> bool:
        """Closed on an object: stopped short of the target on the closing side while pushing
        with (nearly) the full force limit."""
        return bool(force >= GRIPPER_BLOCKED_FORCE_RATIO * self.force_limit
                    and self.close_sign * (self.target - position) > GRIPPER_BLOCKED_ERROR_M)


def couple_fingers(model: RobotModel, max_force_n: float) -> None:
    """Gear every finger to finger 0 (Bullet gear constraints): joint ``k`` follows
    ``finger_mult[k] * axis + finger_offset[k]`` like the motors' targets.

    Independent force-limited fingers on a part push it from both sides with equal force, so
    nothing holds the part and the fingers centred: they shifted together along the jaw axis
    while the arm accelerated (0.15 mm at the demo's place, 0.00 mm geared).

    :param max_force_n: the gripper's ``max_force``, N (sets the gear's force limit).
    """
    m = model
    for k in range(1, len(m.fingers)):
        ratio = float(m.finger_mult[k] / m.finger_mult[0])
        gear = pb.createConstraint(m.body, m.fingers[k], m.body, m.fingers[0], pb.JOINT_GEAR,
                                   [0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0],
                                   physicsClientId=m.client)
        # Bullet holds q_k + gearRatio * q_0 at relativePositionTarget.
        pb.changeConstraint(gear, gearRatio=-ratio, erp=COUPLING_ERP,
                            relativePositionTarget=float(m.finger_offset[k]
                                                         - ratio * m.finger_offset[0]),
                            maxForce=COUPLING_FORCE_RATIO * max_force_n,
                            physicsClientId=m.client)


def finger_gap(model: RobotModel, robot: str) -> float:
    """Distance between the collision shapes of the first two fingers, m (closest points;
    negative if they overlap)."""
    if len(model.fingers) < 2:
        raise errors.NotSupportedError(f'{robot} has no two-finger gripper')
    pts = pb.getClosestPoints(model.body, model.body, 1.0, model.fingers[0], model.fingers[1],
                              physicsClientId=model.client)
    return min(p[8] for p in pts) if pts else math.inf
