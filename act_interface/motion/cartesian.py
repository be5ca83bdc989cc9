"""Linear and circular motions: one Cartesian pipeline, one path shape per motion type.

validate -> solve goal -> build path -> check the box -> joint path (solve, check, fit) ->
check arrival posture -> time law.  The joint path (:mod:`~act_interface.motion.jointpath`):
path samples solved coarse to fine by the Gauss-Newton tracker on the components the robot
keeps (:mod:`~act_interface.motion.tracker`, batched for the fine samples), their count set by
the spline error they leave, each checked (reachability, joint soft limits, singularity,
branch jumps), stored as a C2 cubic spline in ``u``.  The time law
(:func:`~act_interface.motion.timelaw.cartesian_time_law`): time-optimal at the Cartesian
limits where no joint limit binds, else joint-limited (TOPP profile made jerk-limited).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from act_interface import geometry
from act_interface.errors import (
    ActValueError,
    JointLimitError,
    NotSupportedError,
    UnreachableError,
)
from act_interface.motion.batch import BatchKinematics
from act_interface.motion.jointpath import SINGULAR_SIGMA_MIN, JointPathSolver, fmt_mm
from act_interface.motion.limits import JointLimits
from act_interface.motion.motion import Motion, null_motion
from act_interface.motion.path import ArcPath, JointLine, LinePath
from act_interface.motion.settings import MotionSettings, check_vector
from act_interface.motion.timelaw import cartesian_time_law
from act_interface.motion.tracker import PathTracker
from act_interface.robot.kinds import POSTURE_PAIRS

__all__ = ['CartesianPlanner', 'CircularPlanner', 'LinearPlanner']

def check_pose(name: str, T) -> np.ndarray:
    """``T`` as a finite 4x4 transform with an orthonormal rotation (ActValueError else)."""
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise ActValueError(f'{name} must be a 4x4 transform (got shape {T.shape})')
    if not np.all(np.isfinite(T)):
        raise ActValueError(f'{name} contains NaN or infinity')
    if geometry.orthonormal_error(T[:3, :3]) > 1e-6:
        raise ActValueError(f'{name}: the rotation part is not orthonormal (within 1e-6)')
    return T


def _none_if_identity(T):
    if T is None:
        return None
    T = np.asarray(T, dtype=float)
    return None if np.array_equal(T, np.eye(4)) else T


@dataclass
class _Plan:
    """What the steps of one Cartesian plan share."""

    q0: np.ndarray
    settings: MotionSettings
    limits: JointLimits
    rib: np.ndarray | None     # robot_in_base, None = identity (or the 2-axis arm frame)
    tif: np.ndarray | None     # tcp_in_flange, likewise
    T0: np.ndarray             # the start pose
    elbow: float | None
    struct_flag: int
    cart_limits: tuple         # (v_trans, v_rot, accel_time, jerk_trans, jerk_rot), checked
    q_goal: np.ndarray | None = None   # the goal's IK solution (the path's end)


class CartesianPlanner:
    """The pipeline shared by the Cartesian motion types (subclasses give the path shape).

    :param kin: the robot's :class:`~act_interface.kinematics.Kinematics`.
    :param joint_limits: the joints' names and error units (the values come with each plan).
    """

    kind = ''
    op = ''          # the ACT operation, for messages

    def __init__(self, kin, cfg, joint_limits: JointLimits):
        self.kin = kin
        self.cfg = cfg
        self.n = cfg.axis_num
        self.spec = kin.spec if kin is not None else None
        self.joint_limits = joint_limits
        self.singular_sigma_min = SINGULAR_SIGMA_MIN
        self.batch = BatchKinematics(kin) if kin is not None and kin.task is not None else None

    # ---- validate
    def validate(self, q_start, poses, elbow):
        """The start joints and the poses ``[(name, T), ...]``, checked (in that order)."""
        if self.kin is None or not self.spec.supports(self.kind):
            raise NotSupportedError(
                f'{self.op} is not available on {self.cfg.name} (contract sec. 6)')
        q0 = check_vector('start joints', q_start, self.n)
        Ts = [check_pose(name, T) for name, T in poses]
        if elbow is not None and not math.isfinite(float(elbow)):
            raise ActValueError(f'elbow angle must be finite (got {elbow})')
        return q0, Ts

    def build_path(self, p0, R0, p1, R1, via):
        raise NotImplementedError   # each motion type gives its path shape

    # ---- the pipeline
    def plan(self, q0, T_via, T_goal, settings: MotionSettings, elbow, struct_flag,
             goal=None) -> Motion:
        """Plan to ``T_goal`` (robot frame) from the validated start joints ``q0``.

        :param goal: the goal's IK solution when the caller solved it already (the core),
            with the same frames, ``elbow`` and ``struct_flag``; else it is solved here.
        """
        pl = self._start(q0, settings, elbow, struct_flag)
        if self.spec.arm_frame:
            T_via = None if T_via is None else self.spec.with_ignored(T_via, pl.T0)
            T_goal = self.spec.with_ignored(T_goal, pl.T0)
        else:
            T_goal = T_goal.copy()
        if goal is None:
            goal = self.solve_goal(pl, T_goal)
        pl.q_goal = np.asarray(goal.q, dtype=float)
        cp, tcp_goal = self._path_to(pl, T_via, T_goal, goal.q)
        L, phi = cp.length_m, (cp.angle_rad if self.spec.keeps_rotation else 0.0)
        if L < 1e-9 and phi < 1e-9:
            return null_motion(self.kind, q0, pl.T0, JointLine(q0, q0))
        self._check_box(cp, pl)
        tracker = PathTracker(self.kin, cp, pl.rib, pl.tif, self.batch)
        joint_path = JointPathSolver(self, pl, tracker, cp)
        spline, Q, spline_err, segs = joint_path.solve(L, phi)
        self.check_arrival_posture(Q[-1], struct_flag)
        law, u_limits, law_info = cartesian_time_law(spline, L, phi, pl.cart_limits,
                                                     settings.joint_limits())
        return Motion(self.kind, law, spline, law.duration, u_limits, q0.copy(),
                      Q[-1].copy(), pl.T0, tcp_goal, cart_path=cp, corrector=tracker,
                      joint_limits=settings.joint_limits(),
                      info={'segments': segs, 'spline_error_m': spline_err,
                            'coarse_samples': joint_path.coarse, **law_info,
                            'length_m': L, 'angle_rad': phi, 'cart_limits': pl.cart_limits})

    def _start(self, q0, settings, elbow, struct_flag) -> _Plan:
        limits = settings.soft_joint_limits(self.joint_limits)
        cart_limits = settings.cartesian_limits()   # checked before any work
        # identity frames as None: Kinematics then skips the transforms (cheaper per call)
        rib = _none_if_identity(settings.robot_in_base)
        tif = _none_if_identity(settings.tcp_in_flange)
        if self.spec.arm_frame:
            # the 2-axis robot moves in its arm frame (J1 = X, J2 = Y, contract sec. 6): the
            # targets are arm-frame poses, z and rotations ignored (the start's are kept)
            rib = tif = None
        T0 = self.kin.tcp_in_robot(q0, rib, tif)
        return _Plan(q0, settings, limits, rib, tif, T0, elbow, int(struct_flag), cart_limits)

    # ---- solve goal
    def solve_goal(self, pl: _Plan, T_goal):
        """The IK of the target in the requested posture (the path must arrive there)."""
        elbow_kw = {} if (pl.elbow is None or not self.spec.swivel) else \
            {'elbow': float(pl.elbow)}
        flag = self.spec.goal_flag(pl.struct_flag, pl.elbow)
        try:
            return self.kin.ik(T_goal, pl.q0, struct_flag=flag, robot_in_base=pl.rib,
                               tcp_in_flange=pl.tif, limits=pl.limits.array, **elbow_kw)
        except UnreachableError as exc:
            raise UnreachableError(f'{self.kind} target {fmt_mm(T_goal[:3, 3])} is unreachable: '
                                   f'{exc.message}', exc.position_miss_m,
                                   exc.rotation_miss_rad, 1.0) from None
        except JointLimitError as exc:
            raise JointLimitError(exc.joint, exc.value, exc.lower, exc.upper, exc.unit,
                                  where=f'for the {self.kind} target '
                                        f'{fmt_mm(T_goal[:3, 3])}') from None

    # ---- build path
    def _path_to(self, pl: _Plan, T_via, T_goal, q_goal):
        """The Cartesian path to the pose the arm reaches (its kept components are the
        target's) and that pose."""
        R0 = pl.T0[:3, :3]
        T_reached = self.kin.tcp_in_robot(q_goal, pl.rib, pl.tif)
        R1 = T_reached[:3, :3] if self.spec.keeps_rotation else R0
        p1 = T_reached[:3, 3] if self.spec.arm_frame else T_goal[:3, 3]
        via = None if T_via is None else T_via[:3, 3]
        return self.build_path(pl.T0[:3, 3], R0, p1, R1, via), geometry.transform(R1, p1)

    def _check_box(self, cp, pl: _Plan):
        """The path against the Cartesian soft-limit box (robot frame, exact extrema).  The
        2-axis robot's path is in its arm frame: the control point in the robot frame is a
        rigid motion of it there (the tool's rotation is constant), so the same check holds
        on the moved path."""
        s = pl.settings
        rib, tif = _none_if_identity(s.robot_in_base), _none_if_identity(s.tcp_in_flange)
        if self.spec.arm_frame and (rib is not None or tif is not None):
            rib = np.eye(4) if rib is None else rib
            tip = np.zeros(3) if tif is None else cp.R0 @ tif[:3, 3]
            Rr = rib[:3, :3].T
            cp = cp.transformed(Rr, Rr @ (tip - rib[:3, 3]))
        s.cartesian_box().check_path(
            cp, lambda u, p: f'{self.kind} path at {u * 100:.1f} % {fmt_mm(p)}')

    # ---- check arrival posture
    def check_arrival_posture(self, q_end, struct_flag: int):
        """A requested posture must be the one the path arrives in (a path cannot change it)."""
        posture_bits = int(struct_flag) & self.spec.posture_bits
        if not posture_bits:
            return
        have = int(self.kin.posture(q_end))
        for a, b, _ in POSTURE_PAIRS:
            pair = a | b
            want = posture_bits & pair
            if want and want != pair and not (have & want):
                raise ActValueError(
                    f'{self.kind} move: the requested posture (struct_flag 0x{struct_flag:x}) '
                    f'differs from the one the path arrives in (0x{have:x}); a Cartesian '
                    'path cannot change posture (use movePTP)')


class LinearPlanner(CartesianPlanner):
    """The control point on a straight line, the orientation by slerp."""

    kind = 'linear'
    op = 'moveLinearCartesian'

    def build_path(self, p0, R0, p1, R1, via):
        return LinePath(p0, R0, p1, R1)

    def plan_linear(self, q_start, tcp_goal, settings, elbow=None, struct_flag=0, goal=None):
        q0, (Tg,) = self.validate(q_start, [('linear target', tcp_goal)], elbow)
        return self.plan(q0, None, Tg, settings, elbow, struct_flag, goal)


class CircularPlanner(CartesianPlanner):
    """The control point on the circle through start, via point and target."""

    kind = 'circular'
    op = 'moveCircularCartesian'

    def build_path(self, p0, R0, p1, R1, via):
        return ArcPath(p0, via, p1, R0, R1)

    def plan_circular(self, q_start, tcp_via, tcp_goal, settings, elbow=None, struct_flag=0,
                      goal=None):
        q0, (Tv, Tg) = self.validate(
            q_start, [('circular via point', tcp_via), ('circular target', tcp_goal)], elbow)
        return self.plan(q0, Tv, Tg, settings, elbow, struct_flag, goal)
