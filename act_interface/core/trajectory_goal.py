"""A FollowJointTrajectory goal as plain values, its refusals and its tolerances (SI).

The ROS adapter converts the control_msgs goal (or a ``joint_trajectory`` message) into
:class:`TrajectoryGoal`; :func:`prepare` checks everything that does not depend on the arm's
state, as ros2_controllers' joint_trajectory_controller (JTC) validates a trajectory before it
accepts it, plus the checks JTC leaves to chance (NaN, duplicate names, negative times).  A
refusal is a :class:`TrajectoryGoalError`: the goal is rejected at the goal response.

Tolerances follow JTC (``tolerances.hpp``): per joint, ``0`` = the default, ``-1`` = erased
(not checked), ``> 0`` = that tolerance; a default of 0 is "not checked".  A goal whose
tolerances JTC cannot use (another negative value, an unknown joint) keeps every default, with
a note saying why (JTC logs it and goes on).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from act_interface.errors import ActValueError
from act_interface.units import PRISMATIC

__all__ = ['FJT_CODE_NAMES', 'GOAL_TOLERANCE_VIOLATED', 'INVALID_GOAL', 'INVALID_JOINTS',
           'OLD_HEADER_TIMESTAMP', 'PATH_TOLERANCE_VIOLATED', 'SUCCESSFUL', 'UNLIMITED_S',
           'JointTolerance', 'PreparedGoal', 'Tolerances', 'TrajectoryDefaults',
           'TrajectoryGoal', 'TrajectoryGoalError', 'TrajectoryPoint', 'prepare']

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
#: a goal time tolerance of 0 in JTC waits for the goal tolerance without limit: the settling
#: hold then lasts this long (s), in effect for ever (a float the executor can add to)
UNLIMITED_S = 1.0e9
#: JTC's "zero" for the last point's velocities and for the erase value -1 (float epsilon)
FLOAT_EPS = float(np.finfo(np.float32).eps)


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
    """The goal of a FollowJointTrajectory action (or a joint_trajectory message) as plain
    values (SI, ns of the node's clock)."""

    joint_names: list
    points: list
    start_stamp_ns: int = 0          # header.stamp; 0 = start when its turn comes
    path_tolerance: list = field(default_factory=list)
    goal_tolerance: list = field(default_factory=list)
    goal_time_tolerance_s: float = 0.0
    multi_dof_joint_names: list = field(default_factory=list)
    component_tolerance_joints: list = field(default_factory=list)


@dataclass(frozen=True)
class TrajectoryDefaults:
    """The defaults of the tolerances and checks (node parameters; JTC's names in comments).

    :ivar trajectory: ``{joint: path position tolerance}`` (``constraints.<joint>.trajectory``;
        a joint not named, or 0: not checked), rad | m.
    :ivar goal: ``{joint: goal position tolerance}`` (``constraints.<joint>.goal``).
    """

    trajectory: dict = field(default_factory=dict)
    goal: dict = field(default_factory=dict)
    stopped_velocity_tolerance: float = 0.01    # constraints.stopped_velocity_tolerance
    goal_time_s: float = 0.0                    # constraints.goal_time; 0 = no limit
    allow_partial_joints_goal: bool = False     # allow_partial_joints_goal
    start_tolerance_rad: float = 0.01           # ours: a point at the takeover (MoveIt's
    start_tolerance_m: float = 0.001            # allowed_start_tolerance)
    limit_tolerance: float = 0.05               # ours: fraction above speed / accel limits


@dataclass
class Tolerances:
    """Per joint (position, velocity, acceleration) tolerances; ``inf`` = not checked."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    def copy(self) -> Tolerances:
        return Tolerances(self.position.copy(), self.velocity.copy(), self.acceleration.copy())


@dataclass
class PreparedGoal:
    """A goal that passed every state-free check, mapped onto the arm's joints.

    ``times`` count from ``stamp_ns`` (the trajectory's time 0; ``0`` = its takeover).
    """

    joints: np.ndarray               # arm index of each goal joint
    times: np.ndarray                # (m,) s from the trajectory's time 0
    positions: np.ndarray            # (m, k)
    velocities: list                 # per point (k,) or None
    accelerations: list
    stamp_ns: int
    path: Tolerances
    goal: Tolerances
    goal_time_s: float               # UNLIMITED_S when 0 (JTC waits without limit)
    start_tolerance: np.ndarray      # (n,)
    limit_tolerance: float
    notes: list = field(default_factory=list)   # what JTC would log and pass over
    received_ns: int = 0             # the node's clock when it was checked (0: not known)


def _finite(values) -> bool:
    try:
        return all(math.isfinite(float(v)) for v in values)
    except (TypeError, ValueError):
        return False


def _refuse(code: int, message: str):
    raise TrajectoryGoalError(code, message)


def _joint_map(goal: TrajectoryGoal, arm: list, gripper: list, partial_ok: bool) -> np.ndarray:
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
    if not partial_ok and len(names) != len(arm):
        missing = [n for n in arm if n not in names]
        _refuse(INVALID_JOINTS, 'the trajectory must name every joint of the arm (missing: '
                + ', '.join(missing) + '); set allow_partial_joints_goal to true to let the '
                'others hold')
    return np.array([arm.index(n) for n in names], dtype=int)


def _points(goal: TrajectoryGoal, k: int, units: list):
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
                                       ('accelerations', p.accelerations, False)):
            if len(values) != k and (required or len(values)):
                _refuse(INVALID_GOAL, f'{where}: {len(values)} {name} for {k} joints '
                        f'({"required" if required else "give none or one per joint"})')
            if not _finite(values):
                _refuse(INVALID_GOAL, f'{where}: {name} must be finite numbers (no NaN or inf)')
        if len(p.effort):
            _refuse(INVALID_GOAL, f'{where}: efforts are not accepted: the drives are '
                    'position-controlled (as JTC with a position command interface)')
        if len(p.accelerations) and not len(p.velocities):
            _refuse(INVALID_GOAL, f'{where}: accelerations without velocities (give the '
                    'velocities too, or no accelerations)')
        vel.append(np.asarray(p.velocities, dtype=float) if len(p.velocities) else None)
        acc.append(np.asarray(p.accelerations, dtype=float) if len(p.accelerations) else None)
    last = vel[-1]
    if last is not None and np.any(np.abs(last) > FLOAT_EPS):
        j = int(np.argmax(np.abs(last)))
        _refuse(INVALID_GOAL, f'the last point must be at rest: joint {goal.joint_names[j]} '
                f'velocity {last[j]:.6g} {units[j]}/s is not 0 (as JTC\'s '
                'allow_nonzero_velocity_at_trajectory_end: false)')
    if times[-1] <= 0.0 and not goal.start_stamp_ns:
        _refuse(INVALID_GOAL, 'a single point at time 0 asks the arm to jump there: give it a '
                'time_from_start > 0 (the time to get there)')
    return times, np.array([np.asarray(p.positions, dtype=float) for p in pts]), vel, acc


def _resolve(default: float, given: float) -> float:
    """JTC's ``resolve_tolerance_source``: > 0 that, -1 erased (0: not checked), 0 the
    default; ValueError for anything else."""
    if not math.isfinite(given):
        raise ValueError(f'{given}')
    if given > 0.0:
        return given
    if abs(given + 1.0) < FLOAT_EPS:
        return 0.0
    if given < 0.0:
        raise ValueError(f'{given}')
    return default


def _goal_tolerances(goal: TrajectoryGoal, arm: list, path: Tolerances, goal_tol: Tolerances,
                     goal_time_s: float):
    """The goal's tolerances over the defaults (0 = not checked, as inf here), or the defaults
    with a note when JTC would refuse to use them."""
    zero_is_inf = lambda v: math.inf if v <= 0.0 else v  # noqa: E731
    unset = lambda v: 0.0 if math.isinf(v) else v        # noqa: E731
    out_path, out_goal = path.copy(), goal_tol.copy()
    try:
        gt = _resolve(goal_time_s, float(goal.goal_time_tolerance_s))
    except ValueError:
        return path, goal_tol, goal_time_s, [
            f'goal_time_tolerance {goal.goal_time_tolerance_s} s is not a tolerance (> 0, 0 '
            'the default, -1 none): the default tolerances are used']
    for what, entries, tol in (('path_tolerance', goal.path_tolerance, out_path),
                               ('goal_tolerance', goal.goal_tolerance, out_goal)):
        for e in entries:
            if e.name not in arm:
                return path, goal_tol, goal_time_s, [
                    f'{what} names unknown joint {e.name!r} (joints: {", ".join(arm)}): the '
                    'default tolerances are used']
            i = arm.index(e.name)
            for comp in ('position', 'velocity', 'acceleration'):
                values = getattr(tol, comp)
                try:
                    values[i] = zero_is_inf(_resolve(unset(values[i]), float(getattr(e, comp))))
                except ValueError:
                    return path, goal_tol, goal_time_s, [
                        f'{what} of {e.name}: {comp} {getattr(e, comp)} is not a tolerance '
                        '(> 0, 0 the default, -1 none): the default tolerances are used']
    return out_path, out_goal, gt, []


def prepare(goal: TrajectoryGoal, arm: list, kinds: list, gripper: list,
            defaults: TrajectoryDefaults, now_ns: int = 0) -> PreparedGoal:
    """Check a goal and map it onto the arm's joints (``arm``: names J1..Jn, ``kinds``:
    revolute / prismatic each; ``now_ns``: the node's clock, for a stamped trajectory).

    :raises TrajectoryGoalError: with the control_msgs code and the reason (a goal JTC
        rejects, or one this node cannot run whatever the arm's state).
    """
    d = defaults
    joints = _joint_map(goal, arm, gripper, d.allow_partial_joints_goal)
    times, positions, vel, acc = _points(
        goal, len(joints), ['m' if kinds[i] == PRISMATIC else 'rad' for i in joints])
    stamp = int(goal.start_stamp_ns)
    if stamp and stamp + times[-1] * 1e9 < now_ns:
        ago_s = (now_ns - stamp) * 1e-9 - times[-1]
        _refuse(OLD_HEADER_TIMESTAMP, f'the trajectory ended {ago_s:.3f} s ago (header.stamp + '
                'the last time_from_start is in the past; stamp 0 = now)')
    prism = np.array([k == PRISMATIC for k in kinds])
    checked = lambda values: np.array([v if v > 0.0 else math.inf  # noqa: E731 - 0: unchecked
                                       for v in values], dtype=float)
    inf = np.full(len(arm), math.inf)
    path = Tolerances(checked([float(d.trajectory.get(n, 0.0)) for n in arm]), inf.copy(),
                      inf.copy())
    goal_tol = Tolerances(checked([float(d.goal.get(n, 0.0)) for n in arm]),
                          checked([float(d.stopped_velocity_tolerance)] * len(arm)), inf.copy())
    path, goal_tol, goal_time, notes = _goal_tolerances(goal, arm, path, goal_tol,
                                                        float(d.goal_time_s))
    return PreparedGoal(joints, times, positions, vel, acc, stamp, path, goal_tol,
                        goal_time if goal_time > 0.0 else UNLIMITED_S,
                        np.where(prism, d.start_tolerance_m, d.start_tolerance_rad).astype(float),
                        float(d.limit_tolerance), notes, int(now_ns))
