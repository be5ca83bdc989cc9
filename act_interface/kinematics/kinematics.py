"""Kinematics of the seven robot kinds: the model, its task, posture and IK behind one class.

SI inside (m, rad); the only ACT units here are in error messages (through
:class:`~act_interface.units.Units`).  What a target keeps per kind is the table of
:mod:`act_interface.robot.kinds` (spec section 6, docs/kinematics.md); the pieces:

- :mod:`~act_interface.kinematics.model`: Pinocchio FK and Jacobians;
- :mod:`~act_interface.kinematics.tasks`: the kept error and its Jacobian per kind;
- :mod:`~act_interface.kinematics.posture`: struct_flag and the 7-axis swivel;
- :mod:`~act_interface.kinematics.ik`, :mod:`~act_interface.kinematics.candidates`,
  :mod:`~act_interface.kinematics.analytic`: the IK.
"""

from __future__ import annotations

from act_interface.kinematics.analytic import (
    GeometryMismatch,
    PlanarArmSolver,
    ScaraSolver,
    SrsSolver,
)
from act_interface.kinematics.ik import IkResult, IkSolver
from act_interface.kinematics.model import ArmModel
from act_interface.kinematics.posture import Postures
from act_interface.kinematics.tasks import task_for
from act_interface.robot import RobotConfig, kind_of
from act_interface.units import Units

__all__ = ['Kinematics']


def _analytic_solver(spec, geometry):
    """The closed-form solver of the arm's family, or ``None`` (numerical IK only)."""
    try:
        if spec.kind == 'scara':
            return ScaraSolver(geometry)
        if spec.kind == 'articulated' and spec.axis_num in (5, 6):
            return PlanarArmSolver(geometry)
        if spec.kind == 'articulated' and spec.axis_num == 7:
            return SrsSolver(geometry)
    except GeometryMismatch:
        pass        # the model lacks the family's structure: the numerical solver does it
    return None


class Kinematics(ArmModel):
    """Kinematics of one robot configuration: FK / Jacobian (:class:`ArmModel`), the kind's
    task, posture and IK.

    :param cfg: the robot configuration.
    :param units: ACT units used in error messages (default mm / deg).
    :ivar spec: the kind's rules (:class:`~act_interface.robot.KindSpec`).
    :ivar task: its task space (``None`` for the 1-axis robot: no Cartesian motion).
    """

    def __init__(self, cfg: RobotConfig, units: Units | None = None):
        super().__init__(cfg)
        self.units = units or Units('mm_deg')
        self.kind = cfg.kind
        self.spec = kind_of(cfg)
        self.task = task_for(self.spec)
        self.analytic = _analytic_solver(self.spec, self.geometry)
        self.postures = Postures(self, self.spec, self.analytic)
        self.solver = IkSolver(self, self.spec, self.task, self.postures, self.units)
        self._revolute = self.solver.revolute

    # ------------------------------------------------------------------ posture, elbow
    def posture(self, q) -> int:
        """struct_flag bits of ``q`` (see :meth:`Postures.posture`)."""
        return self.postures.posture(q)

    def elbow_angle(self, q) -> float:
        """Swivel angle of the elbow (rad, 7-axis; 0 for other kinds)."""
        return self.postures.elbow_angle(q)

    def supports_cartesian_motion(self, op: str) -> bool:
        """Whether the kind allows a Cartesian motion ``op`` ('linear', 'ptp', 'circular')."""
        return self.spec.supports(op)

    # ------------------------------------------------------------------ IK
    def kept_error(self, q, tcp_in_robot, robot_in_base=None, tcp_in_flange=None):
        """(position_error_m, rotation_error_rad) of the components the kind keeps."""
        return self.solver.kept_error(q, tcp_in_robot, robot_in_base, tcp_in_flange)

    def ik(self, tcp_in_robot, q_current, struct_flag=0, elbow=0.0, robot_in_base=None,
           tcp_in_flange=None, limits=None) -> IkResult:
        """Joint values reaching ``tcp_in_robot`` with the kind's kept components.

        :param q_current: the current joints (SI): "nearest" refers to them.
        :param struct_flag: 0 = nearest posture; else pairs of bits select a branch and an
            unset pair is free; 0x40 = elbow swivel free (7-axis).
        :param elbow: swivel angle (rad, 7-axis; ignored by other kinds or with 0x40;
            ``None`` = free, as 0x40).
        :param limits: (n, 2) SI joint limits (or a :class:`~act_interface.motion.JointLimits`),
            default the config's soft limits.
        :raises NotSupportedError: 1-axis Cartesian robots.
        :raises UnreachableError: out of reach (with the miss distance) or no solution in the
            requested branch.
        :raises JointLimitError: reachable only outside the joint limits.
        """
        return self.solver.ik(tcp_in_robot, q_current, struct_flag, elbow, robot_in_base,
                              tcp_in_flange, limits)

    def ik_track(self, tcp_in_robot, q_seed, elbow=None, robot_in_base=None,
                 tcp_in_flange=None, limits=None) -> IkResult:
        """Local solve from a nearby seed (path following: no branch jump).

        A few Newton steps on the kept residual; the 7-axis arm with a given ``elbow`` uses the
        closed form at that swivel and the candidate nearest the seed.  Falls back to
        :meth:`ik` (nearest posture) when Newton does not converge.
        """
        return self.solver.ik_track(tcp_in_robot, q_seed, elbow, robot_in_base, tcp_in_flange,
                                    limits)

    def _lm(self, q0, T_t, T_tf, T_rb, lim, iters=60, clip=True):
        """Levenberg-Marquardt on the kept residual from ``q0`` (the IK benchmark's baseline);
        ``lim``: (n, 2) array or ``None``."""
        lim = None if lim is None else self.solver.limits_of(lim)
        return self.solver.lm(q0, T_t, T_tf, T_rb, lim, iters, clip)
