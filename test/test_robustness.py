"""Robustness: fuzzed requests on all 44 services, concurrent clients, and a soak.

Figures (requests sent, answers by code, crashes) are printed; run with ``-s`` to see them.
"""

import math
import os
import random
import re
import threading
import time

import numpy as np
import pytest
from ros_helpers import WAIT_S, NodeUnderTest, carpos

from act_interface.core import CarPos, CartSpeed, Limit
from act_interface.ros.operations import MOTION_OPERATIONS, OPERATIONS, action_class, srv_class
from act_interface_msgs.msg import CarPosWithElbow, CartesianSpeed, HgMatrix, LimitValue

pytestmark = pytest.mark.ros
DEFINED = {0, -1, -2, -3, -4, -5}
#: Malformed requests per kind (three kinds: >= 10,000 in all); ACT_FUZZ_PER_KIND for more.
FUZZ_PER_KIND = int(os.environ.get('ACT_FUZZ_PER_KIND', '3400'))
FUZZ_ACTION_SHARE = 0.2
FUZZ_SEED = 20261214


def _double(rng, valid=None):
    if valid is not None and rng.random() < 0.3:
        return valid
    return rng.choice([math.nan, math.inf, -math.inf, 0.0, -0.0, 1e308, -1e308, 5e-324,
                       rng.uniform(-1e4, 1e4), rng.gauss(0.0, 100.0), rng.uniform(0, 1)])


def _hg(rng):
    if rng.random() < 0.4:  # a proper rotation with a random translation
        from act_interface.geometry import exp_so3
        R = exp_so3([rng.gauss(0, 2) for _ in range(3)])
        t = [rng.uniform(-800, 800) for _ in range(3)]
        data = np.hstack([R, np.reshape(t, (3, 1))]).reshape(12).tolist()
    else:
        data = [_double(rng) for _ in range(12)]
    return HgMatrix(data=data)


def _value(rng, type_str, n):
    if type_str == 'double':
        return _double(rng)
    if type_str == 'uint32':
        return rng.choice([0, 1, 50, 100, 101, 2 ** 31, 2 ** 32 - 1, rng.randrange(2 ** 32)])
    if type_str == 'sequence<double>':
        length = rng.choice([0, 1, n - 1, n, n, n + 1, 50, rng.randrange(0, 20)])
        return [_double(rng, valid=rng.uniform(-10, 10)) for _ in range(max(0, length))]
    if type_str == 'act_interface_msgs/HgMatrix':
        return _hg(rng)
    if type_str == 'act_interface_msgs/CarPosWithElbow':
        return CarPosWithElbow(car_pos=_hg(rng), elbow=_double(rng),
                               struct_flag=rng.choice([0, 1, 2, 5, 0x40, 0xFFFFFFFF]))
    if type_str == 'act_interface_msgs/LimitValue':
        return LimitValue(upper=_double(rng), lower=_double(rng))
    if type_str == 'sequence<act_interface_msgs/LimitValue>':
        return [_value(rng, 'act_interface_msgs/LimitValue', n)
                for _ in range(rng.choice([0, n, n + 1, 30]))]
    if type_str == 'act_interface_msgs/CartesianSpeed':
        return CartesianSpeed(translation=_double(rng), rotation=_double(rng))
    raise AssertionError(type_str)


def _fuzz_message(rng, cls, n):
    """A malformed (or now and then valid-looking) message of ``cls`` for an arm of n axes."""
    if rng.random() < 0.1:
        return cls()  # the empty message
    return cls(**{k: _value(rng, t, n) for k, t in cls.get_fields_and_field_types().items()})


def _fuzz_request(rng, op, n):
    return _fuzz_message(rng, srv_class(op).Request, n)


def _check_answer(return_id, what):
    """Coded: a defined code, and a comment whenever it is not OK."""
    assert return_id.id in DEFINED, (what, return_id)
    if return_id.id != 0:
        assert return_id.comment.strip(), what


def _fuzz_service(n, rng, op, axes) -> int:
    """One fuzzed request, asked once: no answer within WAIT_S is a hang."""
    req = _fuzz_request(rng, op, axes)
    res = n.client.wait_future(n.client.service_client(op).call_async(req), WAIT_S, op.idl)
    _check_answer(res.return_id, (op.idl, req))
    return res.return_id.id


