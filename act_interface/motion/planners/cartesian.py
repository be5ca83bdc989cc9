"""Linear and circular motions: one Cartesian pipeline, one path shape per motion type.

validate -> solve goal -> build path -> check the box -> joint path (solve, check, fit) ->
check arrival posture -> time law.  The joint path
(:mod:`~act_interface.motion.planners.jointpath`): path samples solved coarse to fine by the
Gauss-Newton tracker on the components the robot keeps (:mod:`~act_interface.motion.tracker`,
batched for the fine samples), their count set by the spline error they leave, each checked
(reachability, joint soft limits, singularity, branch jumps), stored as a C2 cubic spline in
``u``.  The time law (:func:`~act_interface.motion.timing.timelaw.cartesian_time_law`):
time-optimal at the Cartesian limits where no joint limit binds, else joint-limited (TOPP
profile made jerk-limited).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from act_interface import geometry
from act_interface.errors import (
    ActValueError,
    JointLimitError,
    NotSupportedError,
    UnreachableError,
)
from act_interface.geometry import FloatArray, none_if_identity
from act_interface.motion.arm import ArmKinematics, IkAnswer
from act_interface.motion.batch import BatchKinematics
from act_interface.motion.limits import JointLimits
from act_interface.motion.motion import Motion, null_motion
from act_interface.motion.path import ArcPath, JointLine, LinePath
from act_interface.motion.planners.jointpath import SINGULAR_SIGMA_MIN, JointPathSolver
from act_interface.motion.settings import MotionSettings, check_vector
from act_interface.motion.timing.timelaw import cartesian_time_law
from act_interface.motion.tracker import PathTracker
from act_interface.robot import RobotConfig
from act_interface.robot.kinds import POSTURE_PAIRS
from act_interface.units import Units

__all__ = ['CartesianPlanner', 'CircularPlanner', 'LinearPlanner']

def check_pose(name: str, T: npt.ArrayLike) -> FloatArray:
    """``T`` as a finite 4x4 transform with an orthonormal rotation (ActValueError else)."""
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise ActValueError(f'{name} must be a 4x4 transform (got shape {T.shape})')
    if not np.all(np.isfinite(T)):
        raise ActValueError(f'{name} contains NaN or infinity')
    if geometry.orthonormal_error(T[:3, :3]) > 1e-6:
        raise ActValueError(f'{name}: the rotation part is not orthonormal (within 1e-6)')
    return T


@dataclass
class _Plan:
    """What the steps of one Cartesian plan share."""

    q0: np.ndarray
    settings: MotionSettings
    limits: JointLimits
    robot_in_base: np.ndarray | None   # None = identity (or the 2-axis arm frame)
    tcp_in_flange: np.ndarray | None   # likewise
    T0: np.ndarray             # the start pose
    elbow: float | None
    struct_flag: int
    cart_limits: tuple         # (v_trans, v_rot, accel_time, jerk_trans, jerk_rot), checked
    q_goal: np.ndarray | None = None   # the goal's IK solution (the path's end)


class CartesianPlanner:
    """The pipeline shared by the Cartesian motion types (subclasses give the path shape).

    :param kin: the robot's :class:`~act_interface.kinematics.Kinematics`.
    :param joint_limits: the joints' names and error units (the values come with each plan).
    :param units: the ACT units the messages name lengths in (default mm).
    """

    kind = ''
    op = ''          # the ACT operation, for messages

    def __init__(self, kin: ArmKinematics | None, cfg: RobotConfig,
                 joint_limits: JointLimits, units: Units | None = None) -> None:
        self.kin = kin
        self.units = units or Units('mm_deg')
        self.cfg = cfg
        self.n = cfg.axis_num
        self.spec = kin.spec if kin is not None else None
        self.joint_limits = joint_limits
        self.singular_sigma_min = SINGULAR_SIGMA_MIN
        self.batch = BatchKinematics(kin) if kin is not None and kin.task is not None else None

    # ---- validate
    def validate(self, q_start: npt.ArrayLike, poses: Sequence[tuple[str, npt.ArrayLike]],
                 elbow: float | None) -> tuple[FloatArray, list[FloatArray]]:
        """The start joints and the poses ``[(name, T), ...]``, checked (in that order)."""
        if self.kin is None or self.spec is None or not self.spec.supports(self.kind):
            raise NotSupportedError(
                f'{self.op} is not available on {self.cfg.name} (contract sec. 6)')
        q0 = check_vector('start joints', q_start, self.n)
        Ts = [check_pose(name, T) for name, T in poses]
        if elbow is not None and not math.isfinite(float(elbow)):
            raise ActValueError(f'elbow angle must be finite (got {elbow})')
        return q0, Ts

    def build_path(self, p0: FloatArray, R0: FloatArray, p1: FloatArray, R1: FloatArray,
                   via: FloatArray | None) -> LinePath | ArcPath:
        raise NotImplementedError   # each motion type gives its path shape

    def checked(self, q_start: npt.ArrayLike, poses: Sequence[tuple[str, npt.ArrayLike]],
                elbow: float | None) -> tuple[FloatArray, list[FloatArray]]:
        """:meth:`validate`, then the components the kind ignores taken from the start pose
        (z on the 2-axis robot, in its arm frame): what :meth:`plan_checked` trusts."""
        q0, Ts = self.validate(q_start, poses, elbow)
        assert self.kin is not None and self.spec is not None     # validate() refused none
        if self.spec.arm_frame:
            T0 = self.kin.tcp_in_robot(q0)
            Ts = [self.spec.with_ignored(T, T0) for T in Ts]
        return q0, Ts

    # ---- the pipeline
    def plan_checked(self, q0: FloatArray, T_via: FloatArray | None, T_goal: FloatArray,
                     settings: MotionSettings, elbow: float | None, struct_flag: int,
                     goal: IkAnswer | None = None) -> Motion:
        """Plan to ``T_goal`` (robot frame; the arm frame on the 2-axis robot) from ``q0``,
        trusting the caller's checks (:meth:`checked`, or the core's Cartesian targets): the
        kind supports the motion, ``q0`` and the poses are finite, the rotations orthonormal,
        the ignored components those of the start pose.  Nothing of them is checked again.

        :param goal: the goal's IK solution when the caller solved it already (the core),
            with the same frames, ``elbow`` and ``struct_flag``; else it is solved here.
        """
        assert self.kin is not None and self.spec is not None     # the caller checked
        plan = self._start(q0, settings, elbow, struct_flag)
        T_goal = T_goal.copy()
        if goal is None:
            goal = self.solve_goal(plan, T_goal)
        plan.q_goal = np.asarray(goal.q, dtype=float)
        cart_path, tcp_goal = self._path_to(plan, T_via, T_goal, goal.q)
        L, phi = cart_path.length_m, (cart_path.angle_rad if self.spec.keeps_rotation else 0.0)
        if L < 1e-9 and phi < 1e-9:
            return null_motion(self.kind, q0, plan.T0, JointLine(q0, q0))
        self._check_box(cart_path, plan)
        tracker = PathTracker(self.kin, cart_path, plan.robot_in_base, plan.tcp_in_flange,
                              self.batch)
        joint_path = JointPathSolver(self, plan, tracker, cart_path)
        spline, Q, spline_err, segs = joint_path.solve(L, phi)
        self.check_arrival_posture(Q[-1], struct_flag)
        law, u_limits, law_info = cartesian_time_law(spline, L, phi, plan.cart_limits,
                                                     settings.joint_limits())
        return Motion(self.kind, law, spline, law.duration, u_limits, q0.copy(),
                      Q[-1].copy(), plan.T0, tcp_goal, cart_path=cart_path, corrector=tracker,
                      joint_limits=settings.joint_limits(),
                      info={'segments': segs, 'spline_error_m': spline_err,
                            'coarse_samples': joint_path.coarse, **law_info,
                            'length_m': L, 'angle_rad': phi, 'cart_limits': plan.cart_limits})

    def _start(self, q0, settings, elbow, struct_flag) -> _Plan:
        assert self.kin is not None and self.spec is not None     # validate() refused none
        limits = settings.soft_joint_limits(self.joint_limits)
        cart_limits = settings.cartesian_limits()   # checked before any work
        # identity frames as None: Kinematics then skips the transforms (cheaper per call)
        robot_in_base = none_if_identity(settings.robot_in_base)
        tcp_in_flange = none_if_identity(settings.tcp_in_flange)
        if self.spec.arm_frame:
            # the 2-axis robot moves in its arm frame (J1 = X, J2 = Y, contract sec. 6): the
            # targets are arm-frame poses, z and rotations ignored (the start's are kept)
            robot_in_base = tcp_in_flange = None
        T0 = self.kin.tcp_in_robot(q0, robot_in_base, tcp_in_flange)
        return _Plan(q0, settings, limits, robot_in_base, tcp_in_flange, T0, elbow,
                     int(struct_flag), cart_limits)

    # ---- solve goal
    def solve_goal(self, plan: _Plan, T_goal: FloatArray) -> IkAnswer:
        """The IK of the target in the requested posture (the path must arrive there)."""
        assert self.kin is not None and self.spec is not None     # validate() refused none
        elbow_kw = {} if (plan.elbow is None or not self.spec.swivel) else \
            {'elbow': float(plan.elbow)}
        flag = self.spec.goal_flag(plan.struct_flag, plan.elbow)
        try:
            return self.kin.ik(T_goal, plan.q0, struct_flag=flag,
                               robot_in_base=plan.robot_in_base,
                               tcp_in_flange=plan.tcp_in_flange, limits=plan.limits.array,
                               **elbow_kw)
        except UnreachableError as exc:
            raise UnreachableError(f'{self.kind} target '
                                   f'{self.units.position_text(T_goal[:3, 3])} is unreachable: '
                                   f'{exc.message}', exc.position_miss_m,
                                   exc.rotation_miss_rad, 1.0) from None
        except JointLimitError as exc:
            raise JointLimitError(exc.joint, exc.value, exc.lower, exc.upper, exc.unit,
                                  where=f'for the {self.kind} target '
                                        f'{self.units.position_text(T_goal[:3, 3])}') from None

    # ---- build path
    def _path_to(self, plan: _Plan, T_via, T_goal, q_goal):
        """The Cartesian path to the pose the arm reaches (its kept components are the
        target's) and that pose."""
        assert self.kin is not None and self.spec is not None     # validate() refused none
        R0 = plan.T0[:3, :3]
        T_reached = self.kin.tcp_in_robot(q_goal, plan.robot_in_base, plan.tcp_in_flange)
        R1 = T_reached[:3, :3] if self.spec.keeps_rotation else R0
        p1 = T_reached[:3, 3] if self.spec.arm_frame else T_goal[:3, 3]
        via = None if T_via is None else T_via[:3, 3]
        return self.build_path(plan.T0[:3, 3], R0, p1, R1, via), geometry.transform(R1, p1)

    def _check_box(self, cart_path, plan: _Plan):
        """The path against the Cartesian soft-limit box (robot frame, exact extrema).  The
        2-axis robot's path is in its arm frame: the control point in the robot frame is a
        rigid motion of it there (the tool's rotation is constant), so the same check holds
        on the moved path."""
        assert self.spec is not None     # validate() refused none
        robot_in_base = none_if_identity(plan.settings.robot_in_base)
        tcp_in_flange = none_if_identity(plan.settings.tcp_in_flange)
        if self.spec.arm_frame and (robot_in_base is not None or tcp_in_flange is not None):
            robot_in_base = np.eye(4) if robot_in_base is None else robot_in_base
            tip = np.zeros(3) if tcp_in_flange is None else cart_path.R0 @ tcp_in_flange[:3, 3]
            Rr = robot_in_base[:3, :3].T
            cart_path = cart_path.transformed(Rr, Rr @ (tip - robot_in_base[:3, 3]))
        box = plan.settings.cartesian_box(self.units.length, self.units.length_name)
        box.check_path(cart_path, lambda u, p: f'{self.kind} path at {u * 100:.1f} % '
                                               f'{self.units.position_text(p)}')

    # ---- check arrival posture
    def check_arrival_posture(self, q_end: FloatArray, struct_flag: int) -> None:
        """A requested posture must be the one the path arrives in (a path cannot change it)."""
        assert self.kin is not None and self.spec is not None     # validate() refused none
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

    def build_path(self, p0: FloatArray, R0: FloatArray, p1: FloatArray, R1: FloatArray,
                   via: FloatArray | None) -> LinePath | ArcPath:
        return LinePath(p0, R0, p1, R1)

    def plan(self, q_start: npt.ArrayLike, tcp_goal: npt.ArrayLike, settings: MotionSettings,
             elbow: float | None = None, struct_flag: int = 0,
             goal: IkAnswer | None = None) -> Motion:
        """The control point on a straight line from the pose of ``q_start`` (rad | m) to
        ``tcp_goal`` (4x4, robot frame, m), the orientation by slerp; joint path by IK tracking.

        :param elbow: 7-axis target swivel angle (rad) or ``None`` (keep the current one).
        :param struct_flag: requested posture (0 = nearest); a linear move cannot change it.
        :param goal: the goal's IK solution if the caller solved it already (same frames,
            elbow and struct_flag); else it is solved here.
        """
        q0, (Tg,) = self.checked(q_start, [('linear target', tcp_goal)], elbow)
        return self.plan_checked(q0, None, Tg, settings, elbow, struct_flag, goal)


class CircularPlanner(CartesianPlanner):
    """The control point on the circle through start, via point and target."""

    kind = 'circular'
    op = 'moveCircularCartesian'

    def build_path(self, p0: FloatArray, R0: FloatArray, p1: FloatArray, R1: FloatArray,
                   via: FloatArray | None) -> LinePath | ArcPath:
        assert via is not None                  # a circle has its via point
        return ArcPath(p0, via, p1, R0, R1, units=self.units)

    def plan(self, q_start: npt.ArrayLike, tcp_via: npt.ArrayLike, tcp_goal: npt.ArrayLike,
             settings: MotionSettings, elbow: float | None = None, struct_flag: int = 0,
             goal: IkAnswer | None = None) -> Motion:
        """The control point on the circle through the pose of ``q_start``, ``tcp_via`` and
        ``tcp_goal`` (4x4, robot frame, m), from the start through the via point to the target
        (the via point's orientation is not used); orientation by slerp from start to target;
        ``elbow``, ``struct_flag`` and ``goal`` as for :meth:`LinearPlanner.plan`."""
        q0, (Tv, Tg) = self.checked(
            q_start, [('circular via point', tcp_via), ('circular target', tcp_goal)], elbow)
        return self.plan_checked(q0, Tv, Tg, settings, elbow, struct_flag, goal)
