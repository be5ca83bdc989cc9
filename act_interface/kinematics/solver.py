"""Kinematics of the seven robot kinds on Pinocchio: FK, Jacobian, posture, elbow swivel, IK.

SI inside (m, rad); the only ACT units here are in error messages (through
:class:`~act_interface.units.Units`).  Frames (docs/ARCHITECTURE.md, spec section 5):
``tcp_in_robot = inv(robot_in_base) @ flange_in_base(q) @ tcp_in_flange``.

Inverse kinematics follows the contract's per-kind rules (spec section 6, docs/kinematics.md):

========================= ===============================================================
kind                      kept components of the target (the rest is free)
========================= ===============================================================
Cartesian 1 axis          none: Cartesian motion is NG (:class:`NotSupportedError`)
Cartesian 2 axes          x, y of the control point in the arm (base) frame
Cartesian 3 axes          position
SCARA                     position + yaw ``c = atan2(R[1,0], R[0,0])`` (robot frame)
5-axis                    position + direction of the tool X axis ``R[:, 0]``
6-axis                    full pose
7-axis                    full pose + elbow swivel angle (struct_flag 0x40: swivel free)
========================= ===============================================================

Closed-form solvers (:mod:`act_interface.kinematics.analytic`) give every branch; a damped
least-squares (Levenberg-Marquardt) solver on the kept residual polishes them, handles control
point offsets that the closed forms do not cover, and is the fallback for other geometries.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from act_interface import geometry as geo
from act_interface.errors import ActValueError, JointLimitError, NotSupportedError, UnreachableError
from act_interface.kinematics.analytic import (
    Geometry,
    GeometryMismatch,
    PlanarArmSolver,
    ScaraSolver,
    SrsSolver,
    _cross,
    swivel_angle,
)
from act_interface.robot import RobotConfig
from act_interface.units import PRISMATIC, REVOLUTE, Units

TWO_PI = 2.0 * math.pi

# struct_flag bits (spec section 6)
RIGHTY, LEFTY = 0x01, 0x02
ABOVE, BELOW = 0x04, 0x08
NOFLIP, FLIP = 0x10, 0x20
ELBOW_FREE = 0x40
ALL_BITS = 0x7F
PAIRS = ((RIGHTY, LEFTY, 'righty/lefty'), (ABOVE, BELOW, 'elbow above/below'),
         (NOFLIP, FLIP, 'wrist no-flip/flip'))

# Tolerances of a solution: the kept components are met far below the 1e-6 mm / 1e-6 deg
# the contract asks for.
POS_TOL = 1e-10      # m
ROT_TOL = 1e-10      # rad
SWIVEL_STEP = math.radians(5.0)


@dataclass
class IkResult:
    """An IK solution (SI)."""

    q: np.ndarray
    position_error_m: float
    rotation_error_rad: float
    struct_flag: int
    elbow: float


_EYE3 = np.eye(3)


def _as_pose(T, name: str, rotation_used: bool = True) -> np.ndarray:
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ActValueError(f'{name} must be a finite 4x4 homogeneous transform')
    if rotation_used:
        R = T[:3, :3]
        E = R.T @ R
        det = (R[0, 0] * (R[1, 1] * R[2, 2] - R[1, 2] * R[2, 1])
               - R[0, 1] * (R[1, 0] * R[2, 2] - R[1, 2] * R[2, 0])
               + R[0, 2] * (R[1, 0] * R[2, 1] - R[1, 1] * R[2, 0]))
        err = max(float(np.abs(E - _EYE3).max()), abs(det - 1.0))
        if err > 1e-6:
            raise ActValueError(f'{name}: the rotation part is not orthonormal (deviation '
                                f'{err:.3g} > 1e-6)')
    return T


def _wrap(a: float) -> float:
    return math.remainder(a, TWO_PI)


class Kinematics:
    """Kinematics of one robot configuration.

    :param cfg: the robot configuration.
    :param units: ACT units used in error messages (default mm / deg).
    """

    def __init__(self, cfg: RobotConfig, units: Units | None = None):
        self.cfg = cfg
        self.units = units or Units('mm_deg')
        self.n = cfg.axis_num
        self.kind = cfg.kind
        full = pin.buildModelFromUrdf(str(cfg.urdf_path))
        names = cfg.joint_names
        lock = [full.getJointId(full.names[i]) for i in range(1, full.njoints)
                if full.names[i] not in names]
        self.model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
        # Pinocchio's Data is scratch space: one per thread (the node calls from several).
        self._tls = threading.local()
        m = self.model
        if m.nq != self.n or m.nv != self.n:
            raise ActValueError(f'{cfg.name}: the URDF arm has {m.nq} coordinates, '
                                f'axis_num is {self.n}')
        self._idx = np.array([m.joints[m.getJointId(nm)].idx_q for nm in names])
        self._identity_order = bool(np.all(self._idx == np.arange(self.n)))
        self._fid = m.getFrameId(cfg.flange_link)
        self._fid_base = m.getFrameId(cfg.base_link)
        self._fid_sew = [m.getFrameId(nm) if nm else None
                         for nm in (cfg.shoulder_link, cfg.elbow_link, cfg.wrist_link)]
        self._revolute = np.array([k == REVOLUTE for k in cfg.joint_kinds])
        self._vmax = cfg.max_speeds
        self._soft = cfg.soft_limits
        self._base_inv = np.eye(4)
        pin.framesForwardKinematics(m, self.data, pin.neutral(m))
        Tb = self.data.oMf[self._fid_base].homogeneous
        self._base_identity = bool(np.array_equal(Tb, np.eye(4)))
        if not self._base_identity:  # base_link not at the model root
            self._base_inv = geo.inv_transform(Tb)
        self.geometry = self._extract_geometry()
        self._mode = {('cartesian', 2): 'xy', ('cartesian', 3): 'pos', ('scara', 4): 'yaw',
                      ('articulated', 5): 'xdir'}.get((self.kind, self.n), 'pose')
        if self.kind == 'cartesian' and self.n == 1:
            self._mode = None
        self.analytic = None
        try:
            if self.kind == 'scara':
                self.analytic = ScaraSolver(self.geometry)
            elif self.kind == 'articulated' and self.n in (5, 6):
                self.analytic = PlanarArmSolver(self.geometry)
            elif self.kind == 'articulated' and self.n == 7:
                self.analytic = SrsSolver(self.geometry)
        except GeometryMismatch as exc:
            self.analytic_mismatch = str(exc)
        if self.kind == 'cartesian':
            g = self.geometry
            self._cart_A = g.axis.T.copy()          # flange = F0 + A q
            self._cart_F0 = g.F0.copy()

    # ------------------------------------------------------------------ model plumbing
    @property
    def data(self):
        """Pinocchio data of the calling thread."""
        d = getattr(self._tls, 'data', None)
        if d is None:
            d = self._tls.data = self.model.createData()
        return d

    def _q_model(self, q) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n,):
            raise ActValueError(f'{self.cfg.name}: expected {self.n} joint values, got {q.shape}')
        if self._identity_order:
            return q
        qm = np.empty(self.n)
        qm[self._idx] = q
        return qm

    def _extract_geometry(self) -> Geometry:
        m, d = self.model, self.data
        q0 = pin.neutral(m)
        pin.computeJointJacobians(m, d, q0)
        pin.framesForwardKinematics(m, d, q0)
        axes, points, kinds = [], [], []
        for nm in self.cfg.joint_names:
            jid = m.getJointId(nm)
            col = m.joints[jid].idx_v
            J = np.asarray(pin.getJointJacobian(m, d, jid, pin.WORLD)).reshape(6, -1)[:, col]
            oMi = self._base_inv @ d.oMi[jid].homogeneous
            if self.cfg.joints[len(kinds)].kind == PRISMATIC:
                a = self._base_inv[:3, :3] @ J[:3]
                kinds.append('P')
            else:
                a = self._base_inv[:3, :3] @ J[3:]
                kinds.append('R')
            axes.append(a / np.linalg.norm(a))
            points.append(oMi[:3, 3].copy())
        F0 = self._base_inv @ d.oMf[self._fid].homogeneous
        return Geometry(axes, points, kinds, F0)

    # ------------------------------------------------------------------ forward kinematics
    def flange_in_base(self, q) -> np.ndarray:
        """Pose of the flange in the arm base frame (4x4)."""
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, self._q_model(q))
        pin.updateFramePlacement(m, d, self._fid)
        T = d.oMf[self._fid].homogeneous
        return T if self._base_identity else self._base_inv @ T

    def tcp_in_robot(self, q, robot_in_base=None, tcp_in_flange=None) -> np.ndarray:
        """Pose of the control point in the robot coordinate system (4x4)."""
        T = self.flange_in_base(q)
        if tcp_in_flange is not None:
            T = T @ tcp_in_flange
        if robot_in_base is not None:
            T = geo.inv_transform(robot_in_base) @ T
        return T

    def jacobian(self, q, robot_in_base=None, tcp_in_flange=None) -> np.ndarray:
        """(6, n) Jacobian ``[v; w]`` of the control point, axes of the robot frame."""
        m, d = self.model, self.data
        J = np.asarray(pin.computeFrameJacobian(m, d, self._q_model(q), self._fid,
                                                pin.LOCAL_WORLD_ALIGNED)).reshape(6, -1)
        Rb = self._base_inv[:3, :3]
        Jv = Rb @ J[:3]
        Jw = Rb @ J[3:]
        if tcp_in_flange is not None:
            Rf = Rb @ d.oMf[self._fid].rotation
            r = Rf @ np.asarray(tcp_in_flange)[:3, 3]
            Jv = Jv - geo.skew(r) @ Jw
        if robot_in_base is not None:
            Rr = np.asarray(robot_in_base)[:3, :3].T
            Jv, Jw = Rr @ Jv, Rr @ Jw
        out = np.vstack([Jv, Jw])
        if not self._identity_order:
            out = out[:, self._idx]
        return out

    def _frame_pos(self, fid) -> np.ndarray:
        return (self._base_inv @ self.data.oMf[fid].homogeneous)[:3, 3]

    def sew_points(self, q):
        """Shoulder, elbow and wrist points (base frame) of an arm that names them."""
        if None in self._fid_sew:
            raise NotSupportedError(f'{self.cfg.name} has no shoulder/elbow/wrist frames')
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, self._q_model(q))
        out = []
        for fid in self._fid_sew:
            pin.updateFramePlacement(m, d, fid)
            out.append(self._frame_pos(fid))
        return out

    # ------------------------------------------------------------------ posture, elbow
    def posture(self, q) -> int:
        """struct_flag bits of ``q``: one bit of each pair meaningful for the kind.

        Definitions (docs/kinematics.md): SCARA righty = J2 turned counter-clockwise
        (seen from above, J2 >= 0 about +z); 5/6-axis righty = wrist point in front of the J1
        axis, above = elbow on the upper side of the shoulder-wrist line in the arm plane,
        no-flip = J5 >= 0 (6-axis) / cos J5 >= 0 (5-axis); 7-axis: the signs of J2, J4, J6
        (rotation about +y: J2 >= 0 righty, -J4 >= 0 above, J6 >= 0 no-flip).
        """
        q = np.asarray(q, dtype=float)
        a = self.analytic
        if self.kind == 'cartesian':
            return 0
        if self.kind == 'scara':
            s2 = a.s[1] if a is not None else 1.0
            return RIGHTY if s2 * q[1] >= 0 else LEFTY
        if self.n == 7:
            g = self.geometry
            sg = [float(np.dot(g.axis[i], [0.0, 1.0, 0.0])) for i in (1, 3, 5)]
            bits = RIGHTY if sg[0] * q[1] >= 0 else LEFTY
            bits |= ABOVE if sg[1] * q[3] >= 0 else BELOW
            bits |= NOFLIP if sg[2] * q[5] >= 0 else FLIP
            return bits
        if isinstance(a, PlanarArmSolver):
            bits = RIGHTY if a.wrist_forward(q) >= 0 else LEFTY
            bits |= ABOVE if a.elbow_side(q) > 0 else BELOW
        else:
            S, E, W = self.sew_points(q)
            f = np.array([math.cos(q[0]), math.sin(q[0])])
            ws = (f @ (W - S)[:2], (W - S)[2])
            es = (f @ (E - S)[:2], (E - S)[2])
            bits = RIGHTY if ws[0] >= 0 else LEFTY
            bits |= ABOVE if ws[0] * es[1] - ws[1] * es[0] > 0 else BELOW
        if self.n == 6:
            s5 = float(np.dot(self.geometry.axis[4], [0.0, 1.0, 0.0])) or 1.0
            bits |= NOFLIP if s5 * q[4] >= 0 else FLIP
        else:
            bits |= NOFLIP if math.cos(q[4]) >= 0 else FLIP
        return bits

    def elbow_angle(self, q) -> float:
        """Swivel angle of the elbow (rad, 7-axis; 0 for other kinds)."""
        if self.n != 7 or None in self._fid_sew:
            return 0.0
        S, E, W = self.sew_points(q)
        return swivel_angle(S, E, W)

    def supports_cartesian_motion(self, op: str) -> bool:
        """Whether the kind allows a Cartesian motion ``op`` ('linear', 'ptp', 'circular')."""
        if op not in ('linear', 'ptp', 'circular'):
            raise ActValueError(f"unknown Cartesian motion {op!r}; valid: 'linear', 'ptp', "
                                "'circular'")
        if self.kind != 'cartesian':
            return True
        return op == 'circular' and self.n >= 2

    # ------------------------------------------------------------------ kept residual
    def _tcp_base(self, q, T_tf):
        """Control point pose (base frame) and the flange rotation, after FK at q."""
        Tf = self.flange_in_base(q)
        return (Tf @ T_tf if T_tf is not None else Tf), Tf

    def kept_error(self, q, tcp_in_robot, robot_in_base=None, tcp_in_flange=None):
        """(position_error_m, rotation_error_rad) of the components the kind keeps."""
        T_rb = np.eye(4) if robot_in_base is None else robot_in_base
        T_t = T_rb @ tcp_in_robot
        T, _ = self._tcp_base(q, tcp_in_flange)
        return self._errors(T, T_t, T_rb)

    def _errors(self, T, T_t, T_rb):
        mode = self._mode
        dp = T_t[:3, 3] - T[:3, 3]
        if mode == 'xy':
            return float(math.hypot(dp[0], dp[1])), 0.0
        pe = float(math.sqrt(dp @ dp))
        if mode == 'pos' or mode is None:
            return pe, 0.0
        if mode == 'pose':
            return pe, float(np.linalg.norm(geo.log_so3(T_t[:3, :3] @ T[:3, :3].T)))
        if mode == 'xdir':
            x, xt = T[:3, 0], T_t[:3, 0]
            return pe, float(math.atan2(np.linalg.norm(_cross(x, xt)), x @ xt))
        Rr = T_rb[:3, :3].T
        x, xt = Rr @ T[:3, 0], Rr @ T_t[:3, 0]
        return pe, abs(_wrap(math.atan2(xt[1], xt[0]) - math.atan2(x[1], x[0])))

    def _residual(self, q, T_t, T_tf, T_rb):
        """Kept residual ``e`` (target - current) and its Jacobian, base frame."""
        m, d = self.model, self.data
        J = pin.computeFrameJacobian(m, d, self._q_model(q), self._fid, pin.LOCAL_WORLD_ALIGNED)
        if J.ndim == 1:
            J = J.reshape(6, 1)
        Rb = self._base_inv[:3, :3]
        Tf = self._base_inv @ d.oMf[self._fid].homogeneous
        Jv, Jw = Rb @ J[:3], Rb @ J[3:]
        if not self._identity_order:
            Jv, Jw = Jv[:, self._idx], Jw[:, self._idx]
        if T_tf is not None:
            T = Tf @ T_tf
            Jv = Jv - geo.skew(T[:3, 3] - Tf[:3, 3]) @ Jw
        else:
            T = Tf
        dp = T_t[:3, 3] - T[:3, 3]
        mode = self._mode
        if mode == 'xy':
            return dp[:2], Jv[:2]
        if mode == 'pos':
            return dp, Jv
        if mode == 'pose':
            return np.concatenate([dp, geo.log_so3(T_t[:3, :3] @ T[:3, :3].T)]), np.vstack([Jv, Jw])
        if mode == 'xdir':
            x, xt = T[:3, 0], T_t[:3, 0]
            c = _cross(x, xt)
            s = float(np.linalg.norm(c))
            ang = math.atan2(s, float(x @ xt))
            w = c * (ang / s) if s > 1e-15 else np.zeros(3)
            P = np.eye(3) - np.outer(x, x)
            return np.concatenate([dp, w]), np.vstack([Jv, P @ Jw])
        # yaw (SCARA), in the robot frame
        Rr = T_rb[:3, :3].T
        x, xt = Rr @ T[:3, 0], Rr @ T_t[:3, 0]
        Jwr = Rr @ Jw
        h = x[0] * x[0] + x[1] * x[1]
        if h < 1e-12:
            raise ActValueError('the tool X axis is vertical: the yaw of a SCARA is undefined '
                                '(check the control point offset)')
        row = Jwr[2] - x[2] * (x[0] * Jwr[0] + x[1] * Jwr[1]) / h
        e = _wrap(math.atan2(xt[1], xt[0]) - math.atan2(x[1], x[0]))
        return np.append(dp, e), np.vstack([Jv, row])

    def _lm(self, q0, T_t, T_tf, T_rb, lim, iters=60, clip=True):
        """Levenberg-Marquardt on the kept residual; returns (q, |e|)."""
        q = np.array(q0, dtype=float)
        if clip and lim is not None:
            q = np.clip(q, lim[:, 0], lim[:, 1])
        e, J = self._residual(q, T_t, T_tf, T_rb)
        err = float(e @ e)
        lam = 1e-6
        n = self.n
        eye = np.eye(n)
        for _ in range(iters):
            if err < 1e-26:
                break
            g = J.T @ e
            H = J.T @ J
            while True:
                dq = np.linalg.solve(H + lam * (eye + np.diag(np.diag(H))), g)
                qn = q + dq
                if clip and lim is not None:
                    qn = np.clip(qn, lim[:, 0], lim[:, 1])
                en, Jn = self._residual(qn, T_t, T_tf, T_rb)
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
    def _check_flag(self, struct_flag: int):
        if isinstance(struct_flag, bool) or int(struct_flag) != struct_flag or struct_flag < 0 \
                or struct_flag > ALL_BITS:
            raise ActValueError(f'struct_flag {struct_flag!r} is not valid: use 0 (nearest) or '
                                'bits 0x01 righty, 0x02 lefty, 0x04 above, 0x08 below, 0x10 '
                                'no-flip, 0x20 flip, 0x40 elbow free')
        struct_flag = int(struct_flag)
        for a, b, name in PAIRS:
            if struct_flag & a and struct_flag & b:
                raise ActValueError(f'struct_flag 0x{struct_flag:02x} sets both bits of the '
                                    f'{name} pair (0x{a:02x} and 0x{b:02x}); set one or neither')
        meaningful = {'cartesian': 0, 'scara': RIGHTY | LEFTY}.get(
            self.kind, RIGHTY | LEFTY | ABOVE | BELOW | NOFLIP | FLIP)
        return struct_flag & meaningful, bool(struct_flag & ELBOW_FREE) and self.n == 7

    def _wrap_into(self, C: np.ndarray, q_ref: np.ndarray, lim: np.ndarray) -> np.ndarray:
        """Shift revolute joints by 2 pi k: nearest ``q_ref``, moved into the limits if a turn
        does it (ranges of up to 4 pi)."""
        if not self._revolute.any():
            return C
        rev = self._revolute
        Q = C + rev * (TWO_PI * np.round((q_ref - C) / TWO_PI))
        lo, hi = lim[:, 0], lim[:, 1]
        down = rev & (Q > hi) & (Q - TWO_PI >= lo)
        Q = np.where(down, Q - TWO_PI, Q)
        up = rev & (Q < lo) & (Q + TWO_PI <= hi)
        return np.where(up, Q + TWO_PI, Q)

    def _violation(self, q, lim) -> np.ndarray:
        return np.maximum(lim[:, 0] - q, 0.0) + np.maximum(q - lim[:, 1], 0.0)

    def _distance(self, C, q_ref) -> np.ndarray:
        """Time-like distance: max |dq| / v_max (the PTP duration), Euclidean as tie-break."""
        r = np.abs(C - q_ref) / self._vmax
        return r.max(axis=-1) + 1e-3 * r.sum(axis=-1)

    def _select(self, cands, q_ref, lim, want, mask):
        """Best candidate: in the branch, inside the limits, nearest q_ref.

        :returns: (q, None) or (None, (q_best_outside, violation)) when the branch has
            solutions only outside the limits, or (None, None) when there are none.
        """
        if not cands:
            return None, None
        C = self._wrap_into(np.array(cands), q_ref, lim)
        if mask:
            keep = [i for i in range(len(C)) if self.posture(C[i]) & mask == want]
            if not keep:
                return None, None
            C = C[keep]
        viol = self._violation(C, lim).max(axis=1)
        ok = viol <= 1e-12
        if ok.any():
            Cok = C[ok]
            return Cok[int(np.argmin(self._distance(Cok, q_ref)))], None
        i = int(np.argmin(viol))
        return None, (C[i], viol[i])

    # ------------------------------------------------------------------ errors
    def _limit_error(self, q, lim, where):
        names = self.cfg.joint_names
        viol = self._violation(q, lim)
        i = int(np.argmax(viol))
        kinds = self.cfg.joint_kinds
        sc = self.units.joint_scales(kinds)
        unit = self.units.joint_unit_names(kinds)[i]
        return JointLimitError(names[i], q[i] * sc[i], lim[i, 0] * sc[i], lim[i, 1] * sc[i],
                               unit, where=where)

    def _unreachable(self, pos_miss, rot_miss, what):
        L = self.units.length
        A = self.units.angle
        msg = (f'{self.cfg.name}: the target is out of reach{what}: the best solution misses '
               f'the position by {pos_miss * L:.4g} {self.units.length_name}')
        if rot_miss and rot_miss > ROT_TOL:
            msg += f' and the orientation by {rot_miss * A:.4g} {self.units.angle_name}'
        return UnreachableError(msg, position_miss_m=pos_miss, rotation_miss_rad=rot_miss)

    # ------------------------------------------------------------------ inverse kinematics
    def ik(self, tcp_in_robot, q_current, struct_flag=0, elbow=0.0, robot_in_base=None,
           tcp_in_flange=None, limits=None) -> IkResult:
        """Joint values reaching ``tcp_in_robot`` with the kind's kept components.

        :param q_current: the current joints (SI): "nearest" refers to them.
        :param struct_flag: 0 = nearest posture; else pairs of bits select a branch and an
            unset pair is free; 0x40 = elbow swivel free (7-axis).
        :param elbow: swivel angle (rad, 7-axis; ignored by other kinds or with 0x40;
            ``None`` = free, as 0x40).
        :param limits: (n, 2) SI joint limits, default the config's soft limits.
        :raises NotSupportedError: 1-axis Cartesian robots.
        :raises UnreachableError: out of reach (with the miss distance) or no solution in the
            requested branch.
        :raises JointLimitError: reachable only outside the joint limits.
        """
        if self._mode is None:
            raise NotSupportedError(f'{self.cfg.name}: a 1-axis robot has no Cartesian motion '
                                    '(use movePTPJointAbs / movePTPJointRel)')
        rot = self.kind != 'cartesian'      # Cartesian robots ignore the target rotation
        T_c = _as_pose(tcp_in_robot, 'tcp_in_robot', rot)
        T_rb = np.eye(4) if robot_in_base is None else _as_pose(robot_in_base, 'robot_in_base')
        T_tf = None if tcp_in_flange is None else _as_pose(tcp_in_flange, 'tcp_in_flange')
        q_cur = np.asarray(q_current, dtype=float)
        if q_cur.shape != (self.n,) or not np.all(np.isfinite(q_cur)):
            raise ActValueError(f'q_current must be {self.n} finite joint values')
        lim = self._soft if limits is None else np.asarray(limits, dtype=float)
        want, free = self._check_flag(struct_flag)
        if elbow is None:
            free = self.n == 7            # no swivel given: free (as bit 0x40)
        elif self.n == 7 and not free and not math.isfinite(float(elbow)):
            raise ActValueError(f'elbow angle must be finite (got {elbow})')
        mask = 0
        for a, b, _ in PAIRS:
            if want & (a | b):
                mask |= a | b
        T_t = T_rb @ T_c                                   # control point target, base frame
        T_ft = T_t @ geo.inv_transform(T_tf) if T_tf is not None else T_t  # flange target

        if self.kind == 'cartesian':
            return self._ik_cartesian(T_t, T_ft, T_rb, T_tf, lim)

        cands, miss = self._candidates(T_t, T_ft, T_rb, T_tf, q_cur, elbow, free, lim,
                                       want, mask)
        numeric = self.analytic is None or self._needs_numeric(T_tf, T_rb)
        if numeric and cands:
            # The closed form solved a nearby problem (offsets it does not cover): polish
            # every candidate, and the current joints, on the kept residual, then select.
            seeds = list(self._wrap_into(np.array(cands), q_cur, lim)) + [q_cur]
            cands = [self._lm(c, T_t, T_tf, T_rb, lim)[0] for c in seeds]
            cands = [c for c in cands if self._meets(c, T_t, T_tf, T_rb)]
        q, outside = self._select(cands, q_cur, lim, want, mask)
        if q is not None and not numeric:
            q = self._polish(q, T_t, T_tf, T_rb, lim)
            if q is not None and mask and self.posture(q) & mask != want:
                q = None
            numeric = q is None      # the closed form disagrees with the model: search
        if q is None and numeric:
            q = self._numeric_search(T_t, T_tf, T_rb, q_cur, lim, want, mask)
        if q is None:
            if outside is not None:
                where = ('solution for the target' +
                         (f' in posture 0x{want:02x}' if mask else ''))
                raise self._limit_error(outside[0], lim, where)
            if cands or miss == 0.0:
                what = f' in the requested posture 0x{want:02x}' if mask else ''
                raise UnreachableError(
                    f'{self.cfg.name}: no solution{what} reaches the target inside the joint '
                    'limits' + ('' if not mask else '; other postures may (struct_flag 0 = '
                                'nearest)'), position_miss_m=0.0, rotation_miss_rad=0.0)
            if math.isfinite(miss) and miss > 0.0:
                # geometric miss of the closed form: how far the wrist point (SCARA: the
                # flange axis) lies outside the reachable shell
                raise self._unreachable(miss, 0.0, '')
            qb, _ = self._lm(q_cur, T_t, T_tf, T_rb, lim)     # best effort inside the limits
            pe, re = self.kept_error(qb, T_c, T_rb, T_tf)
            raise self._unreachable(pe, re, '')
        return self._result(q, T_c, T_rb, T_tf)

    def _result(self, q, T_c, T_rb, T_tf) -> IkResult:
        pe, re = self.kept_error(q, T_c, T_rb, T_tf)
        return IkResult(q=q, position_error_m=pe, rotation_error_rad=re,
                        struct_flag=self.posture(q), elbow=self.elbow_angle(q))

    def _needs_numeric(self, T_tf, T_rb) -> bool:
        """Whether the closed form does not cover this offset combination exactly."""
        if self.kind == 'scara':
            return not self._yaw_only(T_rb)
        return False

    @staticmethod
    def _yaw_only(T_rb) -> bool:
        return abs(T_rb[2, 2] - 1.0) < 1e-12

    def _candidates(self, T_t, T_ft, T_rb, T_tf, q_cur, elbow, free, lim, want, mask):
        a = self.analytic
        if a is None:
            return [], math.nan
        if self.kind == 'scara':
            if self._yaw_only(T_rb):
                # yaw of the control point (robot frame) -> flange yaw angle phi
                M = a.R0 @ (np.eye(3) if T_tf is None else T_tf[:3, :3])
                if M[0, 0] ** 2 + M[1, 0] ** 2 < 1e-12:
                    raise ActValueError('the tool X axis is vertical: the yaw of a SCARA is '
                                        'undefined (check the control point offset)')
                beta = math.atan2(T_rb[1, 0], T_rb[0, 0])
                Rr = T_rb[:3, :3].T @ T_t[:3, :3]
                c_t = math.atan2(Rr[1, 0], Rr[0, 0])
                phi = c_t + beta - math.atan2(M[1, 0], M[0, 0])
                t_f = np.zeros(3) if T_tf is None else T_tf[:3, 3]
                p_f = T_t[:3, 3] - geo.rot_z(phi) @ a.R0 @ t_f
                return a.solve(p_f, phi, q_cur)
            return a.solve(T_ft[:3, 3], math.atan2(T_ft[1, 0], T_ft[0, 0]), q_cur)
        if self.n == 5:
            if T_tf is None or np.array_equal(T_tf, np.eye(4)):
                return a.solve5(T_ft[:3, 3], T_ft[:3, 0], q_cur)
            return self._candidates_5axis_offset(T_t, T_tf, q_cur)
        if self.n == 6:
            return a.solve6(T_ft, q_cur)
        # 7-axis
        if not free:
            return a.solve(T_ft, float(elbow), q_cur)
        return self._swivel_search(T_ft, q_cur, lim, want, mask)

    # g(alpha) sampled at 5 angles -> Fourier coefficients (A0, A1, B1, A2, B2)
    _AL5 = np.arange(5) * (TWO_PI / 5)
    _F5 = np.linalg.inv(np.column_stack([np.ones(5), np.cos(_AL5), np.sin(_AL5),
                                         np.cos(2 * _AL5), np.sin(2 * _AL5)]))

    def _candidates_5axis_offset(self, T_t, T_tf, q_cur):
        """5-axis arm with a control point offset: solve for the free roll first.

        The control point keeps position and tool X direction; its roll ``alpha`` about X is
        free.  For each alpha the flange pose is fixed, and the arm reaches it only if the
        flange position and the J5 (approach) axis lie in one vertical plane through the J1
        axis: ``g(alpha) = z . (p_F x a_F) = 0``.  ``p_F`` and ``a_F`` are linear in
        (cos alpha, sin alpha), so g is a trigonometric polynomial of degree 2: its roots are
        those of a quartic on the unit circle.  Each root gives a flange pose for the closed form.
        """
        a = self.analytic
        R_t, p_t = T_t[:3, :3], T_t[:3, 3]
        x_t, y0, z0 = R_t[:, 0], R_t[:, 1], R_t[:, 2]
        R_tf, t_tf = T_tf[:3, :3], T_tf[:3, 3]
        m = R_tf.T @ (a.R0.T @ a.a5)       # J5 axis in the control point frame
        nv = R_tf.T @ t_tf                 # flange origin = p - R_tcp nv

        def rtcp(al):
            c, s = math.cos(al), math.sin(al)
            return np.column_stack([x_t, c * y0 + s * z0, -s * y0 + c * z0])

        def g(al):
            R = rtcp(al)
            pf, af = p_t - R @ nv, R @ m
            return pf[0] * af[1] - pf[1] * af[0]

        co = self._F5 @ np.array([g(al) for al in self._AL5])
        A0, A1, B1, A2, B2 = co
        scale = max(1e-300, float(np.abs(co).max()))
        if scale < 1e-14:
            alphas = [0.0]                 # every roll works (e.g. offset along tool X only)
        else:
            c1, c2 = (A1 - 1j * B1) / 2, (A2 - 1j * B2) / 2
            roots = np.roots([c2, c1, A0, np.conj(c1), np.conj(c2)])
            alphas = []
            for z in roots:
                if abs(abs(z) - 1.0) < 1e-4:
                    al = math.atan2(z.imag, z.real)
                    for _ in range(4):     # Newton on the exact g
                        d = (-A1 * math.sin(al) + B1 * math.cos(al)
                             - 2 * A2 * math.sin(2 * al) + 2 * B2 * math.cos(2 * al))
                        if abs(d) < 1e-14:
                            break
                        al -= g(al) / d
                    alphas.append(al)
        cands = []
        miss = math.inf
        for al in alphas:
            R = rtcp(al)
            R_f = R @ R_tf.T
            p_f = p_t - R @ nv
            c, ms = a.solve5(p_f, R_f[:, 0], q_cur)
            miss = min(miss, ms)
            # solve5 matches the flange position and X axis; keep the ones whose whole flange
            # pose (hence the control point) is right
            for q in c:
                F = self.flange_in_base(q)
                if np.abs(F[:3, :3] - R_f).max() < 1e-7 and np.abs(F[:3, 3] - p_f).max() < 1e-7:
                    cands.append(q)
        if not alphas:
            # no roll puts the flange in an arm plane: miss = closest approach over a grid
            grid = np.linspace(0, TWO_PI, 73)
            miss = min(abs(g(al)) for al in grid)
        return cands, (0.0 if cands else miss)

    def _swivel_search(self, T_ft, q_cur, lim, want, mask):
        """Elbow free: the current swivel if it works, else the nearest one that does.

        Scans the swivel away from the current one in 30 deg steps (both senses), refines the
        first feasible one back towards the current swivel in 5 deg steps; a full 5 deg scan
        catches feasible windows narrower than the coarse step.
        """
        a = self.analytic
        psi0 = self.elbow_angle(q_cur)
        cands, miss = a.solve(T_ft, psi0, q_cur)
        if not cands:
            return cands, miss

        def feasible(psi):
            c, _ = a.solve(T_ft, psi, q_cur)
            return self._select(c, q_cur, lim, want, mask)[0]

        q = self._select(cands, q_cur, lim, want, mask)[0]
        if q is not None:
            return [q], 0.0
        coarse = 6
        for k in range(1, coarse + 1):
            hits = []
            for sgn in (1.0, -1.0):
                psi = psi0 + sgn * k * coarse * SWIVEL_STEP
                q = feasible(psi)
                if q is not None:
                    # refine towards psi0: the nearest feasible swivel on this side
                    for j in range(1, coarse):
                        qf = feasible(psi - sgn * j * SWIVEL_STEP)
                        if qf is None:
                            break
                        q = qf
                    hits.append(q)
            if hits:
                return hits, 0.0
        hits = []
        for k in range(1, 37):
            if k % coarse == 0:
                continue
            for sgn in (1.0, -1.0):
                q = feasible(psi0 + sgn * k * SWIVEL_STEP)
                if q is not None:
                    hits.append(q)
            if hits:
                return hits, 0.0
        return cands, 0.0   # every branch leaves the limits: report from the current swivel

    def _meets(self, q, T_t, T_tf, T_rb) -> bool:
        T, _ = self._tcp_base(q, T_tf)
        pe, re = self._errors(T, T_t, T_rb)
        return pe <= POS_TOL and re <= ROT_TOL

    def _polish(self, q, T_t, T_tf, T_rb, lim):
        """Newton polish of an analytic candidate (needed with offsets the closed form skips)."""
        T, _ = self._tcp_base(q, T_tf)
        pe, re = self._errors(T, T_t, T_rb)
        if pe <= POS_TOL and re <= ROT_TOL:
            return q
        qn, _ = self._lm(q, T_t, T_tf, T_rb, lim)
        T, _ = self._tcp_base(qn, T_tf)
        pe, re = self._errors(T, T_t, T_rb)
        if pe <= POS_TOL and re <= ROT_TOL and self._violation(qn, lim).max() <= 1e-12:
            return qn
        return None

    def _numeric_search(self, T_t, T_tf, T_rb, q_cur, lim, want, mask, restarts=24):
        """LM from the current joints, the analytic seeds and random seeds; branch-filtered."""
        rng = np.random.default_rng(12345)
        seeds = [q_cur, self.cfg.home, lim.mean(axis=1)]
        found = []
        for i in range(restarts):
            s = seeds[i] if i < len(seeds) else rng.uniform(lim[:, 0], lim[:, 1])
            q, err = self._lm(s, T_t, T_tf, T_rb, lim)
            T, _ = self._tcp_base(q, T_tf)
            pe, re = self._errors(T, T_t, T_rb)
            if pe <= POS_TOL and re <= ROT_TOL and self._violation(q, lim).max() <= 1e-12:
                if not mask or self.posture(q) & mask == want:
                    found.append(q)
                    if i < len(seeds):
                        break
        if not found:
            return None
        F = np.array(found)
        return F[int(np.argmin(self._distance(F, q_cur)))]

    def _ik_cartesian(self, T_t, T_ft, T_rb, T_tf, lim):
        A, F0 = self._cart_A, self._cart_F0
        # The flange never turns: the control point sits at F0's rotation times its offset,
        # whatever rotation the target asks for (rotations are ignored).
        p_f = T_t[:3, 3] - (F0[:3, :3] @ T_tf[:3, 3] if T_tf is not None else 0.0)
        d = p_f - F0[:3, 3]
        if self.n == 3:
            q = np.linalg.solve(A, d)
        else:
            q = np.linalg.lstsq(A[:2], d[:2], rcond=None)[0]
        if self._violation(q, lim).max() > 1e-12:
            raise self._limit_error(q, lim, 'solution for the target')
        return self._result(q, geo.inv_transform(T_rb) @ T_t, T_rb, T_tf)

    def ik_track(self, tcp_in_robot, q_seed, elbow=None, robot_in_base=None,
                 tcp_in_flange=None, limits=None) -> IkResult:
        """Local solve from a nearby seed (path following: no branch jump).

        A few Newton steps on the kept residual; the 7-axis arm with a given ``elbow`` uses the
        closed form at that swivel and the candidate nearest the seed.  Falls back to
        :meth:`ik` (nearest posture) when Newton does not converge.
        """
        if self._mode is None:
            raise NotSupportedError(f'{self.cfg.name}: a 1-axis robot has no Cartesian motion')
        T_c = np.asarray(tcp_in_robot, dtype=float)
        T_rb = np.eye(4) if robot_in_base is None else np.asarray(robot_in_base, dtype=float)
        T_tf = None if tcp_in_flange is None else np.asarray(tcp_in_flange, dtype=float)
        lim = self._soft if limits is None else np.asarray(limits, dtype=float)
        q_seed = np.asarray(q_seed, dtype=float)
        if self.n == 7 and elbow is not None and self.analytic is not None:
            return self.ik(T_c, q_seed, 0, elbow, T_rb, T_tf, lim)
        T_t = T_rb @ T_c
        q = q_seed.copy()
        for it in range(9):
            e, J = self._residual(q, T_t, T_tf, T_rb)
            pe = float(np.linalg.norm(e[:3])) if self._mode != 'xy' else float(np.linalg.norm(e))
            re = float(np.linalg.norm(e[3:])) if e.shape[0] > 3 else 0.0
            if pe <= POS_TOL and re <= ROT_TOL:
                break
            if it == 8:
                q = None      # 8 Newton steps did not converge
                break
            if J.shape[0] == self.n:
                try:
                    dq = np.linalg.solve(J, e)
                except np.linalg.LinAlgError:
                    dq = np.linalg.lstsq(J, e, rcond=None)[0]
            else:
                dq = np.linalg.lstsq(J, e, rcond=1e-10)[0]
            q = q + dq
            if np.abs(dq).max() < 1e-6:
                # quadratic convergence: the next error is ~|dq|^2; FK confirms it (cheaper
                # than another Jacobian)
                T, _ = self._tcp_base(q, T_tf)
                pe, re = self._errors(T, T_t, T_rb)
                if pe <= POS_TOL and re <= ROT_TOL:
                    break
        if q is None or np.max(np.abs(q - q_seed) / self._vmax) > 0.5:
            flag = ELBOW_FREE if self.n == 7 else 0
            return self.ik(T_c, q_seed, flag, 0.0, T_rb, T_tf, lim)
        if self._violation(q, lim).max() > 1e-12:
            raise self._limit_error(q, lim, 'path point')
        return self._result(q, T_c, T_rb, T_tf)