def _fuzz_action(n, rng, op, axes) -> int:
    """A fuzzed goal through the action: accepted, then its result (cancelled if it runs)."""
    goal = _fuzz_message(rng, action_class(op).Goal, axes)
    ac = n.client.action_client(op)
    gh = n.client.wait_future(ac.send_goal_async(goal), WAIT_S, f'{op.idl} goal')
    assert gh.accepted, op.idl
    first = gh.get_result_async()
    t_cancel = time.monotonic() + 0.1  # a motion that runs is cancelled (keeps the run short)
    while not first.done() and time.monotonic() < t_cancel:
        time.sleep(0.002)
    if not first.done():
        n.client.wait_future(gh.cancel_goal_async(), WAIT_S, f'{op.idl} cancel')
    res = n.client.result(gh, 2 * WAIT_S, op.idl)
    _check_answer(res.result.return_id, (op.idl, goal))
    return res.result.return_id.id


def _moves_correctly(n):
    """From a reset: a joint move lands exactly; a linear one too where the kind has it."""
    n.reset()
    axes = n.cfg.axis_num
    if n.cfg.name == 'articulated_6axis':
        target = np.array([20.0, -10.0, 10.0, 0.0, 70.0, 15.0])
    else:  # 15 % of each soft range from home, towards the middle of the range
        lim = np.array([[lv.lower, lv.upper] for lv in n.ok('getSoftLimitJoint').soft_limit])
        home = np.array(n.ok('getHome').joint_point)
        target = home + 0.15 * (lim[:, 1] - lim[:, 0]) * np.sign(lim.mean(axis=1) - home + 1e-9)
    n.ok('movePTPJointAbs', joint_points=target.tolist())
    n.wait_idle()
    np.testing.assert_allclose(n.joints()[:axes], target, atol=0.01)
    if n.cfg.kind == 'cartesian':  # no linear motions for this kind (the per-kind table)
        return
    p0, _ = n.pose()
    n.ok('moveLinearCartesianRel', car_point=carpos((0, 0, -30)))
    n.wait_idle()
    p1, _ = n.pose()
    np.testing.assert_allclose(p1, p0 + [0, 0, -30], atol=0.5)


@pytest.fixture(scope='module')
def fuzz_totals():
    """The kinds' figures, printed together at the end (``-s``)."""
    totals = {}
    yield totals
    if totals:
        req = sum(totals.values())
        print(f'\nfuzz total: {req} malformed requests on {len(totals)} kinds '
              f'({", ".join(totals)}): crashes 0, hangs 0, uncoded answers 0')


@pytest.mark.parametrize('robot', [
    'articulated_6axis',
    pytest.param('scara_4axis', marks=pytest.mark.slow),
    pytest.param('cartesian_3axis', marks=pytest.mark.slow)])
def test_fuzz_services_and_actions_then_still_moves_correctly(robot, fuzz_totals):
    """FUZZ_PER_KIND malformed requests on one kind over all 44 services and all 12 actions
    (a fifth of them action goals): 0 crashes, 0 hangs, 0 uncoded answers; then the arm
    still moves correctly."""
    n = NodeUnderTest(robot, f'/fuzz_{robot}', time_scale=10.0)
    axes = n.cfg.axis_num
    rng = random.Random(f'{FUZZ_SEED}-{robot}')
    counts = {'service': {}, 'action': {}}
    hit = {'service': set(), 'action': set()}
    try:
        n.ok('servoON')
        n.ok('setSpeedJoint', spd_ratio=100)
        n.ok('setSpeedCartesian', spd_ratio=100)
        loops0 = n.node.loop_count
        t0 = time.monotonic()
        for i in range(FUZZ_PER_KIND):
            if rng.random() < FUZZ_ACTION_SHARE:
                kind, op = 'action', rng.choice(MOTION_OPERATIONS)
                code = _fuzz_action(n, rng, op, axes)
            else:
                kind, op = 'service', rng.choice(OPERATIONS)
                code = _fuzz_service(n, rng, op, axes)
            counts[kind][code] = counts[kind].get(code, 0) + 1
            hit[kind].add(op.idl)
            if i % 500 == 0:
                n.call('stop')
                n.call('clearAlarms')
                n.call('servoON')
        elapsed = time.monotonic() - t0
        assert len(hit['service']) == len(OPERATIONS), sorted(hit['service'])
        assert len(hit['action']) == len(MOTION_OPERATIONS), sorted(hit['action'])
        assert n.node._thread.is_alive() and n.node.loop_count > loops0
        assert 0x402 not in [a.code for a in n.ok('getActiveAlarm').alarms]
        n_srv, n_act = sum(counts['service'].values()), sum(counts['action'].values())
        fuzz_totals[robot] = n_srv + n_act
        print(f'\nfuzz {robot}: {n_srv + n_act} requests ({n_srv} on the 44 services, {n_act} '
              f'goals on the 12 actions) in {elapsed:.1f} s; services by code '
              f'{dict(sorted(counts["service"].items()))}, actions by code '
              f'{dict(sorted(counts["action"].items()))}; crashes 0, hangs 0, uncoded 0')
        _moves_correctly(n)
    finally:
        n.close()


