"""The rclpy node: one arm behind the ACT interface, composed of its parts.

Its parameters (:mod:`~act_interface.ros.params`), the 44 services and 12 actions
(:mod:`~act_interface.ros.endpoints`), the topics of the control loop
(:mod:`~act_interface.ros.publishers`) and the recording (:mod:`~act_interface.ros.recording`)
all talk to one :class:`act_interface.core.ActCore`.  Services and actions run on a
``MultiThreadedExecutor`` (reentrant callback groups); the control loop runs in its own thread
at the robot's command cycle and never waits for a service.
"""

from __future__ import annotations

import dataclasses
import threading
import time

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from std_msgs.msg import Bool

from act_interface.codes import ALARM_SIMULATION_FAULT, FAULT
from act_interface.core import ActCore
from act_interface.robot import load_config
from act_interface.ros import params
from act_interface.ros.endpoints import OperationEndpoints
from act_interface.ros.publishers import LoopPublishers
from act_interface.sim import Simulation, add_objects, parse_objects
from act_interface.units import Units

__all__ = ['ActNode']

#: Samples of the control loop's period kept (a ring), for the loop's statistics.
LOOP_PERIOD_SAMPLES = 4096


class ActNode(Node):
    """One arm behind the ACT interface (services, actions, topics) in this node's namespace."""

    def __init__(self, node_name: str = 'act_interface', **kwargs):
        super().__init__(node_name, **kwargs)
        values = params.declare(self)
        self._rates = {name: values[name] for name in params.RUNTIME_PARAMETERS}
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self.cfg = load_config(values['robot'])
        if values['cmd_cycle_ms']:
            self.cfg = dataclasses.replace(self.cfg, cmd_cycle_ms=values['cmd_cycle_ms'])
        self.units = Units(values['units'])
        self.sim = Simulation(self.cfg, gui=values['gui'])
        add_objects(self.sim, parse_objects(values['objects']))
        self.core = ActCore(self.cfg, self.sim, self.units)
        self.realtime = values['realtime']
        self.time_scale = values['time_scale']
        self.frame_id = values['frame_id']
        # Messages published per topic (what a recording must hold).
        self.published = {'joint_states': 0, 'tcp_pose': 0, 'status': 0, 'act_calls': 0}
        self.recorder = None
        if values['record']:
            from act_interface.ros.recording import NodeRecording  # only when recording
            self.recorder = NodeRecording(self, values['record'])

        self.endpoints = OperationEndpoints(self, self.core, self.recorder)
        self.loop_publishers = LoopPublishers(self, self.core, self.frame_id, self._rates,
                                              self.published, self.recorder)
        self.create_subscription(Bool, 'emergency_stop', self._on_estop, 10,
                                 callback_group=MutuallyExclusiveCallbackGroup())

        # Control loop statistics (s), read by benchmarks and the status of the loop.
        self.loop_periods = np.zeros(LOOP_PERIOD_SAMPLES)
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
            f'{len(self.endpoints.services)} services, {len(self.endpoints.actions)} actions')

    # ------------------------------------------------------------------ inputs -------------

    def _on_set_parameters(self, changed) -> SetParametersResult:
        reasons = params.refusals(changed)
        if reasons:
            return SetParametersResult(successful=False, reason='; '.join(reasons))
        for p in changed:
            if p.name in self._rates:
                self._rates[p.name] = float(p.value)
        return SetParametersResult(successful=True)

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
        due = dict.fromkeys(params.RUNTIME_PARAMETERS, 0.0)
        while self._running:
            try:
                snap = self.core.step()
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
            elif delay < -period:
                self.loop_overruns += 1
                next_t = time.monotonic()  # fell behind by more than a cycle: do not spiral

    def _publish(self, snap, due: dict) -> None:
        """One cycle's topics (the loop's step after ``core.step``; benchmarks time it)."""
        self.loop_publishers.publish(snap, due)

    def status_msg(self, snap):
        """The status message of a snapshot (ACT units, no stamp)."""
        return self.loop_publishers.status_msg(snap)

    # ------------------------------------------------------------------ shutdown -----------

    def stop_control_loop(self) -> None:
        """Stop the control loop (before the ROS context goes: it publishes); idempotent."""
        self._running = False
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)

    def end_goals(self, timeout_s: float = 5.0) -> bool:
        """Stop the control loop, then answer every action goal in flight (aborted: the node
        shuts down) and wait until the results are sent; call it before the executor stops.
        False if some were not answered within ``timeout_s``."""
        self.stop_control_loop()
        done = self.endpoints.end_goals(timeout_s)
        if not done:
            self.get_logger().warning(f'shutdown: goals still in flight after {timeout_s:g} s')
        return done

    def shutdown(self) -> None:
        """Stop the control loop, finish the recording, close the simulation (idempotent)."""
        self.stop_control_loop()
        self.endpoints.end_goals(0.0)  # execute callbacks still waiting end now
        if self._closed:
            return
        self._closed = True
        if self.recorder is not None:
            self.recorder.close()
        self.sim.close()

    def destroy_node(self):
        self.shutdown()
        return super().destroy_node()
