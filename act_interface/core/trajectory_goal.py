"""A FollowJointTrajectory goal as plain values, its refusals and its tolerances (SI).

The ROS adapter converts the control_msgs goal into :class:`TrajectoryGoal`; :func:`prepare`
checks everything that does not depend on the arm's state (names, sizes, numbers, times,
tolerances, the header stamp) and answers each refusal with the control_msgs error code
(:class:`TrajectoryGoalError`).  Tolerances follow control_msgs: per joint, ``0`` = the
default, ``-1`` = none (erased), ``> 0`` = that tolerance; a joint not named keeps the default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from act_interface.errors import ActValueError
from act_interface.units import PRISMATIC

__all__ = ['FJT_CODE_NAMES', 'GOAL_TOLERANCE_VIOLATED', 'INVALID_GOAL', 'INVALID_JOINTS',
           'OLD_HEADER_TIMESTAMP', 'PATH_TOLERANCE_VIOLATED', 'SUCCESSFUL', 'JointTolerance',
           'PreparedGoal', 'Tolerances', 'TrajectoryDefaults', 'TrajectoryGoal',
           'TrajectoryGoalError', 'TrajectoryPoint', 'prepare']

# control_msgs/action/FollowJointTrajectory result codes (a test checks they agree).
SUCCESSFUL = 0
INVALID_GOAL = -1
INVALID_JOINTS = -2
OLD_HEADER_TIMESTAMP = -3
PATH_TOLERANCE_VIOLATED = -4
GOAL_TOLERANCE_VIOLATED = -5
FJT_CODE_NAMES = {SUCCESSFUL: 'SUCCESSFUL', INVALID_GOAL: 'INVALID_GOAL',
                  INVALID_JOINTS: 'INVALID_JOINTS', OLD_HEADER_TIMESTAMP: 'OLD_HEADER_TIMESTAMP',
                  PATH_TOLERANCE_VIOLATED: 'PATH_TOLERANCE_VIOLATED',
                  GOAL_TOLERANCE_VIOLATED: 'GOAL_TOLERANCE_VIOLATED'}


class TrajectoryGoalError(ActValueError):
    """A refused FollowJointTrajectory goal. :ivar error_code: the control_msgs code."""

    def __init__(self, error_code: int, message: str):
        super().__init__(message)
        self.error_code = error_code


@dataclass
class TrajectoryPoint:
    """One point: ``time_s`` from the trajectory's start, values per goal joint (SI)."""

    time_s: float
    positions: list
    velocities: list = field(default_factory=list)
    accelerations: list = field(default_factory=list)
    effort: list = field(default_factory=list)


@dataclass
class JointTolerance:
    name: str
    position: float = 0.0
    velocity: float = 0.0
    acceleration: float = 0.0


@dataclass
class TrajectoryGoal:
    """The goal of a FollowJointTrajectory action as plain values (SI, ns)."""

    joint_names: list
    points: list
    start_stamp_ns: int = 0          # header.stamp; 0 = start when its turn comes
    received_ns: int = 0             # the clock of the stamp, when the goal arrived
    path_tolerance: list = field(default_factory=list)
    goal_tolerance: list = field(default_factory=list)
    goal_time_tolerance_s: float = 0.0
    multi_dof_joint_names: list = field(default_factory=list)
    component_tolerance_joints: list = field(default_factory=list)


@dataclass(frozen=True)
class TrajectoryDefaults:
    """The defaults of the tolerances and checks (node parameters)."""

    path_tolerance_rad: float = 0.01             # 0 = not checked (the same for each below)
    path_tolerance_m: float = 0.0005
    goal_tolerance_rad: float = 0.001
    goal_tolerance_m: float = 0.0001
    stopped_velocity_tolerance: float = 0.01    # rad/s | m/s (as the JTC default)
    goal_time_tolerance_s: float = 1.0
    start_tolerance_rad: float = 0.01           # as MoveIt's allowed_start_tolerance
    start_tolerance_m: float = 0.001
    limit_tolerance: float = 0.05               # fraction above the speed / accel limits


