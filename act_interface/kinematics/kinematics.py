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

from collections.abc import Callable

import numpy.typing as npt

from act_interface.geometry import FloatArray, VectorLike
from act_interface.kinematics.analytic import (
    ClosedFormSolver,
    Geometry,
    GeometryMismatch,
    PlanarArmSolver,
    ScaraSolver,
    SrsSolver,
)
from act_interface.kinematics.decomposed import (
    DecomposedSolver,
    snap_geometry,
    spherical_wrist_approximation,
)
from act_interface.kinematics.ik import IkResult, IkSolver
from act_interface.kinematics.model import ArmModel
from act_interface.kinematics.posture import Postures
from act_interface.kinematics.redundant import LockedJointSolver
from act_interface.kinematics.tasks import task_for
from act_interface.motion import JointLimits
from act_interface.robot import KindSpec, RobotConfig, kind_of
from act_interface.units import Units

__all__ = ['Kinematics', 'choose_solver']


def _first(attempts):
    """The first solver an attempt builds: ``(solver, name, reason)``; the reasons of the
    failed attempts are kept for the log."""
    failed = []
    for name, build in attempts:
        try:
            solver = build()
        except GeometryMismatch as exc:
            failed.append(f'{name}: {exc}')
            continue
        return solver, name, failed
    return None, None, failed


def choose_solver(spec: KindSpec, geometry: Geometry
                  ) -> tuple[ClosedFormSolver | None, str, str]:
    """The IK solver of an arm: ``(closed-form solver or None, name, reason)``.

    The families are tried in order (docs/kinematics.md, "Solvers"): the project's own
    closed forms on the chain as it is, then on the chain with rounded URDF values snapped
    (refined on the real model), then EAIK's subproblem decompositions; the numerical solver
    only when none applies.
    """
    if spec.kind == 'cartesian':
        return None, 'linear (Cartesian axes)', 'prismatic axes: the pose is linear in q'
    snapped, dev = snap_geometry(geometry)
    approx = (f' (URDF values snapped by {dev:.2g}, refined on the real model)'
              if dev > 0.0 else '')
    attempts: list[tuple[str, Callable[[], ClosedFormSolver]]] = []
    if spec.kind == 'scara':
        attempts = [('closed form: SCARA', lambda: ScaraSolver(geometry)),
                    ('closed form: SCARA' + approx, lambda: ScaraSolver(snapped))]
    elif spec.axis_num == 5:
        attempts = [('closed form: 5-axis planar arm', lambda: PlanarArmSolver(geometry)),
                    ('closed form: 5-axis planar arm' + approx,
                     lambda: PlanarArmSolver(snapped))]
    elif spec.axis_num == 6:
        attempts = [('closed form: planar arm, spherical wrist',
                     lambda: PlanarArmSolver(geometry)),
                    ('closed form: planar arm, spherical wrist' + approx,
                     lambda: PlanarArmSolver(snapped)),
                    ('closed form: subproblem decomposition (EAIK)',
                     lambda: DecomposedSolver(geometry))]
    elif spec.axis_num == 7:
        attempts = [('closed form: S-R-S at the swivel angle', lambda: SrsSolver(geometry)),
                    ('closed form: S-R-S at the swivel angle' + approx,
                     lambda: SrsSolver(snapped)),
                    ('closed form J1-J6 (EAIK) + 1-D search of J7 for the swivel',
                     lambda: LockedJointSolver(geometry))]
    solver, name, failed = _first(attempts)
    if solver is None:
        return None, 'numerical (Levenberg-Marquardt, seeded restarts)', \
            'no closed form applies: ' + '; '.join(failed)
    return solver, _named(solver, name), ('the chain has the structure' if not failed
                                          else '; '.join(failed))


def numeric_seeder(spec: KindSpec, geometry: Geometry) -> DecomposedSolver | None:
    """Closed-form seeds for the numerical IK of a 6-axis arm without a closed form: the
    branches of the same arm with a spherical wrist through its J4 / J5 crossing, or
    ``None``."""
    if spec.kind != 'articulated' or spec.axis_num != 6:
        return None
    approx = spherical_wrist_approximation(geometry)
    if approx is None:
        return None
    try:
        return DecomposedSolver(approx)       # its least-squares answers seed too
    except GeometryMismatch:
        return None