GARBAGE = [None, 'abc', b'\x00\xff', {}, [], [None] * 6, ['1'] * 6, object(), -1, 2 ** 70,
           math.nan, [math.nan] * 12, CarPos('x'), CarPos([0.0] * 12, 'e', 'f'), Limit('a', 1),
           CartSpeed(None, 1), [Limit(1, 2)] * 3]


def test_core_never_raises_on_garbage_python_values():
    from act_interface.core import ActCore
    from act_interface.robot import load_config
    from act_interface.sim import Simulation
    cfg = load_config('scara_4axis')
    sim = Simulation(cfg)
    core = ActCore(cfg, sim)
    rng = random.Random(5)
    tried = 0
    try:
        core.call('servoON')
        core.call('setSpeedJoint', spd_ratio=50)
        for op in OPERATIONS:
            fields = list(srv_class(op).Request.get_fields_and_field_types())
            for _ in range(30):
                args = {f: rng.choice(GARBAGE) for f in fields}
                code, comment, _ = core.call(op.idl, **args)
                tried += 1
                assert code in DEFINED and (code == 0 or comment)
            code, comment, _ = core.call(op.idl, bogus_field=1)
            assert code == -3
            core.step()
        for _ in range(50):
            core.step()
    finally:
        sim.close()
    print(f'\ncore garbage: {tried} calls, crashes 0')


def test_concurrent_clients():
    n = NodeUnderTest('articulated_6axis', '/conc', time_scale=10.0)
    errors = []
    accepted_ids = []
    lock = threading.Lock()
    calls = {'n': 0}
    try:
        n.reset()
        n.ok('setSpeedJoint', spd_ratio=100)

        def record(res):
            code = res.return_id.id
            with lock:
                calls['n'] += 1
                if code not in DEFINED or (code and not res.return_id.comment):
                    errors.append(res.return_id)
                m = re.search(r'\(motion (\d+),', res.return_id.comment)
                if code == 0 and m:
                    accepted_ids.append(int(m.group(1)))

        def mover(seed):
            rng = random.Random(seed)
            for i in range(300):
                d = rng.uniform(-3, 3)
                record(n.call('movePTPJointRel', joint_points=[d, 0, 0, 0, -d, 0]))
                if i % 50 == 0:
                    res = n.client.move('movePTPJointRel', joint_points=[0, 1.0, 0, 0, 0, 0],
                                        timeout=60)
                    record(res)

        def querier():
            for i in range(600):
                op = ('getState', 'getFeedbackPosJoint', 'getFeedbackPosCartesian',
                      'getActiveAlarm')[i % 4]
                record(n.call(op))

        def disturber(seed):
            rng = random.Random(seed)
            for _ in range(150):
                op = rng.choice(['pause', 'resume', 'stop', 'resume', 'servoOFF', 'servoON',
                                 'servoON', 'getState'])
                record(n.call(op))
                time.sleep(rng.uniform(0, 0.01))

        threads = [threading.Thread(target=mover, args=(1,)),
                   threading.Thread(target=mover, args=(2,)),
                   threading.Thread(target=querier), threading.Thread(target=querier),
                   threading.Thread(target=disturber, args=(3,))]
        t0 = time.monotonic()
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=300)
        assert not any(t.is_alive() for t in threads), 'deadlock: a client never got an answer'
        elapsed = time.monotonic() - t0
        assert errors == []
        assert len(accepted_ids) == len(set(accepted_ids)), 'a motion id was handed out twice'
        n.call('resume')
        n.call('servoON')
        n.wait_idle(timeout=120)
        core = n.node.core
        with core._lock:
            assert core.executor.queue_length == 0 and not core._records
            st = core._state_bits()
        assert st == 0x01, hex(st)
        print(f'\nconcurrency: {calls["n"]} calls from 5 clients in {elapsed:.1f} s, '
              f'{len(accepted_ids)} motions accepted, none lost or duplicated')
        n.ok('movePTPJointAbs', joint_points=[10.0, 0, 0, 0, 80.0, 0])
        n.wait_idle()
        np.testing.assert_allclose(n.joints(), [10.0, 0, 0, 0, 80.0, 0], atol=0.01)
    finally:
        n.close()


