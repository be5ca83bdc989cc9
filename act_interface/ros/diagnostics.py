"""/diagnostics (diagnostic_msgs/DiagnosticArray): the node's health, once per second.

Four statuses, named ``<node>: <part>`` with the robot config as hardware id:

- ``control loop``: period p50 / p99 / max and overruns over the last window (the time since
  the previous message); WARN / ERROR when the p99 exceeds ``diag_period_warn`` /
  ``diag_period_error`` command cycles or the overruns reach ``diag_overruns_warn`` /
  ``diag_overruns_error``;
- ``simulation``: the step time (``core.step``: motion, physics, feedback, safety) p50 / p99 /
  max, WARN / ERROR above ``diag_step_warn`` / ``diag_step_error`` of the command cycle;
- ``robot``: alarms (a FAULT alarm: ERROR, a WARNING alarm: WARN), servo, motion, queue;
- ``recorder`` (when recording): drops (WARN), write errors (ERROR), file size;
- ``ros2_control`` (with that backend; the step status is then ``backend step``): the
  connection to the arm (:func:`connection_status`): ERROR while the backend's fault stands
  (stale or missing feedback, a missing controller: alarm 0x404), WARN while feedback or a
  controller is missing within the start's grace, else OK; feedback age, messages, goals.

The levels are pure functions of the numbers (:func:`level_above`, :func:`loop_status`...), the
message building is :class:`Diagnostics`.
"""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from act_interface.codes import FAULT, SERVO_ON, WARNING, state_names
from act_interface.units import MS_PER_S

__all__ = ['ERROR', 'OK', 'WARN', 'Diagnostics', 'connection_status', 'level_above',
           'loop_status', 'recorder_status', 'robot_status', 'step_status', 'window']

OK, WARN, ERROR = (int.from_bytes(v, 'little') if isinstance(v, bytes) else int(v)
                   for v in (DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR))


def level_above(value: float, warn: float, error: float) -> int:
    """ERROR from ``error`` up, WARN from ``warn`` up, else OK."""
    return ERROR if value >= error else WARN if value >= warn else OK


def window(ring: np.ndarray, count: int, since: int) -> np.ndarray:
    """The samples ``since .. count`` of a ring buffer (the newest ``len(ring)`` at most)."""
    n = min(count - since, len(ring), count)
    if n <= 0:
        return ring[:0]
    idx = np.arange(count - n, count) % len(ring)
    return ring[idx]


def _ms(v: float) -> str:
    return f'{v * MS_PER_S:.3f}'


def _percentiles(samples) -> tuple[float, float, float]:
    if not len(samples):
        return 0.0, 0.0, 0.0
    p50, p99 = np.percentile(samples, [50, 99])
    return float(p50), float(p99), float(np.max(samples))


def loop_status(periods_s, overruns: int, overruns_total: int, period_s: float | None,
                t: dict) -> tuple[int, str, dict]:
    """(level, message, values) of the control loop over one window.

    :param period_s: the loop's wall-clock period (the command cycle / ``time_scale``);
        ``None`` without ``realtime`` (as fast as possible: no period to keep).
    """
    p50, p99, mx = _percentiles(periods_s)
    lvl = level_above(overruns, t['diag_overruns_warn'], t['diag_overruns_error'])
    if period_s is not None:
        lvl = max(lvl, level_above(p99 / period_s, t['diag_period_warn'],
                                   t['diag_period_error']))
    msg = {OK: 'on time', WARN: 'late', ERROR: 'falling behind'}[lvl]
    if period_s is None:
        msg = 'as fast as possible (realtime off)'
    if len(periods_s) == 0:
        lvl, msg = WARN, 'no control cycle in this window'
    return lvl, msg, {'period target (ms)': _ms(period_s) if period_s else 'none',
                      'period p50 (ms)': _ms(p50),
                      'period p99 (ms)': _ms(p99), 'period max (ms)': _ms(mx),
                      'cycles': str(len(periods_s)), 'overruns': str(overruns),
                      'overruns since start': str(overruns_total)}


def step_status(steps_s, budget_s: float, t: dict) -> tuple[int, str, dict]:
    """(level, message, values) of the simulation step time over one window.

    :param budget_s: the wall-clock time a cycle may take (the loop's period).
    """
    p50, p99, mx = _percentiles(steps_s)
    lvl = level_above(p99 / budget_s, t['diag_step_warn'], t['diag_step_error'])
    msg = {OK: 'step within its budget', WARN: 'step slow', ERROR: 'step longer than its budget'
           }[lvl]
    return lvl, msg, {'step p50 (ms)': _ms(p50), 'step p99 (ms)': _ms(p99),
                      'step max (ms)': _ms(mx), 'budget (ms)': _ms(budget_s)}


