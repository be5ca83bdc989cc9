"""Concurrency and fairness against one node: 8 clients x 1,000 mixed calls, checked against
the node's own motion records and its call log (act_calls in the recorded bag); a client
flooding one service at its maximum rate while another calls.

Figures are printed (``-s``); ``ACT_CONC_CLIENTS`` / ``ACT_CONC_CALLS`` change the size.
"""

import collections
import os
import random
import re
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest
from action_msgs.msg import GoalStatus
from ros_helpers import START_S, WAIT_S, NodeUnderTest, carpos, wait_until

from act_interface.ros.client import ActCallError, ActClient
from act_interface.tools.rerun import recorded_calls
from act_interface_msgs.msg import ReturnId

pytestmark = pytest.mark.ros
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFINED = {0, -1, -2, -3, -4, -5}
CONC_CLIENTS = int(os.environ.get('ACT_CONC_CLIENTS', '8'))
CONC_CALLS = int(os.environ.get('ACT_CONC_CALLS', '1000'))
MOTION_ID = re.compile(r'\(motion (\d+),')
QUERIES = ('getState', 'getFeedbackPosJoint', 'getFeedbackPosCartesian', 'getActiveAlarm',
           'getMaxSpeedJoint', 'getSoftLimitJoint', 'getHome', 'getBaseOffset')


class _MotionEnds:
    """White-box watch on the node's motion records: each one created, each end (its ``done``
    set) and each execution to the end by the executor, counted."""

    def __init__(self, core):
        self.lock = threading.Lock()
        self.records = {}                       # motion id -> MotionRecord
        self.ends = collections.Counter()       # motion id -> times its record ended
        self.executed = collections.Counter()   # motion id -> times the executor finished it
        self.alarms = collections.Counter()     # alarm code -> times raised
        watch = self
        raise_alarm = core.raise_alarm

        def counted_alarm(code, type_, description):
            watch.alarms[code] += 1
            raise_alarm(code, type_, description)
        core.raise_alarm = counted_alarm

        class Records(dict):
            def __setitem__(self, mid, rec):
                done_set = rec.done.set

                def counted_set():
                    with watch.lock:
                        watch.ends[mid] += 1
                    done_set()
                rec.done.set = counted_set
                with watch.lock:
                    assert mid not in watch.records, f'motion id {mid} handed out twice'
                    watch.records[mid] = rec
                super().__setitem__(mid, rec)

        with core._lock:
            assert not core._records
            core.queue.records = Records()   # the queue owns the records
            ex = core.executor
            step = ex.step

            def counted_step(dt):
                sp = step(dt)
                for mid in sp.finished:
                    watch.executed[mid] += 1
                return sp
            ex.step = counted_step


class _Tally:
    """What the clients did and got, shared by their threads."""

    def __init__(self):
        self.lock = threading.Lock()
        self.ops = collections.Counter()          # operation -> calls sent
        self.codes = collections.Counter()        # code -> answers
        self.kinds = collections.Counter()        # category -> calls
        self.service_motion_ids = []              # ids of motions accepted through services
        self.goals = 0
        self.goal_status = collections.Counter()  # final status of each goal
        self.bad = []                             # uncoded answers
        self.latency = []                         # s, every service call

    def answer(self, op, kind, return_id, dt=None):
        with self.lock:
            self.ops[op] += 1
            self.kinds[kind] += 1
            self.codes[return_id.id] += 1
            if return_id.id not in DEFINED or (return_id.id and not return_id.comment.strip()):
                self.bad.append((op, return_id.id, return_id.comment))
            if dt is not None:
                self.latency.append(dt)


def _call(c, tally, kind, op, **fields):
    t0 = time.monotonic()
    res = c.call(op, timeout=WAIT_S, **fields)
    tally.answer(op, kind, res.return_id, time.monotonic() - t0)
    return res