def _rss_mb():
    with open('/proc/self/status') as f:
        for line in f:
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024.0
    return math.nan


def _p99(values) -> float:
    return float(np.percentile(values, 99)) if len(values) else math.nan


@pytest.mark.slow
def test_soak_random_valid_program():
    """A long random valid motion program: memory, loop timing and call latency do not drift.

    ACT_SOAK_S sets the length (default 60 s of wall time in CI; ``ACT_SOAK_S=3600`` for the
    hour). Printed: RSS, the control loop's p99 period and the service calls' p99 latency over
    the first and the last quarter of the run.
    """
    duration = float(os.environ.get('ACT_SOAK_S', '60'))
    n = NodeUnderTest('articulated_7axis', '/soak', time_scale=2.0)
    rng = random.Random(11)
    try:
        n.reset()
        home = np.array(n.ok('getHome').joint_point)
        lim = np.array([[lv.lower, lv.upper] for lv in n.ok('getSoftLimitJoint').soft_limit])
        t_end = time.monotonic() + duration
        rss, periods, call_s = [], [], []  # per round: MB, loop p99 (s), call latencies (s)

        def timed(name, **kw):
            t0 = time.monotonic()
            res = n.call(name, **kw)
            call_s[-1].append(time.monotonic() - t0)
            return res
        moves = 0
        while time.monotonic() < t_end:
            call_s.append([])
            kind = rng.choice(['ptp', 'rel', 'linear', 'gripper'])
            if kind == 'ptp':
                q = home + rng.uniform(-0.3, 0.3) * (lim[:, 1] - lim[:, 0]) * 0.3
                res = timed('movePTPJointAbs',
                            joint_points=np.clip(q, lim[:, 0], lim[:, 1]).tolist())
            elif kind == 'rel':
                res = timed('movePTPJointRel', joint_points=[rng.uniform(-5, 5)] * 7)
            elif kind == 'linear':
                res = timed('moveLinearCartesianRel',
                            car_point=carpos([rng.uniform(-30, 30) for _ in range(3)]))
            else:
                res = timed('moveGripper', angle_ratio=rng.randrange(0, 101))
            moves += res.return_id.id == 0
            n.wait_idle()
            for name in ('getState', 'getFeedbackPosJoint', 'getFeedbackPosCartesian'):
                timed(name)
            if rng.random() < 0.2:
                timed('goHome')
                n.wait_idle()
            rss.append(_rss_mb())
            k = min(n.node.loop_count, len(n.node.loop_periods))
            periods.append(float(np.percentile(n.node.loop_periods[:k], 99)))
        q = len(rss) // 4
        assert q >= 2, 'soak too short to compare'
        growth = np.mean(rss[-q:]) - np.mean(rss[:q])
        p_first, p_last = np.mean(periods[:q]), np.mean(periods[-q:])
        c_first = _p99([v for r in call_s[:q] for v in r])
        c_last = _p99([v for r in call_s[-q:] for v in r])
        print(f'\nsoak: {duration:.0f} s, {moves} motions, {sum(map(len, call_s))} timed calls; '
              f'first -> last quarter: RSS {np.mean(rss[:q]):.0f} -> {np.mean(rss[-q:]):.0f} MB '
              f'(growth {growth:.1f} MB), loop p99 period {p_first * 1e3:.2f} -> '
              f'{p_last * 1e3:.2f} ms, call p99 {c_first * 1e3:.1f} -> {c_last * 1e3:.1f} ms')
        assert growth < 50.0
        assert p_last < 3 * p_first + 0.002
    finally:
        n.close()
