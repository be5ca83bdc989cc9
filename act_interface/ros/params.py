"""The node's parameters: one declarative schema for declaration, defaults, ranges, validation.

Each :class:`Param` gives its ROS descriptor (type, read-only, range shown by ``ros2 param
describe``) and checks a value; the node declares :data:`PARAMETERS` at start and refuses a
change at run time with the same reasons.  The values given at start (``-p``, a params file)
are checked before anything is declared: an unknown name, a wrong type or a value out of range
stops the node with every reason at once (:func:`override_reasons`; ``actctl up`` checks a
params file with the same function before it starts anything).
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
)

__all__ = ['JOINT_CONSTRAINT', 'PARAMETERS', 'PARAMS_BY_NAME', 'RATE_PARAMETERS', 'REMOVED',
           'RUNTIME_PARAMETERS', 'TRAJECTORY_PARAMETERS', 'Param', 'coerce',
           'consistency_reasons', 'declare', 'declare_joint_constraints',
           'joint_constraint_param', 'override_reasons', 'refusals']

_PARAMETER_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
                    float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING,
                    tuple: ParameterType.PARAMETER_DOUBLE_ARRAY}
#: Parameters rclpy declares on every node (not this schema's, never refused).
ROS_OWN = ('use_sim_time', 'start_type_description_service')
#: Parameters that existed once: the fix to give when a file or ``-p`` still sets one.
_JTC = 'joint_trajectory_controller\'s parameter'
REMOVED = {'frame_id': 'tcp_pose and status are now in the frame "<frame_prefix>robot"; set '
                       'frame_prefix instead',
           'trajectory_path_tolerance_rad': f'use {_JTC} constraints.<joint>.trajectory (rad | m '
                                            'per joint; 0 = not checked, the default)',
           'trajectory_path_tolerance_m': f'use {_JTC} constraints.<joint>.trajectory',
           'trajectory_goal_tolerance_rad': f'use {_JTC} constraints.<joint>.goal (rad | m per '
                                            'joint; 0 = not checked, the default)',
           'trajectory_goal_tolerance_m': f'use {_JTC} constraints.<joint>.goal',
           'trajectory_stopped_velocity_tolerance': f'use {_JTC} '
                                                    'constraints.stopped_velocity_tolerance',
           'trajectory_goal_time_tolerance_s': f'use {_JTC} constraints.goal_time (s; 0 = no '
                                               'limit, the default)'}
#: joint_trajectory_controller's per-joint tolerances, declared for the arm's joints
#: (``constraints.J2.trajectory``): rad | m, 0 = not checked
JOINT_CONSTRAINT = re.compile(r'^constraints\.([^.]+)\.(trajectory|goal)$')


@dataclass(frozen=True)
class Param:
    """One node parameter: the single schema for declaration, defaults and validation.

    A tuple default is a double array of exactly that length.
    """

    name: str
    default: object
    description: str
    read_only: bool = True
    low: float | None = None
    high: float | None = None
    choices: tuple = ()

    def descriptor(self) -> ParameterDescriptor:
        d = ParameterDescriptor(name=self.name, type=_PARAMETER_TYPES[type(self.default)],
                                read_only=self.read_only, description=self.description)
        if self.choices:
            d.additional_constraints = 'one of: ' + ', '.join(self.choices)
        if self.low is not None and isinstance(self.default, float):
            d.floating_point_range = [FloatingPointRange(from_value=float(self.low),
                                                         to_value=float(self.high), step=0.0)]
        elif self.low is not None and isinstance(self.default, int):
            d.integer_range = [IntegerRange(from_value=int(self.low), to_value=int(self.high),
                                            step=1)]
        return d

    def reason(self, value) -> str:
        """Why ``value`` is not acceptable ('' when it is)."""
        if isinstance(self.default, tuple):
            return self._array_reason(value)
        if type(value) is not type(self.default) and not (
                isinstance(self.default, float) and type(value) is int):
            return (f'{self.name} must be a {_type_name(self.default)}, not '
                    f'{_type_name(value)} {value!r}')
        if self.choices and value not in self.choices:
            return f'{self.name} must be one of {", ".join(self.choices)}, not {value!r}'
        if self.low is not None and not (self.low <= value <= self.high):
            return f'{self.name} = {value} is outside {self.low} .. {self.high}'
        return ''

    def _array_reason(self, value) -> str:
        n = len(self.default)
        try:
            values = [v for v in value]
        except TypeError:
            values = None
        if isinstance(value, str) or values is None or len(values) != n or not all(
                type(v) in (int, float) for v in values):
            return f'{self.name} must be a list of {n} numbers, not {value!r}'
        if not all(math.isfinite(v) for v in values):
            return f'{self.name} must hold finite numbers, not {values!r}'
        return ''


def _type_name(value) -> str:
    return {bool: 'bool', int: 'integer', float: 'double', str: 'string',
            tuple: 'list of numbers'}.get(type(value), type(value).__name__)


PARAMETERS = (
    Param('robot', 'articulated_6axis', 'robot config: one of the names in config/ or a YAML path'),
    Param('units', 'mm_deg', 'units of every ACT field: mm_deg (the spec revision) or si',
          choices=('mm_deg', 'si')),
    Param('gui', False, 'open the PyBullet GUI'),
    Param('realtime', True, 'pace the control loop by the wall clock (False: as fast as possible)'),
    Param('time_scale', 1.0, 'with realtime: simulated seconds per wall-clock second (tests run '
          'faster than real time with e.g. 4.0)', low=0.1, high=100.0),
    Param('max_catch_up_s', 0.5, 'on wall-clock stamps: how far behind the clock (s) a late '
          'control loop runs its missed cycles back to back (its motions stay on the clock, as '
          'a trajectory controller samples by the clock); beyond it the time is dropped and '
          'the motions run that much late (a WARN says so)', low=0.0, high=60.0),
    Param('joint_state_rate_hz', 0.0, 'joint_states rate; 0 = every command cycle',
          read_only=False, low=0.0, high=1000.0),
    Param('status_rate_hz', 20.0, 'status topic rate', read_only=False, low=0.1, high=1000.0),
    Param('pose_rate_hz', 50.0, 'tcp_pose rate; 0 = every command cycle', read_only=False,
          low=0.0, high=1000.0),
    Param('record', '', 'record an MCAP bag to this path ("" = off)'),
    Param('objects', '', 'boxes in the simulated cell: "NAME X Y Z SX SY SZ MASS; ..." '
          '(mm in the arm base frame, kg; mass 0 = fixed), see act_interface/sim/scene.py'),
    Param('collision_check', True, 'refuse motions that collide (self, floor, the fixed objects) '
          'at planning time, before anything moves; the simulation\'s collision alarm 0x401 stays'),
    Param('blend_radius_mm', 0.0, 'blend consecutive queued arm motions within this radius of '
          'each target, without stopping (0 = stop at every target, the spec\'s behaviour)',
          low=0.0, high=500.0),
    Param('executor', 'events', 'executor of the services and actions: events (rclpy\'s '
          'EventsExecutor, one thread, the fastest) or multi_threaded (rclpy\'s '
          'MultiThreadedExecutor), see act_interface/ros/executors.py',
          choices=('events', 'multi_threaded')),
    Param('cmd_cycle_ms', 0, 'command cycle of the control loop and the simulation in ms '
          '(0 = the robot config\'s cmd_cycle_ms; e.g. 1 for a 1 kHz loop)', low=0, high=100),
    # --- the robot model and TF (act_interface/frames) ---
    Param('frame_prefix', 'auto', 'prefix of every frame of this arm (links, base, tool0, robot, '
          'tcp): "auto" = the namespace without its leading "/" plus "/" ("" at the root), '
          '"" = none, or e.g. "left_"'),
    Param('world_frame', '', 'parent frame of <prefix>base_link on tf_static ("" = none: '
          'base_link is a root), e.g. "world" to put several arms in one tree'),
    Param('base_link_in_world', (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), 'pose of <prefix>base_link in '
          'world_frame: [x, y, z] in m, [roll, pitch, yaw] in rad (R = Rz Ry Rx)'),
    Param('publish_tf', True, 'publish tf and tf_static (false: leave it to a '
          'robot_state_publisher fed with robot_description and joint_states)'),
    Param('tf_topic', '/tf', 'topic of the moving transforms (absolute by ROS convention; a '
          'relative name is resolved in the namespace)'),
    Param('tf_static_topic', '/tf_static', 'topic of the static transforms (transient local)'),
    Param('tf_rate_hz', 50.0, 'tf rate (movable joints); 0 = every command cycle',
          read_only=False, low=0.0, high=1000.0),
    # --- diagnostics (/diagnostics): rate and the thresholds of the levels ---
    Param('diagnostics_rate_hz', 1.0, 'rate of /diagnostics', read_only=False, low=0.1,
          high=100.0),
    Param('diag_period_warn', 1.5, 'control loop period p99 above this many command cycles: '
          'WARN', read_only=False, low=1.0, high=1000.0),
    Param('diag_period_error', 3.0, 'control loop period p99 above this many command cycles: '
          'ERROR', read_only=False, low=1.0, high=1000.0),
    Param('diag_overruns_warn', 1, 'overruns (cycles more than one cycle late) in one '
          'diagnostics window: WARN from this many', read_only=False, low=1, high=1_000_000),
    Param('diag_overruns_error', 50, 'overruns in one diagnostics window: ERROR from this many',
          read_only=False, low=1, high=1_000_000),
    Param('diag_step_warn', 0.5, 'simulation step (core.step) p99 above this fraction of the '
          'command cycle: WARN', read_only=False, low=0.01, high=1000.0),
    Param('diag_step_error', 1.0, 'simulation step p99 above this fraction of the command '
          'cycle: ERROR', read_only=False, low=0.01, high=1000.0),
    # the standard ROS actions (control_msgs), docs/trajectory.md
    Param('trajectory_action_name', 'follow_joint_trajectory', 'name of the '
          'FollowJointTrajectory action, under the namespace and trajectory_controller_prefix'),
    Param('trajectory_controller_prefix', '', 'controller-like prefix of the trajectory action '
          '(<namespace>/<prefix>/<name>; "" = directly in the namespace; the MoveIt config '
          'packages of moveit/ use arm_controller)'),
    Param('gripper_action_name', 'gripper_cmd', 'name of the GripperCommand action, under the '
          'namespace and gripper_controller_prefix'),
    Param('gripper_controller_prefix', '', 'controller-like prefix of the gripper action '
          '("" = directly in the namespace; the MoveIt configs use gripper_controller)'),
    # joint_trajectory_controller's own parameters (same names, defaults and meaning), besides
    # constraints.<joint>.trajectory / .goal declared per joint (joint_constraint_param)
    Param('allow_partial_joints_goal', False, 'accept trajectories naming only some of the '
          'arm\'s joints (the others hold); false: every joint, as JTC', read_only=False),
    Param('constraints.stopped_velocity_tolerance', 0.01, 'goal velocity tolerance of every '
          'joint (rad/s | m/s; 0 = not checked), as JTC', read_only=False, low=0.0, high=100.0),
    Param('constraints.goal_time', 0.0, 'default goal time tolerance: how long after the '
          'trajectory\'s end the joints may take to get within the goal tolerance (s; 0 = no '
          'limit, as JTC)', read_only=False, low=0.0, high=3600.0),
    Param('controller_state_rate_hz', 50.0, 'controller_state rate, whether a trajectory runs '
          'or not; 0 = every command cycle', read_only=False, low=0.0, high=1000.0),
    Param('trajectory_start_tolerance_rad', 0.01, 'how far a point at the start of a trajectory '
          '(time 0) may be from the state at rest it starts from, revolute joints (rad)',
          low=0.0, high=3.2),
    Param('trajectory_start_tolerance_m', 0.001, 'the same for prismatic joints (m)',
          low=0.0, high=1.0),
    Param('trajectory_limit_tolerance', 0.05, 'fraction by which an interpolated trajectory '
          'may exceed a joint\'s speed or acceleration limit before it is refused',
          low=0.0, high=1.0),
    Param('gripper_allow_stalling', True, 'a GripperCommand that stalls on an object succeeds '
          '(False: it aborts, as ros2_controllers\' allow_stalling false)'),
    # --- the backend: what moves the arm (docs/hardware.md) ---
    Param('backend', 'simulation', 'what moves the arm: simulation (PyBullet) or ros2_control '
          '(an arm\'s joint_trajectory_controller and /joint_states, docs/hardware.md)',
          choices=('simulation', 'ros2_control')),
    Param('controller_action', 'joint_trajectory_controller/follow_joint_trajectory',
          'ros2_control: the FollowJointTrajectory action of the arm\'s controller (command_mode '
          'goal; a relative name resolves in the namespace)'),
    Param('controller_topic', 'joint_trajectory_controller/joint_trajectory', 'ros2_control: '
          'the JointTrajectory topic of the arm\'s controller (command_mode stream)'),
    Param('command_mode', 'stream', 'ros2_control: stream (every command cycle the next '
          'setpoints on controller_topic, as MoveIt Servo) or goal (each motion, brake and '
          'resume as one FollowJointTrajectory goal on controller_action)',
          choices=('stream', 'goal')),
    Param('joint_states_topic', '/joint_states', 'ros2_control: the arm\'s measured joints '
          '(sensor_msgs/JointState, matched by name; the node then publishes its own '
          'joint_states only where this is not that topic)'),
    Param('gripper_action', '', 'ros2_control: the GripperCommand action of the gripper\'s '
          'controller ("" = no gripper connected: gripper operations are refused)'),
    Param('feedback_timeout_s', 0.1, 'ros2_control: feedback older than this (node time) is '
          'stale: alarm 0x404, nothing is commanded', low=0.001, high=60.0),
    Param('tracking_window_s', 0.5, 'ros2_control: how far the arm may lag its command (the '
          'transport, the controller, a goal\'s acceptance): measured joints farther than the '
          'tracking limit from every command of this window raise alarm 0x400', low=0.001,
          high=60.0),
    Param('stream_every_cycles', 1, 'ros2_control, stream mode: a JointTrajectory every this '
          'many command cycles (1 = every cycle, as MoveIt Servo; more for a controller that '
          'plans each one), and at once when the plan changes', low=1, high=1000),
    Param('command_lead_s', 0.0, 'ros2_control: how long before it takes effect each change of '
          'plan (a motion\'s start, a pause, stop or resume) is sent: the controller\'s delay in '
          'taking a new trajectory (0 = at once, as joint_trajectory_controller; a controller '
          'that plans and checks each trajectory needs its planning time)', low=0.0, high=5.0),
    Param('arrival_tolerance_rad', 1e-5, 'ros2_control: a motion ends once every revolute '
          'joint is this close to its end (rad)', low=1e-9, high=0.5),
    Param('arrival_tolerance_m', 1e-6, 'ros2_control: the same for prismatic joints (m)',
          low=1e-10, high=0.1),
    Param('arrival_timeout_s', 2.0, 'ros2_control: how long after the end of its command the '
          'arm may take to arrive (then the tracking alarm 0x400)', low=0.01, high=600.0),
)
PARAMS_BY_NAME = {p.name: p for p in PARAMETERS}
#: The parameters of the trajectory controller (docs/trajectory.md), per joint ones aside.
TRAJECTORY_PARAMETERS = tuple(p.name for p in PARAMETERS if p.name.startswith(
    ('trajectory_', 'constraints.', 'allow_partial_joints_goal')))
#: The parameters that may change while the node runs.
RUNTIME_PARAMETERS = tuple(p.name for p in PARAMETERS if not p.read_only)
#: The publishing rates (each a ``due`` time in the control loop).
RATE_PARAMETERS = tuple(n for n in RUNTIME_PARAMETERS if n.endswith('_rate_hz'))
#: (warn, error) pairs: warn must not exceed error.
_PAIRS = (('diag_period_warn', 'diag_period_error'), ('diag_overruns_warn', 'diag_overruns_error'),
          ('diag_step_warn', 'diag_step_error'))


def joint_constraint_param(name: str) -> Param | None:
    """The schema of a per-joint tolerance ``constraints.<joint>.trajectory | goal``
    (``None`` for any other name); which joints exist is the robot's (the node declares
    them for its joints)."""
    m = JOINT_CONSTRAINT.match(name)
    if m is None:
        return None
    what = 'path' if m.group(2) == 'trajectory' else 'goal'
    return Param(name, 0.0, f'{what} position tolerance of joint {m.group(1)} (rad | m; 0 = '
                 'not checked), as joint_trajectory_controller', read_only=False, low=0.0,
                 high=1.0e3)


def _spec(name: str) -> Param | None:
    return PARAMS_BY_NAME.get(name) or joint_constraint_param(name)


def declare_joint_constraints(node, joint_names) -> dict:
    """Declare ``constraints.<joint>.trajectory`` and ``.goal`` for every arm joint (after the
    robot is known); ``{name: value}``.

    :raises ValueError: a value given at start for a joint the arm does not have, naming it.
    """
    overrides = {name: p.value for name, p in getattr(node, '_parameter_overrides', {}).items()}
    unknown = sorted({JOINT_CONSTRAINT.match(n).group(1) for n in overrides
                      if JOINT_CONSTRAINT.match(n)} - set(joint_names))
    if unknown:
        raise ValueError('constraints.<joint>: no joint ' + ', '.join(unknown) + ' on this arm '
                         '(its joints: ' + ', '.join(joint_names) + ')')
    values = {}
    for joint in joint_names:
        for kind in ('trajectory', 'goal'):
            spec = joint_constraint_param(f'constraints.{joint}.{kind}')
            value = coerce(spec, overrides.get(spec.name, spec.default))
            node.declare_parameter(spec.name, value, spec.descriptor(), ignore_override=True)
            values[spec.name] = float(node.get_parameter(spec.name).value)
    return values


def coerce(spec: Param, value):
    """``value`` in the schema's type where that loses nothing (an integer for a double)."""
    if isinstance(spec.default, float) and type(value) is int:
        return float(value)
    if isinstance(spec.default, tuple) and not spec.reason(value):
        return [float(v) for v in value]
    return value