def _motion(c, tally, rng, home):
    kind = rng.choice(['rel', 'abs', 'linear', 'gripper'])
    if kind == 'rel':
        d = rng.uniform(-3, 3)
        op, fields = 'movePTPJointRel', {'joint_points': [d, 0, 0, 0, -d, 0]}
    elif kind == 'abs':
        q = [h + rng.uniform(-10, 10) for h in home]
        op, fields = 'movePTPJointAbs', {'joint_points': q}
    elif kind == 'linear':
        op, fields = 'moveLinearCartesianRel', {
            'car_point': carpos([rng.uniform(-10, 10) for _ in range(3)])}
    else:
        op, fields = 'moveGripper', {'angle_ratio': rng.randrange(0, 101)}
    res = _call(c, tally, 'motion', op, **fields)
    m = MOTION_ID.search(res.return_id.comment)
    if res.return_id.id == 0:
        assert m, res.return_id.comment
        with tally.lock:
            tally.service_motion_ids.append(int(m.group(1)))


def _action(c, tally, rng):
    """A joint step through the action; half of them cancelled at once or a little later."""
    d = rng.uniform(-3, 3)
    gh = c.send_motion('movePTPJointRel', joint_points=[0, d, 0, 0, 0, 0], timeout=WAIT_S)
    assert gh.accepted
    with tally.lock:
        tally.goals += 1
    if rng.random() < 0.5:
        time.sleep(rng.uniform(0, 0.03))
        c.wait_future(gh.cancel_goal_async(), WAIT_S, 'cancel')
    try:
        res = c.result(gh, 2.0, 'goal')
    except ActCallError:  # held by another client's pause: cancel it (a cancel ends it)
        c.wait_future(gh.cancel_goal_async(), WAIT_S, 'cancel')
        res = c.result(gh, WAIT_S, 'goal')
    tally.answer('action movePTPJointRel', 'action', res.result.return_id)
    with tally.lock:
        tally.goal_status[res.status] += 1


def _program(c, tally, seed, calls, home, t_acc):
    rng = random.Random(seed)
    for _ in range(calls):
        r = rng.random()
        if r < 0.25:
            _motion(c, tally, rng, home)
        elif r < 0.35:
            _action(c, tally, rng)
        elif r < 0.70:
            _call(c, tally, 'query', rng.choice(QUERIES))
        elif r < 0.82:
            which = rng.choice(['setSpeedJoint', 'setSpeedCartesian', 'setAccelTimeJoint'])
            if which == 'setAccelTimeJoint':
                _call(c, tally, 'setting', which, acl_time=rng.uniform(t_acc, 2 * t_acc))
            else:
                _call(c, tally, 'setting', which, spd_ratio=rng.randrange(30, 101))
        elif r < 0.95:
            _call(c, tally, 'pause/resume/stop', rng.choice(['pause', 'resume', 'resume', 'stop']))
        else:
            _call(c, tally, 'servo', rng.choice(['servoOFF', 'servoON', 'servoON', 'servoON']))


