"""The node's parameters: one declarative schema for declaration, defaults, ranges, validation.

Each :class:`Param` gives its ROS descriptor (type, read-only, range shown by ``ros2 param
describe``) and checks a value; the node declares :data:`PARAMETERS` at start and refuses a
change at run time with the same reasons.
"""

from __future__ import annotations

from dataclasses import dataclass

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
)

__all__ = ['PARAMETERS', 'PARAMS_BY_NAME', 'RUNTIME_PARAMETERS', 'Param', 'declare',
           'refusals']

_PARAMETER_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
                    float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING}


@dataclass(frozen=True)
class Param:
    """One node parameter: the single schema for declaration, defaults and validation."""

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
        if type(value) is not type(self.default) and not (
                isinstance(self.default, float) and isinstance(value, int)):
            return f'{self.name} must be a {type(self.default).__name__}, not {value!r}'
        if self.choices and value not in self.choices:
            return f'{self.name} must be one of {", ".join(self.choices)}, not {value!r}'
        if self.low is not None and not (self.low <= value <= self.high):
            return f'{self.name} = {value} is outside {self.low} .. {self.high}'
        return ''


PARAMETERS = (
    Param('robot', 'articulated_6axis', 'robot config: one of the names in config/ or a YAML path'),
    Param('units', 'mm_deg', 'units of every ACT field: mm_deg (the spec revision) or si',
          choices=('mm_deg', 'si')),
    Param('gui', False, 'open the PyBullet GUI'),
    Param('realtime', True, 'pace the control loop by the wall clock (False: as fast as possible)'),
    Param('time_scale', 1.0, 'with realtime: simulated seconds per wall-clock second (tests run '
          'faster than real time with e.g. 4.0)', low=0.1, high=100.0),
    Param('joint_state_rate_hz', 0.0, 'joint_states rate; 0 = every command cycle',
          read_only=False, low=0.0, high=1000.0),
    Param('status_rate_hz', 20.0, 'status topic rate', read_only=False, low=0.1, high=1000.0),
    Param('pose_rate_hz', 50.0, 'tcp_pose rate; 0 = every command cycle', read_only=False,
          low=0.0, high=1000.0),
    Param('frame_id', 'robot', 'frame_id of tcp_pose (the robot coordinate system)'),
    Param('record', '', 'record an MCAP bag to this path ("" = off)'),
    Param('objects', '', 'boxes in the simulated cell: "NAME X Y Z SX SY SZ MASS; ..." '
          '(mm in the arm base frame, kg; mass 0 = fixed), see act_interface/sim/scene.py'),
    Param('executor', 'events', 'executor of the services and actions: events (rclpy\'s '
          'EventsExecutor, one thread, the fastest) or multi_threaded (rclpy\'s '
          'MultiThreadedExecutor), see act_interface/ros/executors.py',
          choices=('events', 'multi_threaded')),
    Param('cmd_cycle_ms', 0, 'command cycle of the control loop and the simulation in ms '
          '(0 = the robot config\'s cmd_cycle_ms; e.g. 1 for a 1 kHz loop)', low=0, high=100),
)
PARAMS_BY_NAME = {p.name: p for p in PARAMETERS}
#: The parameters that may change while the node runs (the publishing rates).
RUNTIME_PARAMETERS = tuple(p.name for p in PARAMETERS if not p.read_only)


def declare(node) -> dict:
    """Declare every parameter on ``node``; return ``{name: value}``.

    :raises ValueError: naming every value out of its schema.
    """
    for p in PARAMETERS:
        node.declare_parameter(p.name, p.default, p.descriptor())
    values = {p.name: node.get_parameter(p.name).value for p in PARAMETERS}
    bad = [r for p in PARAMETERS if (r := p.reason(values[p.name]))]
    if bad:
        raise ValueError('; '.join(bad))
    return values


def refusals(params) -> list[str]:
    """Why a run-time change of ``params`` (rclpy ``Parameter`` objects) is refused, if it is.

    Parameters outside the schema are not this node's concern and pass.
    """
    reasons = []
    for p in params:
        spec = PARAMS_BY_NAME.get(p.name)
        if spec is None:
            continue
        if spec.read_only:
            reasons.append(f'{p.name} is read-only (set it at start)')
            continue
        r = spec.reason(p.value)
        if r:
            reasons.append(r)
    return reasons
