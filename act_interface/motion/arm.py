"""What the planners need of an arm's kinematics, as a type: :class:`ArmKinematics`.

:class:`act_interface.kinematics.Kinematics` is the one implementation; it is built on this
package (its :class:`~act_interface.motion.JointLimits`), so the planners cannot import it
and name its shape instead (structural types: nothing registers or inherits).
"""

from __future__ import annotations

from typing import Protocol

from act_interface.geometry import FloatArray, VectorLike
from act_interface.robot import KindSpec, RobotConfig

__all__ = ['ArmGeometry', 'ArmKinematics', 'ArmTask', 'IkAnswer', 'JointPath', 'JointRates',
           'ULimits']


class ArmTask(Protocol):
    """The kept components of a control point target (kinematics.tasks.Task)."""

    @property
    def keeps_rotation(self) -> bool: ...

    def error(self, T: FloatArray, T_target: FloatArray,
              frame: FloatArray | None = None) -> FloatArray: ...

    def residual(self, T: FloatArray, T_target: FloatArray, Jv: FloatArray, Jw: FloatArray,
                 frame: FloatArray | None = None) -> tuple[FloatArray, FloatArray]: ...


class ArmGeometry(Protocol):
    """Joint axes and points at q = 0, base frame (kinematics.analytic.Geometry)."""

    @property
    def n(self) -> int: ...
    @property
    def kinds(self) -> list[str]: ...
    @property
    def axis(self) -> FloatArray: ...
    @property
    def point(self) -> FloatArray: ...
    @property
    def F0(self) -> FloatArray: ...


class IkAnswer(Protocol):
    """An IK solution, SI (kinematics.IkResult)."""

    @property
    def q(self) -> FloatArray: ...
    @property
    def position_error_m(self) -> float: ...
    @property
    def rotation_error_rad(self) -> float: ...
    @property
    def struct_flag(self) -> int: ...
    @property
    def elbow(self) -> float: ...


class ArmKinematics(Protocol):
    """FK, Jacobian, posture and IK of one arm (kinematics.Kinematics): the methods and
    attributes the planners call, with its units (SI, 4x4 poses)."""

    @property
    def cfg(self) -> RobotConfig: ...
    @property
    def spec(self) -> KindSpec: ...
    @property
    def task(self) -> ArmTask | None: ...
    @property
    def geometry(self) -> ArmGeometry: ...

    def tcp_in_robot(self, q: VectorLike, robot_in_base: FloatArray | None = None,
                     tcp_in_flange: FloatArray | None = None) -> FloatArray: ...

    def tcp_in_base(self, q: VectorLike,
                    tcp_in_flange: FloatArray | None = None) -> FloatArray: ...

    def control_point(self, q: VectorLike, tcp_in_flange: FloatArray | None = None
                      ) -> tuple[FloatArray, FloatArray, FloatArray]: ...

    def posture(self, q: VectorLike) -> int: ...

    def elbow_angle(self, q: VectorLike) -> float: ...

    def ik(self, tcp_in_robot: FloatArray, q_current: FloatArray, struct_flag: int = 0,
           elbow: float | None = 0.0, robot_in_base: FloatArray | None = None,
           tcp_in_flange: FloatArray | None = None,
           limits: FloatArray | None = None) -> IkAnswer: ...

    def ik_track(self, tcp_in_robot: FloatArray, q_seed: FloatArray,
                 elbow: float | None = None, robot_in_base: FloatArray | None = None,
                 tcp_in_flange: FloatArray | None = None,
                 limits: FloatArray | None = None) -> IkAnswer: ...


#: per-joint ``(velocity, acceleration, jerk)`` limit arrays (SI), as
#: :meth:`~act_interface.motion.MotionSettings.joint_limits` gives them
JointRates = tuple[FloatArray, FloatArray, FloatArray]
#: ``(V, A, J)``: limits of a path parameter's speed, acceleration and jerk
ULimits = tuple[float, float, float]


class JointPath(Protocol):
    """A joint path ``q(u)``, ``u`` in [0, 1] (JointSpline, CompositePath, SampledPath)."""

    @property
    def segments(self) -> int: ...

    def eval_many(self, us: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]: ...
