"""PyBullet simulation backend: one simulated arm (+ gripper) per :class:`Simulation`.

ROS-free.  The clock owner (the node's control thread, or a test) calls, once per command
cycle::

    sim.command(q, qd, gripper)     # setpoint of the executor for the end of this cycle
    sim.step()                      # one command cycle of physics
    fb = sim.feedback()             # what the simulated sensors measure
    sim.collisions()                # self / floor / obstacle contacts -> alarm and stop

Design (see ``docs/simulation.md``):

- every instance has its own physics client (DIRECT by default, GUI on request), so several
  arms in one process never share a world;
- the physics time step is the command cycle, gravity is on, the floor is a plane at z = 0;
- joints are driven by Bullet's position motor (a velocity constraint whose target is
  ``kp * (q_target - q) / dt + qd_target``) limited to the joint's ``max_effort``: the motor
  compensates gravity and inertia up to that force and no further, so feedback lags a step
  command and sags under a load it cannot carry;
- feedback is read back from the physics (``getJointStates``), never echoed from the command;
- servo off engages brakes: a velocity brake until the joints stand still, then a position
  hold at the measured position, both with ``BRAKE_EFFORT_FACTOR * max_effort``;
- collisions come from contact points at the pose reached by the last step; pairs that touch
  by design (links joined by a joint or rigidly by fixed joints, the gripper's own links,
  fingers on an object) are filtered out of the physics and the report.
"""

from __future__ import annotations

import itertools
import math
import os
import pathlib
import sys
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np
import pybullet as pb

from act_interface import errors, units
from act_interface.codes import ALARM_EMERGENCY_STOP

#: alarm code of the emergency stop (spec section 3).

_FLOOR = 'floor'


@dataclass(frozen=True)
class Feedback:
    """What the simulated sensors measure at the end of the last step (SI).

    :ivar time: simulated time, s (number of steps x cycle).
    :ivar q: measured joint positions (rad | m), ``axis_num`` values.
    :ivar qd: measured joint velocities (rad/s | m/s).
    :ivar effort: motor torque / force applied in the last step (N m | N), gravity included.
    :ivar gripper: measured position of the gripper axis (finger joint 0), m; ``None``
        without a gripper.
    :ivar gripper_velocity: m/s (``None`` without a gripper).
    :ivar gripper_force: force of the gripper motor in the closing direction, N (> 0 while
        squeezing; ``None`` without a gripper).
    :ivar gripper_blocked: the fingers are stopped short of their target by an object while
        pushing with (nearly) the full ``max_force``: "closed on an object".
    :ivar servo_on: servo state (False: brakes hold).
    :ivar alarms: active alarm codes raised by the simulation (``ALARM_EMERGENCY_STOP``).
    :ivar saturated: per joint, the motor pushed with its full ``max_effort`` in the last
        step (blocked, overloaded or commanded faster than it can follow); the node may
        raise an overload / tracking alarm from it.
    """

    time: float
    q: np.ndarray
    qd: np.ndarray
    effort: np.ndarray
    gripper: float | None = None
    gripper_velocity: float | None = None
    gripper_force: float | None = None
    gripper_blocked: bool = False
    servo_on: bool = False
    alarms: tuple[int, ...] = ()
    saturated: np.ndarray | None = None


@dataclass(frozen=True)
class Contact:
    """One touching pair found in the last step.

    :ivar kind: ``'self'`` (two links of the arm), ``'floor'`` or ``'object'`` (a box of
        :meth:`Simulation.add_box` touched by a link that is not a finger).
    :ivar link_a: the arm link (URDF name).
    :ivar link_b: the other arm link, ``'floor'`` or the box name.
    :ivar depth_m: penetration depth, m (>= 0).
    """

    kind: str
    link_a: str
    link_b: str
    depth_m: float

    def __str__(self) -> str:
        return f'{self.kind}: {self.link_a} - {self.link_b} ({self.depth_m * 1000.0:.2f} mm)'


@dataclass
class _Box:
    name: str
    body: int
    size_m: np.ndarray
    mass_kg: float


@dataclass
class _Drive:
    """Bullet indices and limits of the driven joints, in command order."""

    index: list = field(default_factory=list)
    effort: np.ndarray = None


