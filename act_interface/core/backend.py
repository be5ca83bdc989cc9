"""What the core needs of the arm it drives, as a type: :class:`RobotBackend`.

The simulation (:class:`act_interface.sim.Simulation`) is one; a real driver is another.
The core sits below ``sim`` in the layers, so it names the shape it calls instead of
importing it (structural types: nothing registers or inherits).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

from act_interface.geometry import FloatArray

__all__ = ['BackendFeedback', 'RobotBackend']


class BackendFeedback(Protocol):
    """What the sensors measured at the end of the last step, SI (sim.Feedback)."""

    @property
    def time(self) -> float: ...
    @property
    def q(self) -> FloatArray: ...
    @property
    def qd(self) -> FloatArray: ...
    @property
    def effort(self) -> FloatArray: ...
    @property
    def gripper(self) -> float | None: ...
    @property
    def gripper_velocity(self) -> float | None: ...
    @property
    def gripper_force(self) -> float | None: ...
    @property
    def gripper_blocked(self) -> bool: ...


class RobotBackend(Protocol):
    """The arm: commands in, measurements out, one control cycle per :meth:`step`."""

    @property
    def emergency_stop_active(self) -> bool: ...

    def reset(self, q: FloatArray, gripper: float | None = None) -> None: ...

    def set_servo(self, on: bool) -> None: ...

    def press_emergency_stop(self) -> None: ...

    def release_emergency_stop(self) -> None: ...

    def clear_alarms(self) -> bool: ...

    def command(self, q: FloatArray, qd: FloatArray | None = None,
                gripper: float | None = None) -> None: ...

    def set_gripper_force(self, force_n: float | None) -> None: ...

    def step(self) -> None: ...

    def feedback(self) -> BackendFeedback: ...

    def contacts(self) -> Sequence[Any]: ...