@pytest.mark.slow
def test_8_clients_1000_mixed_calls_no_motion_lost_or_duplicated(tmp_path):
    bag_path = str(tmp_path / 'conc.mcap')
    n = NodeUnderTest('articulated_6axis', '/conc8', time_scale=10.0, record=bag_path)
    clients = []
    tally = _Tally()
    try:
        n.reset()
        home = list(n.ok('getHome').joint_point)
        t_acc = n.ok('getMinAccelTimeJoint').acl_time
        watch = _MotionEnds(n.node.core)
        for k in range(CONC_CLIENTS):
            clients.append(ActClient('/conc8', node_name=f'conc_{k}', context=n.ctx))
        for c in clients:
            assert c.wait_for_node(timeout=WAIT_S)
        failures = []

        def run(c, seed):
            try:
                _program(c, tally, seed, CONC_CALLS, home, t_acc)
            except BaseException as exc:  # noqa: BLE001 - reported by the test
                failures.append(f'client {seed}: {type(exc).__name__}: {exc}')
        threads = [threading.Thread(target=run, args=(c, k)) for k, c in enumerate(clients)]
        t0 = time.monotonic()
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=CONC_CALLS * 2.0)
        assert not any(t.is_alive() for t in threads), 'deadlock: a client never got an answer'
        elapsed = time.monotonic() - t0
        assert failures == []
        assert tally.bad == []
        # Let what is queued run out, then the node's state is consistent (a servoON while
        # the arm still brakes is refused, test_faults.py; alarms a random motion may have
        # raised are cleared).
        n.ok('resume')
        n.call('clearAlarms')
        wait_until(lambda: n.call('servoON').return_id.id == ReturnId.OK,
                   what='servoON accepted once the arm stands still')
        n.wait_idle()
        core = n.node.core
        with core._lock:
            assert core.executor.queue_length == 0 and not core._records
            st = core._state_bits()
        assert st == 0x01, hex(st)
        ended = _check_motions(watch, tally)
        res = _call(n.client, tally, 'final', 'movePTPJointAbs',
                    joint_points=[10.0, 0, 0, 0, 80.0, 0])
        assert res.return_id.id == 0, res.return_id.comment
        tally.service_motion_ids.append(int(MOTION_ID.search(res.return_id.comment).group(1)))
        n.wait_idle()
        np.testing.assert_allclose(n.joints(), [10.0, 0, 0, 0, 80.0, 0], atol=0.01)
    finally:
        for c in clients:
            c.close()
        n.close()  # finalises the bag
    # The bag: every call in the call log (it has the queue's reserve); telemetry at ten
    # times real time may outrun the writer on a loaded machine: its drops are counted
    # (and the diagnostics warn), never the calls'
    rec_stats = n.node.recorder.bag.stats()
    calls_topic = n.node.recorder.topics['act_calls']
    assert calls_topic not in rec_stats.dropped_per_topic, rec_stats.dropped_per_topic
    logged = _check_call_log(bag_path, tally)
    lat = np.array(tally.latency) * 1e3
    print(f'\nconcurrency: {CONC_CLIENTS} clients x {CONC_CALLS} mixed calls = '
          f'{sum(tally.kinds.values())} calls in {elapsed:.0f} s ({dict(tally.kinds)}); answers '
          f'by code {dict(sorted(tally.codes.items()))}; call p50 {np.percentile(lat, 50):.1f} '
          f'ms, p99 {np.percentile(lat, 99):.1f} ms; {ended["finished"] + ended["aborted"]} '
          f'motions accepted ({len(tally.service_motion_ids) - 1} by services, '
          f'{tally.goals} goals, '
          f'{tally.goal_status[GoalStatus.STATUS_CANCELED]} cancelled), each ended exactly once '
          f'({ended["finished"]} ran to the end, {ended["aborted"]} stopped/aborted), none lost '
          f'or duplicated; {logged} calls in the bag\'s act_calls agree; no deadlock; alarms '
          f'raised {dict(watch.alarms)}; bag: {rec_stats.written} messages written, '
          f'telemetry dropped {rec_stats.dropped_per_topic or 0} (queue high-water mark '
          f'{rec_stats.max_queued})')


def _check_motions(watch, tally) -> dict:
    """Every accepted motion ended exactly once; none ran twice; the clients' ids are the
    node's."""
    ids = tally.service_motion_ids
    assert len(ids) == len(set(ids)), 'a motion id was answered twice'
    assert set(ids) <= set(watch.records), 'a client was told of a motion the node never had'
    assert len(watch.records) - len(ids) <= tally.goals
    not_once = {mid: watch.ends[mid] for mid in watch.records if watch.ends[mid] != 1}
    assert not not_once, f'motions not ended exactly once: {not_once}'
    finished = aborted = 0
    for mid, rec in watch.records.items():
        ran = rec.code == 0 and rec.comment == 'motion finished'
        assert watch.executed[mid] == (1 if ran else 0), (mid, rec, watch.executed[mid])
        finished += ran
        aborted += not ran
    return {'finished': finished, 'aborted': aborted}


