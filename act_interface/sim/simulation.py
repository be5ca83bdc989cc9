"""PyBullet simulation backend: one simulated arm (+ gripper) per :class:`Simulation`.

ROS-free.  It implements :class:`act_interface.backend.Backend` (what the core commands and
reads; its feedback is always fresh and measures the cycle's command at once).  The clock
owner (the node's control thread, or a test) calls, once per command cycle::

    sim.command(q, qd, gripper)     # setpoint of the executor for the end of this cycle
    sim.step()                      # one command cycle of physics
    fb = sim.feedback()             # what the simulated sensors measure
    sim.collisions()                # self / floor / obstacle contacts -> alarm and stop

:class:`Simulation` is the facade over the parts (see ``docs/simulation.md``): the world
(:mod:`~act_interface.sim.world`: own physics client, floor, solver, clock), the arm's model
(:mod:`~act_interface.sim.model`), its drives and brakes (:mod:`~act_interface.sim.drives`),
the gripper (:mod:`~act_interface.sim.gripper`), the contacts
(:mod:`~act_interface.sim.contacts`), the boxes of the cell (:mod:`~act_interface.sim.boxes`),
the e-stop (:mod:`~act_interface.sim.estop`) and the feedback
(:mod:`~act_interface.sim.feedback`).
"""

from __future__ import annotations

import math

import numpy as np

from act_interface import errors
from act_interface.sim.boxes import Boxes
from act_interface.sim.contacts import (
    CONTACT_TOLERANCE_M,
    Contact,
    ContactMonitor,
    filter_collisions,
)
from act_interface.sim.drives import POSITION_GAIN, ArmDrives, check_joints, install_motors
from act_interface.sim.estop import EmergencyStop
from act_interface.sim.feedback import Feedback, measure
from act_interface.sim.gripper import Gripper, finger_gap
from act_interface.sim.model import load_robot
from act_interface.sim.world import OwnsWorld, World
from act_interface.units import MS_PER_S

__all__ = ['Simulation']