class Simulation:
    """PyBullet simulation of one arm of a :class:`~act_interface.robot.config.RobotConfig`.

    The robot starts servo-off (brakes hold) at ``cfg.home`` with the gripper open.

    :param cfg: the robot configuration (URDF, joints, gripper, command cycle).
    :param gui: open the PyBullet GUI (one per process) instead of a DIRECT client.
    :param cycle_s: physics step, s; default ``cfg.cmd_cycle_ms / 1000``.
    :param realtime: make :meth:`step` sleep so that simulated time keeps wall-clock pace;
        default runs as fast as it is called.
    :param position_gain: ``kp`` of the position motor per step (0 < kp <= 1): the fraction
        of the position error removed per cycle when the motor is not force-limited.
    """

    #: brake torque (force) = this x the joint's max_effort (brakes are stronger than motors).
    BRAKE_EFFORT_FACTOR = 3.0
    #: below this speed (rad/s | m/s, every joint) the velocity brake turns into a position hold.
    BRAKE_STANDSTILL_SPEED = 1e-3
    #: contact points closer than this (m) count as touching.
    CONTACT_TOLERANCE_M = 1e-4
    #: penetration Bullet leaves uncorrected at a resting contact, m (its default 1e-5).
    CONTACT_SLOP_M = 1e-6
    #: default position gain of the motors (see ``position_gain``).
    POSITION_GAIN = 0.5
    #: integral action of the servo, per cycle: removes what the constraint solver leaves
    #: (it does not converge exactly on a stretched arm or with contacts, e.g. a held part).
    INTEGRAL_GAIN = 0.2
    #: the integral only acts on errors below this (rad | m) and is bounded by it (no wind-up
    #: on a step command, a blocked or overloaded joint).
    INTEGRAL_ZONE = {units.REVOLUTE: math.radians(0.2), units.PRISMATIC: 0.2e-3}
    #: iterations of Bullet's constraint solver per step: free motion (it converges and
    #: exits early) ...
    SOLVER_ITERATIONS = 500
    #: ... and while the robot touches something (contact rows never reach the residual
    #: threshold, so every step would run all iterations: 10x the cost for a held part).
    CONTACT_SOLVER_ITERATIONS = 100
    #: holding force of otherwise undriven movable joints (joints the config does not name).
    PASSIVE_JOINT_EFFORT = 1000.0
    #: "blocked" = gripper force >= this fraction of max_force and target not reached.
    GRIPPER_BLOCKED_FORCE_RATIO = 0.8
    #: and the finger stands further than this (m) from its target.
    GRIPPER_BLOCKED_ERROR_M = 2e-4

    def __init__(self, cfg, gui: bool = False, cycle_s: float | None = None,
                 realtime: bool = False, position_gain: float | None = None):
        self.cfg = cfg
        self.n = int(cfg.axis_num)
        self.dt = float(cycle_s) if cycle_s is not None else cfg.cmd_cycle_ms / 1000.0
        if not (math.isfinite(self.dt) and 1e-5 <= self.dt <= 0.1):
            raise errors.ActValueError(
                f'simulation cycle {self.dt * 1000.0:.4g} ms is outside 0.01 .. 100 ms')
        kp = self.POSITION_GAIN if position_gain is None else float(position_gain)
        if not (0.0 < kp <= 1.0):
            raise errors.ActValueError(f'position_gain {kp} must be in (0, 1]')
        self.kp = kp
        self.realtime = bool(realtime)
        self.gui = bool(gui)

        if gui and sys.platform.startswith('linux') and not os.environ.get('DISPLAY'):
            # PyBullet's GUI would call exit() on "cannot connect to X server": refuse first.
            raise errors.ActError('the PyBullet GUI needs an X display (DISPLAY is not set); '
                                  'run with gui:=false for the DIRECT (headless) simulation')
        self._pc = pb.connect(pb.GUI if gui else pb.DIRECT)
        if self._pc < 0:
            raise errors.ActError('PyBullet could not open a '
                                  + ('GUI (only one per process; is there a display?)'
                                     if gui else 'DIRECT physics client'))
        self._connected = True
        try:
            self._build_world()
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------ set-up

    def _build_world(self) -> None:
        pc = self._pc
        pb.resetSimulation(physicsClientId=pc)
        pb.setGravity(0.0, 0.0, -9.81, physicsClientId=pc)
        pb.setTimeStep(self.dt, physicsClientId=pc)
        # One physics step per command cycle (no substeps).  PyBullet's default solver (50
        # iterations, early exit at residual 1e-7) does not converge on the motor rows of a
        # stretched arm and left 0.01 deg at standstill (5-axis); converging (it usually
        # exits early) keeps every config below 1e-5 deg, at ~2x the step cost (bench_sim).
        pb.setPhysicsEngineParameter(numSubSteps=0, deterministicOverlappingPairs=1,
                                     numSolverIterations=self.SOLVER_ITERATIONS,
                                     solverResidualThreshold=1e-12,
                                     contactSlop=self.CONTACT_SLOP_M, physicsClientId=pc)
        self._iterations = self.SOLVER_ITERATIONS
        self._contact_points = ()
        if self.gui:
            pb.configureDebugVisualizer(pb.COV_ENABLE_GUI, 0, physicsClientId=pc)

        # Floor: an infinite static plane through z = 0, normal +z.
        plane = pb.createCollisionShape(pb.GEOM_PLANE, planeNormal=[0, 0, 1], physicsClientId=pc)
        vis = -1
        if self.gui:
            vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[2, 2, 0.0005],
                                       rgbaColor=[0.8, 0.8, 0.8, 1], physicsClientId=pc)
        self._floor = pb.createMultiBody(0.0, plane, vis, [0, 0, 0], physicsClientId=pc)

        urdf = pathlib.Path(self.cfg.urdf_path)
        if not urdf.is_file():
            raise errors.ConfigError(str(getattr(self.cfg, 'source', self.cfg.name)),
                                     'urdf', str(urdf), 'URDF file not found')
        flags = (pb.URDF_USE_SELF_COLLISION | pb.URDF_USE_INERTIA_FROM_FILE
                 | pb.URDF_MAINTAIN_LINK_ORDER | pb.URDF_USE_IMPLICIT_CYLINDER)
        self._robot = pb.loadURDF(str(urdf), [0, 0, 0], [0, 0, 0, 1], useFixedBase=True,
                                  flags=flags, physicsClientId=pc)
        if self._robot < 0:
            raise errors.ConfigError(str(getattr(self.cfg, 'source', self.cfg.name)),
                                     'urdf', str(urdf), 'PyBullet could not load the URDF')
        self._read_model(urdf)
        self._filter_collisions()
        # Motors take force from the config, not from Bullet's default damping of links.
        for link in range(-1, self._num_links):
            pb.changeDynamics(self._robot, link, linearDamping=0.0, angularDamping=0.0,
                              physicsClientId=pc)
        # Bullet starts every joint with a velocity motor (target 0, some force) that would
        # act as friction: switch them all off before installing our own motors.
        movable = [j for j in range(self._num_links) if self._joint_type[j] != pb.JOINT_FIXED]
        if movable:
            pb.setJointMotorControlArray(self._robot, movable, pb.VELOCITY_CONTROL,
                                         targetVelocities=[0.0] * len(movable),
                                         forces=[0.0] * len(movable), physicsClientId=pc)
        self._passive = [j for j in movable
                         if j not in self._arm.index and j not in self._fingers]
        if self._passive:
            pb.setJointMotorControlArray(
                self._robot, self._passive, pb.POSITION_CONTROL,
                targetPositions=[0.0] * len(self._passive),
                forces=[self.PASSIVE_JOINT_EFFORT] * len(self._passive),
                positionGains=[self.kp] * len(self._passive), physicsClientId=pc)

        if self.gui:
            pb.resetDebugVisualizerCamera(1.6, 45.0, -25.0, [0.0, 0.0, 0.35],
                                          physicsClientId=pc)
        self._boxes: dict[str, _Box] = {}
        self._box_by_body: dict[int, _Box] = {}
        self._alarms: set[int] = set()
        self._estop_input = False
        self.reset(np.asarray(self.cfg.home, dtype=float), None)

    def _read_model(self, urdf: pathlib.Path) -> None:
        pc, r = self._pc, self._robot
        src = str(getattr(self.cfg, 'source', self.cfg.name))
        self._num_links = pb.getNumJoints(r, physicsClientId=pc)
        base_name = pb.getBodyInfo(r, physicsClientId=pc)[0].decode()
        self._link_name = {-1: base_name}
        self._link_index = {base_name: -1}
        self._parent = {-1: None}
        self._joint_type = {}
        joint_index = {}
        for j in range(self._num_links):
            info = pb.getJointInfo(r, j, physicsClientId=pc)
            name, jtype, link, parent = info[1].decode(), info[2], info[12].decode(), info[16]
            joint_index[name] = j
            self._joint_type[j] = jtype
            self._link_name[j] = link
            self._link_index[link] = j
            self._parent[j] = parent
        if self.cfg.base_link != base_name:
            raise errors.ConfigError(src, 'base_link', self.cfg.base_link,
                                     f'the URDF root link is {base_name!r}')

        want = {units.REVOLUTE: pb.JOINT_REVOLUTE, units.PRISMATIC: pb.JOINT_PRISMATIC}
        self._arm = _Drive()
        for i, js in enumerate(self.cfg.joints):
            if js.name not in joint_index:
                raise errors.ConfigError(src, f'joints[{i}].name', js.name,
                                         f'no such joint in {urdf.name} (joints: '
                                         f'{", ".join(sorted(joint_index))})')
            j = joint_index[js.name]
            if self._joint_type[j] != want[js.kind]:
                raise errors.ConfigError(src, f'joints[{i}].kind', js.kind,
                                         f'the URDF joint {js.name} is of another type')
            self._arm.index.append(j)
        self._arm.effort = np.array([js.max_effort for js in self.cfg.joints], dtype=float)
        self._i_zone = np.array([self.INTEGRAL_ZONE[js.kind] for js in self.cfg.joints])

        g = self.cfg.gripper
        self._fingers: list[int] = []
        self._finger_mult = np.ones(0)
        self._finger_offset = np.zeros(0)
        if g is not None:
            mimic = _read_mimic(urdf)
            mult, off = [], []
            for k, name in enumerate(g.joints):
                if name not in joint_index:
                    raise errors.ConfigError(src, f'gripper.joints[{k}]', name,
                                             f'no such joint in {urdf.name}')
                self._fingers.append(joint_index[name])
                m, o = (1.0, 0.0)
                if k > 0 and name in mimic and mimic[name][0] == g.joints[0]:
                    m, o = mimic[name][1], mimic[name][2]
                mult.append(m)
                off.append(o)
            self._finger_mult = np.array(mult)
            self._finger_offset = np.array(off)
            # closing direction of the axis: +1 if closing increases the joint value.
            self._close_sign = 1.0 if g.closed > g.open else -1.0
        self._finger_links = set(self._fingers)

    def _rigid_group(self) -> dict[int, int]:
        """Map every link to the root of its rigid group (links joined by fixed joints)."""
        group = {}
        for link in [-1] + list(range(self._num_links)):
            root = link
            while root != -1 and self._joint_type[root] == pb.JOINT_FIXED:
                root = self._parent[root]
            group[link] = root
        return group

    def _filter_collisions(self) -> None:
        """Switch off contacts that happen by design, keep every other pair."""
        pc, r = self._pc, self._robot
        group = self._rigid_group()
        self._group = group
        links = [-1] + list(range(self._num_links))
        # Links of the gripper: the fingers and the rigid group that carries them (the hand).
        gripper_links = set(self._fingers)
        for f in self._fingers:
            hand = group[self._parent[f]]
            gripper_links.update(k for k in links if group[k] == hand)
        self._gripper_links = gripper_links
        excluded = set()
        for a, b in itertools.combinations(links, 2):
            ga, gb = group[a], group[b]
            adjacent = (ga == gb or (gb != -1 and group[self._parent[gb]] == ga)
                        or (ga != -1 and group[self._parent[ga]] == gb))
            if adjacent or (a in gripper_links and b in gripper_links):
                excluded.add((a, b))
                pb.setCollisionFilterPair(r, r, a, b, 0, physicsClientId=pc)
        self._excluded_pairs = excluded
        # The base (and everything rigidly fixed to it) stands on the floor.
        for link in links:
            if group[link] == -1:
                pb.setCollisionFilterPair(r, self._floor, link, -1, 0, physicsClientId=pc)

    # ------------------------------------------------------------------ state

    def reset(self, q, gripper: float | None = None) -> None:
        """Teleport the arm to ``q`` (SI) at rest, the gripper to ``gripper`` (m; default
        open); motor targets follow, so nothing moves afterwards.  Servo state and alarms are
        unchanged; simulated time restarts at 0."""
        q = self._check_q(q, 'reset')
        pc, r = self._pc, self._robot
        for j, v in zip(self._arm.index, q):
            pb.resetJointState(r, j, float(v), 0.0, physicsClientId=pc)
        g = self.cfg.gripper
        if g is not None:
            gpos = g.open if gripper is None else self._check_gripper(gripper, 'reset')
            for j, m, o in zip(self._fingers, self._finger_mult, self._finger_offset):
                pb.resetJointState(r, j, float(m * gpos + o), 0.0, physicsClientId=pc)
            self._g_target = float(gpos)
            self._g_last_cmd = float(gpos)
        else:
            self._g_target = None
            self._g_last_cmd = None
        self._q_target = q.copy()
        self._qd_target = np.zeros(self.n)
        self._qd_last_cmd = np.zeros(self.n)
        self._integral = np.zeros(self.n)
        self._joint_states = None
        self._g_vel = 0.0
        self._steps = 0
        self._stepped = False
        self._t_wall0 = None
        if getattr(self, '_servo', None) is None:
            self._servo = False
        self._brake_mode = None if self._servo else 'hold'
        self._hold_q = q.copy()

    @property
    def servo_on(self) -> bool:
        return self._servo

    @property
    def time(self) -> float:
        """Simulated time since the last :meth:`reset`, s."""
        return self._steps * self.dt

    @property
    def alarms(self) -> tuple[int, ...]:
        return tuple(sorted(self._alarms))

    @property
    def emergency_stop_active(self) -> bool:
        """The emergency-stop input is pressed (set by :meth:`emergency_stop`)."""
        return self._estop_input

    def set_servo(self, on: bool) -> None:
        """Servo on: the motors take over from the brakes at the measured position (no jump).
        Servo off: brakes stop the arm and hold it where it stopped.

        :raises errors.StatusError: servo on while the emergency stop is active or its alarm
            is not cleared.
        """
        on = bool(on)
        if on == self._servo:
            return
        if on:
            if self._estop_input or ALARM_EMERGENCY_STOP in self._alarms:
                raise errors.StatusError(
                    'servo on refused: emergency stop '
                    + ('is pressed (release it, then clearAlarms)' if self._estop_input
                       else 'alarm 0x1 is active (clearAlarms first)'))
            q, _ = self._measure_arm()
            self._q_target = q
            self._qd_target = np.zeros(self.n)
            self._qd_last_cmd = np.zeros(self.n)
            self._integral = np.zeros(self.n)
            # The gripper keeps its setpoint: it stood still at it, or squeezes an object
            # short of it (taking the measured position would let go of the object).
            self._g_vel = 0.0
            self._servo = True
            self._brake_mode = None
        else:
            self._servo = False
            self._brake_mode = 'brake'
            self._g_vel = 0.0
            self._integral = np.zeros(self.n)

    def emergency_stop(self) -> None:
        """The emergency-stop input: raises alarm 0x1 and switches the servos off (brakes).

        The alarm stays until :meth:`release_emergency_stop` and then :meth:`clear_alarms`."""
        self._estop_input = True
        self._alarms.add(ALARM_EMERGENCY_STOP)
        self.set_servo(False)

    def release_emergency_stop(self) -> None:
        """Release the emergency-stop input (the alarm stays until :meth:`clear_alarms`)."""
        self._estop_input = False

    def clear_alarms(self) -> bool:
        """Clear the simulation's alarms whose cause is gone.

        :returns: True if no alarm remains."""
        if not self._estop_input:
            self._alarms.discard(ALARM_EMERGENCY_STOP)
        return not self._alarms

    # ------------------------------------------------------------------ cycle

    def command(self, q, qd=None, gripper: float | None = None) -> None:
        """Setpoint for the end of the next cycle: joint positions ``q`` (SI), velocities
        ``qd`` (feed-forward; default 0) and the gripper position (m; default unchanged).

        Ignored while the servos are off (the brakes hold; the executor is halted then).

        :raises errors.ActValueError: wrong length, NaN or infinity.
        """
        q = self._check_q(q, 'command')
        qd = np.zeros(self.n) if qd is None else self._check_q(qd, 'command velocity')
        if gripper is not None:
            if self.cfg.gripper is None:
                raise errors.NotSupportedError(f'{self.cfg.name} has no gripper')
            gripper = self._check_gripper(gripper, 'command')
        if not self._servo:
            return
        self._q_target = q
        # The physics integrates position with the velocity at the end of the step, so the
        # velocity that lands exactly on the setpoint is the mean over the cycle: the
        # trapezoid of the previous and this setpoint velocity (exact to O(jerk dt^3)).
        self._qd_target = 0.5 * (qd + self._qd_last_cmd)
        self._qd_last_cmd = qd
        if gripper is not None:
            g = self.cfg.gripper
            vmax = g.max_speed
            self._g_vel = float(np.clip((gripper - self._g_last_cmd) / self.dt, -vmax, vmax))
            self._g_target = self._g_last_cmd = gripper
        else:
            self._g_vel = 0.0

    def step(self) -> None:
        """Advance the physics by one command cycle (sleeps first with ``realtime=True``)."""
        if self.realtime:
            now = time.perf_counter()
            if self._t_wall0 is None:
                self._t_wall0 = now - self._steps * self.dt
            wait = self._t_wall0 + (self._steps + 1) * self.dt - now
            if wait > 0.0:
                time.sleep(wait)
            elif wait < -10.0 * self.dt:
                # Far behind (a debugger, a slow machine): keep pace from now, no burst.
                self._t_wall0 = now - (self._steps + 1) * self.dt
        pc = self._pc
        self._apply_motors()
        pb.stepSimulation(physicsClientId=pc)
        self._steps += 1
        self._stepped = True
        # The gripper feed-forward belongs to one cycle only (the executor sends the next).
        self._g_vel = 0.0
        # Bullet found the step's contacts at its start; detect again at the pose reached so
        # that collisions() is about the measured pose, not one cycle old (costs ~3 us).
        pb.performCollisionDetection(physicsClientId=pc)
        self._contact_points = pb.getContactPoints(bodyA=self._robot, physicsClientId=pc)
        iters = self.CONTACT_SOLVER_ITERATIONS if self._contact_points else self.SOLVER_ITERATIONS
        if iters != self._iterations:
            self._iterations = iters
            pb.setPhysicsEngineParameter(numSolverIterations=iters, physicsClientId=pc)
        st = pb.getJointStates(self._robot, self._arm.index, physicsClientId=pc)
        self._joint_states = st
        if self._servo:
            # Integral action on small errors of joints the motor can still push.
            err = self._q_target - np.array([x[0] for x in st])
            eff = np.array([x[3] for x in st])
            act = (np.abs(err) < self._i_zone) & (np.abs(eff) < (1.0 - 1e-6) * self._arm.effort)
            self._integral = np.clip(self._integral + self.INTEGRAL_GAIN * err * act,
                                     -self._i_zone, self._i_zone)
        elif self._brake_mode == 'brake':
            qd = np.array([x[1] for x in st])
            if not qd.size or np.max(np.abs(qd)) < self.BRAKE_STANDSTILL_SPEED:
                self._brake_mode = 'hold'
                self._hold_q = np.array([x[0] for x in st])

    def feedback(self) -> Feedback:
        """The measured state after the last step."""
        st = self._joint_states
        if st is None:  # no step since reset(): read the teleported state
            st = pb.getJointStates(self._robot, self._arm.index, physicsClientId=self._pc)
        q = np.array([s[0] for s in st], dtype=float)
        qd = np.array([s[1] for s in st], dtype=float)
        eff = np.array([s[3] for s in st], dtype=float)
        saturated = self._servo & (np.abs(eff) >= (1.0 - 1e-6) * self._arm.effort)
        if self.cfg.gripper is None:
            return Feedback(self.time, q, qd, eff, servo_on=self._servo, alarms=self.alarms,
                            saturated=saturated)
        gpos, gvel, gforce = self._measure_gripper()
        blocked = (gforce >= self.GRIPPER_BLOCKED_FORCE_RATIO * self.cfg.gripper.max_force
                   and self._close_sign * (self._g_target - gpos) > self.GRIPPER_BLOCKED_ERROR_M)
        return Feedback(self.time, q, qd, eff, gpos, gvel, gforce, bool(blocked),
                        self._servo, self.alarms, saturated)

    # ------------------------------------------------------------------ collisions

    def contacts(self) -> list[Contact]:
        """Touching pairs at the pose after the last step (self, floor, object), deepest
        first."""
        pc, r = self._pc, self._robot
        if not self._stepped:
            pb.performCollisionDetection(physicsClientId=pc)
            self._contact_points = pb.getContactPoints(bodyA=r, physicsClientId=pc)
            self._stepped = True
        found: dict[tuple, Contact] = {}
        for cp in self._contact_points:
            dist = cp[8]
            if dist > self.CONTACT_TOLERANCE_M:
                continue
            body_b, la, lb = cp[2], cp[3], cp[4]
            if body_b == r:
                a, b = sorted((la, lb))
                key = ('self', a, b)
                kind, name_b = 'self', self._link_name[b]
                name_a = self._link_name[a]
            elif body_b == self._floor:
                key = ('floor', la)
                kind, name_a, name_b = 'floor', self._link_name[la], _FLOOR
            elif body_b in self._box_by_body:
                if la in self._finger_links:  # fingers touch objects by design (grasp)
                    continue
                box = self._box_by_body[body_b]
                key = ('object', la, box.name)
                kind, name_a, name_b = 'object', self._link_name[la], box.name
            else:
                continue
            depth = max(0.0, -dist)
            old = found.get(key)
            if old is None or depth > old.depth_m:
                found[key] = Contact(kind, name_a, name_b, depth)
        return sorted(found.values(), key=lambda c: -c.depth_m)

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
        :returns: the box name (``box_1``, ... unless given).
        """
        size = np.asarray(size_m, dtype=float).reshape(-1)
        pos = np.asarray(position_m, dtype=float).reshape(-1)
        rpy = np.asarray(rpy, dtype=float).reshape(-1)
        if size.size != 3 or pos.size != 3 or rpy.size != 3:
            raise errors.ActValueError('add_box: size, position and rpy take 3 values each')
        if not (np.all(np.isfinite(size)) and np.all(size > 0)):
            raise errors.ActValueError(f'add_box: size {size.tolist()} m must be finite and > 0')
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(rpy))):
            raise errors.ActValueError('add_box: position and rpy must be finite')
        if not (math.isfinite(mass_kg) and mass_kg >= 0.0):
            raise errors.ActValueError(f'add_box: mass {mass_kg} kg must be >= 0')
        name = name or f'box_{len(self._boxes) + 1}'
        if name in self._boxes or name == _FLOOR:
            raise errors.ActValueError(f'add_box: the name {name!r} is taken '
                                       f'(boxes: {", ".join(self._boxes) or "none"})')
        pc = self._pc
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=(size / 2).tolist(),
                                      physicsClientId=pc)
        vis = -1
        if self.gui:
            vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=(size / 2).tolist(),
                                       rgbaColor=[0.9, 0.5, 0.1, 1], physicsClientId=pc)
        quat = pb.getQuaternionFromEuler(rpy.tolist())
        body = pb.createMultiBody(float(mass_kg), col, vis, pos.tolist(), quat,
                                  physicsClientId=pc)
        pb.changeDynamics(body, -1, lateralFriction=float(friction), physicsClientId=pc)
        box = _Box(name, body, size, float(mass_kg))
        self._boxes[name] = box
        self._box_by_body[body] = box
        self._stepped = False
        return name

    def remove_box(self, name: str) -> None:
        box = self._boxes.pop(name, None)
        if box is None:
            raise errors.ActValueError(f'remove_box: no box {name!r} '
                                       f'(boxes: {", ".join(self._boxes) or "none"})')
        del self._box_by_body[box.body]
        pb.removeBody(box.body, physicsClientId=self._pc)
        self._stepped = False

    def box_in_world(self, name: str) -> np.ndarray:
        """Pose of a box (4x4, base frame)."""
        if name not in self._boxes:
            raise errors.ActValueError(
                f'no box {name!r} (boxes: {", ".join(self._boxes) or "none"})')
        pos, quat = pb.getBasePositionAndOrientation(self._boxes[name].body,
                                                     physicsClientId=self._pc)
        return _pose(pos, quat)

    # ------------------------------------------------------------------ geometry

    @property
    def finger_links(self) -> list[str]:
        """URDF links moved by the gripper's finger joints, in ``cfg.gripper.joints`` order."""
        return [self._link_name[j] for j in self._fingers]

    @property
    def link_names(self) -> list[str]:
        return [self._link_name[k] for k in sorted(self._link_name)]

    def link_in_world(self, link: str) -> np.ndarray:
        """Pose of a URDF link frame (4x4) in the world = the arm's base frame, measured."""
        if link not in self._link_index:
            raise errors.ActValueError(f'no link {link!r} (links: {", ".join(self.link_names)})')
        k = self._link_index[link]
        if k == -1:
            pos, quat = pb.getBasePositionAndOrientation(self._robot, physicsClientId=self._pc)
        else:
            ls = pb.getLinkState(self._robot, k, computeForwardKinematics=True,
                                 physicsClientId=self._pc)
            pos, quat = ls[4], ls[5]
        return _pose(pos, quat)

    def link_aabb(self, link: str) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounds (lower, upper corner, m, world frame) of a link's collision
        shapes (Bullet's, so they include its small collision margin)."""
        if link not in self._link_index:
            raise errors.ActValueError(f'no link {link!r} (links: {", ".join(self.link_names)})')
        lo, hi = pb.getAABB(self._robot, self._link_index[link], physicsClientId=self._pc)
        return np.array(lo), np.array(hi)

    def finger_gap(self) -> float:
        """Distance between the collision shapes of the first two fingers, m (closest points;
        negative if they overlap).  An independent measure of how far the gripper is open."""
        if len(self._fingers) < 2:
            raise errors.NotSupportedError(f'{self.cfg.name} has no two-finger gripper')
        pts = pb.getClosestPoints(self._robot, self._robot, 1.0, self._fingers[0],
                                  self._fingers[1], physicsClientId=self._pc)
        return min(p[8] for p in pts) if pts else math.inf

    # ------------------------------------------------------------------ end

    def close(self) -> None:
        """Disconnect the physics client (idempotent)."""
        if getattr(self, '_connected', False):
            self._connected = False
            try:
                pb.disconnect(physicsClientId=self._pc)
            except pb.error:
                pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:  # interpreter shutdown: pybullet may be gone already
            pass

    # ------------------------------------------------------------------ internals

    def _check_q(self, q, what: str) -> np.ndarray:
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.size != self.n:
            raise errors.ActValueError(f'{what}: {q.size} joint values given, '
                                       f'{self.cfg.name} has {self.n} axes')
        if not np.all(np.isfinite(q)):
            raise errors.ActValueError(f'{what}: joint values must be finite (got {q.tolist()})')
        return q.copy()

    def _check_gripper(self, value, what: str) -> float:
        g = self.cfg.gripper
        if g is None:
            raise errors.NotSupportedError(f'{self.cfg.name} has no gripper')
        v = float(value)
        if not math.isfinite(v):
            raise errors.ActValueError(f'{what}: gripper position must be finite')
        lo, hi = sorted((g.closed, g.open))
        return min(max(v, lo), hi)

    def _measure_arm(self) -> tuple[np.ndarray, np.ndarray]:
        if not self.n:
            return np.zeros(0), np.zeros(0)
        st = pb.getJointStates(self._robot, self._arm.index, physicsClientId=self._pc)
        return (np.array([s[0] for s in st], dtype=float),
                np.array([s[1] for s in st], dtype=float))

    def _measure_gripper(self) -> tuple[float, float, float]:
        s = pb.getJointState(self._robot, self._fingers[0], physicsClientId=self._pc)
        m, o = self._finger_mult[0], self._finger_offset[0]
        return (float((s[0] - o) / m), float(s[1] / m),
                float(self._close_sign * s[3] * m))

    def _apply_motors(self) -> None:
        pc, r = self._pc, self._robot
        if self.n:
            if self._servo:
                # Bullet's motor velocity target is kp*(target - q)/dt + qd_target; aiming at
                # the setpoint one cycle back along the mean velocity makes a motion track
                # without lag (q(t+dt) = setpoint when the motor is not saturated).
                aim = self._q_target + self._integral - self._qd_target * self.dt
                pb.setJointMotorControlArray(
                    r, self._arm.index, pb.POSITION_CONTROL,
                    targetPositions=aim.tolist(),
                    targetVelocities=self._qd_target.tolist(),
                    forces=self._arm.effort.tolist(),
                    positionGains=[self.kp] * self.n, velocityGains=[1.0] * self.n,
                    physicsClientId=pc)
            elif self._brake_mode == 'brake':
                pb.setJointMotorControlArray(
                    r, self._arm.index, pb.VELOCITY_CONTROL,
                    targetVelocities=[0.0] * self.n,
                    forces=(self.BRAKE_EFFORT_FACTOR * self._arm.effort).tolist(),
                    physicsClientId=pc)
            else:  # hold
                pb.setJointMotorControlArray(
                    r, self._arm.index, pb.POSITION_CONTROL,
                    targetPositions=self._hold_q.tolist(), targetVelocities=[0.0] * self.n,
                    forces=(self.BRAKE_EFFORT_FACTOR * self._arm.effort).tolist(),
                    positionGains=[self.kp] * self.n, velocityGains=[1.0] * self.n,
                    physicsClientId=pc)
        self._apply_finger_motors()

    def _apply_finger_motors(self) -> None:
        g = self.cfg.gripper
        if g is None:
            return
        # Servo off: the gripper holds its last setpoint (a self-locking gripper keeps
        # squeezing what it holds, a free one stops within one cycle).
        target = self._g_target
        vel = self._g_vel if self._servo else 0.0
        pb.setJointMotorControlArray(
            self._robot, self._fingers, pb.POSITION_CONTROL,
            targetPositions=(self._finger_mult * (target - vel * self.dt)
                             + self._finger_offset).tolist(),
            targetVelocities=(self._finger_mult * vel).tolist(),
            forces=[float(g.max_force)] * len(self._fingers),
            positionGains=[self.kp] * len(self._fingers),
            velocityGains=[1.0] * len(self._fingers), physicsClientId=self._pc)


def _pose(pos, quat) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = np.array(pb.getMatrixFromQuaternion(quat)).reshape(3, 3)
    T[:3, 3] = pos
    return T


def _read_mimic(urdf: pathlib.Path) -> dict[str, tuple[str, float, float]]:
    """``joint -> (mimicked joint, multiplier, offset)`` from the URDF's ``<mimic>`` tags
    (PyBullet ignores them; the gripper's mirrored finger follows them)."""
    try:
        root = ET.parse(urdf).getroot()
    except ET.ParseError:
        return {}
    out = {}
    for j in root.iter('joint'):
        m = j.find('mimic')
        if m is not None and m.get('joint'):
            out[j.get('name')] = (m.get('joint'), float(m.get('multiplier', 1.0)),
                                  float(m.get('offset', 0.0)))
    return out