def consistency_reasons(values: dict) -> list[str]:
    """Why a set of values is inconsistent across parameters (a warn level above its error;
    simulation-only settings with the ros2_control backend)."""
    reasons = [f'{w} = {values[w]} is above {e} = {values[e]} (the warning level must not '
               f'exceed the error level)' for w, e in _PAIRS if values[w] > values[e]]
    if values.get('backend') == 'ros2_control':   # (a run-time check has the settable ones)
        if not values['realtime']:
            reasons.append('realtime false runs the control loop as fast as possible: an '
                           'arm\'s controllers run in real time (backend ros2_control needs '
                           'realtime true)')
        if values['gui']:
            reasons.append('gui opens the PyBullet simulation\'s window: there is none with '
                           'backend ros2_control (set gui false)')
    return reasons


def override_reasons(overrides: dict, source: str = '') -> list[str]:
    """Why the values given at start (``{name: value}``) cannot start the node.

    Names outside the schema are refused (with the closest known name, or the fix for a
    removed parameter); rclpy's own parameters and ``qos_overrides.*`` pass.
    """
    at = f' ({source})' if source else ''
    reasons = []
    for name, value in overrides.items():
        spec = _spec(name)
        if spec is None:
            if name in ROS_OWN or name.startswith('qos_overrides.'):
                continue
            if name in REMOVED:
                reasons.append(f'{name}{at}: this parameter was removed: {REMOVED[name]}')
                continue
            close = difflib.get_close_matches(name, PARAMS_BY_NAME, n=1)
            hint = f'did you mean {close[0]}? ' if close else ''
            reasons.append(f'{name}{at}: no such parameter ({hint}the parameters are listed in '
                           f'README "Running the node" and by ros2 param list)')
            continue
        r = spec.reason(value)
        if r:
            reasons.append(r + at)
    if not reasons:
        values = {p.name: coerce(p, overrides.get(p.name, p.default)) for p in PARAMETERS}
        reasons = [r + at for r in consistency_reasons(values)]
    return reasons


