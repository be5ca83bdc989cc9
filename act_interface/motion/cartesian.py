"""Linear and circular motions: one Cartesian pipeline, one path shape per motion type.

validate -> solve goal -> build path -> track joint path -> check arrival posture -> fit ->
time law.  The Cartesian path (:mod:`act_interface.motion.path`) is sampled every 10 mm /
5 deg; every sample is solved from its neighbours by the Gauss-Newton tracker on the
components the robot keeps (:mod:`act_interface.motion.tracker`; ``Kinematics.ik_track``
decides where the tracker does not converge and for a 7-axis swivel target), checked
(reachability, joint and Cartesian soft limits, singularity, branch jumps), and the joint
path stored as a C2 cubic spline in ``u`` whose deviation from the path is measured between
samples.  The time law (:func:`~act_interface.motion.timelaw.cartesian_time_law`) is one 1-D
time-optimal jerk-limited profile on ``u`` fitted to every joint's own limits.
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
    SingularityError,
    UnreachableError,
)
from act_interface.motion.limits import CartesianBox, JointLimits
from act_interface.motion.motion import Motion, null_motion
from act_interface.motion.path import ArcPath, JointLine, JointSpline, LinePath
from act_interface.motion.settings import MotionSettings, check_vector
from act_interface.motion.timelaw import TimeLaw, cartesian_time_law
from act_interface.motion.tracker import TRACK_TOL, PathTracker
from act_interface.robot.kinds import POSTURE_PAIRS
from act_interface.units import MM_PER_M

__all__ = ['CartesianPlanner', 'CircularPlanner', 'LinearPlanner']

#: sample spacing of Cartesian paths (translation, m / rotation, rad) and sample count bounds
SAMPLE_STEP_M = 0.010
SAMPLE_STEP_RAD = math.radians(5.0)
MIN_SEGMENTS = 8
MAX_SEGMENTS = 400
#: a joint step between neighbouring samples above this is a posture-branch jump (rad | m)
BRANCH_JUMP_RAD = math.radians(15.0)
BRANCH_JUMP_M = 0.05
#: smallest singular value of the task Jacobian (m/rad, rad/rad) accepted along a path
SINGULAR_SIGMA_MIN = 2e-3
#: largest deviation of the uncorrected joint spline from the Cartesian path (m)
SPLINE_TOL_M = 1e-4


def fmt_mm(p) -> str:
    """A position (m) as ``(x, y, z) mm`` for messages."""
    return '(' + ', '.join(f'{x * MM_PER_M:.3f}' for x in p) + ') mm'


class _Where:
    """The place on a path for error messages, formatted lazily (the loop is hot)."""

    __slots__ = ('kind', 'u', 'cp')

    def __init__(self, kind, u, cp):
        self.kind, self.u, self.cp = kind, u, cp

    def __str__(self):
        return f'{self.kind} path at {self.u * 100:.1f} % {fmt_mm(self.cp.position(self.u))}'

    def __format__(self, spec):
        return str(self)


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
        cp, tcp_goal = self._path_to(pl, T_via, T_goal, goal.q)
        L, phi = cp.length_m, (cp.angle_rad if self.spec.keeps_rotation else 0.0)
        if L < 1e-9 and phi < 1e-9:
            return null_motion(self.kind, q0, pl.T0, JointLine(q0, q0))
        self._check_box(cp, pl)
        segs = int(max(MIN_SEGMENTS, math.ceil(L / SAMPLE_STEP_M),
                       math.ceil(phi / SAMPLE_STEP_RAD)))
        segs = min(segs, MAX_SEGMENTS)
        tracker = PathTracker(self.kin, cp, pl.rib, pl.tif)
        Q = self.track_joint_path(pl, tracker, cp, segs)
        self.check_arrival_posture(Q[-1], struct_flag)
        spline, spline_err = self.fit(Q, cp, pl)
        prof, u_limits, law_info = cartesian_time_law(spline, L, phi, pl.cart_limits,
                                                      settings.joint_limits())
        return Motion(self.kind, TimeLaw(prof), spline, prof.duration, u_limits, q0.copy(),
                      Q[-1].copy(), pl.T0, tcp_goal, cart_path=cp, corrector=tracker,
                      joint_limits=settings.joint_limits(),
                      info={'segments': segs, 'spline_error_m': spline_err, **law_info,
                            'length_m': L, 'angle_rad': phi, 'cart_limits': pl.cart_limits})

    def _start(self, q0, settings, elbow, struct_flag) -> _Plan:
        limits = self.joint_limits.with_array(settings.joint_soft_limits)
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
        s = pl.settings
        if not self.spec.arm_frame or (_none_if_identity(s.robot_in_base) is None
                                       and _none_if_identity(s.tcp_in_flange) is None):
            # the box is in the robot frame: checkable on an arm-frame path only when the
            # frames coincide
            CartesianBox(s.cart_soft_limits).check_path(
                cp, lambda u, p: f'{self.kind} path at {u * 100:.1f} % {fmt_mm(p)}')

    # ---- track joint path
    def track_joint_path(self, pl: _Plan, tracker: PathTracker, cp, segs: int) -> np.ndarray:
        """Solve every path sample from its neighbours and check it; returns (segs + 1, n)."""
        q0, kin = pl.q0, self.kin
        us = np.linspace(0.0, 1.0, segs + 1)
        swivel_given = self.spec.swivel and pl.elbow is not None
        e0 = kin.elbow_angle(q0) if self.spec.swivel else 0.0
        de = math.remainder(float(pl.elbow) - e0, 2.0 * math.pi) if swivel_given else 0.0
        Q = np.empty((segs + 1, self.n))
        Q[0] = q0
        prev = prev2 = prev3 = q0
        for i in range(segs + 1):
            u = float(us[i])
            where = _Where(self.kind, u, cp)   # formatted only when a check fails
            if i == 0:
                q, J = q0, tracker.jacobian(q0, 0.0)
            else:
                # quadratic extrapolation of the previous samples: a close seed
                seed = 3.0 * (prev - prev2) + prev3 if i >= 3 else 2.0 * prev - prev2
                q = J = None
                if not swivel_given:
                    # the end sample is solved exactly: it is the motion's target
                    q, J = (tracker.track(seed, u) if i < segs else
                            tracker.track(seed, u, accept_step=1e-9, accept_err=TRACK_TOL))
                if q is None:
                    e_track = e0 + u * de if swivel_given else None
                    q = self._track_by_ik(pl, cp, u, seed, e_track, where)
                    J = tracker.jacobian(q, u)
                pl.limits.check(q, where)
                self._branch_check(prev, q, where)
            self._singularity_check(J, where)
            Q[i] = q
            prev3, prev2, prev = prev2, prev, q
        return Q

    def _track_by_ik(self, pl: _Plan, cp, u, seed, elbow, where) -> np.ndarray:
        """The Kinematics' own local solver decides (swivel given, or no convergence: it
        reports unreachable / limits with its reasons)."""
        try:
            res = self.kin.ik_track(cp.pose(u), seed, elbow=elbow, robot_in_base=pl.rib,
                                    tcp_in_flange=pl.tif, limits=pl.limits.array)
        except UnreachableError as exc:
            raise UnreachableError(f'{where} is unreachable: {exc.message}',
                                   exc.position_miss_m, exc.rotation_miss_rad, u) from None
        except JointLimitError as exc:
            raise JointLimitError(exc.joint, exc.value, exc.lower, exc.upper,
                                  exc.unit, where=str(where)) from None
        return np.asarray(res.q, dtype=float)

    def _branch_check(self, q_prev, q, where):
        lim = self.joint_limits
        for j in range(self.n):
            s, unit = lim.scales[j], lim.units[j]
            jump = BRANCH_JUMP_RAD if unit == 'deg' else BRANCH_JUMP_M
            d = abs(q[j] - q_prev[j])
            if d > jump:
                raise ActValueError(
                    f'{where}: joint {lim.names[j]} jumps by {d * s:.4g} {unit} '
                    f'between neighbouring path samples (posture branch change or wrist flip; '
                    f'limit {jump * s:.4g} {unit}); split the move or use movePTP')

    def _singularity_check(self, J, where):
        sig = np.linalg.svd(J, compute_uv=False)
        smin = float(sig[min(J.shape[0], self.n) - 1])
        if smin < self.singular_sigma_min:
            raise SingularityError(
                f'{where} passes too near a singularity (smallest singular value of the '
                f'Jacobian {smin:.3g} < {self.singular_sigma_min:.3g}); choose another path '
                'or use movePTP')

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

    # ---- fit
    def fit(self, Q, cp, pl: _Plan):
        """The C2 spline through the samples, and how far it strays from the path between
        them (at the segment midpoints; the executor's correction step removes it, this
        bounds what it starts from)."""
        segs = len(Q) - 1
        h = 1.0 / segs
        dq0 = (-3.0 * Q[0] + 4.0 * Q[1] - Q[2]) / (2.0 * h)
        dq1 = (3.0 * Q[-1] - 4.0 * Q[-2] + Q[-3]) / (2.0 * h)
        spline = JointSpline(Q, dq0, dq1)
        spline_err = 0.0
        for i in range(segs):
            um = (i + 0.5) * h
            Tm = self.kin.tcp_in_robot(spline.eval(um)[0], pl.rib, pl.tif)
            spline_err = max(spline_err, float(np.linalg.norm(Tm[:3, 3] - cp.position(um))))
        if spline_err > SPLINE_TOL_M:
            raise ActValueError(
                f'{self.kind} move: the joint path cannot follow the Cartesian path closely '
                f'enough between samples ({spline_err * MM_PER_M:.3g} mm > '
                f'{SPLINE_TOL_M * MM_PER_M:.3g} mm; the path passes too near a singularity or '
                'a joint limit); choose another path or use movePTP')
        return spline, spline_err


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