class Simulation(OwnsWorld):
    """PyBullet simulation of one arm of a :class:`~act_interface.robot.config.RobotConfig`.

    The robot starts servo-off (brakes hold) at ``cfg.home`` with the gripper open.

    :param cfg: the robot configuration (URDF, joints, gripper, command cycle).
    :param gui: open the PyBullet GUI (one per process) instead of a DIRECT client.
    :param cycle_s: physics step, s; default ``cfg.cmd_cycle_s``.
    :param realtime: make :meth:`step` sleep so that simulated time keeps wall-clock pace;
        default runs as fast as it is called.
    :param position_gain: ``kp`` of the position motor per step (0 < kp <= 1): the fraction
        of the position error removed per cycle when the motor is not force-limited.
    """

    #: contact points closer than this (m) count as touching (the contacts' constant; each
    #: tuning constant lives in the module of its part).
    CONTACT_TOLERANCE_M = CONTACT_TOLERANCE_M
    #: :class:`~act_interface.backend.Backend`: the feedback after :meth:`step` measures the
    #: cycle's command (no transport between the core and the arm)
    name = 'simulation'
    immediate_feedback = True
    tracking_window_s = 0.0
    feedback_timeout_s = 0.0
    command_lead_s = 0.0
    arrival_tolerance_rad = arrival_tolerance_m = arrival_timeout_s = 0.0   # (not lagging)

    def __init__(self, cfg, gui: bool = False, cycle_s: float | None = None,
                 realtime: bool = False, position_gain: float | None = None):
        self.cfg = cfg
        self.n = int(cfg.axis_num)
        self.dt = float(cycle_s) if cycle_s is not None else cfg.cmd_cycle_s
        if not (math.isfinite(self.dt) and 1e-5 <= self.dt <= 0.1):
            raise errors.ActValueError(f'simulation cycle {self.dt * MS_PER_S:.4g} ms is '
                                       f'outside 0.01 .. 100 ms')
        kp = POSITION_GAIN if position_gain is None else float(position_gain)
        if not (0.0 < kp <= 1.0):
            raise errors.ActValueError(f'position_gain {kp} must be in (0, 1]')
        self.kp = kp
        self.realtime = bool(realtime)
        self.gui = bool(gui)
        self._world = World(self.dt, self.gui, self.realtime)
        self._pc = self._world.client  # the physics client id of this instance
        try:
            self._build()
        except BaseException:
            self.close()
            raise

    def _build(self) -> None:
        """The world, the arm and its parts, in the order the physics is set up."""
        self._world.build()
        self._model = load_robot(self._pc, self.cfg)
        filter_collisions(self._model, self._world.floor, self.cfg.disabled_collisions)
        install_motors(self._model, self.kp)
        self._world.place_camera()
        self._boxes = Boxes(self._pc, self.gui)
        self._contacts = ContactMonitor(self._world, self._model, self._boxes)
        self._estop = EmergencyStop()
        self._drives = ArmDrives(self._model, self.cfg.joints, self.dt, self.kp)
        self._gripper = (Gripper(self._model, self.cfg.gripper, self.dt, self.kp)
                         if self.cfg.gripper is not None else None)
        self.reset(np.asarray(self.cfg.home, dtype=float), None)

    # ------------------------------------------------------------------ state

    def reset(self, q, gripper: float | None = None) -> None:
        """Teleport the arm to ``q`` (SI) at rest, the gripper to ``gripper`` (m; default
        open); motor targets follow, so nothing moves afterwards.  Servo state and alarms are
        unchanged; simulated time restarts at 0."""
        q = check_joints(q, self.n, self.cfg.name, 'reset')
        g = self._gripper
        if g is not None:
            gpos = g.spec.open if gripper is None else g.clamp(gripper, 'reset')
        self._drives.reset(q)
        if g is not None:
            g.reset(gpos)
        self._world.restart_clock()
        self._contacts.invalidate()

    def start(self, q, gripper: float | None = None) -> None:
        """:class:`~act_interface.backend.Backend`: the core's start places the arm
        (:meth:`reset`)."""
        self.reset(q, gripper)

    @property
    def has_gripper(self) -> bool:
        return self._gripper is not None

    def fault(self) -> str:
        """Nothing stands between the core and the simulated arm: never a fault."""
        return ''

    def motion_failures(self) -> list:
        """No controller of its own refuses motions: always empty."""
        return []

    def gripper_outcome(self, motion_id: int):
        """Not needed: a gripper motion ends with its time law (``immediate_feedback``)."""
        return None

    @property
    def servo_on(self) -> bool:
        return self._drives.servo_on

    @property
    def time(self) -> float:
        """Simulated time since the last :meth:`reset`, s."""
        return self._world.time

    @property
    def alarms(self) -> tuple[int, ...]:
        return self._estop.alarms

    @property
    def emergency_stop_active(self) -> bool:
        """The emergency-stop input is pressed (set by :meth:`emergency_stop`)."""
        return self._estop.pressed

    def set_servo(self, on: bool) -> None:
        """Servo on: the motors take over from the brakes at the measured position (no jump).
        Servo off: brakes stop the arm and hold it where it stopped.

        :raises errors.StatusError: servo on while the emergency stop is active or its alarm
            is not cleared.
        """
        on = bool(on)
        if on == self._drives.servo_on:
            return
        if on:
            self._estop.check_servo_on()
            self._drives.switch_on()
        else:
            self._drives.switch_off()
        # The gripper keeps its setpoint: it stood still at it, or squeezes an object short
        # of it (taking the measured position would let go of the object).
        if self._gripper is not None:
            self._gripper.stop()

    def emergency_stop(self) -> None:
        """The emergency-stop input: raises alarm 0x1 and switches the servos off (brakes).

        The alarm stays until :meth:`release_emergency_stop` and then :meth:`clear_alarms`."""
        self._estop.press()
        self.set_servo(False)

    def press_emergency_stop(self) -> None:
        """Latch the emergency-stop input and its alarm 0x1 only (a flag, safe from any
        thread); the caller switches the servos off in its next cycle (:meth:`set_servo`)."""
        self._estop.press()

    def release_emergency_stop(self) -> None:
        """Release the emergency-stop input (the alarm stays until :meth:`clear_alarms`)."""
        self._estop.release()

    def clear_alarms(self) -> bool:
        """Clear the simulation's alarms whose cause is gone.

        :returns: True if no alarm remains."""
        return self._estop.clear_alarms()

    # ------------------------------------------------------------------ cycle

    def command(self, q, qd=None, gripper: float | None = None) -> None:
        """Setpoint for the end of the next cycle: joint positions ``q`` (SI), velocities
        ``qd`` (feed-forward; default 0) and the gripper position (m; default unchanged).

        Ignored while the servos are off (the brakes hold; the executor is halted then).

        :raises errors.ActValueError: wrong length, NaN or infinity.
        """
        name = self.cfg.name
        q = check_joints(q, self.n, name, 'command')
        qd = (np.zeros(self.n) if qd is None
              else check_joints(qd, self.n, name, 'command velocity'))
        if gripper is not None:
            if self._gripper is None:
                raise errors.NotSupportedError(f'{name} has no gripper')
            gripper = self._gripper.clamp(gripper, 'command')
        if not self._drives.servo_on:
            return
        self._drives.command(q, qd)
        if self._gripper is not None:
            if gripper is not None:
                self._gripper.command(gripper)
            else:
                self._gripper.stop()

    def command_setpoint(self, cmd) -> None:
        """:class:`~act_interface.backend.Backend`: a :class:`~act_interface.backend.
        JointCommand` as :meth:`command` (positions, velocities, gripper)."""
        self.command(cmd.q, cmd.qd, cmd.gripper)

    def set_gripper_force(self, force_n: float | None) -> None:
        """The fingers' force limit from now on (N; ``None`` = the config's ``max_force``,
        larger values are capped there)."""
        if self._gripper is None:
            raise errors.NotSupportedError(f'{self.cfg.name} has no gripper')
        self._gripper.set_force_limit(force_n)

    def step(self) -> None:
        """Advance the physics by one command cycle (sleeps first with ``realtime=True``)."""
        self._drives.apply()
        if self._gripper is not None:
            self._gripper.apply(self._drives.servo_on)
        self._world.step()
        if self._gripper is not None:
            self._gripper.stop()
        self._contacts.detect()
        self._drives.after_step()

    def feedback(self) -> Feedback:
        """The measured state after the last step."""
        return measure(self.time, self._drives, self._gripper, self.alarms)

    # ------------------------------------------------------------------ collisions

    def contacts(self) -> list[Contact]:
        """Touching pairs at the pose after the last step (self, floor, object), deepest
        first."""
        return self._contacts.contacts()

    def collisions(self) -> list[str]:
        """Self / floor / obstacle contacts of the last step as readable strings
        (``'self: link_2 - link_5 (0.31 mm)'``); empty when nothing touches."""
        return [str(c) for c in self.contacts()]

    def add_box(self, size_m, position_m, rpy=(0.0, 0.0, 0.0), mass_kg: float = 0.0,
                name: str | None = None, friction: float = 1.0) -> str:
        """Add a box (a test object), world frame = the arm's base frame.

        :param size_m: edge lengths (x, y, z), m.
        :param position_m: centre, m.
        :param rpy: orientation, rad (``Rz(yaw) Ry(pitch) Rx(roll)``).
        :param mass_kg: 0 = fixed in space (an obstacle, or an object the gripper closes on
            without holding it); > 0 = a free body (falls, can be grasped).
        :param friction: lateral (Coulomb) friction coefficient.
        :returns: the box name (``box_1``, ... unless given).
        """
        name = self._boxes.add(size_m, position_m, rpy, mass_kg, name, friction)
        self._contacts.invalidate()
        return name

    def remove_box(self, name: str) -> None:
        self._boxes.remove(name)
        self._contacts.invalidate()

    def box_in_world(self, name: str) -> np.ndarray:
        """Pose of a box (4x4, base frame)."""
        return self._boxes.pose(name)

    # ------------------------------------------------------------------ geometry

    @property
    def finger_links(self) -> list[str]:
        """URDF links moved by the gripper's finger joints, in ``cfg.gripper.joints`` order."""
        return [self._model.link_name[j] for j in self._model.fingers]

    @property
    def link_names(self) -> list[str]:
        return self._model.link_names

    def link_in_world(self, link: str) -> np.ndarray:
        """Pose of a URDF link frame (4x4) in the world = the arm's base frame, measured."""
        return self._model.link_in_world(link)

    def link_aabb(self, link: str) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounds (lower, upper corner, m, world frame) of a link's collision
        shapes (Bullet's, so they include its small collision margin)."""
        return self._model.link_aabb(link)

    def finger_gap(self) -> float:
        """Distance between the collision shapes of the first two fingers, m (closest points;
        negative if they overlap).  An independent measure of how far the gripper is open."""
        return finger_gap(self._model, self.cfg.name)

    # ------------------------------------------------------------------ end