def declare(node) -> dict:
    """Check the values given at start, declare every parameter on ``node``; ``{name: value}``.

    :raises ValueError: naming every value out of its schema (nothing is declared then).
    """
    # rclpy keeps the values of -p and --params-file for this node here (no public getter).
    overrides = {name: p.value for name, p in getattr(node, '_parameter_overrides', {}).items()}
    bad = override_reasons(overrides)
    if bad:
        raise ValueError('; '.join(bad))
    for p in PARAMETERS:
        value = coerce(p, overrides.get(p.name, p.default))
        default = list(p.default) if isinstance(p.default, tuple) else p.default
        node.declare_parameter(p.name, value if p.name in overrides else default,
                               p.descriptor(), ignore_override=True)
    return {p.name: _plain(node.get_parameter(p.name).value) for p in PARAMETERS}


def _plain(value):
    return [float(v) for v in value] if hasattr(value, 'tolist') or isinstance(
        value, (list, tuple)) or type(value).__name__ == 'array' else value


def refusals(params, current: dict | None = None) -> list[str]:
    """Why a run-time change of ``params`` (rclpy ``Parameter`` objects) is refused, if it is.

    :param current: the values in force (for the warn/error consistency); default: none.
    Parameters outside the schema are not this node's concern and pass.
    """
    reasons = []
    changed = {}
    for p in params:
        spec = _spec(p.name)
        if spec is None:
            continue
        if spec.read_only:
            reasons.append(f'{p.name} is read-only (set it at start)')
            continue
        r = spec.reason(p.value)
        if r:
            reasons.append(r)
        else:
            changed[p.name] = coerce(spec, p.value)
    if not reasons and current is not None:
        reasons = consistency_reasons({**current, **changed})
    return reasons