@dataclass
class Tolerances:
    """Per joint (position, velocity, acceleration) tolerances; ``inf`` = not checked."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


@dataclass
class PreparedGoal:
    """A goal that passed every state-free check, mapped onto the arm's joints."""

    joints: np.ndarray               # arm index of each goal joint
    times: np.ndarray                # (m,) s from the trajectory's start
    positions: np.ndarray            # (m, k)
    velocities: list                 # per point (k,) or None
    accelerations: list
    path: Tolerances
    goal: Tolerances
    goal_time_s: float
    start_tolerance: np.ndarray      # (n,)
    stopped_velocity: np.ndarray     # (n,)
    limit_tolerance: float
    delay_s: float = 0.0             # hold at the start before it (a stamp in the future)


def _finite(values) -> bool:
    try:
        return all(math.isfinite(float(v)) for v in values)
    except (TypeError, ValueError):
        return False


def _refuse(code: int, message: str):
    raise TrajectoryGoalError(code, message)


def _joint_map(goal: TrajectoryGoal, arm: list, gripper: list) -> np.ndarray:
    if goal.multi_dof_joint_names or goal.component_tolerance_joints:
        _refuse(INVALID_JOINTS, 'multi-DOF trajectories and component tolerances are not '
                'accepted: this arm has no multi-DOF joint (joints: ' + ', '.join(arm) + ')')
    names = list(goal.joint_names)
    if not names:
        _refuse(INVALID_JOINTS, 'the trajectory names no joint (joints: ' + ', '.join(arm) + ')')
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        _refuse(INVALID_JOINTS, 'joint names given more than once: ' + ', '.join(dup))
    for n in names:
        if n in gripper:
            _refuse(INVALID_JOINTS, f'joint {n} is the gripper: drive it with the gripper_cmd '
                    'action (GripperCommand), not in a joint trajectory')
        if n not in arm:
            _refuse(INVALID_JOINTS, f'unknown joint {n!r}; this arm\'s joints are '
                    + ', '.join(arm))
    return np.array([arm.index(n) for n in names], dtype=int)


def _points(goal: TrajectoryGoal, k: int):
    pts = list(goal.points)
    if not pts:
        _refuse(INVALID_GOAL, 'the trajectory has no points')
    times = np.array([float(p.time_s) for p in pts])
    vel, acc = [], []
    for i, p in enumerate(pts):
        where = f'point {i} (t = {times[i]:.6g} s)'
        if not math.isfinite(times[i]) or times[i] < 0.0:
            _refuse(INVALID_GOAL, f'{where}: time_from_start must be >= 0')
        if i and times[i] <= times[i - 1]:
            _refuse(INVALID_GOAL, f'{where}: time_from_start must be later than the previous '
                    f'point\'s ({times[i - 1]:.6g} s): times must increase strictly')
        for name, values, required in (('positions', p.positions, True),
                                       ('velocities', p.velocities, False),
                                       ('accelerations', p.accelerations, False),
                                       ('effort', p.effort, False)):
            if len(values) != k and (required or len(values)):
                _refuse(INVALID_GOAL, f'{where}: {len(values)} {name} for {k} joints '
                        f'({"required" if required else "give none or one per joint"})')
            if not _finite(values):
                _refuse(INVALID_GOAL, f'{where}: {name} must be finite numbers (no NaN or inf)')
        if len(p.accelerations) and not len(p.velocities):
            _refuse(INVALID_GOAL, f'{where}: accelerations without velocities')
        vel.append(np.asarray(p.velocities, dtype=float) if len(p.velocities) else None)
        acc.append(np.asarray(p.accelerations, dtype=float) if len(p.accelerations) else None)
    if times[-1] <= 0.0:
        _refuse(INVALID_GOAL, 'the last point must have time_from_start > 0 (a single point '
                'at time 0 is where the arm stands)')
    return times, np.array([np.asarray(p.positions, dtype=float) for p in pts]), vel, acc


