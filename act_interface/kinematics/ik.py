"""Inverse kinematics on the kind's task: closed forms, Levenberg-Marquardt polish and search.

Closed-form solvers (:mod:`act_interface.kinematics.analytic`, their candidates in
:mod:`act_interface.kinematics.candidates`) give every branch; a damped least-squares
(Levenberg-Marquardt) solver on the kept residual (:mod:`act_interface.kinematics.tasks`)
polishes them, handles control point offsets that the closed forms do not cover, and is the
fallback for other geometries.  Branch selection: the requested posture bits, inside the joint
limits (:class:`~act_interface.motion.JointLimits`), nearest the current joints in time.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from act_interface import geometry as geo
from act_interface.errors import ActValueError, NotSupportedError, UnreachableError
from act_interface.geometry import FloatArray, VectorLike
from act_interface.kinematics import candidates, lapack
from act_interface.kinematics.decomposed import DecomposedSolver
from act_interface.kinematics.model import ArmModel
from act_interface.kinematics.posture import Postures, posture_mask
from act_interface.kinematics.selection import LIMIT_TOL, Selected, Selector
from act_interface.kinematics.swivel import newton_pose_swivel
from act_interface.kinematics.tasks import Task
from act_interface.motion import JointLimits
from act_interface.robot.kinds import ELBOW_FREE, KindSpec
from act_interface.units import REVOLUTE, Units

__all__ = ['IkResult', 'IkSolver', 'POS_TOL', 'ROT_TOL']

TWO_PI = 2.0 * math.pi
# Tolerances of a solution: the kept components are met far below the 1e-6 mm / 1e-6 deg
# the contract asks for.
POS_TOL = 1e-10      # m
ROT_TOL = 1e-10      # rad
#: damped Newton of the search: plain steps once the error is below this (m | rad, quadratic
#: convergence from there), and a start given up when still above ABORT_ERROR after
#: ABORT_AFTER steps (from there quadratic convergence would be done in 3 or 4)
UNDAMPED_BELOW = 0.05
ABORT_AFTER = 12
ABORT_ERROR = 1e-3
#: starts after the branch seeds: the current joints, home, mid-range, then random ones (45);
#: a start given up early is cheap, so more of them buy back the success the give-up rule
#: costs (xArm6, 10,000 poses: 99.86 % with 24, 99.99 % with 48 at the same mean time)
RANDOM_RESTARTS = 48
_EYE3 = np.eye(3)
_EYE4 = np.eye(4)
_EYE4.setflags(write=False)     # the robot frame of calls without one: shared, never written


@dataclass
class IkResult:
    """An IK solution (SI)."""

    q: np.ndarray
    position_error_m: float
    rotation_error_rad: float
    struct_flag: int
    elbow: float


@dataclass
class IkTarget:
    """One IK problem: the target in the base frame and what the solution must meet.

    :ivar T_c: control point target, robot frame. :ivar T_t: the same in the base frame.
    :ivar T_ft: the flange target, base frame. :ivar T_rb: robot_in_base (4x4).
    :ivar T_tf: tcp_in_flange (``None``: identity). :ivar want / mask: requested posture bits
        and the pairs they select. :ivar free: the 7-axis swivel is free.
    """

    T_c: np.ndarray
    T_t: np.ndarray
    T_ft: np.ndarray
    T_rb: np.ndarray
    T_tf: np.ndarray | None
    q_cur: np.ndarray
    lim: JointLimits
    want: int = 0
    mask: int = 0
    elbow: float | None = 0.0
    free: bool = False


def _as_pose(T, name: str, rotation_used: bool = True) -> np.ndarray:
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise ActValueError(f'{name} must be a finite 4x4 homogeneous transform')
    r0, r1, r2, r3 = T.tolist()
    # one sum is finite when every entry is (else the exact check: huge entries overflow it)
    if not math.isfinite(sum(r0) + sum(r1) + sum(r2) + sum(r3)) and \
            not np.all(np.isfinite(T)):
        raise ActValueError(f'{name} must be a finite 4x4 homogeneous transform')
    if rotation_used:
        err = _orthonormal_error(r0, r1, r2)
        if err > 1e-6:
            raise ActValueError(f'{name}: the rotation part is not orthonormal (deviation '
                                f'{err:.3g} > 1e-6)')
    return T


def _orthonormal_error(r0, r1, r2) -> float:
    """Largest entry of ``|R^T R - I|`` and ``|det R - 1|`` from the rows of R."""
    a0, a1, a2 = r0[0], r1[0], r2[0]     # columns
    b0, b1, b2 = r0[1], r1[1], r2[1]
    c0, c1, c2 = r0[2], r1[2], r2[2]
    det = (a0 * (b1 * c2 - b2 * c1) - b0 * (a1 * c2 - a2 * c1) + c0 * (a1 * b2 - a2 * b1))
    err = max(abs(a0 * a0 + a1 * a1 + a2 * a2 - 1.0), abs(b0 * b0 + b1 * b1 + b2 * b2 - 1.0),
              abs(c0 * c0 + c1 * c1 + c2 * c2 - 1.0), abs(a0 * b0 + a1 * b1 + a2 * b2),
              abs(a0 * c0 + a1 * c1 + a2 * c2), abs(b0 * c0 + b1 * c1 + b2 * c2),
              abs(det - 1.0))
    return err if math.isfinite(err) else math.inf


class IkSolver:
    """IK of one arm on its task (see the module docstring)."""

    def __init__(self, model: ArmModel, spec: KindSpec, task: Task | None, postures: Postures,
                 units: Units, seeder: DecomposedSolver | None = None) -> None:
        cfg = model.cfg
        self.cfg = cfg
        self.n = model.n
        self.model = model
        self.spec = spec
        self.task = task
        self.postures = postures
        self.analytic = postures.analytic
        self.units = units
        #: closed form of a nearby arm whose branches seed the numerical search (or None)
        self.seeder = seeder
        self.revolute = np.array([k == REVOLUTE for k in cfg.joint_kinds])
        self._vmax = cfg.max_speeds
        self.selector = Selector(self.revolute, cfg.max_speeds, postures.posture)
        # struct_flag -> (want, swivel free, mask), validated once
        self._flags: dict[int, tuple[int, bool, int]] = {}
        kinds = cfg.joint_kinds
        self.soft_limits = JointLimits(cfg.joint_soft_limits, cfg.joint_names,
                                       units.joint_scales(kinds), units.joint_unit_names(kinds))
        if spec.kind == 'cartesian':
            g = model.geometry
            self._cart_A = g.axis.T.copy()          # flange = F0 + A q
            self._cart_F0 = g.F0.copy()

    def limits_of(self, limits: JointLimits | npt.ArrayLike | None) -> JointLimits:
        """The joint limits of a call: the config's soft limits or an (n, 2) array."""
        if limits is None:
            return self.soft_limits
        if isinstance(limits, JointLimits):
            return limits
        return self.soft_limits.with_array(limits)

    # ------------------------------------------------------------------ kept residual
    def residual(self, q: VectorLike, T_t: FloatArray, T_tf: FloatArray | None,
                 T_rb: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Kept residual ``e`` (target - current) and its Jacobian, base frame."""
        T, Jv, Jw = self.model.control_point(q, T_tf)
        assert self.task is not None            # the 1-axis robot has no Cartesian target
        return self.task.residual(T, T_t, Jv, Jw, T_rb)

    def miss(self, q: VectorLike, T_t: FloatArray, T_tf: FloatArray | None,
             T_rb: FloatArray) -> tuple[float, float]:
        """Kept (position, rotation) error of ``q`` against a base-frame target."""
        assert self.task is not None            # the 1-axis robot has no Cartesian target
        return self.task.miss(self.model.tcp_in_base(q, T_tf), T_t, T_rb)

    def meets(self, q: VectorLike, T_t: FloatArray, T_tf: FloatArray | None,
              T_rb: FloatArray) -> bool:
        pe, re = self.miss(q, T_t, T_tf, T_rb)
        return pe <= POS_TOL and re <= ROT_TOL

    def kept_error(self, q: VectorLike, tcp_in_robot: FloatArray,
                   robot_in_base: FloatArray | None = None,
                   tcp_in_flange: FloatArray | None = None) -> tuple[float, float]:
        """(position_error_m, rotation_error_rad) of the components the kind keeps."""
        if robot_in_base is None:
            return self.miss(q, np.asarray(tcp_in_robot, dtype=float), tcp_in_flange, _EYE4)
        return self.miss(q, robot_in_base @ tcp_in_robot, tcp_in_flange, robot_in_base)

    def lm(self, q0: VectorLike, T_t: FloatArray, T_tf: FloatArray | None, T_rb: FloatArray,
           lim: JointLimits | None, iters: int = 60,
           clip: bool = True) -> tuple[FloatArray, float]:
        """Levenberg-Marquardt on the kept residual; returns (q, |e|)."""
        q = np.array(q0, dtype=float)
        bounds = lim if clip else None
        if bounds is not None:
            q = np.clip(q, bounds.lower, bounds.upper)
        e, J = self.residual(q, T_t, T_tf, T_rb)
        err = float(e @ e)
        lam = 1e-6
        eye = np.eye(self.n)
        for _ in range(iters):
            # |e| < 3e-12: well inside POS_TOL / ROT_TOL; below it float noise of the FK
            # rejects every step and only grows the damping
            if err < 1e-23:
                break
            g = J.T @ e
            H = J.T @ J
            while True:
                dq = lapack.solve(H + lam * (eye + np.diag(np.diag(H))), g)
                qn = q + dq
                if bounds is not None:
                    qn = np.clip(qn, bounds.lower, bounds.upper)
                en, Jn = self.residual(qn, T_t, T_tf, T_rb)
                errn = float(en @ en)
                if errn < err:
                    q, e, J, err = qn, en, Jn, errn
                    lam = max(lam / 10.0, 1e-12)
                    break
                lam *= 10.0
                if lam > 1e6:
                    return q, math.sqrt(err)
        return q, math.sqrt(err)

    # ------------------------------------------------------------------ branch selection
    def wrap_into(self, C: np.ndarray, q_ref: np.ndarray, lim: JointLimits) -> np.ndarray:
        """Shift revolute joints by 2 pi k: nearest ``q_ref``, moved into the limits if a turn
        does it (ranges of up to 4 pi)."""
        if not self.revolute.any():
            return C
        rev = self.revolute
        Q = C + rev * (TWO_PI * np.round((q_ref - C) / TWO_PI))
        lo, hi = lim.lower, lim.upper
        down = rev & (Q > hi) & (Q - TWO_PI >= lo)
        Q = np.where(down, Q - TWO_PI, Q)
        up = rev & (Q < lo) & (Q + TWO_PI <= hi)
        return np.where(up, Q + TWO_PI, Q)

    def distance(self, C: FloatArray, q_ref: FloatArray) -> FloatArray:
        """Time-like distance: max |dq| / v_max (the PTP duration), Euclidean as tie-break."""
        r = np.abs(C - q_ref) / self._vmax
        return r.max(axis=-1) + 1e-3 * r.sum(axis=-1)

    def select(self, cands: Sequence[VectorLike], q_ref: VectorLike, lim: JointLimits,
               want: int, mask: int) -> Selected:
        """Best candidate: in the branch, inside the limits, nearest q_ref (see
        :meth:`~act_interface.kinematics.selection.Selector.select`).

        :returns: (q, None) or (None, (q_best_outside, violation)) when the branch has
            solutions only outside the limits, or (None, None) when there are none.
        """
        return self.selector.select(cands, q_ref, lim, want, mask)

    def _inside(self, q, lim: JointLimits) -> bool:
        return lim.violation(q).max() <= LIMIT_TOL

    # ------------------------------------------------------------------ errors, results
    def unreachable(self, pos_miss: float, rot_miss: float,
                    what: str) -> UnreachableError:
        L = self.units.length
        A = self.units.angle
        msg = (f'{self.cfg.name}: the target is out of reach{what}: the best solution misses '
               f'the position by {pos_miss * L:.4g} {self.units.length_name}')
        if rot_miss and rot_miss > ROT_TOL:
            msg += f' and the orientation by {rot_miss * A:.4g} {self.units.angle_name}'
        return UnreachableError(msg, position_miss_m=pos_miss, rotation_miss_rad=rot_miss)

    def result(self, q: FloatArray, T_c: FloatArray, T_rb: FloatArray | None,
               T_tf: FloatArray | None,
               errors: tuple[float, float] | None = None) -> IkResult:
        """The :class:`IkResult` of ``q`` (``errors``: its kept errors when just measured)."""
        pe, re = self.kept_error(q, T_c, T_rb, T_tf) if errors is None else errors
        return IkResult(q=q, position_error_m=pe, rotation_error_rad=re,
                        struct_flag=self.postures.posture(q),
                        elbow=self.postures.elbow_angle(q))

    # ------------------------------------------------------------------ inverse kinematics
    def _no_cartesian(self):
        if self.task is None:
            raise NotSupportedError(f'{self.cfg.name}: a 1-axis robot has no Cartesian motion '
                                    '(use movePTPJointAbs / movePTPJointRel)')

    def target(self, tcp_in_robot: npt.ArrayLike, q_current: npt.ArrayLike, struct_flag: int,
               elbow: float | None, robot_in_base: npt.ArrayLike | None,
               tcp_in_flange: npt.ArrayLike | None,
               limits: JointLimits | npt.ArrayLike | None) -> IkTarget:
        """Validate the arguments of :meth:`ik` into an :class:`IkTarget`."""
        T_c = _as_pose(tcp_in_robot, 'tcp_in_robot', self.spec.keeps_rotation)
        if robot_in_base is None:
            T_rb, T_t = _EYE4, T_c                         # control point target, base frame
        else:
            T_rb = _as_pose(robot_in_base, 'robot_in_base')
            T_t = T_rb @ T_c
        T_tf = None if tcp_in_flange is None else _as_pose(tcp_in_flange, 'tcp_in_flange')
        q_cur = np.asarray(q_current, dtype=float)
        if q_cur.shape != (self.n,) or (not math.isfinite(float(q_cur.sum()))
                                         and not np.all(np.isfinite(q_cur))):
            raise ActValueError(f'q_current must be {self.n} finite joint values')
        lim = self.limits_of(limits)
        want, free, mask = self._flag(struct_flag)
        if elbow is None:
            free = self.spec.swivel            # no swivel given: free (as bit 0x40)
        elif self.spec.swivel and not free and not math.isfinite(float(elbow)):
            raise ActValueError(f'elbow angle must be finite (got {elbow})')
        T_ft = T_t @ geo.inv_transform(T_tf) if T_tf is not None else T_t  # flange target
        return IkTarget(T_c, T_t, T_ft, T_rb, T_tf, q_cur, lim, want, mask, elbow, free)

    def _flag(self, struct_flag) -> tuple[int, bool, int]:
        """``(want, swivel free, mask)`` of a struct_flag (checked by
        :meth:`Postures.check_flag` the first time an int is seen)."""
        hit = self._flags.get(struct_flag) if type(struct_flag) is int else None
        if hit is None:
            want, free = self.postures.check_flag(struct_flag)
            hit = (want, free, posture_mask(want))
            if type(struct_flag) is int:
                self._flags[struct_flag] = hit
        return hit

    def ik(self, tcp_in_robot: npt.ArrayLike, q_current: npt.ArrayLike, struct_flag: int = 0,
           elbow: float | None = 0.0, robot_in_base: npt.ArrayLike | None = None,
           tcp_in_flange: npt.ArrayLike | None = None,
           limits: JointLimits | npt.ArrayLike | None = None) -> IkResult:
        """Joint values reaching ``tcp_in_robot`` with the kind's kept components (see
        :meth:`act_interface.kinematics.Kinematics.ik`)."""
        self._no_cartesian()
        pb = self.target(tcp_in_robot, q_current, struct_flag, elbow, robot_in_base,
                         tcp_in_flange, limits)
        if self.spec.kind == 'cartesian':
            return self._ik_cartesian(pb)
        cands: Sequence[VectorLike]
        cands, miss = candidates.closed_form(self, pb)
        numeric = self.analytic is None or candidates.needs_numeric(self, pb)
        if numeric and cands:
            # The closed form solved a nearby problem (offsets it does not cover): polish
            # every candidate, and the current joints, on the kept residual, then select.
            seeds = list(self.wrap_into(np.array(cands), pb.q_cur, pb.lim)) + [pb.q_cur]
            cands = [self.lm(c, pb.T_t, pb.T_tf, pb.T_rb, pb.lim)[0] for c in seeds]
            cands = [c for c in cands if self.meets(c, pb.T_t, pb.T_tf, pb.T_rb)]
        q, outside = self.select(cands, pb.q_cur, pb.lim, pb.want, pb.mask)
        errors = None
        if q is not None and not numeric:
            errors = self.miss(q, pb.T_t, pb.T_tf, pb.T_rb)
            if errors[0] > POS_TOL or errors[1] > ROT_TOL:
                q, errors = self._polish(q, pb), None
                if q is not None and pb.mask and \
                        self.postures.posture(q) & pb.mask != pb.want:
                    q = None         # the polish left the branch
            numeric = q is None      # the closed form disagrees with the model: search
        if q is None and outside is None and getattr(self.analytic, 'deviation', 0.0) > 0.0 \
                and hasattr(self.analytic, 'solve6'):
            # a chain snapped from rounded values: a pose near the border of the snapped
            # chain's reach is a least-squares one there; its answers seed the search
            numeric = True
        if q is None and numeric:
            q, errors = self._numeric_search(pb), None
        if q is None:
            raise self._failure(pb, cands, miss, outside)
        return self.result(q, pb.T_c, pb.T_rb, pb.T_tf, errors)

    def _failure(self, pb: IkTarget, cands, miss, outside) -> Exception:
        """The error of an IK without solution: limits, branch, or out of reach."""
        if outside is not None:
            where = ('solution for the target' +
                     (f' in posture 0x{pb.want:02x}' if pb.mask else ''))
            return pb.lim.worst_error(outside[0], where)
        if cands or miss == 0.0:
            what = f' in the requested posture 0x{pb.want:02x}' if pb.mask else ''
            return UnreachableError(
                f'{self.cfg.name}: no solution{what} reaches the target inside the joint '
                'limits' + ('' if not pb.mask else '; other postures may (struct_flag 0 = '
                            'nearest)'), position_miss_m=0.0, rotation_miss_rad=0.0)
        if math.isfinite(miss) and miss > 0.0:
            # geometric miss of the closed form: how far the wrist point (SCARA: the
            # flange axis) lies outside the reachable shell
            return self.unreachable(miss, 0.0, '')
        qb, _ = self.lm(pb.q_cur, pb.T_t, pb.T_tf, pb.T_rb, pb.lim)  # best effort in limits
        pe, re = self.kept_error(qb, pb.T_c, pb.T_rb, pb.T_tf)
        return self.unreachable(pe, re, '')

    def _polish(self, q, pb: IkTarget):
        """Newton polish of an analytic candidate (needed with offsets the closed form skips,
        and on a chain snapped from rounded URDF values: there with the swivel kept too)."""
        if self.meets(q, pb.T_t, pb.T_tf, pb.T_rb):
            return q
        if self.spec.swivel and not pb.free:
            qn = self._newton_swivel(q, pb)
            if qn is not None and self._inside(qn, pb.lim):
                return qn
        qn, _ = self.lm(q, pb.T_t, pb.T_tf, pb.T_rb, pb.lim)
        if self.meets(qn, pb.T_t, pb.T_tf, pb.T_rb) and self._inside(qn, pb.lim):
            return qn
        return None

    def _newton_swivel(self, q, pb: IkTarget, steps=8):
        """Newton on the pose and the swivel together (7 x 7); ``None`` if not converged."""
        assert pb.elbow is not None             # called with the swivel given
        return newton_pose_swivel(self.model, pb.T_ft, float(pb.elbow), q, steps,
                                  max_step=math.inf)

    def _corrected_seed(self, seeder, s, pb: IkTarget):
        """One fixed-point step on a seed of the approximate arm: solve it again for the
        target moved by the two arms' difference at the seed (``T inv(F_real) F_approx``),
        keep the branch nearest the seed (closer seeds, fewer Newton steps; figures in
        docs/kinematics.md)."""
        try:
            F_real = self.model.flange_in_base(s)
            T2 = pb.T_ft @ geo.inv_transform(F_real) @ seeder.tip_pose(s)
            C, _ = seeder.solve6(T2, s, least_squares=True)
        except (AttributeError, ValueError):
            return s
        best, best_d = s, 0.5
        for c in C:
            d = max(abs(math.remainder(a - b, TWO_PI)) for a, b in zip(c, s))
            if d < best_d:
                best, best_d = c, d
        return np.asarray(best, dtype=float)

    def _numeric_search(self, pb: IkTarget, restarts: int = RANDOM_RESTARTS):
        """Damped Newton from the seeder's branches (nearest first), the current joints, home,
        mid-range and random seeds: the first solution in the branch and inside the limits."""
        rng = np.random.default_rng(12345)
        lim = pb.lim

        def good(q):      # (Newton's answers meet the target: it stops only then)
            return (self._inside(q, lim)
                    and (not pb.mask or self.postures.posture(q) & pb.mask == pb.want))

        seeds = []
        seeder = self.seeder
        if seeder is None and isinstance(self.analytic, DecomposedSolver) and \
                self.analytic.deviation > 0.0:
            seeder = self.analytic
        if seeder is not None:
            # the approximate arm's branches (and least-squares answers), nearest first
            approx, _ = seeder.solve6(pb.T_ft, pb.q_cur, least_squares=True)
            if approx:
                A = self.wrap_into(np.array(approx), pb.q_cur, lim)
                seeds = list(A[np.argsort(self.distance(A, pb.q_cur))])
        seeds += [pb.q_cur, self.cfg.home, lim.array.mean(axis=1)]
        n_approx = len(seeds) - 3
        ref = pb.q_cur.tolist()
        for i in range(len(seeds) + restarts - 3):
            s = seeds[i] if i < len(seeds) else rng.uniform(lim.lower, lim.upper)
            if i < n_approx:
                s = self._corrected_seed(seeder, s, pb)
            q = self._newton(s, pb.T_t, pb.T_tf, pb.T_rb, steps=20, damped=True)
            if q is None:
                continue
            q = np.array(self.selector.wrap(q.tolist(), ref, lim))
            if good(q):
                return q
        return None

    def _ik_cartesian(self, pb: IkTarget) -> IkResult:
        A, F0 = self._cart_A, self._cart_F0
        T_tf = pb.T_tf
        # The flange never turns: the control point sits at F0's rotation times its offset,
        # whatever rotation the target asks for (rotations are ignored).
        p_f = pb.T_t[:3, 3] - (F0[:3, :3] @ T_tf[:3, 3] if T_tf is not None else 0.0)
        d = p_f - F0[:3, 3]
        if self.n == 3:
            q = np.linalg.solve(A, d)
        else:
            q = np.linalg.lstsq(A[:2], d[:2], rcond=None)[0]
        if not self._inside(q, pb.lim):
            raise pb.lim.worst_error(q, 'solution for the target')
        return self.result(q, geo.inv_transform(pb.T_rb) @ pb.T_t, pb.T_rb, T_tf)

    # ------------------------------------------------------------------ path following
    def ik_track(self, tcp_in_robot: npt.ArrayLike, q_seed: npt.ArrayLike,
                 elbow: float | None = None, robot_in_base: npt.ArrayLike | None = None,
                 tcp_in_flange: npt.ArrayLike | None = None,
                 limits: JointLimits | npt.ArrayLike | None = None) -> IkResult:
        """Local solve from a nearby seed (see :meth:`act_interface.kinematics.Kinematics.
        ik_track`)."""
        if self.task is None:
            raise NotSupportedError(f'{self.cfg.name}: a 1-axis robot has no Cartesian motion')
        T_c = np.asarray(tcp_in_robot, dtype=float)
        T_rb = np.eye(4) if robot_in_base is None else np.asarray(robot_in_base, dtype=float)
        T_tf = None if tcp_in_flange is None else np.asarray(tcp_in_flange, dtype=float)
        lim = self.limits_of(limits)
        q_seed = np.asarray(q_seed, dtype=float)
        if self.spec.swivel and elbow is not None and self.analytic is not None:
            near = getattr(self.analytic, 'solve_near', None)
            if near is not None:     # J7 the parameter: secant steps from the seed's q7
                T_t = T_rb @ T_c
                T_ft = T_t @ geo.inv_transform(T_tf) if T_tf is not None else T_t
                q = near(T_ft, float(elbow), q_seed)
                if q is not None:
                    q = self.wrap_into(q[None, :], q_seed, lim)[0]
                if q is not None and self.meets(q, T_t, T_tf, T_rb) and self._inside(q, lim) \
                        and np.max(np.abs(q - q_seed) / self._vmax) <= 0.5:
                    return self.result(q, T_c, T_rb, T_tf)
            return self.ik(T_c, q_seed, 0, elbow, T_rb, T_tf, lim)
        q = self._newton(q_seed, T_rb @ T_c, T_tf, T_rb)
        if q is None or np.max(np.abs(q - q_seed) / self._vmax) > 0.5:
            flag = ELBOW_FREE if self.spec.swivel else 0
            return self.ik(T_c, q_seed, flag, 0.0, T_rb, T_tf, lim)
        if not self._inside(q, lim):
            raise lim.worst_error(q, 'path point')
        return self.result(q, T_c, T_rb, T_tf)

    def _newton(self, q_seed, T_t, T_tf, T_rb, steps=8, damped=False):
        """A few Newton steps on the kept residual; ``None`` when ``steps`` do not converge.

        :param damped: damped least-squares steps of at most 0.4 rad (seeds far from the
            solution, near singular ones: the least-squares answers of a closed form)."""
        q = q_seed.copy()
        for it in range(steps + 1):
            e, J = self.residual(q, T_t, T_tf, T_rb)
            pe, re = self.task.norms(e)
            if pe <= POS_TOL and re <= ROT_TOL:
                break
            if it == steps or (damped and it >= ABORT_AFTER and max(pe, re) > ABORT_ERROR):
                return None      # the Newton steps did not converge (or will not in time)
            if damped and max(pe, re) > UNDAMPED_BELOW:
                lam = 1e-8 + 1e-2 * (pe * pe + re * re)
                dq = lapack.solve(J.T @ J + lam * np.eye(self.n), J.T @ e)
                big = float(np.abs(dq).max())
                q = q + (dq if big <= 0.4 else dq * (0.4 / big))
                continue
            if J.shape[0] == self.n:
                try:
                    dq = lapack.solve(J, e)
                except lapack.SingularMatrix:
                    dq = np.linalg.lstsq(J, e, rcond=None)[0]
            else:
                dq = np.linalg.lstsq(J, e, rcond=1e-10)[0]
            if damped:
                big = float(np.abs(dq).max())
                if big > 0.4:
                    dq = dq * (0.4 / big)
            q = q + dq
            if np.abs(dq).max() < 1e-6:
                # quadratic convergence: the next error is ~|dq|^2; FK confirms it (cheaper
                # than another Jacobian)
                if self.meets(q, T_t, T_tf, T_rb):
                    break
        return q
