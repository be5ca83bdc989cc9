"""The rclpy node: one arm behind the ACT interface, composed of its parts.

Its parameters (:mod:`~act_interface.ros.params`), the 44 services and 12 actions
(:mod:`~act_interface.ros.endpoints`), the topics of the control loop
(:mod:`~act_interface.ros.publishers`) and the recording (:mod:`~act_interface.ros.recording`)
all talk to one :class:`act_interface.core.ActCore`, which commands the arm's backend (the
``backend`` parameter): the PyBullet simulation, or a ros2_control arm
(:mod:`~act_interface.ros.ros2_control`, docs/hardware.md).  Services and actions run on the
executor the ``executor`` parameter names (:mod:`~act_interface.ros.executors`;
:meth:`ActNode.spin`); the control loop runs in its own thread at the robot's command cycle
and never waits for a service.
"""

from __future__ import annotations

import dataclasses
import threading
import time

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool

from act_interface.codes import ALARM_SIMULATION_FAULT, FAULT
from act_interface.core import ActCore
from act_interface.frames import (
    AUTO_PREFIX,
    FrameNameError,
    FrameTree,
    default_prefix,
    frame_id_reasons,
)
from act_interface.robot import load_config
from act_interface.ros import params
from act_interface.ros.clock import StampClock
from act_interface.ros.diagnostics import Diagnostics
from act_interface.ros.endpoints import OperationEndpoints
from act_interface.ros.executors import Spinner, create_executor
from act_interface.ros.frames import FramePublishers
from act_interface.ros.gripper_action import GripperAction
from act_interface.ros.publishers import JOINT_STATES_QOS, LoopPublishers
from act_interface.ros.ros2_control import (
    Ros2ControlLink,
    backend_reasons,
    own_joint_states_clash,
)
from act_interface.ros.trajectory_action import TrajectoryAction
from act_interface.sim import Simulation, add_objects, parse_objects
from act_interface.units import MS_PER_S, Units

__all__ = ['ActNode']

#: Samples of the control loop's period kept (a ring), for the loop's statistics.
LOOP_PERIOD_SAMPLES = 4096
#: at most one WARN of dropped time this often (s, wall clock)
DROP_WARN_PERIOD_S = 5.0
#: How the start message names the node's clock (ros/clock.py).
CLOCK_WORDS = {'simulated': 'simulated time on /clock', 'ros': 'ROS time (use_sim_time)',
               'wall': 'wall-clock stamps'}
#: The topics a recording holds (``ActNode.published`` counts each): /clock is not one.
RECORDED = ('joint_states', 'tcp_pose', 'status', 'act_calls', 'robot_description', 'tf_static',
            'tf', 'diagnostics')


@dataclasses.dataclass(frozen=True)
class _Received:
    """A topic the node records but does not publish (what ``NodeRecording.add`` reads)."""

    topic_name: str
    msg_type: type
    qos_profile: object


def _frame_tree(cfg, values: dict, namespace: str) -> FrameTree:
    """The arm's frames from the parameters (prefix, world placement), checked."""
    prefix = values['frame_prefix']
    if prefix == AUTO_PREFIX:
        prefix = default_prefix(namespace)
    world = values['world_frame']
    if world:
        reasons = frame_id_reasons(world, 'the world frame')
        if reasons:
            raise FrameNameError('world_frame', world, reasons)
    for key in ('tf_topic', 'tf_static_topic'):
        if not values[key].strip('/'):
            raise FrameNameError(key, values[key], ['a topic name is needed (default: '
                                                    f'{params.PARAMS_BY_NAME[key].default})'])
    return FrameTree(cfg, prefix, world, values['base_link_in_world'])


