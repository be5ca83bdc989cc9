"""The emergency-stop input of the simulated robot and the alarm it latches.

Pressing it raises alarm 0x1 (the servo goes off: :class:`~act_interface.sim.Simulation` does
that); the alarm stays until the input is released *and* the alarms are cleared, and servo on
is refused until then.
"""

from __future__ import annotations

from act_interface import errors
from act_interface.codes import ALARM_EMERGENCY_STOP

__all__ = ['EmergencyStop']


class EmergencyStop:
    """The e-stop input and the simulation's active alarms."""

    def __init__(self):
        self.pressed = False
        self._alarms: set[int] = set()

    @property
    def alarms(self) -> tuple[int, ...]:
        """Active alarm codes, sorted."""
        return tuple(sorted(self._alarms))

    def press(self) -> None:
        self.pressed = True
        self._alarms.add(ALARM_EMERGENCY_STOP)

    def release(self) -> None:
        """Release the input (the alarm stays until :meth:`clear_alarms`)."""
        self.pressed = False

    def clear_alarms(self) -> bool:
        """Clear the alarms whose cause is gone; True if no alarm remains."""
        if not self.pressed:
            self._alarms.discard(ALARM_EMERGENCY_STOP)
        return not self._alarms

    def check_servo_on(self) -> None:
        """:raises errors.StatusError: the input is pressed or its alarm is not cleared."""
        if self.pressed or ALARM_EMERGENCY_STOP in self._alarms:
            raise errors.StatusError(
                'servo on refused: emergency stop '
                + ('is pressed (release it, then clearAlarms)' if self.pressed
                   else 'alarm 0x1 is active (clearAlarms first)'))
