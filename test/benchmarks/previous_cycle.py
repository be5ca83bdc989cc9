"""The per-cycle code as it was before the control-cycle cuts, for a same-run A/B of the cycle.

``use_previous(True)`` puts the previous functions back on the classes and modules the control
cycle calls (what each one was: the git history of the named module); ``use_previous(False)``
restores the current ones.  Only bench_node.py's cycle figure uses this.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb

from act_interface import geometry
from act_interface.codes import ALARM_COLLISION, ALARM_EMERGENCY_STOP, FAULT
from act_interface.core import safety
from act_interface.kinematics import model as kin_model
from act_interface.kinematics import tasks
from act_interface.motion import path
from act_interface.sim import drives, gripper, simulation

__all__ = ['use_previous']


def _log_so3(R):                       # geometry.log_so3: numpy scalar indexing
    R = np.asarray(R, dtype=float)
    cos_th = max(-1.0, min(1.0, (np.trace(R) - 1.0) / 2.0))
    th = math.acos(cos_th)
    if th < 1e-9:
        return np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2.0
    if math.pi - th < 1e-6:
        B = (R + np.eye(3)) / 2.0
        i = int(np.argmax(np.diag(B)))
        axis = B[:, i] / math.sqrt(max(B[i, i], 1e-300))
        axis /= np.linalg.norm(axis)
        return axis * th
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return v * (th / (2.0 * math.sin(th)))


def _transform(R=None, p=None):        # geometry.transform: a new identity each call
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    if p is not None:
        T[:3, 3] = p
    return T


def _rotation(self, u):                 # LinePath / ArcPath.rotation: exp_so3 and a product
    return self.R0 @ geometry.exp_so3(u * self._w_local)


def _control_point(self, q, tcp_in_flange=None):   # ArmModel.control_point: no identity skip
    import pinocchio as pin
    m, d = self.model, self.data
    J = pin.computeFrameJacobian(m, d, self.q_model(q), self._fid, pin.LOCAL_WORLD_ALIGNED)
    if J.ndim == 1:
        J = J.reshape(6, 1)
    Rb = self._base_inv[:3, :3]
    Tf = self._base_inv @ d.oMf[self._fid].homogeneous
    Jv, Jw = Rb @ J[:3], Rb @ J[3:]
    if not self._identity_order:
        Jv, Jw = Jv[:, self._idx], Jw[:, self._idx]
    if tcp_in_flange is None:
        return Tf, Jv, Jw
    T = Tf @ tcp_in_flange
    return T, Jv - geometry.skew(T[:3, 3] - Tf[:3, 3]) @ Jw, Jw


def _pose_jacobian(self, T, Jv, Jw, frame=None):   # PoseTask.jacobian: vstack
    return np.vstack([Jv, Jw])


def _check_joints(q, n, robot, what):   # sim check_joints: no short way for arrays
    from act_interface import errors
    q = np.asarray(q, dtype=float).reshape(-1)
    if q.size != n:
        raise errors.ActValueError(f'{what}: {q.size} joint values given, {robot} has {n} axes')
    if not np.all(np.isfinite(q)):
        raise errors.ActValueError(f'{what}: joint values must be finite (got {q.tolist()})')
    return q.copy()


def _drives_apply(self):                # ArmDrives.apply: argument lists built every cycle
    if not self.n:
        return
    pc, r, idx, n = self._model.client, self._model.body, self._model.arm_joints, self.n
    if self.mode == drives.SERVO:
        aim = self._q_target + self._integral - self._qd_target * self.dt
        pb.setJointMotorControlArray(
            r, idx, pb.POSITION_CONTROL, targetPositions=aim.tolist(),
            targetVelocities=self._qd_target.tolist(), forces=self.effort.tolist(),
            positionGains=[self.kp] * n, velocityGains=[1.0] * n, physicsClientId=pc)
    elif self.mode == drives.BRAKE:
        pb.setJointMotorControlArray(
            r, idx, pb.VELOCITY_CONTROL, targetVelocities=[0.0] * n,
            forces=(drives.BRAKE_EFFORT_FACTOR * self.effort).tolist(), physicsClientId=pc)
    else:
        pb.setJointMotorControlArray(
            r, idx, pb.POSITION_CONTROL, targetPositions=self._hold_q.tolist(),
            targetVelocities=[0.0] * n,
            forces=(drives.BRAKE_EFFORT_FACTOR * self.effort).tolist(),
            positionGains=[self.kp] * n, velocityGains=[1.0] * n, physicsClientId=pc)


def _gripper_apply(self, servo_on):     # Gripper.apply: argument lists built every cycle
    m = self._model
    vel = self._velocity if servo_on else 0.0
    k = len(m.fingers)
    pb.setJointMotorControlArray(
        m.body, m.fingers, pb.POSITION_CONTROL,
        targetPositions=(m.finger_mult * (self.target - vel * self.dt) + m.finger_offset).tolist(),
        targetVelocities=(m.finger_mult * vel).tolist(), forces=[float(self.spec.max_force)] * k,
        positionGains=[self.kp] * k, velocityGains=[1.0] * k, physicsClientId=m.client)


def _after_step(self):                  # ArmDrives.after_step: np.clip, arrays again in measure
    st = pb.getJointStates(self._model.body, self._model.arm_joints,
                           physicsClientId=self._model.client)
    self._joint_states = st
    self._measured = None
    if self.mode == drives.SERVO:
        err = self._q_target - np.array([x[0] for x in st])
        eff = np.array([x[3] for x in st])
        act = (np.abs(err) < self._i_zone) & ~self.saturated(eff)
        self._integral = np.clip(self._integral + drives.INTEGRAL_GAIN * err * act,
                                 -self._i_zone, self._i_zone)
    elif self.mode == drives.BRAKE:
        qd = np.array([x[1] for x in st])
        if not qd.size or np.max(np.abs(qd)) < drives.BRAKE_STANDSTILL_SPEED:
            self.mode = drives.HOLD
            self._hold_q = np.array([x[0] for x in st])


def _measured(self):                    # (the feedback built its arrays from the tuples)
    st = self.joint_states()
    return tuple(np.array([x[k] for x in st], dtype=float) for k in (0, 1, 3))


def _safety_check(self, snap, sim, alarms, servo_on, q_command, settings):
    contacts = sim.contacts()           # SafetyMonitor.check: the contact sets every cycle
    keys = {(c.kind, c.link_a, c.link_b) for c in contacts}
    with self._lock:
        self._acked_contacts &= keys
        self._contact_keys = keys
        new = [c for c in contacts if (c.kind, c.link_a, c.link_b) not in self._acked_contacts]
    if new:
        self._raise(ALARM_COLLISION, FAULT,
                    'collision in simulation: ' + ', '.join(str(c) for c in new))
    if sim.emergency_stop_active and ALARM_EMERGENCY_STOP not in alarms:
        self._raise(ALARM_EMERGENCY_STOP, FAULT, 'emergency stop')
    if not servo_on:
        return
    if not alarms and self._tracking(snap.q, q_command):
        return
    self._soft_limits(snap, settings)


_PATCHES = [(geometry, 'log_so3', _log_so3), (geometry, 'transform', _transform),
            (path.LinePath, 'rotation', _rotation), (path.ArcPath, 'rotation', _rotation),
            (kin_model.ArmModel, 'control_point', _control_point),
            (tasks.PoseTask, 'jacobian', _pose_jacobian),
            (simulation, 'check_joints', _check_joints),
            (drives.ArmDrives, 'apply', _drives_apply), (gripper.Gripper, 'apply', _gripper_apply),
            (drives.ArmDrives, 'after_step', _after_step),
            (drives.ArmDrives, 'measured', _measured),
            (safety.SafetyMonitor, 'check', _safety_check)]
_CURRENT = [(owner, name, owner.__dict__[name]) for owner, name, _ in _PATCHES]


def use_previous(on: bool) -> None:
    """The previous per-cycle code (``True``) or the current one (``False``)."""
    for (owner, name, old), (_, _, now) in zip(_PATCHES, _CURRENT):
        setattr(owner, name, old if on else now)
