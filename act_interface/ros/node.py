"""The rclpy node: ACT operations as services and actions, topics, the control thread.

The node only converts messages and calls :class:`act_interface.core.actcore.ActCore`.  Services and
actions run on a ``MultiThreadedExecutor`` (reentrant callback groups); the control loop runs
in its own thread at the robot's command cycle and never waits for a service.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from dataclasses import dataclass

import numpy as np
import rclpy
from builtin_interfaces.msg import Time as TimeMsg
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.action import CancelResponse, GoalResponse
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool

from act_interface import errors, geometry
from act_interface.codes import ALARM_SIMULATION_FAULT, FAULT
from act_interface.core import ActCore
from act_interface.operations import OPERATIONS, action_class, srv_class
from act_interface.ros.actions import ReliableActionServer
from act_interface.ros.convert import carpos_msg, fill_response, request_to_args, return_id
from act_interface.units import Units
from act_interface_msgs.msg import Alarm, Status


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
        ptype = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
                 float: ParameterType.PARAMETER_DOUBLE,
                 str: ParameterType.PARAMETER_STRING}[type(self.default)]
        d = ParameterDescriptor(name=self.name, type=ptype, read_only=self.read_only,
                                description=self.description)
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
    Param('cmd_cycle_ms', 0, 'command cycle of the control loop and the simulation in ms '
          '(0 = the robot config\'s cmd_cycle_ms; e.g. 1 for a 1 kHz loop)', low=0, high=100),
)
PARAMS_BY_NAME = {p.name: p for p in PARAMETERS}


class ActNode(Node):
    """One arm behind the ACT interface (services, actions, topics) in this node's namespace."""

    def __init__(self, node_name: str = 'act_interface', **kwargs):
        super().__init__(node_name, **kwargs)
        for p in PARAMETERS:
            self.declare_parameter(p.name, p.default, p.descriptor())
        values = {p.name: self.get_parameter(p.name).value for p in PARAMETERS}
        bad = [r for p in PARAMETERS if (r := p.reason(values[p.name]))]
        if bad:
            raise ValueError('; '.join(bad))
        self._rates = {k: values[k] for k in ('joint_state_rate_hz', 'status_rate_hz',
                                              'pose_rate_hz')}
        self.add_on_set_parameters_callback(self._on_set_parameters)

        from act_interface.robot import load_config
        from act_interface.sim import Simulation
        self.cfg = load_config(values['robot'])
        if values['cmd_cycle_ms']:
            self.cfg = dataclasses.replace(self.cfg, cmd_cycle_ms=values['cmd_cycle_ms'])
        self.units = Units(values['units'])
        self.sim = Simulation(self.cfg, gui=values['gui'])
        from act_interface.sim import add_objects, parse_objects
        add_objects(self.sim, parse_objects(values['objects']))
        self.core = ActCore(self.cfg, self.sim, self.units)
        self.realtime = values['realtime']
        self.time_scale = values['time_scale']
        self.frame_id = values['frame_id']
        self.recorder = None
        if values['record']:
            from act_interface.ros.recording import NodeRecording
            self.recorder = NodeRecording(self, values['record'])

        self._services_group = ReentrantCallbackGroup()
        self._actions_group = ReentrantCallbackGroup()
        self._services = [
            self.create_service(srv_class(op), op.service, self._service_callback(op),
                                callback_group=self._services_group)
            for op in OPERATIONS]
        self._actions = [
            ReliableActionServer(self, action_class(op), op.service,
                         execute_callback=self._action_callback(op),
                         goal_callback=lambda _g: GoalResponse.ACCEPT,
                         cancel_callback=lambda _g: CancelResponse.ACCEPT,
                         callback_group=self._actions_group)
            for op in OPERATIONS if op.motion]
        self.pub_joint_states = self.create_publisher(JointState, 'joint_states',
                                                      QoSProfile(depth=50))
        self.pub_status = self.create_publisher(Status, 'status', 10)
        self.pub_pose = self.create_publisher(PoseStamped, 'tcp_pose', 10)
        self.create_subscription(Bool, 'emergency_stop', self._on_estop, 10,
                                 callback_group=MutuallyExclusiveCallbackGroup())
        self._joint_names = [j.name for j in self.cfg.joints]
        if self.cfg.gripper is not None:
            self._joint_names.append(self.cfg.gripper.joints[0])

        # Messages published per topic (what a recording must hold).
        self.published = {'joint_states': 0, 'tcp_pose': 0, 'status': 0, 'act_calls': 0}
        # Control loop statistics (s), read by benchmarks and the status of the loop.
        self.loop_periods = np.zeros(4096)
        self.loop_count = 0
        self.loop_overruns = 0
        self._running = True
        self._closed = False
        self._thread = threading.Thread(target=self._control_loop, name='act_control',
                                        daemon=True)
        self._thread.start()
        self.get_logger().info(
            f'ACT interface up: robot {self.cfg.name} ({self.cfg.kind}, {self.cfg.axis_num} '
            f'axes), units {self.units.mode}, cycle {self.cfg.cmd_cycle_ms} ms, '
            f'{len(self._services)} services, {len(self._actions)} actions')

    # ------------------------------------------------------------------ parameters ---------

    def _on_set_parameters(self, params) -> SetParametersResult:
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
        if reasons:
            return SetParametersResult(successful=False, reason='; '.join(reasons))
        for p in params:
            if p.name in self._rates:
                self._rates[p.name] = float(p.value)
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------ services -----------

    def _service_callback(self, op):
        def callback(request, response):
            t0 = time.monotonic()
            stamp = self.get_clock().now().to_msg()
            try:
                code, comment, ans = self.core.call(op.idl, **request_to_args(request))
                if ans is not None:
                    fill_response(response, ans.values)
            except Exception as exc:  # noqa: BLE001 - the node must answer, whatever happens
                code, comment = errors.to_return_id(exc)
            response.return_id = return_id(code, comment)
            if self.recorder is not None:
                self.recorder.log_call(op, 'service', stamp, request, response,
                                       time.monotonic() - t0)
            return response
        return callback

    # ------------------------------------------------------------------ actions ------------

    def _action_callback(self, op):
        cls = action_class(op)

        def execute(goal_handle):
            t0 = time.monotonic()
            stamp = self.get_clock().now().to_msg()
            result = cls.Result()
            try:
                code, comment, ans = self.core.call(op.idl, **request_to_args(goal_handle.request))
            except Exception as exc:  # noqa: BLE001
                (code, comment), ans = errors.to_return_id(exc), None
            if code != errors.OK:
                result.return_id = return_id(code, comment)
                goal_handle.abort()
            else:
                rec = ans.record
                cancelled = False
                while not rec.done.wait(0.05):
                    if goal_handle.is_cancel_requested and not cancelled:
                        cancelled = True
                        self.core.cancel_motion(rec.motion_id)
                    goal_handle.publish_feedback(self._feedback(cls, rec.motion_id))
                if goal_handle.is_cancel_requested:
                    goal_handle.canceled()
                    result.return_id = return_id(errors.OK, f'cancelled: {rec.comment}')
                elif rec.code == errors.OK:
                    goal_handle.succeed()
                    result.return_id = return_id(rec.code, rec.comment)
                else:
                    goal_handle.abort()
                    result.return_id = return_id(rec.code, rec.comment)
            if self.recorder is not None:
                self.recorder.log_call(op, 'action', stamp, goal_handle.request, result,
                                       time.monotonic() - t0)
            return result
        return execute

    def _feedback(self, cls, motion_id: int):
        snap = self.core.snapshot()
        fb = cls.Feedback()
        ex = self.core.executor
        fb.progress = float(ex.progress) if ex.active_id == motion_id else 0.0
        fb.joint_pos = self.core.joints_from_si(snap.q)
        fb.car_pos = carpos_msg(self.core.carpos_of(snap))
        return fb

    # ------------------------------------------------------------------ inputs -------------

    def _on_estop(self, msg: Bool) -> None:
        if msg.data:
            self.core.emergency_stop()
        else:
            self.core.release_estop()

    # ------------------------------------------------------------------ control loop -------

    def _control_loop(self) -> None:
        period = self.cfg.cmd_cycle_ms / 1000.0 / self.time_scale  # wall-clock seconds
        next_t = time.monotonic()
        last = next_t
        due = {'joint_state_rate_hz': 0.0, 'status_rate_hz': 0.0, 'pose_rate_hz': 0.0}
        while self._running:
            try:
                snap = self.core.step()
                self._publish(snap, due)
            except Exception as exc:  # noqa: BLE001 - a fault alarms, it does not kill the loop
                if not self._running or not self.context.ok():
                    break  # shutting down: the publishers are gone, not a fault
                self.core.raise_alarm(ALARM_SIMULATION_FAULT, FAULT, f'control loop fault: {type(exc).__name__}: {exc}')
                self.get_logger().error(f'control loop fault: {exc!r}')
            now = time.monotonic()
            self.loop_periods[self.loop_count % len(self.loop_periods)] = now - last
            self.loop_count += 1
            last = now
            if not self.realtime:
                continue
            next_t += period
            delay = next_t - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            elif delay < -period:
                self.loop_overruns += 1
                next_t = time.monotonic()  # fell behind by more than a cycle: do not spiral

    def _publish(self, snap, due: dict) -> None:
        now = time.monotonic()

        def is_due(key: str) -> bool:
            rate = self._rates[key]
            if rate <= 0.0:
                return True
            if now >= due[key]:
                due[key] = max(due[key] + 1.0 / rate, now)
                return True
            return False

        stamp = TimeMsg(sec=snap.stamp_ns // 1_000_000_000, nanosec=snap.stamp_ns % 1_000_000_000)
        if is_due('joint_state_rate_hz'):
            js = JointState()
            js.header.stamp = stamp
            js.name = self._joint_names
            pos, vel, eff = snap.q.tolist(), snap.qd.tolist(), snap.effort.tolist()
            if len(snap.gripper_q):
                pos.append(float(snap.gripper_q[0]))
                vel.append(float(snap.gripper_qd[0]))
                eff.append(float(snap.gripper_effort[0]))
            js.position, js.velocity, js.effort = pos, vel, eff
            self.pub_joint_states.publish(js)
            self.published['joint_states'] += 1
            if self.recorder is not None:
                self.recorder.write('joint_states', js, snap.stamp_ns)
        if is_due('pose_rate_hz'):
            ps = PoseStamped()
            ps.header.stamp = stamp
            ps.header.frame_id = self.frame_id
            T = snap.tcp_in_robot
            ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = (float(v) for v in T[:3, 3])
            (ps.pose.orientation.x, ps.pose.orientation.y, ps.pose.orientation.z,
             ps.pose.orientation.w) = geometry.matrix_to_quat(T[:3, :3])
            self.pub_pose.publish(ps)
            self.published['tcp_pose'] += 1
            if self.recorder is not None:
                self.recorder.write('tcp_pose', ps, snap.stamp_ns)
        if is_due('status_rate_hz'):
            st = self.status_msg(snap)
            st.header.stamp = stamp
            self.pub_status.publish(st)
            self.published['status'] += 1
            if self.recorder is not None:
                self.recorder.write('status', st, snap.stamp_ns)

    def status_msg(self, snap) -> Status:
        core = self.core
        st = Status()
        st.header.frame_id = self.frame_id
        st.state = snap.state
        st.alarms = [Alarm(code=a.code, type=a.type, description=a.description)
                     for a in snap.alarms]
        st.queue_length = snap.queue_length
        st.queue_depth = self.cfg.queue_depth
        st.progress = snap.progress
        st.joint_pos = core.joints_from_si(snap.q)
        if self.cfg.gripper is not None and len(snap.gripper_q):
            g = self.cfg.gripper
            st.gripper_ratio = float(g.ratio(float(snap.gripper_q[0])))
        st.car_pos = carpos_msg(core.carpos_of(snap))
        st.spd_ratio_joint = core.speed_ratio_joint
        st.spd_ratio_cartesian = core.speed_ratio_cart
        st.units = self.units.mode
        return st

    # ------------------------------------------------------------------ shutdown -----------

    def stop_control_loop(self) -> None:
        """Stop the control loop (before the ROS context goes: it publishes); idempotent."""
        self._running = False
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)

    def shutdown(self) -> None:
        """Stop the control loop, finish the recording, close the simulation (idempotent)."""
        self.stop_control_loop()
        if self._closed:
            return
        self._closed = True
        if self.recorder is not None:
            self.recorder.close()
        self.sim.close()

    def destroy_node(self):
        self.shutdown()
        return super().destroy_node()


def loop_jitter_ms(node: ActNode) -> dict:
    """Period statistics of the control loop over the last samples (ms)."""
    n = min(node.loop_count, len(node.loop_periods))
    if n < 2:
        return {}
    p = np.sort(node.loop_periods[:n]) * 1000.0
    target = node.cfg.cmd_cycle_ms
    err = np.abs(p - target)
    return {'p50': float(np.percentile(err, 50)), 'p99': float(np.percentile(err, 99)),
            'max': float(err.max()), 'mean_period': float(p.mean()),
            'overruns': node.loop_overruns, 'samples': n}