def _named(solver, name):
    if isinstance(solver, DecomposedSolver):
        name = f'{name}: {solver.family}' + (
            f' (URDF values snapped by {solver.deviation:.2g}, refined on the real model)'
            if solver.deviation else '')
    elif isinstance(solver, LockedJointSolver):
        name = f'{name}: {solver.inner.family}' + (
            f' (snapped by {solver.inner.deviation:.2g}, refined)' if solver.inner.deviation
            else '')
    return name


class Kinematics(ArmModel):
    """Kinematics of one robot configuration: FK / Jacobian (:class:`ArmModel`), the kind's
    task, posture and IK.

    :param cfg: the robot configuration.
    :param units: ACT units used in error messages (default mm / deg).
    :ivar spec: the kind's rules (:class:`~act_interface.robot.KindSpec`).
    :ivar task: its task space (``None`` for the 1-axis robot: no Cartesian motion).
    :ivar solver_name: the IK solver the arm got (closed-form family or numerical).
    :ivar solver_reason: why: the structure found, or why each closed form did not apply.
    """

    def __init__(self, cfg: RobotConfig, units: Units | None = None) -> None:
        super().__init__(cfg)
        self.units = units or Units('mm_deg')
        self.kind = cfg.kind
        self.spec = kind_of(cfg)
        self.task = task_for(self.spec)
        self.analytic, self.solver_name, self.solver_reason = choose_solver(self.spec,
                                                                            self.geometry)
        self.postures = Postures(self, self.spec, self.analytic)
        if isinstance(self.analytic, LockedJointSolver):
            self.analytic.bind(self.postures.elbow_angle, self)
        seeder = None
        if self.analytic is None:
            seeder = numeric_seeder(self.spec, self.geometry)
            if seeder is not None:
                self.solver_name = ('numerical (Levenberg-Marquardt from the closed-form '
                                    'branches of the arm with a spherical wrist, restarts)')
        self.solver = IkSolver(self, self.spec, self.task, self.postures, self.units, seeder)
        self._revolute = self.solver.revolute

    # ------------------------------------------------------------------ posture, elbow
    def posture(self, q: VectorLike) -> int:
        """struct_flag bits of ``q`` (see :meth:`Postures.posture`)."""
        return self.postures.posture(q)

    def elbow_angle(self, q: VectorLike) -> float:
        """Swivel angle of the elbow (rad, 7-axis; 0 for other kinds)."""
        return self.postures.elbow_angle(q)

    def supports_cartesian_motion(self, op: str) -> bool:
        """Whether the kind allows a Cartesian motion ``op`` ('linear', 'ptp', 'circular')."""
        return self.spec.supports(op)

    # ------------------------------------------------------------------ IK
    def kept_error(self, q: VectorLike, tcp_in_robot: FloatArray,
                   robot_in_base: FloatArray | None = None,
                   tcp_in_flange: FloatArray | None = None) -> tuple[float, float]:
        """(position_error_m, rotation_error_rad) of the components the kind keeps."""
        return self.solver.kept_error(q, tcp_in_robot, robot_in_base, tcp_in_flange)

    def ik(self, tcp_in_robot: npt.ArrayLike, q_current: npt.ArrayLike, struct_flag: int = 0,
           elbow: float | None = 0.0, robot_in_base: npt.ArrayLike | None = None,
           tcp_in_flange: npt.ArrayLike | None = None,
           limits: JointLimits | npt.ArrayLike | None = None) -> IkResult:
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

    def ik_track(self, tcp_in_robot: npt.ArrayLike, q_seed: npt.ArrayLike,
                 elbow: float | None = None, robot_in_base: npt.ArrayLike | None = None,
                 tcp_in_flange: npt.ArrayLike | None = None,
                 limits: JointLimits | npt.ArrayLike | None = None) -> IkResult:
        """Local solve from a nearby seed (path following: no branch jump).

        A few Newton steps on the kept residual; the 7-axis arm with a given ``elbow`` uses the
        closed form at that swivel and the candidate nearest the seed.  Falls back to
        :meth:`ik` (nearest posture) when Newton does not converge.
        """
        return self.solver.ik_track(tcp_in_robot, q_seed, elbow, robot_in_base, tcp_in_flange,
                                    limits)