def _check_call_log(path, tally) -> int:
    """The node's call log agrees with what the clients sent and were told."""
    logs = [log for _, log in recorded_calls(path)]
    per_op = collections.Counter(
        ('action ' + log.operation) if log.kind == 'action' else log.operation for log in logs)
    for op, sent in tally.ops.items():
        if op.startswith('move') or op.startswith('action '):
            assert per_op[op] == sent, (op, per_op[op], sent)  # never asked twice: exact
        else:
            assert per_op[op] >= sent, (op, per_op[op], sent)  # idempotent: may be asked again
    logged_ids = sorted(int(MOTION_ID.search(log.response_text).group(1)) for log in logs
                        if log.kind == 'service' and log.operation.startswith('move')
                        and log.return_id.id == 0)
    assert logged_ids == sorted(tally.service_motion_ids)
    assert per_op['action movePTPJointRel'] == tally.goals
    return len(logs)


FLOODER = textwrap.dedent('''
    import sys, time
    sys.path.insert(0, {repo!r})
    from act_interface.ros import env as ros_env
    ros_env.configure()
    import rclpy
    rclpy.init()
    from act_interface.ros.operations import BY_IDL, srv_class
    from act_interface.ros.client import ActClient
    c = ActClient({ns!r}, node_name='flooder')
    assert c.wait_for_node({start_s})
    op = BY_IDL['getFeedbackPosCartesian']
    client, request = c.service_client(op), srv_class(op).Request()
    in_flight, answered, t0 = [], 0, time.monotonic()
    t_report = t0
    print('FLOODING', flush=True)
    while time.monotonic() - t0 < 600:  # until killed
        still = [f for f in in_flight if not f.done()]
        answered += len(in_flight) - len(still)
        in_flight = still
        while len(in_flight) < 16:  # as many requests in flight as the client keeps
            in_flight.append(client.call_async(request))
        time.sleep(0)
        if time.monotonic() - t_report > 0.5:
            t_report = time.monotonic()
            print('ANSWERED', answered, t_report - t0, flush=True)
''')


def _victim_latencies(n, calls: int) -> np.ndarray:
    """Latencies (s) of another client's mixed calls: a query, a setting, the state."""
    ops = [('getState', {}), ('getFeedbackPosJoint', {}), ('setSpeedJoint', {'spd_ratio': 50})]
    out = []
    for i in range(calls):
        op, fields = ops[i % len(ops)]
        t0 = time.monotonic()
        res = n.call(op, **fields)
        out.append(time.monotonic() - t0)
        assert res.return_id.id == 0, res.return_id.comment
    return np.array(out)


def test_a_flooding_client_does_not_starve_another():
    n = NodeUnderTest('articulated_6axis', '/flood', time_scale=4.0)
    proc = None
    try:
        n.reset()
        base = _victim_latencies(n, 300)
        proc = subprocess.Popen([sys.executable, '-c', FLOODER.format(repo=REPO, ns='/flood',
                                                                     start_s=START_S)],
                                stdout=subprocess.PIPE, text=True, cwd=REPO)
        assert proc.stdout.readline().strip() == 'FLOODING'
        t0 = time.monotonic()
        flooded = _victim_latencies(n, 300)
        elapsed = time.monotonic() - t0
        assert proc.poll() is None, 'the flooder stopped early'
    finally:
        if proc is not None:
            proc.send_signal(signal.SIGKILL)
            reports = proc.stdout.read().split()
            proc.wait()
        n.close()
    answered, flood_s = (int(reports[-2]), float(reports[-1])) if len(reports) >= 3 else (0, 1)
    p50b, p99b = np.percentile(base, [50, 99]) * 1e3
    p50f, p99f = np.percentile(flooded, [50, 99]) * 1e3
    print(f'\nflood: another client flooding getFeedbackPosCartesian (16 requests in flight, '
          f'{answered / flood_s:.0f} answers/s); this client\'s 300 calls: p50 {p50b:.1f} -> '
          f'{p50f:.1f} ms, p99 {p99b:.1f} -> {p99f:.1f} ms, max {flooded.max() * 1e3:.0f} ms '
          f'({elapsed:.1f} s)')
    # Starved would be answers held back for seconds; served among the flood is well below.
    assert p99f < 1000.0, p99f
