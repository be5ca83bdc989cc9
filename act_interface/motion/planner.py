"""Motion planning: PTP (joint space), linear and circular (Cartesian), gripper -> :class:`Motion`.

Every motion is a geometric path ``u in [0, 1] -> q`` plus a time law ``t -> u`` (a Ruckig
profile), so the executor can pause and stop *along the path* (brake the time law, keep the
path) and resume the same path to the same target.

- PTP: one multi-DoF Ruckig trajectory with ``Synchronization.Phase``. Each axis gets the
  limits of the normalised path parameter scaled by its own displacement (the tightest axis
  sets them), so phase synchronisation always succeeds and the joint path is the straight
  line; this is the time-optimal straight-line joint motion for the per-axis limits
  (velocity = max speed x ratio, acceleration = that velocity / accel time, jerk from the
  config). The time law is the trajectory of the axis with the largest displacement.
- Linear / circular: the Cartesian path (:mod:`act_interface.motion.path`) is sampled every 10 mm /
  5 deg; every sample is solved from its neighbours by a Gauss-Newton tracker on the
  components the robot keeps, using ``Kinematics`` FK and Jacobian (continuous posture
  branch; ``Kinematics.ik_track`` decides where the tracker does not converge and for a
  7-axis swivel target), checked (reachability, joint and Cartesian soft limits,
  singularity, branch jumps), and the joint path stored as a C2 cubic spline in ``u``
  whose deviation from the path is measured between samples. The executor adds one
  Gauss-Newton correction per cycle so the control point stays on the exact path. The time
  law is one 1-D time-optimal jerk-limited Ruckig profile on ``u`` with limits from the
  Cartesian speed (translation and rotation together), the accel time and the Cartesian
  jerk; where a joint would exceed its own velocity, acceleration or jerk limit, the binding
  ``u`` limit is lowered (for the whole motion) and the law re-planned.

All SI.  Errors are :mod:`act_interface.errors` exceptions naming the reason and the place.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from act_interface import geometry
from act_interface.errors import (
    ActValueError,
    CartesianLimitError,
    JointLimitError,
    NotSupportedError,
    SingularityError,
    StatusError,
    UnreachableError,
)
from act_interface.motion import trajectory
from act_interface.motion.path import ArcPath, JointLine, JointSpline, LinePath

MM = 1000.0
DEG = 180.0 / math.pi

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
#: the gripper has no accel/jerk in the config: time to full speed (s), jerk ramp time (s)
GRIPPER_ACCEL_TIME = 0.1
GRIPPER_JERK_TIME = 0.05
#: largest deviation of the uncorrected joint spline from the Cartesian path (m)
SPLINE_TOL_M = 1e-4
#: the planner's path tracker: Gauss-Newton iterations and tolerance (m | rad per component)
TRACK_ITERS = 8
TRACK_TOL = 1e-10
TRACK_STEP = 1e-4
#: an inner sample is accepted after a step that leaves this kept error (FK check; m | rad):
#: the spline check and the executor's correction step make the path exact
TRACK_ACCEPT_ERR = 1e-8
#: joint-limit slowdown: time samples of the Cartesian time law, and the safety margin on the
#: sampled peaks
SLOWDOWN_TIME_SAMPLES = 150
SLOWDOWN_MARGIN = 0.005
#: re-plans that lower only the binding u limit before falling back to a uniform time scaling
SLOWDOWN_ITERS = 4
#: struct_flag bit "7-axis elbow free: keep the nearest" (contract sec. 6)
ELBOW_FREE_FLAG = 0x40


@dataclass
class MotionSettings:
    """What the ACT set* operations configure, SI.

    Ratios are fractions (0..1; the ACT % / 100).  Accel times are the time to reach the
    commanded speed from rest (the decel time is the same).
    """

    joint_max_speed: np.ndarray
    joint_speed_ratio: float
    joint_accel_time: float
    joint_min_accel_time: float
    joint_max_jerk: np.ndarray
    cart_max_speed: tuple[float, float]
    cart_speed_ratio: float
    cart_accel_time: float
    cart_min_accel_time: float
    cart_max_jerk: tuple[float, float]
    joint_soft_limits: np.ndarray
    cart_soft_limits: np.ndarray
    robot_in_base: np.ndarray = field(default_factory=lambda: np.eye(4))
    tcp_in_flange: np.ndarray = field(default_factory=lambda: np.eye(4))

    @classmethod
    def from_config(cls, cfg, joint_speed_ratio: float = 0.0, cart_speed_ratio: float = 0.0):
        """The settings of a freshly started robot (ratios 0 % as the spec says)."""
        min_acc = float(max(j.min_accel_time for j in cfg.joints))
        return cls(
            joint_max_speed=np.array([j.max_speed for j in cfg.joints], dtype=float),
            joint_speed_ratio=float(joint_speed_ratio),
            joint_accel_time=min_acc,
            joint_min_accel_time=min_acc,
            joint_max_jerk=np.array([j.max_jerk for j in cfg.joints], dtype=float),
            cart_max_speed=tuple(float(x) for x in cfg.max_speed_cartesian),
            cart_speed_ratio=float(cart_speed_ratio),
            cart_accel_time=float(cfg.min_accel_time_cartesian),
            cart_min_accel_time=float(cfg.min_accel_time_cartesian),
            cart_max_jerk=tuple(float(x) for x in cfg.max_jerk_cartesian),
            joint_soft_limits=np.array([[j.soft_lower, j.soft_upper] for j in cfg.joints],
                                       dtype=float),
            cart_soft_limits=np.array(cfg.cartesian_soft_limits, dtype=float).copy(),
        )

    def joint_limits(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each joint's own limits (velocity, acceleration, jerk), independent of the ratio."""
        v = np.asarray(self.joint_max_speed, dtype=float)
        return v, v / self.joint_min_accel_time, np.asarray(self.joint_max_jerk, dtype=float)


