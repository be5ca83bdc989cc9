"""The arm's drives: position-controlled motors limited to each joint's ``max_effort``, with
velocity feed-forward and a small integral action; brakes while the servo is off.

Bullet's position motor is a velocity constraint whose target is
``kp * (q_target - q) / dt + qd_target``, limited to the force: the motor compensates gravity
and inertia up to that force and no further, so the arm lags a step command and sags under a
load it cannot carry.  Servo off engages brakes: a velocity brake until the joints stand
still, then a position hold at the measured position, both with
``BRAKE_EFFORT_FACTOR * max_effort``.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from act_interface import errors, units
from act_interface.sim.model import RobotModel

__all__ = ['BRAKE', 'BRAKE_EFFORT_FACTOR', 'BRAKE_STANDSTILL_SPEED', 'HOLD', 'INTEGRAL_GAIN',
           'INTEGRAL_ZONE', 'PASSIVE_JOINT_EFFORT', 'POSITION_GAIN', 'SERVO', 'ArmDrives',
           'check_joints', 'install_motors']

#: default position gain ``kp`` of the motors: the fraction of the position error removed per
#: cycle when the motor is not force-limited.
POSITION_GAIN = 0.5
#: brake torque (force) = this x the joint's max_effort (brakes are stronger than motors).
BRAKE_EFFORT_FACTOR = 3.0
#: below this speed (rad/s | m/s, every joint) the velocity brake turns into a position hold.
BRAKE_STANDSTILL_SPEED = 1e-3
#: integral action of the servo, per cycle: removes what the constraint solver leaves
#: (it does not converge exactly on a stretched arm or with contacts, e.g. a held part).
INTEGRAL_GAIN = 0.2
#: the integral only acts on errors below this (rad | m) and is bounded by it (no wind-up
#: on a step command, a blocked or overloaded joint).
INTEGRAL_ZONE = {units.REVOLUTE: 0.2 * units.RAD_PER_DEG, units.PRISMATIC: 0.2 * units.M_PER_MM}
#: holding force of otherwise undriven movable joints (joints the config does not name).
PASSIVE_JOINT_EFFORT = 1000.0
#: a motor pushing with this fraction of its max_effort is saturated (at its limit).
_SATURATION_RATIO = 1.0 - 1e-6

# What drives the arm: the servo's motors, the velocity brake, the position hold.
SERVO, BRAKE, HOLD = 'servo', 'brake', 'hold'


def install_motors(model: RobotModel, kp: float) -> None:
    """Replace Bullet's defaults: no link damping, no default motors; joints the config does
    not drive (not arm, not finger) are held at 0 with :data:`PASSIVE_JOINT_EFFORT`."""
    pc, r = model.client, model.body
    # Motors take force from the config, not from Bullet's default damping of links.
    for link in model.links:
        pb.changeDynamics(r, link, linearDamping=0.0, angularDamping=0.0, physicsClientId=pc)
    # Bullet starts every joint with a velocity motor (target 0, some force) that would
    # act as friction: switch them all off before installing our own motors.
    movable = model.movable_joints
    if movable:
        pb.setJointMotorControlArray(r, movable, pb.VELOCITY_CONTROL,
                                     targetVelocities=[0.0] * len(movable),
                                     forces=[0.0] * len(movable), physicsClientId=pc)
    passive = [j for j in movable if j not in model.arm_joints and j not in model.fingers]
    if passive:
        pb.setJointMotorControlArray(
            r, passive, pb.POSITION_CONTROL, targetPositions=[0.0] * len(passive),
            forces=[PASSIVE_JOINT_EFFORT] * len(passive), positionGains=[kp] * len(passive),
            physicsClientId=pc)


def check_joints(q, n: int, robot: str, what: str) -> np.ndarray:
    """``q`` as a new array of ``n`` finite values, else :class:`errors.ActValueError`."""
    if type(q) is np.ndarray and q.dtype == np.float64 and q.shape == (n,) and \
            np.isfinite(q).all():
        return q.copy()   # the control loop's setpoints, every cycle: the short way
    q = np.asarray(q, dtype=float).reshape(-1)
    if q.size != n:
        raise errors.ActValueError(f'{what}: {q.size} joint values given, '
                                   f'{robot} has {n} axes')
    if not np.all(np.isfinite(q)):
        raise errors.ActValueError(f'{what}: joint values must be finite (got {q.tolist()})')
    return q.copy()


class ArmDrives:
    """Motors and brakes of the config's joints (in command order), and their setpoint.

    :param joints: the config's joint specs (``kind``, ``max_effort``).
    :param dt: command cycle, s.
    :param kp: position gain of the motors.
    """

    def __init__(self, model: RobotModel, joints, dt: float, kp: float):
        self._model = model
        self.n = len(model.arm_joints)
        self.dt = dt
        self.kp = kp
        self.effort = np.array([js.max_effort for js in joints], dtype=float)
        # The motor call's constant arguments, built once (it runs every cycle).
        self._gains = [float(kp)] * self.n
        self._ones = [1.0] * self.n
        self._zeros = [0.0] * self.n
        self._forces = self.effort.tolist()
        self._brake_forces = (BRAKE_EFFORT_FACTOR * self.effort).tolist()
        self._i_zone = np.array([INTEGRAL_ZONE[js.kind] for js in joints])
        self.mode = HOLD  # a robot starts servo-off
        self._joint_states = None
        self._zero_setpoint(np.zeros(self.n))
        self._hold_q = np.zeros(self.n)

    @property
    def servo_on(self) -> bool:
        return self.mode == SERVO

    def _zero_setpoint(self, q: np.ndarray) -> None:
        self._q_target = q
        self._qd_target = np.zeros(self.n)
        self._qd_last_cmd = np.zeros(self.n)
        self._integral = np.zeros(self.n)

    def reset(self, q: np.ndarray) -> None:
        """Teleport the joints to ``q`` at rest; the motor targets (or the hold) follow."""
        pc, r = self._model.client, self._model.body
        for j, v in zip(self._model.arm_joints, q):
            pb.resetJointState(r, j, float(v), 0.0, physicsClientId=pc)
        self._zero_setpoint(q.copy())
        self._joint_states = None
        if not self.servo_on:
            self.mode = HOLD
        self._hold_q = q.copy()

    def switch_on(self) -> None:
        """The motors take over from the brakes at the measured position (no jump)."""
        self._zero_setpoint(self.measured_q())
        self.mode = SERVO

    def switch_off(self) -> None:
        """Brakes: stop, then hold where stopped."""
        self.mode = BRAKE
        self._integral = np.zeros(self.n)

    def command(self, q: np.ndarray, qd: np.ndarray) -> None:
        """Setpoint (position, velocity) for the end of the next cycle."""
        self._q_target = q
        # The physics integrates position with the velocity at the end of the step, so the
        # velocity that lands exactly on the setpoint is the mean over the cycle: the
        # trapezoid of the previous and this setpoint velocity (exact to O(jerk dt^3)).
        self._qd_target = 0.5 * (qd + self._qd_last_cmd)
        self._qd_last_cmd = qd

    def apply(self) -> None:
        """Motor (or brake) targets for the next step."""
        if not self.n:
            return
        pc, r, idx = self._model.client, self._model.body, self._model.arm_joints
        if self.mode == SERVO:
            # Bullet's motor velocity target is kp*(target - q)/dt + qd_target; aiming at
            # the setpoint one cycle back along the mean velocity makes a motion track
            # without lag (q(t+dt) = setpoint when the motor is not saturated).
            aim = self._q_target + self._integral - self._qd_target * self.dt
            pb.setJointMotorControlArray(
                r, idx, pb.POSITION_CONTROL, targetPositions=aim.tolist(),
                targetVelocities=self._qd_target.tolist(), forces=self._forces,
                positionGains=self._gains, velocityGains=self._ones, physicsClientId=pc)
        elif self.mode == BRAKE:
            pb.setJointMotorControlArray(
                r, idx, pb.VELOCITY_CONTROL, targetVelocities=self._zeros,
                forces=self._brake_forces, physicsClientId=pc)
        else:  # HOLD
            pb.setJointMotorControlArray(
                r, idx, pb.POSITION_CONTROL, targetPositions=self._hold_q.tolist(),
                targetVelocities=self._zeros, forces=self._brake_forces,
                positionGains=self._gains, velocityGains=self._ones, physicsClientId=pc)

    def after_step(self) -> None:
        """Read the joints after a step: integral action (servo) or brake -> hold."""
        st = pb.getJointStates(self._model.body, self._model.arm_joints,
                               physicsClientId=self._model.client)
        self._joint_states = st
        # Position, velocity and applied torque of each joint, once per step (feedback reads
        # them too): rows of Bullet's (q, qd, reaction forces, torque) tuples.
        q = np.array([x[0] for x in st], dtype=float)
        qd = np.array([x[1] for x in st], dtype=float)
        eff = np.array([x[3] for x in st], dtype=float)
        self._measured = (q, qd, eff)
        if self.mode == SERVO:
            # Integral action on small errors of joints the motor can still push.
            err = self._q_target - q
            act = (np.abs(err) < self._i_zone) & ~self.saturated(eff)
            # = np.clip(..., -zone, zone), without its wrapper's cost (every cycle)
            self._integral = np.minimum(np.maximum(self._integral + INTEGRAL_GAIN * err * act,
                                                   -self._i_zone), self._i_zone)
        elif self.mode == BRAKE:
            if not qd.size or np.max(np.abs(qd)) < BRAKE_STANDSTILL_SPEED:
                self.mode = HOLD
                self._hold_q = q.copy()

    def saturated(self, effort: np.ndarray) -> np.ndarray:
        """Per joint, the motor pushes with its full ``max_effort``."""
        return np.abs(effort) >= _SATURATION_RATIO * self.effort

    def joint_states(self):
        """Bullet's joint states after the last step (read now if none since reset)."""
        if self._joint_states is None:
            return pb.getJointStates(self._model.body, self._model.arm_joints,
                                     physicsClientId=self._model.client)
        return self._joint_states

    def measured(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """New arrays of the joints' position, velocity and applied torque after the last
        step (read now if none since reset)."""
        if self._joint_states is None:
            st = self.joint_states()
            return tuple(np.array([x[k] for x in st], dtype=float) for k in (0, 1, 3))
        return tuple(a.copy() for a in self._measured)

    def measured_q(self) -> np.ndarray:
        if not self.n:
            return np.zeros(0)
        st = pb.getJointStates(self._model.body, self._model.arm_joints,
                               physicsClientId=self._model.client)
        return np.array([s[0] for s in st], dtype=float)