class ActNode(Node):
    """One arm behind the ACT interface (services, actions, topics) in this node's namespace."""

    def __init__(self, node_name: str = 'act_interface', **kwargs):
        super().__init__(node_name, **kwargs)
        values = params.declare(self)
        #: The run-time parameters in force (rates, diagnostics thresholds).
        self._rates = {name: values[name] for name in params.RUNTIME_PARAMETERS}
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self.cfg = load_config(values['robot'])
        if values['cmd_cycle_ms']:
            self.cfg = dataclasses.replace(self.cfg, cmd_cycle_ms=values['cmd_cycle_ms'])
        # The frames first: a bad prefix or model stops the node before anything is written.
        self.frame_tree = _frame_tree(self.cfg, values, self.get_namespace())
        self.frame_id = self.frame_tree.names.robot
        self.units = Units(values['units'])
        reasons = backend_reasons(self, values)
        if reasons:
            raise ValueError('; '.join(reasons))
        self.realtime = values['realtime']
        self.max_catch_up_s = values['max_catch_up_s']
        self.time_scale = values['time_scale']
        self.clock = StampClock(self, simulated=not self.realtime or self.time_scale != 1.0,
                                cycle_ns=self.cfg.cmd_cycle_ms * 1_000_000,
                                cycle_source=self._cycle_now)
        objects = parse_objects(values['objects'])   # the planning check's cell, any backend
        self.backend_kind = values['backend']
        #: the node's own joint_states go out unless the backend reads that very topic
        self.own_joint_states = not own_joint_states_clash(self, values)
        self.sim = None     # the simulation backend (None with ros2_control)
        self.link = None    # the ros2_control backend's ROS side
        if self.backend_kind == 'simulation':
            self.sim = Simulation(self.cfg, gui=values['gui'])
            add_objects(self.sim, objects)
            backend = self.sim
        else:
            self.link = Ros2ControlLink(self, self.cfg, values, self.clock.now_ns,
                                        record=None if self.own_joint_states
                                        else self._record_joint_states)
            backend = self.link.arm
        self.core = ActCore(self.cfg, backend, self.units,
                            collision_check=values['collision_check'], objects=objects,
                            blend_radius_m=values['blend_radius_mm'] / 1000.0,
                            now_ns=self.clock.now_ns)
        self.executor_kind = values['executor']
        # Messages published per topic (what a recording must hold).
        self.published = dict.fromkeys(RECORDED, 0)
        self.recorder = None
        if values['record']:
            from act_interface.ros.recording import NodeRecording  # only when recording
            self.recorder = NodeRecording(self, values['record'])

        self.endpoints = OperationEndpoints(self, self.core, self.recorder)
        self.frames = FramePublishers(self, self.core, self.frame_tree, self.clock, values,
                                      self.send)
        self.diagnostics = Diagnostics(self, self._rates)
        # the standard ROS actions (control_msgs): MoveIt, rqt, scripts drive the same queue
        self.trajectory_action = TrajectoryAction(self, self.core, values, self.recorder,
                                                  self._rates)
        self.gripper_action = (GripperAction(self, self.core, values, self.recorder)
                               if self.cfg.gripper is not None else None)
        self.loop_publishers = LoopPublishers(self, self.core, self.frame_id, self._rates,
                                              self.frames, self.diagnostics,
                                              joint_states=self.own_joint_states)
        if self.recorder is not None:
            for key, pub in {**self.loop_publishers.publishers(), **self.frames.publishers(),
                             'diagnostics': self.diagnostics.pub}.items():
                self.recorder.add(key, pub)
            if not self.own_joint_states:   # the arm's own joint_states are recorded instead
                self.recorder.add('joint_states', _Received(
                    self.link.joint_states_topic, JointState, JOINT_STATES_QOS))
        self.create_subscription(Bool, 'emergency_stop', self._on_estop, 10,
                                 callback_group=MutuallyExclusiveCallbackGroup())

        # Control loop statistics (s), read by benchmarks, tests and /diagnostics.
        self.loop_periods = np.zeros(LOOP_PERIOD_SAMPLES)
        self.step_times = np.zeros(LOOP_PERIOD_SAMPLES)
        self.loop_count = 0
        self.loop_overruns = 0
        self._drop_warned = -DROP_WARN_PERIOD_S
        self.loop_dropped_s = 0.0   # wall-clock time the loop dropped (fell too far behind)
        self.frames.start(time.time_ns())
        self._running = True
        self._closed = False
        self._thread = threading.Thread(target=self._control_loop, name='act_control',
                                        daemon=True)
        self._thread.start()
        self.get_logger().info(
            f'ACT interface up: robot {self.cfg.name} ({self.cfg.kind}, {self.cfg.axis_num} '
            f'axes), units {self.units.mode}, cycle {self.cfg.cmd_cycle_ms} ms, '
            f'{len(self.endpoints.services)} services, {len(self.endpoints.actions)} actions, '
            f'frames {self.frame_tree.names.base_link} .. {self.frame_tree.names.tcp}, '
            f'{CLOCK_WORDS[self.clock.mode]}, '
            f'{self.trajectory_action.name}'
            + (f', {self.gripper_action.name}' if self.gripper_action else '')
            + f', backend {self._backend_text()}')
        kin = self.core.kin
        self.get_logger().info(f'IK of {self.cfg.name}: {kin.solver_name} ({kin.solver_reason})')

    def _backend_text(self) -> str:
        if self.link is None:
            return 'simulation (PyBullet)'
        link = self.link
        own = ('' if self.own_joint_states else
               f'; this node publishes no joint_states of its own ({link.joint_states_topic} '
               f'is the arm\'s)')
        return (f'ros2_control ({link.mode} to '
                f'{link.topic_name if link.mode == "stream" else link.action_name}, feedback '
                f'{link.joint_states_topic}, gripper {link.gripper_name or "none"}{own})')

    def _cycle_now(self) -> int:
        """The control loop's last cycle (the simulated time of "now"; 0 before the core)."""
        core = getattr(self, 'core', None)
        return core.cycle if core is not None else 0

    def _record_joint_states(self, msg) -> None:
        """The arm's joint_states, recorded when the node publishes none of its own."""
        recorder = getattr(self, 'recorder', None)
        if recorder is not None:
            self.published['joint_states'] += 1
            recorder.write('joint_states', msg, time.time_ns())

    def send(self, key: str, publisher, msg, log_time_ns: int) -> None:
        """Publish ``msg``, count it, and record it when the topic is recorded."""
        publisher.publish(msg)
        self.published[key] += 1
        if self.recorder is not None:
            self.recorder.write(key, msg, log_time_ns)

    # ------------------------------------------------------------------ inputs -------------

    def _on_set_parameters(self, changed) -> SetParametersResult:
        reasons = params.refusals(changed, self._rates)
        if reasons:
            return SetParametersResult(successful=False, reason='; '.join(reasons))
        for p in changed:
            if p.name in self._rates:
                self._rates[p.name] = params.coerce(params.PARAMS_BY_NAME[p.name], p.value)
        return SetParametersResult(successful=True)

    def _on_estop(self, msg: Bool) -> None:
        if msg.data:
            self.core.emergency_stop()
        else:
            self.core.release_estop()

    # ------------------------------------------------------------------ control loop -------

    def _control_loop(self) -> None:
        period = self.cfg.cmd_cycle_s / self.time_scale  # wall-clock seconds
        # On wall-clock stamps the motions' time is the clock's: trajectories are stamped and
        # placed in it (here and by a ros2_control arm), so a late loop runs the missed cycles
        # back to back rather than dropping them (its executor would run behind the clock by
        # every stall).  Simulated time is the cycles' own: there a stall is simply dropped.
        catch_up = self.clock.mode == 'wall'
        late = False
        next_t = time.monotonic()
        last = next_t
        due = dict.fromkeys(params.RATE_PARAMETERS, 0.0)
        while self._running:
            try:
                t_step = time.perf_counter()
                snap = self.core.step()
                self.step_times[self.loop_count % len(self.step_times)] = \
                    time.perf_counter() - t_step
                self._publish(snap, due)
            except Exception as exc:  # noqa: BLE001 - a fault alarms, it does not kill the loop
                if not self._running or not self.context.ok():
                    break  # shutting down: the publishers are gone, not a fault
                self.core.raise_alarm(ALARM_SIMULATION_FAULT, FAULT,
                                      f'control loop fault: {type(exc).__name__}: {exc}')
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
                late = False
            elif delay < -period:
                if not late:             # a stall (one, however many cycles it costs)
                    self.loop_overruns += 1
                late = True
                if not catch_up or delay < -self.max_catch_up_s:
                    next_t = time.monotonic()  # the time is dropped: do not spiral
                    self.loop_dropped_s += -delay
                    if catch_up:   # (simulated time: the cycles are the time)
                        self._warn_dropped(-delay)

    def _warn_dropped(self, dropped_s: float) -> None:
        """A WARN (at most every DROP_WARN_PERIOD_S) when the loop dropped time: its motions
        then run that much behind the clock (a trajectory of a client, a stamp)."""
        now = time.monotonic()
        if now - self._drop_warned < DROP_WARN_PERIOD_S:
            return
        self._drop_warned = now
        self.get_logger().warning(
            f'control loop fell {dropped_s:.3f} s behind the clock and dropped that time '
            f'({self.loop_dropped_s:.3f} s in all): the machine does not keep the pace of '
            f'{self.cfg.cmd_cycle_s * MS_PER_S:g} ms cycles (lower its load, or raise '
            f'cmd_cycle_ms)')

    def _publish(self, snap, due: dict) -> None:
        """One cycle's topics and action feedback (the loop's step after ``core.step``;
        benchmarks time it)."""
        self.loop_publishers.publish(snap, due)
        now = time.monotonic()
        self.endpoints.publish_feedback(snap, now)
        self.trajectory_action.publish_feedback(snap, now)
        if self.gripper_action is not None:
            self.gripper_action.publish_feedback(now)

    def status_msg(self, snap):
        """The status message of a snapshot (ACT units, no stamp)."""
        return self.loop_publishers.status_msg(snap)

    # ------------------------------------------------------------------ executor -----------

    def spin(self, on_exit=None) -> Spinner:
        """Serve this node on a new executor of its ``executor`` parameter, in a thread.

        :param on_exit: called in that thread when spinning ends.
        :returns: the running :class:`~act_interface.ros.executors.Spinner` (``stop()`` it).
        """
        executor = create_executor(self.executor_kind, self.context,
                                   num_threads=8 + self.cfg.queue_depth)
        executor.add_node(self)
        return Spinner(executor, 'act_executor', self.get_logger(), on_exit).start()

    # ------------------------------------------------------------------ shutdown -----------

    def stop_control_loop(self) -> None:
        """Stop the control loop (before the ROS context goes: it publishes); idempotent."""
        self._running = False
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)

    @property
    def closing(self):
        """Set once the node shuts down: goals are refused, those in flight end (aborted)."""
        return self.endpoints.closing

    def end_goals(self, timeout_s: float = 5.0) -> bool:
        """Stop the control loop, then answer every action goal in flight (aborted: the node
        shuts down) and wait until the results are sent; call it before the executor stops.
        False if some were not answered within ``timeout_s``."""
        self.stop_control_loop()
        done = self.endpoints.end_goals(timeout_s, self._standard_ends())
        if not done:
            self.get_logger().warning(f'shutdown: goals still in flight after {timeout_s:g} s')
        return done

    def _standard_ends(self) -> list:
        """The goal trackers of FollowJointTrajectory and GripperCommand."""
        actions = (getattr(self, 'trajectory_action', None), getattr(self, 'gripper_action', None))
        return [a.goals for a in actions if a is not None]

    def shutdown(self) -> None:
        """Stop the control loop, finish the recording, close the simulation (idempotent)."""
        self.stop_control_loop()
        self.endpoints.end_goals(0.0, self._standard_ends())  # goals still running end now
        if self._closed:
            return
        self._closed = True
        if self.recorder is not None:
            self.recorder.close()
        self.core.close()
        if self.link is not None:
            self.link.close()
        self.core.backend.close()

    def destroy_node(self):
        self.shutdown()
        return super().destroy_node()
