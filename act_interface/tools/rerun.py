"""Send the ACT calls recorded in a bag again, in order, to a live node, and compare answers.

Each ``act_calls`` record holds the exact CDR of the request (or action goal) and of the
answer.  The calls are replayed with the recorded gaps between them (scaled by ``rate``),
services as services and actions as actions (waiting for their result, as the original
client did), so the sequence of states the node goes through is the same.
"""

from __future__ import annotations

import math
import time

import numpy as np
from rclpy.serialization import deserialize_message

from act_interface.ros.operations import BY_IDL, action_class, lookup, srv_class

__all__ = ['compare', 'format_report', 'recorded_calls', 'rerun_bag']

# Out-values are measured on a simulation: equal within these (ACT units) counts as the same.
ABS_TOL = 0.5
REL_TOL = 1e-3


def _values(msg) -> dict:
    """Flatten a response into {path: value} of numbers and strings (comments excluded)."""
    out = {}

    def walk(prefix, v):
        if hasattr(v, 'get_fields_and_field_types'):
            for k in v.get_fields_and_field_types():
                if k == 'comment' or k == 'description':
                    continue
                walk(f'{prefix}.{k}' if prefix else k, getattr(v, k))
        elif isinstance(v, (list, tuple)) or hasattr(v, 'tolist'):
            seq = v.tolist() if hasattr(v, 'tolist') else list(v)
            out[f'{prefix}.len'] = len(seq)
            for i, x in enumerate(seq):
                walk(f'{prefix}[{i}]', x)
        else:
            out[prefix] = v
    walk('', msg)
    return out


def compare(recorded, live) -> list[str]:
    """Differences between two answers of the same type (numbers within tolerance)."""
    a, b = _values(recorded), _values(live)
    diffs = []
    for k in sorted(set(a) | set(b)):
        va, vb = a.get(k), b.get(k)
        if isinstance(va, float) or isinstance(vb, float):
            try:
                fa, fb = float(va), float(vb)
            except (TypeError, ValueError):
                diffs.append(f'{k}: {va!r} -> {vb!r}')
                continue
            if not (math.isclose(fa, fb, rel_tol=REL_TOL, abs_tol=ABS_TOL)):
                diffs.append(f'{k}: {fa:.6g} -> {fb:.6g}')
        elif va != vb:
            diffs.append(f'{k}: {va!r} -> {vb!r}')
    return diffs


def recorded_calls(path) -> list[tuple[int, object]]:
    """The CommandLog messages of a bag, in order: ``[(log_time_ns, CommandLog), ...]``."""
    from act_interface.recording import bag
    from act_interface_msgs.msg import CommandLog
    out = []
    for m in bag.read_messages(path):
        if m.type_name == 'act_interface_msgs/msg/CommandLog':
            out.append((m.log_time_ns, deserialize_message(m.data, CommandLog)))
    out.sort(key=lambda x: x[0])
    return out


def rerun_bag(path, namespace: str = '', rate: float = 1.0, timeout: float = 120.0,
              client=None) -> dict:
    """Re-send every recorded ACT call to the node in ``namespace``.

    :returns: ``{'calls': n, 'differences': [(index, operation, [diff, ...])],
        'no_node': bool, 'final_pose': CarPosWithElbow | None, 'skipped': n}`` (``skipped``:
        the logged FollowJointTrajectory / GripperCommand goals, which are not re-sent).
    """
    from act_interface.ros.client import ActCallError, ActClient
    calls = recorded_calls(path)
    own = client is None
    if own:
        client = ActClient(namespace, node_name='actctl_rerun')
    report = {'calls': 0, 'differences': [], 'no_node': False, 'final_pose': None,
              'path': str(path), 'skipped': 0}
    try:
        if not client.wait_for_node(timeout=min(timeout, 30.0)):
            report['no_node'] = True
            return report
        t_rec0 = calls[0][1].stamp if calls else None
        t0 = time.monotonic()
        rec0_ns = _stamp_ns(t_rec0) if t_rec0 is not None else 0
        for i, (_, log) in enumerate(calls):
            if log.operation not in BY_IDL:   # FollowJointTrajectory, GripperCommand: not ACT
                report['skipped'] += 1
                continue
            due = (_stamp_ns(log.stamp) - rec0_ns) / 1e9 / rate
            delay = t0 + due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            op, recorded, live = _resend(client, log, timeout)
            report['calls'] += 1
            diffs = compare(recorded, live)
            if diffs:
                report['differences'].append((i, op.idl, diffs))
        report['final_pose'] = client.call('getFeedbackPosCartesian').pos
    except ActCallError:
        report['no_node'] = True
    finally:
        if own:
            client.close()
    return report


def _resend(client, log, timeout: float):
    """Send one recorded call again as it was sent (action or service); (op, recorded, live)."""
    op = lookup(log.operation)
    if log.kind == 'action':
        cls = action_class(op)
        goal = deserialize_message(bytes(log.request_cdr), cls.Goal)
        recorded = deserialize_message(bytes(log.response_cdr), cls.Result)
        fields = {k: getattr(goal, k) for k in goal.get_fields_and_field_types()}
        return op, recorded, client.move(op.idl, timeout=timeout, **fields)
    cls = srv_class(op)
    req = deserialize_message(bytes(log.request_cdr), cls.Request)
    recorded = deserialize_message(bytes(log.response_cdr), cls.Response)
    fields = {k: getattr(req, k) for k in req.get_fields_and_field_types()}
    return op, recorded, client.call(op.idl, timeout=timeout, **fields)


def _stamp_ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def format_report(report: dict) -> str:
    if report['no_node']:
        return f'rerun {report["path"]}: no node answered'
    lines = [f'rerun {report["path"]}: {report["calls"]} calls sent, '
             f'{len(report["differences"])} answered differently'
             + (f', {report["skipped"]} control_msgs goals not re-sent'
                if report.get('skipped') else '')]
    for i, name, diffs in report['differences']:
        lines.append(f'  #{i} {name}: ' + '; '.join(diffs[:6]) + (' ...' if len(diffs) > 6 else ''))
    if report['final_pose'] is not None:
        m = np.asarray(report['final_pose'].car_pos.data).reshape(3, 4)
        lines.append(f'  final position: ({m[0, 3]:.3f}, {m[1, 3]:.3f}, {m[2, 3]:.3f})')
    return '\n'.join(lines)
