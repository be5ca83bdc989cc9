"""The safety monitor: the alarms the control loop raises from what it measures.

Once per cycle, after the feedback: collisions in the simulation (0x401), the e-stop input
(0x1), the tracking error (0x400: measured far from commanded; with a lagging backend, far
from every command of its tracking window: the commanded path) and the joint and Cartesian
soft limits (0x4, 0x5: measured beyond them by a margin).  clearAlarms acknowledges what
persists (:meth:`SafetyMonitor.acknowledge`): a contact already there, or the arm still outside
a limit it may now move back from.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from act_interface.codes import (
    ALARM_CARTESIAN_SOFT_LIMIT,
    ALARM_COLLISION,
    ALARM_EMERGENCY_STOP,
    ALARM_JOINT_SOFT_LIMIT,
    ALARM_TRACKING_ERROR,
    FAULT,
)
from act_interface.core.robot_units import RobotUnits
from act_interface.core.types import (
    CART_LIMIT_MARGIN_M,
    SOFT_LIMIT_MARGIN,
    TRACKING_LIMIT,
    Snapshot,
)
from act_interface.geometry import FloatArray
from act_interface.motion import CartesianBox, JointLimits, MotionSettings
from act_interface.robot import KindSpec

if TYPE_CHECKING:
    from act_interface.backend import Backend

#: A contact pair counts as still touching this many check cycles after it was last seen
#: (0.2 s at 4 ms): clearAlarms acknowledges it, and it alarms again only once apart that long.
CONTACT_MEMORY_CYCLES = 50

__all__ = ['SafetyMonitor']


class SafetyMonitor:
    """The alarms of one robot's measured state.

    :param raise_alarm: ``(code, type, description) -> None`` (the core's).
    :param lock: the core's state lock (guards the acknowledgement state).
    """

    def __init__(self, robot_units: RobotUnits, spec: KindSpec,
                 raise_alarm: Callable[[int, int, str], None], lock: threading.RLock) -> None:
        self.robot_units = robot_units
        self.units = robot_units.units
        self.spec = spec
        self._raise = raise_alarm
        self._lock = lock
        kinds = robot_units.joint_kinds
        self.limit_margin = np.array([SOFT_LIMIT_MARGIN[k] for k in kinds])
        self.tracking_limit = np.array([TRACKING_LIMIT[k] for k in kinds])
        self._acked_contacts: set = set()
        # contact pair -> the check cycle it was last seen in: a pair resting on the floor
        # flickers in and out of contact from one cycle to the next
        self._last_seen: dict = {}
        self._cycle = 0
        self._limit_ack = False
        # (settings, JointLimits, CartesianBox) cache
        self._limits: tuple[object, JointLimits | None, CartesianBox | None] = (None, None, None)

    def _limit_objects(self, settings) -> tuple[JointLimits, CartesianBox]:
        """The limit objects of the settings in force (settings are replaced, never changed)."""
        if self._limits[0] is not settings:
            self._limits = (settings, JointLimits(settings.joint_soft_limits),
                            CartesianBox(settings.cart_soft_limits))
        joints, box = self._limits[1], self._limits[2]
        assert joints is not None and box is not None   # made for the settings above
        return joints, box

    def check(self, snap: Snapshot, backend: Backend, alarms: dict, servo_on: bool,
              q_command: FloatArray, settings: MotionSettings) -> None:
        """The checks of one cycle (see the module docstring).

        :param q_command: the commanded joints (``(n,)``), or the commands the measured state
            may match (``(k, n)``: a lagging backend's tracking window).
        """
        contacts = backend.contacts()
        self._cycle += 1
        if contacts or self._last_seen:   # (no contact now nor lately: nothing changes)
            self._check_contacts(contacts)
        if backend.emergency_stop_active and ALARM_EMERGENCY_STOP not in alarms:
            self._raise(ALARM_EMERGENCY_STOP, FAULT, 'emergency stop')
        if not servo_on or not snap.feedback_fresh:
            return
        if not alarms and self._tracking(snap.q, q_command):
            return
        self._soft_limits(snap, settings)

    def _check_contacts(self, contacts) -> None:
        keys = {(c.kind, c.link_a, c.link_b) for c in contacts}
        with self._lock:
            for key in keys:
                self._last_seen[key] = self._cycle
            recent = {key for key, seen in self._last_seen.items()
                      if self._cycle - seen < CONTACT_MEMORY_CYCLES}
            self._last_seen = {key: self._last_seen[key] for key in recent}
            # Contacts acknowledged by clearAlarms may persist (or flicker) while the arm
            # moves away; only a new touching pair, or one apart for a while, raises the
            # alarm again.
            self._acked_contacts &= recent
            new = [c for c in contacts if (c.kind, c.link_a, c.link_b) not in self._acked_contacts]
        if new:
            self._raise(ALARM_COLLISION, FAULT,
                        'collision in simulation: ' + ', '.join(str(c) for c in new))

    def _tracking(self, q, q_command) -> bool:
        """Measured far from commanded: blocked, overloaded or a motor too weak (0x400).
        Against a window of commands: far from the nearest of them (the arm lags, but on
        the commanded path)."""
        lim = self.tracking_limit
        window = np.ndim(q_command) == 2
        err_all = np.abs(np.atleast_2d(q_command) - q)
        ratio = np.max(err_all / lim, axis=1)
        k = int(np.argmin(ratio))
        if ratio[k] <= 1.0:
            return False
        err = err_all[k]
        i = int(np.argmax(err / lim))
        scale, unit = self.robot_units.scales[i], self.robot_units.unit_names[i]
        what = (f'the commanded path (the nearest command of the last {len(ratio)} cycles)'
                if window else 'its command')
        self._raise(ALARM_TRACKING_ERROR, FAULT,
                    f'tracking error: joint {self.robot_units.names[i]} is '
                    f'{err[i] * scale:.3g} {unit} from {what} (limit {lim[i] * scale:.3g} '
                    f'{unit}): blocked or overloaded')
        return True

    def all_inside(self, snap: Snapshot, settings: MotionSettings) -> bool:
        """All joints and the control point inside their soft limits (with the margins)."""
        joints, box = self._limit_objects(settings)
        if not joints.inside(snap.q, self.limit_margin):
            return False
        if not self.spec.has_cartesian:
            return True
        return box.inside(snap.tcp_in_robot[:3, 3], CART_LIMIT_MARGIN_M)

    def _soft_limits(self, snap: Snapshot, settings) -> None:
        """Alarms 0x4 / 0x5 when a measured value crossed its soft limit (by the margin)."""
        if not self._limit_ack and self.all_inside(snap, settings):
            return  # every cycle's case: the checks below would find nothing, change nothing
        joints, box = self._limit_objects(settings)
        i = joints.first_outside(snap.q, self.limit_margin)
        if i is not None and not self._limit_ack:
            scale, unit = self.robot_units.scales[i], self.robot_units.unit_names[i]
            self._raise(ALARM_JOINT_SOFT_LIMIT, FAULT,
                        f'joint {self.robot_units.names[i]} at {snap.q[i] * scale:.4g} {unit} '
                        f'crossed its soft limit {joints.lower[i] * scale:.4g} .. '
                        f'{joints.upper[i] * scale:.4g} {unit}')
        k = None
        if self.spec.has_cartesian:
            p = snap.tcp_in_robot[:3, 3]
            k = box.first_outside(p, CART_LIMIT_MARGIN_M)
            if k is not None and not self._limit_ack:
                L = self.units.length
                self._raise(ALARM_CARTESIAN_SOFT_LIMIT, FAULT,
                            f'control point {"xyz"[k]} = {p[k] * L:.4g} '
                            f'{self.units.length_name} crossed the Cartesian soft limit '
                            f'{box.lower[k] * L:.4g} .. {box.upper[k] * L:.4g}')
        if self._limit_ack and joints.inside(snap.q) and (
                not self.spec.has_cartesian or box.inside(snap.tcp_in_robot[:3, 3])):
            # back inside the limits themselves, not only the alarm's margin band: an arm
            # halted at the band's edge settles a little back into it, and a reset there
            # re-raised the alarm as it wavered across the edge
            self._limit_ack = False

    def acknowledge(self, alarms: dict) -> None:
        """clearAlarms: what persists without being a new event is acknowledged (under the
        core's lock)."""
        if ALARM_JOINT_SOFT_LIMIT not in alarms and ALARM_CARTESIAN_SOFT_LIMIT not in alarms:
            self._limit_ack = True  # until the arm is back inside its limits
        if ALARM_COLLISION not in alarms:
            # The collision is over once the arm stood still; the user may move it away.
            self._acked_contacts = set(self._last_seen)   # touching, or lately