def _tolerances(entries, arm: list, default: Tolerances, what: str) -> Tolerances:
    tol = Tolerances(default.position.copy(), default.velocity.copy(),
                     default.acceleration.copy())
    for e in entries:
        if e.name not in arm:
            _refuse(INVALID_JOINTS, f'{what} names unknown joint {e.name!r} (joints: '
                    + ', '.join(arm) + ')')
        i = arm.index(e.name)
        for comp in ('position', 'velocity', 'acceleration'):
            v = float(getattr(e, comp))
            if not math.isfinite(v) or (v < 0.0 and v != -1.0):
                _refuse(INVALID_GOAL, f'{what} of {e.name}: {comp} {v} must be > 0, 0 (the '
                        'default) or -1 (no tolerance)')
            if v > 0.0:
                getattr(tol, comp)[i] = v
            elif v == -1.0:
                getattr(tol, comp)[i] = math.inf
    return tol


def _timing(goal: TrajectoryGoal, times: np.ndarray):
    """``(times, delay_s, kept)``: the times from the trajectory's start as the motion plays
    it, the hold before it (a stamp in the future) and the points kept (a stamp in the past:
    the elapsed points are skipped, the rest starts from where the arm stands)."""
    if goal.start_stamp_ns == 0:
        return times, 0.0, slice(None)
    offset_s = (goal.start_stamp_ns - goal.received_ns) * 1e-9
    if offset_s + times[-1] <= 0.0:
        _refuse(OLD_HEADER_TIMESTAMP, f'the trajectory ended {-(offset_s + times[-1]):.3f} s '
                'ago (header.stamp + the last time_from_start is in the past; stamp 0 = now)')
    if offset_s >= 0.0:
        return times, offset_s, slice(None)
    shifted = times + offset_s
    first = int(np.argmax(shifted > 0.0))
    return shifted[first:], 0.0, slice(first, None)


def prepare(goal: TrajectoryGoal, arm: list, kinds: list, gripper: list,
            defaults: TrajectoryDefaults) -> PreparedGoal:
    """Check a goal and map it onto the arm's joints (``arm``: names J1..Jn, ``kinds``:
    revolute / prismatic each).

    :raises TrajectoryGoalError: with the control_msgs code and the reason.
    """
    joints = _joint_map(goal, arm, gripper)
    times, positions, vel, acc = _points(goal, len(joints))
    d = defaults
    prism = np.array([k == PRISMATIC for k in kinds])
    per_kind = lambda rad, m: np.where(prism, m, rad).astype(float)  # noqa: E731
    checked = lambda x: np.where(x > 0.0, x, math.inf)  # noqa: E731 - a default 0: unchecked
    inf = np.full(len(arm), math.inf)
    stopped = np.full(len(arm), float(d.stopped_velocity_tolerance))
    path = _tolerances(goal.path_tolerance, arm,
                       Tolerances(checked(per_kind(d.path_tolerance_rad, d.path_tolerance_m)),
                                  inf.copy(), inf.copy()), 'path_tolerance')
    goal_tol = _tolerances(goal.goal_tolerance, arm,
                           Tolerances(checked(per_kind(d.goal_tolerance_rad, d.goal_tolerance_m)),
                                      checked(stopped), inf.copy()), 'goal_tolerance')
    gt = float(goal.goal_time_tolerance_s)
    if not math.isfinite(gt) or gt < 0.0:
        _refuse(INVALID_GOAL, f'goal_time_tolerance {gt} s must be >= 0 (0 = the default)')
    times, delay, kept = _timing(goal, times)
    return PreparedGoal(joints, times, positions[kept], vel[kept], acc[kept], path, goal_tol,
                        gt if gt > 0.0 else float(d.goal_time_tolerance_s),
                        per_kind(d.start_tolerance_rad, d.start_tolerance_m), stopped,
                        float(d.limit_tolerance), delay)
