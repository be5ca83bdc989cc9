"""The arm's Pinocchio model: forward kinematics and Jacobians of the control point (SI).

Frames (docs/ARCHITECTURE.md, spec section 5):
``tcp_in_robot = inv(robot_in_base) @ flange_in_base(q) @ tcp_in_flange``.  ``base`` is the
arm's base link (the URDF root may differ), ``robot`` the ACT robot coordinate system.
"""

from __future__ import annotations

import threading
from collections.abc import Iterable, Sequence

import numpy as np
import pinocchio as pin

from act_interface import geometry as geo
from act_interface.errors import ActValueError, NotSupportedError
from act_interface.geometry import FloatArray, VectorLike
from act_interface.kinematics.analytic import Geometry
from act_interface.robot import RobotConfig
from act_interface.units import PRISMATIC

__all__ = ['ArmModel']


class ArmModel:
    """FK and Jacobians of one robot configuration's arm (the gripper joints locked).

    :ivar model: the Pinocchio model of the arm joints (ACT joint order via :meth:`q_model`).
    :ivar geometry: joint axes and points at q = 0 in the base frame (the analytic solvers').
    """

    def __init__(self, cfg: RobotConfig) -> None:
        self.cfg = cfg
        self.n = cfg.axis_num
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
        self._base_inv = np.eye(4)
        pin.framesForwardKinematics(m, self.data, pin.neutral(m))
        Tb = self.data.oMf[self._fid_base].homogeneous
        self._base_identity = bool(np.array_equal(Tb, np.eye(4)))
        if not self._base_identity:  # base_link not at the model root
            self._base_inv = geo.inv_transform(Tb)
        self.geometry = self._extract_geometry()

    @property
    def data(self) -> pin.Data:
        """Pinocchio data of the calling thread."""
        d = getattr(self._tls, 'data', None)
        if d is None:
            d = self._tls.data = self.model.createData()
        return d

    @property
    def has_sew_frames(self) -> bool:
        """Whether the config names shoulder, elbow and wrist links."""
        return None not in self._fid_sew

    def q_model(self, q: VectorLike) -> FloatArray:
        """ACT joint order -> Pinocchio's (checks the length)."""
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
        axes: list[FloatArray] = []
        points: list[FloatArray] = []
        kinds: list[str] = []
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
    def flange_in_base(self, q: VectorLike) -> FloatArray:
        """Pose of the flange in the arm base frame (4x4)."""
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, self.q_model(q))
        pin.updateFramePlacement(m, d, self._fid)
        T = d.oMf[self._fid].homogeneous
        return T if self._base_identity else self._base_inv @ T

    def tcp_in_base(self, q: VectorLike, tcp_in_flange: FloatArray | None = None) -> FloatArray:
        """Pose of the control point in the arm base frame (4x4)."""
        Tf = self.flange_in_base(q)
        return Tf @ tcp_in_flange if tcp_in_flange is not None else Tf

    def tcp_in_robot(self, q: VectorLike, robot_in_base: FloatArray | None = None,
                     tcp_in_flange: FloatArray | None = None) -> FloatArray:
        """Pose of the control point in the robot coordinate system (4x4)."""
        T = self.flange_in_base(q)
        if tcp_in_flange is not None:
            T = T @ tcp_in_flange
        if robot_in_base is not None:
            T = geo.inv_transform(robot_in_base) @ T
        return T

    def jacobian(self, q: VectorLike, robot_in_base: FloatArray | None = None,
                 tcp_in_flange: FloatArray | None = None) -> FloatArray:
        """(6, n) Jacobian ``[v; w]`` of the control point, axes of the robot frame."""
        m, d = self.model, self.data
        J = np.asarray(pin.computeFrameJacobian(m, d, self.q_model(q), self._fid,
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

    def control_point(self, q: VectorLike, tcp_in_flange: FloatArray | None = None
                      ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Control point pose and its Jacobian, base frame, from one Pinocchio call.

        :returns: ``(T, Jv, Jw)``: the 4x4 pose and the (3, n) linear / angular rows.
        """
        m, d = self.model, self.data
        J = pin.computeFrameJacobian(m, d, self.q_model(q), self._fid, pin.LOCAL_WORLD_ALIGNED)
        if J.ndim == 1:
            J = J.reshape(6, 1)
        Tf = d.oMf[self._fid].homogeneous
        if self._base_identity:   # the usual case: skip two products (the executor's cycle)
            Jv, Jw = J[:3], J[3:]
        else:
            Rb = self._base_inv[:3, :3]
            Tf = self._base_inv @ Tf
            Jv, Jw = Rb @ J[:3], Rb @ J[3:]
        if not self._identity_order:
            Jv, Jw = Jv[:, self._idx], Jw[:, self._idx]
        if tcp_in_flange is None:
            return Tf, Jv, Jw
        T = Tf @ tcp_in_flange
        return T, Jv - geo.skew(T[:3, 3] - Tf[:3, 3]) @ Jw, Jw

    def joint_points(self, q: VectorLike, attached: Sequence[tuple[int, VectorLike]]
                     ) -> list[tuple[float, float, float]]:
        """Points fixed to joint frames, in the base frame at ``q`` (as float triples: the
        posture of every IK answer needs them, and numpy's overhead would be most of it).

        :param attached: ``(joint index (ACT order), point in that joint's frame)`` pairs, as
            :meth:`attach_points` returns them.
        """
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, self.q_model(q))
        out = []
        oMi = d.oMi
        for jid, (x, y, z) in attached:
            M = oMi[jid].homogeneous if self._base_identity else \
                self._base_inv @ oMi[jid].homogeneous
            (r0, r1, r2, _) = M.tolist()
            out.append((r0[0] * x + r0[1] * y + r0[2] * z + r0[3],
                        r1[0] * x + r1[1] * y + r1[2] * z + r1[3],
                        r2[0] * x + r2[1] * y + r2[2] * z + r2[3]))
        return out

    def attach_points(self, points: Iterable[tuple[int, VectorLike]]
                      ) -> list[tuple[int, tuple[float, ...]]]:
        """Attach base-frame points at q = 0 to joint frames: ``(joint index, point)`` pairs
        for :meth:`joint_points` (a point on joint i's axis stays on it whatever q_i)."""
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, pin.neutral(m))
        base = geo.inv_transform(self._base_inv)
        out = []
        for i, p in points:
            jid = m.getJointId(self.cfg.joint_names[i])
            M = d.oMi[jid]
            pw = base[:3, :3] @ np.asarray(p, dtype=float) + base[:3, 3]
            out.append((jid, tuple(float(v) for v in M.rotation.T @ (pw - M.translation))))
        return out

    def sew_points(self, q: VectorLike) -> list[FloatArray]:
        """Shoulder, elbow and wrist points (base frame) of an arm that names them."""
        if not self.has_sew_frames:
            raise NotSupportedError(f'{self.cfg.name} has no shoulder/elbow/wrist frames')
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, self.q_model(q))
        out = []
        for fid in self._fid_sew:
            M = pin.updateFramePlacement(m, d, fid)
            out.append(M.translation if self._base_identity else
                       self._base_inv[:3, :3] @ M.translation + self._base_inv[:3, 3])
        return out

    def sew_jacobians(self, q: VectorLike
                      ) -> tuple[FloatArray, FloatArray, list[FloatArray], list[FloatArray]]:
        """The flange pose with its Jacobian, and the shoulder, elbow and wrist points with
        their position Jacobians, from one Pinocchio pass (Newton on pose and swivel).

        :returns: ``(T, J, points, point_jacobians)``: the 4x4 flange pose, its (6, n)
            ``[v; w]`` Jacobian, three points (3,) and three (3, n) Jacobians, base frame.
        """
        m, d = self.model, self.data
        pin.computeJointJacobians(m, d, self.q_model(q))
        Rb = self._base_inv[:3, :3]
        out = []
        for fid in (self._fid, *self._fid_sew):
            M = pin.updateFramePlacement(m, d, fid)
            J = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
            if not self._identity_order:
                J = J[:, self._idx]
            if self._base_identity:
                out.append((M.homogeneous, J))
            else:
                out.append((self._base_inv @ M.homogeneous,
                            np.vstack([Rb @ J[:3], Rb @ J[3:]])))
        (T, J), sew = out[0], out[1:]
        return T, J, [Ts[:3, 3] for Ts, _ in sew], [Js[:3] for _, Js in sew]
