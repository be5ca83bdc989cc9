"""Robustness: fuzzed requests on all 44 services, concurrent clients, and a soak.

Figures (requests sent, answers by code, crashes) are printed; run with ``-s`` to see them.
"""

import math
import random
import re
import threading
import time

import numpy as np
import pytest
from ros_helpers import NodeUnderTest, carpos

from act_interface.core import CarPos, CartSpeed, Limit
from act_interface.operations import OPERATIONS, srv_class
from act_interface_msgs.msg import CarPosWithElbow, CartesianSpeed, HgMatrix, LimitValue

pytestmark = pytest.mark.ros
DEFINED = {0, -1, -2, -3, -4, -5}
FUZZ_REQUESTS = 3000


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


def _fuzz_request(rng, op, n):
    cls = srv_class(op).Request
    if rng.random() < 0.1:
        return cls()  # the empty message
    return cls(**{k: _value(rng, t, n) for k, t in cls.get_fields_and_field_types().items()})


def test_fuzz_all_services_then_still_moves_correctly():
    n = NodeUnderTest('articulated_6axis', '/fuzz', time_scale=10.0)
    rng = random.Random(20261214)
    counts = {}
    try:
        n.ok('servoON')
        n.ok('setSpeedJoint', spd_ratio=100)
        n.ok('setSpeedCartesian', spd_ratio=100)
        loops0 = n.node.loop_count
        t0 = time.monotonic()
        for i in range(FUZZ_REQUESTS):
            op = rng.choice(OPERATIONS)
            req = _fuzz_request(rng, op, 6)
            res = n.client._wait(n.client.service_client(op).call_async(req), 10.0, op.idl)
            code = res.return_id.id
            counts[code] = counts.get(code, 0) + 1
            assert code in DEFINED, (op.idl, req, res)
            if code != 0:
                assert res.return_id.comment.strip(), (op.idl, req)
            if i % 500 == 0:
                n.call('stop')
                n.call('clearAlarms')
                n.call('servoON')
        elapsed = time.monotonic() - t0
        assert n.node._thread.is_alive() and n.node.loop_count > loops0
        assert 0x402 not in [a.code for a in n.ok('getActiveAlarm').alarms]
        print(f'\nfuzz: {FUZZ_REQUESTS} requests in {elapsed:.1f} s, answers by code {counts}, '
              f'crashes 0')
        # Afterwards the node still moves correctly.
        n.reset()
        target = [20.0, -10.0, 10.0, 0.0, 70.0, 15.0]
        n.ok('movePTPJointAbs', joint_points=target)
        n.wait_idle()
        np.testing.assert_allclose(n.joints(), target, atol=0.01)
        p0, R0 = n.pose()
        n.ok('moveLinearCartesianRel', car_point=carpos((0, 0, -50)))
        n.wait_idle()
        p1, _ = n.pose()
        np.testing.assert_allclose(p1, p0 + [0, 0, -50], atol=0.5)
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


@pytest.mark.slow
def test_soak_random_valid_program():
    """A long random valid motion program: memory and loop timing do not drift.

    ACT_SOAK_S sets the length (default 60 s of wall time in CI).
    """
    import os
    duration = float(os.environ.get('ACT_SOAK_S', '60'))
    n = NodeUnderTest('articulated_7axis', '/soak', time_scale=2.0)
    rng = random.Random(11)
    try:
        n.reset()
        home = np.array(n.ok('getHome').joint_point)
        lim = np.array([[l.lower, l.upper] for l in n.ok('getSoftLimitJoint').soft_limit])
        t_end = time.monotonic() + duration
        rss, periods = [], []
        moves = 0
        while time.monotonic() < t_end:
            kind = rng.choice(['ptp', 'rel', 'linear', 'gripper'])
            if kind == 'ptp':
                q = home + rng.uniform(-0.3, 0.3) * (lim[:, 1] - lim[:, 0]) * 0.3
                res = n.call('movePTPJointAbs', joint_points=np.clip(q, lim[:, 0], lim[:, 1]).tolist())
            elif kind == 'rel':
                res = n.call('movePTPJointRel', joint_points=[rng.uniform(-5, 5)] * 7)
            elif kind == 'linear':
                res = n.call('moveLinearCartesianRel',
                             car_point=carpos([rng.uniform(-30, 30) for _ in range(3)]))
            else:
                res = n.call('moveGripper', angle_ratio=rng.randrange(0, 101))
            moves += res.return_id.id == 0
            n.wait_idle()
            if rng.random() < 0.2:
                n.ok('goHome')
                n.wait_idle()
            rss.append(_rss_mb())
            k = min(n.node.loop_count, len(n.node.loop_periods))
            periods.append(float(np.percentile(n.node.loop_periods[:k], 99)))
        q = len(rss) // 4
        assert q >= 2, 'soak too short to compare'
        growth = np.mean(rss[-q:]) - np.mean(rss[:q])
        p_first, p_last = np.mean(periods[:q]), np.mean(periods[-q:])
        print(f'\nsoak: {duration:.0f} s, {moves} motions, RSS {rss[0]:.0f} -> {rss[-1]:.0f} MB '
              f'(growth {growth:.1f} MB), loop p99 period {p_first * 1e3:.2f} -> '
              f'{p_last * 1e3:.2f} ms')
        assert growth < 50.0
        assert p_last < 3 * p_first + 0.002
    finally:
        n.close()