class TimeLaw:
    """``t -> (u, du/dt, d2u/dt2)`` read from one DoF of a Ruckig profile.

    ``u = (p_dof(t) - offset) * scale``; for 1-D path profiles offset 0 and scale 1.
    """

    def __init__(self, profile: trajectory.Profile, dof: int = 0, offset: float = 0.0,
                 scale: float = 1.0):
        self.profile = profile
        self.dof = dof
        self.offset = offset
        self.scale = scale
        self.duration = profile.duration

    def at(self, t: float) -> tuple[float, float, float]:
        p, v, a = self.profile.at_scalar(t, self.dof)
        return (p - self.offset) * self.scale, v * self.scale, a * self.scale


class GripperPath:
    """The gripper axis on a line ``g(u) = g0 + u (g1 - g0)`` (m)."""

    def __init__(self, g0: float, g1: float):
        self.g0 = float(g0)
        self.g1 = float(g1)
        self.dg = self.g1 - self.g0

    def eval(self, u: float) -> tuple[float, float, float]:
        return self.g0 + u * self.dg, self.dg, 0.0


@dataclass(frozen=True)
class Motion:
    """A planned, checked motion (treat as immutable).

    :ivar kind: ``'ptp' | 'linear' | 'circular' | 'gripper'``.
    :ivar law: time law of the path parameter ``u`` (0 -> 1).
    :ivar path: ``u -> (q, dq/du, d2q/du2)`` (arm) or gripper position.
    :ivar u_limits: (velocity, acceleration, jerk) limits of ``u`` the law was planned with
        (the executor brakes and resumes with them).
    :ivar cart_path: the Cartesian path (linear / circular) or ``None``.
    :ivar corrector: ``(q, u) -> q`` one Gauss-Newton step onto the Cartesian path, or None.
    :ivar info: planning figures (samples, slowdown factor, ...).
    """

    kind: str
    law: TimeLaw
    path: object
    duration: float
    u_limits: tuple[float, float, float]
    q_start: np.ndarray
    q_end: np.ndarray
    tcp_start: np.ndarray | None = None
    tcp_end: np.ndarray | None = None
    gripper_start: float | None = None
    gripper_end: float | None = None
    cart_path: object = None
    corrector: object = None
    info: dict = field(default_factory=dict)
    #: each joint's own (v, a, j) limits, for Cartesian motions whose brake / resume profiles
    #: must be checked against them (None: the u limits already bound every joint exactly)
    joint_limits: tuple | None = None

    def plan_brake(self, u: float, ud: float, udd: float) -> trajectory.Profile:
        """A 1-D brake of ``u`` from ``(u, ud, udd)`` to rest, within every joint's limits.

        The ``u`` limits of the motion bound the joints on its own time law; a brake (or a
        resume) puts decelerations where the law had none, so for Cartesian paths the profile
        is checked and its acceleration / jerk lowered until no joint exceeds its limit (a
        brake cannot lower the speed it starts from).
        """
        return self._within_joint_limits(
            lambda V, A, J: trajectory.plan_brake(u, ud, udd, V, A, J), lower_v=False)

    def plan_resume(self, u: float, ud: float = 0.0, udd: float = 0.0) -> trajectory.Profile:
        """A 1-D profile of ``u`` from ``(u, ud, udd)`` to rest at ``u = 1`` (the same path to
        the same target), within every joint's limits (see :meth:`plan_brake`)."""
        return self._within_joint_limits(
            lambda V, A, J: trajectory.plan_position(u, 1.0, V, A, J, ud, udd), lower_v=True)

    def _within_joint_limits(self, make, lower_v: bool) -> trajectory.Profile:
        V, A, J = self.u_limits
        prof = make(V, A, J)
        if self.joint_limits is None or not hasattr(self.path, 'eval_many'):
            return prof             # PTP / gripper: the u limits bound every axis exactly
        m = 1.0 + SLOWDOWN_MARGIN
        for it in range(SLOWDOWN_ITERS):
            rv, ra, rj = (x * m for x in joint_peaks(self.path, prof, J, self.joint_limits))
            if ra <= 1.0 and rj <= 1.0 and (rv <= 1.0 or not lower_v):
                break
            k = 1.0 if it == 0 else 2.0
            V = V / rv ** k if (lower_v and rv > 1.0) else V
            A = A / ra ** k if ra > 1.0 else A
            J = J / rj ** k if rj > 1.0 else J
            prof = make(V, A, J)
        return prof

    def joints_at(self, u: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint position and its first two derivatives in ``u`` (corrected if Cartesian)."""
        q, dq, ddq = self.path.eval(u)
        if self.corrector is not None:
            q = self.corrector(q, u)
        return q, dq, ddq


# --------------------------------------------------------------------------- helpers

def joint_peaks(spline, prof, Jk, limits) -> tuple[float, float, float]:
    """Largest ratios (velocity, acceleration, jerk) of any joint to its own limit when the
    joint path ``spline`` is run with the 1-D time law ``prof`` (over the ``u`` range it
    covers).

    The law is sampled in time; ``du/dt`` and ``d2u/dt2`` are interpolated onto a dense grid
    in ``u`` (8 points per spline segment plus the time samples), where each joint's velocity
    ``q1 ud``, acceleration ``q2 ud^2 + q1 udd`` and a jerk bound
    ``|q3| ud^3 + 3 |q2| ud |udd| + |q1| J`` are evaluated (``qk`` = k-th derivative of the
    joint spline in ``u``, ``J`` the law's jerk limit).

    :param limits: ``(v, a, j)`` per-joint arrays (:meth:`MotionSettings.joint_limits`).
    """
    vj, aj, jj = limits
    ts = np.linspace(0.0, prof.duration, SLOWDOWN_TIME_SAMPLES)
    tr = prof._traj
    pva = np.array([tr.at_time(float(t)) for t in ts])[:, :, 0]
    U = np.maximum.accumulate(pva[:, 0])
    UD, UDD = pva[:, 1], pva[:, 2]
    knots = np.linspace(0.0, 1.0, 8 * spline.segments + 1)
    grid = np.union1d(knots[(knots > U[0]) & (knots < U[-1])], U)
    ud = np.abs(np.interp(grid, U, UD))[:, None]
    udd = np.interp(grid, U, UDD)[:, None]
    d1, d2, d3 = spline.eval_many(grid)
    rv = float(np.max(np.abs(d1) * ud / vj))
    ra = float(np.max(np.abs(d2 * ud * ud + d1 * udd) / aj))
    rj = float(np.max((np.abs(d3) * ud ** 3 + 3.0 * np.abs(d2) * ud * np.abs(udd)
                       + np.abs(d1) * Jk) / jj))
    return rv, ra, rj



def _fmt_mm(p) -> str:
    return '(' + ', '.join(f'{x * MM:.3f}' for x in p) + ') mm'


class _Where:
    """The place on a path for error messages, formatted lazily (the loop is hot)."""

    __slots__ = ('kind', 'u', 'cp')

    def __init__(self, kind, u, cp):
        self.kind, self.u, self.cp = kind, u, cp

    def __str__(self):
        return f'{self.kind} path at {self.u * 100:.1f} % {_fmt_mm(self.cp.position(self.u))}'

    def __format__(self, spec):
        return str(self)


def _check_vector(name: str, v, n: int) -> np.ndarray:
    arr = np.asarray(v, dtype=float).reshape(-1)
    if arr.shape[0] != n:
        raise ActValueError(f'{name} has {arr.shape[0]} values; this robot has {n} axes')
    if not np.all(np.isfinite(arr)):
        raise ActValueError(f'{name} contains NaN or infinity: {arr.tolist()}')
    return arr


def _check_pose(name: str, T) -> np.ndarray:
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise ActValueError(f'{name} must be a 4x4 transform (got shape {T.shape})')
    if not np.all(np.isfinite(T)):
        raise ActValueError(f'{name} contains NaN or infinity')
    if geometry.orthonormal_error(T[:3, :3]) > 1e-6:
        raise ActValueError(f'{name}: the rotation part is not orthonormal (within 1e-6)')
    return T


def _check_ratio(ratio: float, what: str, op: str) -> float:
    if not math.isfinite(ratio):
        raise ActValueError(f'{what} speed ratio is {ratio} (must be 1 .. 100 %, see {op})')
    if ratio > 1.0 + 1e-12 or ratio < 0.0:
        raise ActValueError(f'{what} speed ratio {ratio * 100:.4g} % is outside 0 .. 100 % '
                            f'(see {op})')
    if ratio <= 0.0:
        raise StatusError(f'{what} speed ratio is 0 %: set it with {op} before moving')
    return ratio


def _check_accel_time(t: float, t_min: float, what: str, op: str) -> float:
    if not math.isfinite(t) or t <= 0.0:
        raise ActValueError(f'{what} accel time {t} s must be a positive number (see {op})')
    if t < t_min - 1e-12:
        raise ActValueError(f'{what} accel time {t:.4g} s is below the minimum '
                            f'{t_min:.4g} s (see {op} / its setMinAccelTime)')
    return t


def _joint_units(cfg) -> list[tuple[float, str]]:
    return [(DEG, 'deg') if k == 'revolute' else (MM, 'mm') for k in cfg.joint_kinds]


def _none_if_identity(T):
    if T is None:
        return None
    T = np.asarray(T, dtype=float)
    return None if np.array_equal(T, np.eye(4)) else T


def task_mode(cfg) -> str:
    """Which components of the control point pose a Cartesian motion keeps (contract sec. 6).

    ``'full'`` (6-, 7-axis), ``'xdir'`` (5-axis: position + tool X direction),
    ``'yaw'`` (SCARA: position + rotation about Z), ``'position'`` (3-axis Cartesian),
    ``'xy'`` (2-axis Cartesian), ``'none'`` (1-axis).
    """
    if cfg.kind == 'articulated':
        return 'xdir' if cfg.axis_num == 5 else 'full'
    if cfg.kind == 'scara':
        return 'yaw'
    return {3: 'position', 2: 'xy'}.get(cfg.axis_num, 'none')


class _Corrector:
    """One Gauss-Newton step from ``q`` onto the Cartesian path pose at ``u``.

    Only the components the robot keeps are corrected; the step is the least-squares
    (minimum-norm) one, so a redundant arm's swivel is left alone.
    """

    def __init__(self, kin, cart_path, mode: str, robot_in_base, tcp_in_flange):
        self.kin = kin
        self.cart_path = cart_path
        self.mode = mode
        self.robot_in_base = robot_in_base
        self.tcp_in_flange = tcp_in_flange

    def target(self, u):
        """The path pose at ``u`` as ``(position, rotation)``."""
        if self.mode in ('position', 'xy'):
            return self.cart_path.position(u), None
        return self.cart_path.position(u), self.cart_path.rotation(u)

    def error_and_jacobian(self, q, u, target=None):
        T = self.kin.tcp_in_robot(q, self.robot_in_base, self.tcp_in_flange)
        J = self.kin.jacobian(q, self.robot_in_base, self.tcp_in_flange)
        p_des, R_des = self.target(u) if target is None else target
        dp = p_des - T[:3, 3]
        mode = self.mode
        if mode == 'position':
            return dp, J[:3]
        if mode == 'xy':
            return dp[:2], J[:2]
        if mode == 'full':
            dw = geometry.log_so3(R_des @ T[:3, :3].T)
            return np.concatenate([dp, dw]), J
        if mode == 'yaw':
            dw = geometry.log_so3(R_des @ T[:3, :3].T)
            return np.concatenate([dp, dw[2:3]]), np.vstack([J[:3], J[5:6]])
        # xdir: rotate the tool X axis onto the desired one; roll about X is free
        x = T[:3, 0]
        x_des = R_des[:, 0]
        dw = np.cross(x, x_des)
        P = np.eye(3) - np.outer(x, x)
        return np.concatenate([dp, dw]), np.vstack([J[:3], P @ J[3:]])

    @staticmethod
    def solve(J, e):
        """Least-squares / minimum-norm step ``J dq = e`` (square, wide or tall ``J``)."""
        r, n = J.shape
        try:
            if r == n:
                return np.linalg.solve(J, e)
            if r < n:
                return J.T @ np.linalg.solve(J @ J.T, e)
            return np.linalg.solve(J.T @ J, J.T @ e)
        except np.linalg.LinAlgError:
            return np.linalg.lstsq(J, e, rcond=1e-9)[0]

    def __call__(self, q, u):
        e, J = self.error_and_jacobian(q, u)
        return q + self.solve(J, e)

    def track(self, seed, u, iters=TRACK_ITERS, accept_step=TRACK_STEP,
              accept_err=TRACK_ACCEPT_ERR):
        """Gauss-Newton from ``seed`` onto the path pose at ``u``.

        Stops when the kept error is below ``TRACK_TOL`` or the last step was below
        ``accept_step`` (quadratic convergence: the error left is of the order of the square
        of that step; the spline check and the executor's correction step take it from there).

        :returns: ``(q, J)`` (J at q or one tiny step before) when converged, else
            ``(None, None)``.
        """
        tgt = self.target(u)
        q = np.array(seed, dtype=float)
        for _ in range(iters):
            e, J = self.error_and_jacobian(q, u, tgt)
            if np.max(np.abs(e)) <= TRACK_TOL:
                return q, J
            dq = self.solve(J, e)
            q = q + dq
            if np.max(np.abs(dq)) <= accept_step or self.pose_error(q, tgt) <= accept_err:
                return q, J   # J one (small) step old: fine for the singularity check
        return None, None

    def pose_error(self, q, target) -> float:
        """Largest kept-component error at ``q`` by FK only (no Jacobian): position in m,
        rotation as the largest entry difference of the kept axes (~ angle, rad)."""
        T = self.kin.tcp_in_robot(q, self.robot_in_base, self.tcp_in_flange)
        p_des, R_des = target
        mode = self.mode
        if mode == 'xy':
            return float(np.max(np.abs(p_des[:2] - T[:2, 3])))
        err = float(np.max(np.abs(p_des - T[:3, 3])))
        if mode == 'position':
            return err
        if mode in ('xdir', 'yaw'):
            return max(err, float(np.max(np.abs(R_des[:, 0] - T[:3, 0]))))
        return max(err, float(np.max(np.abs(R_des - T[:3, :3]))))


# --------------------------------------------------------------------------- planner

class MotionPlanner:
    """Plans and checks motions for one robot.

    :param kin: the robot's :class:`act_interface.kinematics.solver.Kinematics`.
    :param cfg: its :class:`act_interface.robot.config.RobotConfig`.
    """

    def __init__(self, kin, cfg):
        self.kin = kin
        self.cfg = cfg
        self.n = cfg.axis_num
        self.mode = task_mode(cfg)
        self.units = _joint_units(cfg)
        self.singular_sigma_min = SINGULAR_SIGMA_MIN

    # ---- checks shared by every arm motion

    def _joint_limit_check(self, q, limits, where):
        if not ((q < limits[:, 0] - 1e-9).any() or (q > limits[:, 1] + 1e-9).any()):
            return
        for j in range(self.n):
            lo, hi = limits[j]
            if q[j] < lo - 1e-9 or q[j] > hi + 1e-9:
                s, unit = self.units[j]
                raise JointLimitError(self.cfg.joint_names[j], q[j] * s, lo * s, hi * s, unit,
                                      where=str(where))

    def _ptp_limits(self, settings):
        ratio = _check_ratio(settings.joint_speed_ratio, 'joint', 'setSpeedJoint')
        tau = _check_accel_time(settings.joint_accel_time, settings.joint_min_accel_time,
                                'joint', 'setAccelTimeJoint')
        vmax = _check_vector('joint max speed', settings.joint_max_speed, self.n)
        if np.any(vmax <= 0.0):
            raise ActValueError(f'joint max speeds must be > 0 (got {vmax.tolist()})')
        jerk = _check_vector('joint max jerk', settings.joint_max_jerk, self.n)
        v = vmax * ratio
        return v, v / tau, jerk

    # ---- PTP

    def plan_ptp(self, q_start, q_goal, settings: MotionSettings) -> Motion:
        """A phase-synchronised joint-space motion from ``q_start`` to ``q_goal``.

        :raises ActValueError / StatusError / JointLimitError / TrajectoryError.
        """
        q0 = _check_vector('start joints', q_start, self.n)
        q1 = _check_vector('target joints', q_goal, self.n)
        limits = np.asarray(settings.joint_soft_limits, dtype=float)
        self._joint_limit_check(q1, limits, 'target')
        v, a, j = self._ptp_limits(settings)
        dq = q1 - q0
        moving = np.abs(dq) > 1e-12
        tcp0 = self._tcp(q0, settings)
        tcp1 = self._tcp(q1, settings)
        if not np.any(moving):
            return self._null_motion('ptp', q0, tcp0, JointLine(q0, q1))
        ad = np.abs(dq[moving])
        # limits of the normalised parameter u: the tightest axis decides each one
        V = float(np.min(v[moving] / ad))
        A = float(np.min(a[moving] / ad))
        Jk = float(np.min(j[moving] / ad))
        # per-axis limits proportional to the displacement: Phase synchronisation is exact
        ad_all = np.where(moving, np.abs(dq), 1.0)
        prof = trajectory.plan_phase_synchronized(q0, q1, V * ad_all, A * ad_all, Jk * ad_all)
        k = int(np.argmax(np.abs(dq)))
        law = TimeLaw(prof, dof=k, offset=float(q0[k]), scale=1.0 / float(dq[k]))
        return Motion('ptp', law, JointLine(q0, q1), prof.duration, (V, A, Jk), q0.copy(),
                      q1.copy(), tcp0, tcp1, info={'profile': prof, 'joint_limits': (v, a, j)})

    def _tcp(self, q, settings):
        if self.kin is None:
            return None
        return self.kin.tcp_in_robot(q, settings.robot_in_base, settings.tcp_in_flange)

    def _null_motion(self, kind, q0, tcp0, path):
        prof = trajectory.plan_position(0.0, 0.0, 1.0, 1.0, 1.0)
        return Motion(kind, TimeLaw(prof), path, 0.0, (1.0, 1.0, 1.0), q0.copy(), q0.copy(),
                      tcp0, tcp0, info={'null': True})

    # ---- gripper

    def plan_gripper(self, *args, q_hold=None) -> Motion:
        """The gripper axis from its start to its goal position (m) at its max speed.

        Call as ``plan_gripper(pos_start, pos_goal)`` or ``plan_gripper(q_hold, pos_start,
        pos_goal)`` (``q_hold``: the arm joints held meanwhile, kept in the motion's record).
        """
        if len(args) == 3:
            q_hold, pos_start, pos_goal = args
        elif len(args) == 2:
            pos_start, pos_goal = args
        else:
            raise TypeError('plan_gripper(pos_start, pos_goal) or (q_hold, pos_start, pos_goal)')
        g = self.cfg.gripper
        if g is None:
            raise NotSupportedError(f'{self.cfg.name} has no gripper')
        g0 = float(pos_start)
        g1 = float(pos_goal)
        if not (math.isfinite(g0) and math.isfinite(g1)):
            raise ActValueError(f'gripper positions must be finite (got {g0}, {g1})')
        lo, hi = min(g.closed, g.open), max(g.closed, g.open)
        if g1 < lo - 1e-9 or g1 > hi + 1e-9:
            raise ActValueError(f'gripper target {g1 * MM:.4g} mm is outside its range '
                                f'{lo * MM:.4g} .. {hi * MM:.4g} mm')
        qh = None if q_hold is None else np.asarray(q_hold, dtype=float).copy()
        path = GripperPath(g0, g1)
        d = abs(g1 - g0)
        if d < 1e-12:
            prof = trajectory.plan_position(0.0, 0.0, 1.0, 1.0, 1.0)
            return Motion('gripper', TimeLaw(prof), path, 0.0, (1.0, 1.0, 1.0), qh, qh,
                          gripper_start=g0, gripper_end=g1, info={'null': True})
        vmax = g.max_speed
        amax = vmax / GRIPPER_ACCEL_TIME
        jmax = amax / GRIPPER_JERK_TIME
        V, A, J = vmax / d, amax / d, jmax / d
        prof = trajectory.plan_position(0.0, 1.0, V, A, J)
        return Motion('gripper', TimeLaw(prof), path, prof.duration, (V, A, J), qh, qh,
                      gripper_start=g0, gripper_end=g1)

    # ---- Cartesian

    def _cart_limits(self, settings):
        ratio = _check_ratio(settings.cart_speed_ratio, 'Cartesian', 'setSpeedCartesian')
        tau = _check_accel_time(settings.cart_accel_time, settings.cart_min_accel_time,
                                'Cartesian', 'setAccelTimeCartesian')
        vt, vr = (float(x) for x in settings.cart_max_speed)
        jt, jr = (float(x) for x in settings.cart_max_jerk)
        for name, x in (('translation speed', vt), ('rotation speed', vr),
                        ('translation jerk', jt), ('rotation jerk', jr)):
            if not math.isfinite(x) or x <= 0.0:
                raise ActValueError(f'Cartesian max {name} must be > 0 (got {x})')
        return vt * ratio, vr * ratio, tau, jt, jr

    def _goal_rotation(self, q_goal_ik, R0, settings):
        """The orientation the path ends in (what the robot can keep of the target)."""
        if self.mode in ('position', 'xy'):
            return R0
        return self._tcp(q_goal_ik, settings)[:3, :3]

    def plan_linear(self, q_start, tcp_goal, settings: MotionSettings, elbow=None,
                    struct_flag: int = 0) -> Motion:
        """The control point on a straight line to ``tcp_goal`` (robot frame), orientation by
        slerp; joint path by IK tracking.

        :param elbow: 7-axis target swivel angle (rad) or ``None`` (keep the current one).
        :param struct_flag: requested posture (0 = nearest); a linear move cannot change it.
        """
        if self.kin is None or not self.kin.supports_cartesian_motion('linear'):
            raise NotSupportedError(
                f'moveLinearCartesian is not available on {self.cfg.name} (contract sec. 6)')
        q0 = _check_vector('start joints', q_start, self.n)
        Tg = _check_pose('linear target', tcp_goal)
        self._check_elbow(elbow)
        return self._plan_cartesian('linear', q0, None, Tg, settings, elbow, struct_flag)

    def plan_circular(self, q_start, tcp_via, tcp_goal, settings: MotionSettings, elbow=None,
                      struct_flag: int = 0) -> Motion:
        """The control point on the circle through start, ``tcp_via`` and ``tcp_goal``,
        from the start through the via point to the target (the via point's orientation is
        not used); orientation by slerp from start to target."""
        if self.kin is None or not self.kin.supports_cartesian_motion('circular'):
            raise NotSupportedError(
                f'moveCircularCartesian is not available on {self.cfg.name} (contract sec. 6)')
        q0 = _check_vector('start joints', q_start, self.n)
        Tv = _check_pose('circular via point', tcp_via)
        Tg = _check_pose('circular target', tcp_goal)
        self._check_elbow(elbow)
        return self._plan_cartesian('circular', q0, Tv, Tg, settings, elbow, struct_flag)

    def _check_elbow(self, elbow):
        if elbow is not None and not math.isfinite(float(elbow)):
            raise ActValueError(f'elbow angle must be finite (got {elbow})')

    def _plan_cartesian(self, kind, q0, Tv, Tg, settings, elbow, struct_flag) -> Motion:
        kin = self.kin
        limits = np.asarray(settings.joint_soft_limits, dtype=float)
        vt, vr, tau, jt, jr = self._cart_limits(settings)
        # identity frames as None: Kinematics then skips the transforms (cheaper per call)
        rib = _none_if_identity(settings.robot_in_base)
        tif = _none_if_identity(settings.tcp_in_flange)
        arm_frame = self.mode == 'xy'
        if arm_frame:
            # the 2-axis robot moves in its arm frame (J1 = X, J2 = Y, contract sec. 6): the
            # targets are arm-frame poses, z and rotations ignored (the start's are kept)
            rib = tif = None
        T0 = kin.tcp_in_robot(q0, rib, tif)
        Tg = Tg.copy()
        if arm_frame:
            Tv = None if Tv is None else self._same_z(Tv, T0)
            Tg = self._same_z(Tg, T0)
        elbow_kw = {} if (elbow is None or self.cfg.axis_num != 7) else {'elbow': float(elbow)}
        posture_bits = int(struct_flag) & ~ELBOW_FREE_FLAG
        goal_flag = posture_bits | (ELBOW_FREE_FLAG if (self.cfg.axis_num == 7 and elbow is None)
                                    else 0)
        try:
            goal = kin.ik(Tg, q0, struct_flag=goal_flag, robot_in_base=rib,
                          tcp_in_flange=tif, limits=limits, **elbow_kw)
        except UnreachableError as exc:
            raise UnreachableError(f'{kind} target {_fmt_mm(Tg[:3, 3])} is unreachable: '
                                   f'{exc.message}', exc.position_miss_m,
                                   exc.rotation_miss_rad, 1.0) from None
        except JointLimitError as exc:
            raise JointLimitError(exc.joint, exc.value, exc.lower, exc.upper, exc.unit,
                                  where=f'for the {kind} target {_fmt_mm(Tg[:3, 3])}') from None
        R0 = T0[:3, :3]
        R1 = self._goal_rotation(goal.q, R0, settings)
        p1 = kin.tcp_in_robot(goal.q, rib, tif)[:3, 3] if self.mode == 'xy' else Tg[:3, 3]
        if kind == 'linear':
            cp = LinePath(T0[:3, 3], R0, p1, R1)
        else:
            cp = ArcPath(T0[:3, 3], Tv[:3, 3], p1, R0, R1)
        L, phi = cp.length_m, cp.angle_rad
        if self.mode in ('position', 'xy'):
            phi = 0.0
        tcp_goal_path = geometry.transform(R1, p1)
        if L < 1e-9 and phi < 1e-9:
            return self._null_motion(kind, q0, T0, JointLine(q0, q0))
        if not arm_frame or (_none_if_identity(settings.robot_in_base) is None
                             and _none_if_identity(settings.tcp_in_flange) is None):
            # the box is in the robot frame: checkable on an arm-frame path only when the
            # frames coincide
            self._cart_box_check(cp, kind, settings)

        # ---- sample and solve the joint path
        segs = int(max(MIN_SEGMENTS, math.ceil(L / SAMPLE_STEP_M),
                       math.ceil(phi / SAMPLE_STEP_RAD)))
        if segs > MAX_SEGMENTS:
            segs = MAX_SEGMENTS
        us = np.linspace(0.0, 1.0, segs + 1)
        e0 = kin.elbow_angle(q0) if self.cfg.axis_num == 7 else 0.0
        e_track = None
        de = 0.0
        if self.cfg.axis_num == 7 and elbow is not None:
            de = math.remainder(float(elbow) - e0, 2.0 * math.pi)
        corr = _Corrector(kin, cp, self.mode, rib, tif)
        Q = np.empty((segs + 1, self.n))
        Q[0] = q0
        prev = prev2 = prev3 = q0
        use_tracker = not (self.cfg.axis_num == 7 and elbow is not None)
        for i in range(0, segs + 1):
            u = float(us[i])
            where = _Where(kind, u, cp)   # formatted only when a check fails
            if i == 0:
                q, J = q0, corr.error_and_jacobian(q0, 0.0)[1]
            else:
                # quadratic extrapolation of the previous samples: a close seed
                seed = 3.0 * (prev - prev2) + prev3 if i >= 3 else 2.0 * prev - prev2
                q = J = None
                if use_tracker:
                    # the end sample is solved exactly: it is the motion's target
                    q, J = (corr.track(seed, u) if i < segs else
                            corr.track(seed, u, accept_step=1e-9, accept_err=TRACK_TOL))
                if q is None:
                    # the Kinematics' own local solver decides (swivel given, or no
                    # convergence: it reports unreachable / limits with its reasons)
                    if self.cfg.axis_num == 7 and elbow is not None:
                        e_track = e0 + u * de
                    try:
                        res = kin.ik_track(cp.pose(u), seed, elbow=e_track, robot_in_base=rib,
                                           tcp_in_flange=tif, limits=limits)
                    except UnreachableError as exc:
                        raise UnreachableError(f'{where} is unreachable: {exc.message}',
                                               exc.position_miss_m, exc.rotation_miss_rad,
                                               u) from None
                    except JointLimitError as exc:
                        raise JointLimitError(exc.joint, exc.value, exc.lower, exc.upper,
                                              exc.unit, where=str(where)) from None
                    q = np.asarray(res.q, dtype=float)
                    J = corr.error_and_jacobian(q, u)[1]
                self._joint_limit_check(q, limits, where)
                self._branch_check(prev, q, where)
            self._singularity_check(J, kind, where)
            Q[i] = q
            prev3, prev2, prev = prev2, prev, q
        # a requested posture must be the one the path arrives in (a path cannot change it)
        if posture_bits:
            have = int(kin.posture(Q[-1]))
            for pair in (0x03, 0x0C, 0x30):
                want = posture_bits & pair
                if want and want != pair and not (have & want):
                    raise ActValueError(
                        f'{kind} move: the requested posture (struct_flag 0x{struct_flag:x}) '
                        f'differs from the one the path arrives in (0x{have:x}); a Cartesian '
                        'path cannot change posture (use movePTP)')

        h = 1.0 / segs
        dq0 = (-3.0 * Q[0] + 4.0 * Q[1] - Q[2]) / (2.0 * h)
        dq1 = (3.0 * Q[-1] - 4.0 * Q[-2] + Q[-3]) / (2.0 * h)
        spline = JointSpline(Q, dq0, dq1)
        # how far the spline alone strays from the path between samples (at the segment
        # midpoints); the executor's correction step removes it, this bounds what it starts from
        spline_err = 0.0
        for i in range(segs):
            um = (i + 0.5) * h
            Tm = kin.tcp_in_robot(spline.eval(um)[0], rib, tif)
            spline_err = max(spline_err, float(np.linalg.norm(Tm[:3, 3] - cp.position(um))))
        if spline_err > SPLINE_TOL_M:
            raise ActValueError(
                f'{kind} move: the joint path cannot follow the Cartesian path closely enough '
                f'between samples ({spline_err * MM:.3g} mm > {SPLINE_TOL_M * MM:.3g} mm; '
                'the path passes too near a singularity or a joint limit); choose another '
                'path or use movePTP')

        # ---- time law on u: Cartesian limits, then uniform slowdown for the joints
        cand_v, cand_a, cand_j = [], [], []
        if L > 1e-9:
            cand_v.append(vt / L)
            cand_a.append(vt / tau / L)
            cand_j.append(jt / L)
        if phi > 1e-9:
            cand_v.append(vr / phi)
            cand_a.append(vr / tau / phi)
            cand_j.append(jr / phi)
        V, A, Jk = min(cand_v), min(cand_a), min(cand_j)
        V0, A0, J0 = V, A, Jk
        prof = trajectory.plan_position(0.0, 1.0, V, A, Jk)
        peaks = self._joint_peaks(spline, prof, Jk, settings)
        first_peaks = peaks
        m = 1.0 + SLOWDOWN_MARGIN
        # lower only the u limit whose joint quantity is too high, re-plan, re-check
        for it in range(SLOWDOWN_ITERS):
            rv, ra, rj = (x * m for x in peaks)
            if max(rv, ra, rj) <= 1.0:
                break
            # the other terms of each joint quantity do not shrink with its own u limit:
            # after the first re-plan, overshoot (power 2) so it settles in few re-plans
            k = 1.0 if it == 0 else 2.0
            V = V / rv ** k if rv > 1.0 else V
            A = A / ra ** k if ra > 1.0 else A
            Jk = Jk / rj ** k if rj > 1.0 else Jk
            prof = trajectory.plan_position(0.0, 1.0, V, A, Jk)
            peaks = self._joint_peaks(spline, prof, Jk, settings)
        rv, ra, rj = (x * m for x in peaks)
        if max(rv, ra, rj) > 1.0:
            # not settled: a uniform time scaling of the last law is exact in one step
            c = min(1.0 / rv if rv > 0 else 1.0, 1.0 / math.sqrt(ra) if ra > 0 else 1.0,
                    1.0 / rj ** (1.0 / 3.0) if rj > 0 else 1.0, 1.0)
            V, A, Jk = V * c, A * c * c, Jk * c ** 3
            prof = trajectory.plan_position(0.0, 1.0, V, A, Jk)
            peaks = (peaks[0] * c, peaks[1] * c * c, peaks[2] * c ** 3)
        slowdown = (V / V0, A / A0, Jk / J0)
        corrector = corr
        return Motion(kind, TimeLaw(prof), spline, prof.duration, (V, A, Jk), q0.copy(),
                      Q[-1].copy(), T0, tcp_goal_path, cart_path=cp, corrector=corrector,
                      joint_limits=settings.joint_limits(),
                      info={'segments': segs, 'spline_error_m': spline_err,
                            'slowdown': min(slowdown), 'slowdown_vaj': slowdown,
                            'joint_peaks_cartesian': first_peaks, 'joint_peaks': peaks,
                            'length_m': L, 'angle_rad': phi,
                            'cart_limits': (vt, vr, tau, jt, jr)})

    @staticmethod
    def _same_z(T, T0):
        """``T`` with the z and the rotation of ``T0`` (2-axis robots, arm frame)."""
        out = T.copy()
        out[2, 3] = T0[2, 3]
        out[:3, :3] = T0[:3, :3]
        return out

    def _cart_box_check(self, cp, kind, settings):
        box = np.asarray(settings.cart_soft_limits, dtype=float)
        lo, hi = cp.position_extrema()
        for k, axis in enumerate('xyz'):
            if lo[k] < box[k, 0] - 1e-9 or hi[k] > box[k, 1] + 1e-9:
                # the first place on the path that leaves the box
                us = np.linspace(0.0, 1.0, 2001)
                frac = next((u for u in us if not (box[k, 0] - 1e-9 <= cp.position(u)[k]
                                                  <= box[k, 1] + 1e-9)), 1.0)
                p = cp.position(frac)
                raise CartesianLimitError(
                    axis, p[k] * MM, box[k, 0] * MM, box[k, 1] * MM,
                    where=f'{kind} path at {frac * 100:.1f} % {_fmt_mm(p)}')

    def _branch_check(self, q_prev, q, where):
        for j, (s, unit) in enumerate(self.units):
            lim = BRANCH_JUMP_RAD if unit == 'deg' else BRANCH_JUMP_M
            d = abs(q[j] - q_prev[j])
            if d > lim:
                raise ActValueError(
                    f'{where}: joint {self.cfg.joint_names[j]} jumps by {d * s:.4g} {unit} '
                    f'between neighbouring path samples (posture branch change or wrist flip; '
                    f'limit {lim * s:.4g} {unit}); split the move or use movePTP')

    def _singularity_check(self, J, kind, where):
        sig = np.linalg.svd(J, compute_uv=False)
        smin = float(sig[min(J.shape[0], self.n) - 1])
        if smin < self.singular_sigma_min:
            raise SingularityError(
                f'{where} passes too near a singularity (smallest singular value of the '
                f'Jacobian {smin:.3g} < {self.singular_sigma_min:.3g}); choose another path '
                'or use movePTP')

    def _joint_peaks(self, spline, prof, Jk, settings):
        return joint_peaks(spline, prof, Jk, settings.joint_limits())