def robot_status(state: int, alarms, queue_length: int, queue_depth: int,
                 progress: float) -> tuple[int, str, dict]:
    """(level, message, values) of the arm: alarms decide the level."""
    types = {a.type for a in alarms}
    lvl = ERROR if FAULT in types else WARN if alarms else OK
    if alarms:
        msg = 'alarm: ' + '; '.join(f'0x{a.code:x} {a.description}' for a in alarms)
    else:
        msg = ('servo on' if state & SERVO_ON else 'servo off') + (
            ', moving' if queue_length or 'MOVING' in state_names(state) else ', idle')
    values = {'state': f'0x{state:02x} ' + ' | '.join(state_names(state)),
              'alarms': str(len(alarms)), 'queue length': str(queue_length),
              'queue depth': str(queue_depth), 'progress': f'{progress:.3f}'}
    for i, a in enumerate(alarms):
        kind = {FAULT: 'fault', WARNING: 'warning'}.get(a.type, 'unknown')
        values[f'alarm {i + 1}'] = f'0x{a.code:x} ({kind}) {a.description}'
    return lvl, msg, values


def recorder_status(stats, errors: int, path: str) -> tuple[int, str, dict]:
    """(level, message, values) of the recording (a :class:`RecorderStats` snapshot)."""
    failed = errors + stats.encode_errors
    lvl = ERROR if failed or stats.last_error else WARN if stats.dropped else OK
    msg = {OK: 'recording', WARN: 'recording, messages dropped',
           ERROR: f'recording failed: {stats.last_error or "write refused"}'}[lvl]
    return lvl, msg, {'path': path, 'file size (bytes)': str(stats.file_bytes),
                      'messages written': str(stats.written), 'dropped': str(stats.dropped),
                      'errors': str(failed), 'queued': str(stats.queued)}


def connection_status(values: dict) -> tuple[int, str, dict]:
    """(level, message, values) of a ros2_control arm's connection, from
    :meth:`~act_interface.backend.RemoteArm.status` (plain strings; ``'none'``: no problem)."""
    fault = values.get('fault', 'none')
    problems = [values.get(k, 'none') for k in ('feedback problem', 'controller problem')]
    if fault != 'none':
        return ERROR, fault, values
    waiting = [p for p in problems if p != 'none']
    if waiting:
        return WARN, 'waiting: ' + '; '.join(waiting), values
    return OK, f'connected ({values.get("mode", "?")} to {values.get("controller", "?")})', values


def _status(name: str, hardware_id: str, result) -> DiagnosticStatus:
    lvl, msg, values = result
    return DiagnosticStatus(level=bytes([lvl]), name=name, message=msg, hardware_id=hardware_id,
                            values=[KeyValue(key=k, value=v) for k, v in values.items()])


class Diagnostics:
    """Builds the node's DiagnosticArray from its loop statistics, snapshot and recorder.

    :param node: the :class:`~act_interface.ros.node.ActNode` (``loop_periods``,
        ``step_times``, ``loop_count``, ``loop_overruns``, ``recorder``).
    :param live: the run-time parameter values (thresholds), read at each message.
    """

    def __init__(self, node, live: dict):
        self.node = node
        self.live = live
        self.name = node.get_fully_qualified_name()
        self.pub = node.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._since = 0
        self._overruns_since = 0

    def message(self, snap, stamp) -> DiagnosticArray:
        node = self.node
        period_s = node.cfg.cmd_cycle_ms / 1000.0 / node.time_scale
        count = node.loop_count
        periods = window(node.loop_periods, count, self._since)
        steps = window(node.step_times, count, self._since)
        overruns = node.loop_overruns - self._overruns_since
        self._since, self._overruns_since = count, node.loop_overruns
        hw = node.cfg.name
        link = getattr(node, 'link', None)
        step_name = 'simulation' if link is None else 'backend step'
        statuses = [
            _status(f'{self.name}: control loop', hw,
                    loop_status(periods, overruns, node.loop_overruns,
                                period_s if node.realtime else None, self.live)),
            _status(f'{self.name}: {step_name}', hw, step_status(steps, period_s, self.live)),
            _status(f'{self.name}: robot', hw,
                    robot_status(snap.state, snap.alarms, snap.queue_length,
                                 node.cfg.queue_depth, snap.progress))]
        if link is not None:
            statuses.append(_status(f'{self.name}: ros2_control', hw,
                                    connection_status(link.arm.status())))
        if node.recorder is not None:
            statuses.append(_status(f'{self.name}: recorder', hw,
                                    recorder_status(node.recorder.bag.stats(),
                                                    node.recorder.errors, node.recorder.path)))
        msg = DiagnosticArray(status=statuses)
        msg.header.stamp = stamp
        return msg
