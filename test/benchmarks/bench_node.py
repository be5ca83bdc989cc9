"""Benchmark of the ACT node: call latency, motion acceptance, 1 kHz loop, accuracy, time
optimality, scale (figures 1-5 and 7 of docs/benchmarks.md).

Run:  ``python test/benchmarks/bench_node.py [--quick] [--sections cycle,latency,...]
[--json out.json]`` (after ``source scripts/env.sh``).  Every figure is printed next to a
baseline measured in the same run, and as a ratio to it:

- ``cycle``: the control cycle in the node by part (perf_counter_ns; cProfile found the
  parts), the profile-driven changes A/B-tested against the previous code in the same run.
- ``latency``: round trip of getState / getFeedbackPosJoint from an rclpy client to the node
  (its own process, as ``act_node`` runs) against a bare ``std_srvs/Trigger`` server in a
  process set up the same way (same executor, same thread count); both called by the same
  client code, interleaved in blocks so that both see the same machine load.
- ``accept``: service call to OK of PTP, 500 mm linear and 180 deg circular moves on the 6- and
  7-axis arms; baselines: the getState round trip and the planner alone (in this process).
- ``loop``: control-loop period error at 1 kHz (``cmd_cycle_ms:=1``) on the 7-axis arm, moving,
  while an external client process issues 200 calls/s; baseline: a bare loop with the node's
  pacing code and no work, in its own process, before and after; CPU share of both processes.
- ``accuracy`` / ``optimality``: every robot kind in the core (no ROS, stepped cycle by cycle):
  commanded and measured deviation from the ideal line / circle, final position and
  orientation error, executed duration against the time-optimal bound computed here
  independently (closed-form jerk-limited rest-to-rest time, bisection on the peak velocity).
- ``scale``: 1, 2, 4, 8 arms (one ``act_node`` process each, 6-axis, 4 ms, all moving): call
  latency and loop period error per arm count, and how many arms hold their command cycle.

Internal modes (started by the benchmark itself): ``--serve-node``, ``--serve-trigger``,
``--bare-loop``, ``--load``.  Every process keeps DDS on loopback (``ros_env.configure``) in
the ROS domain the parent claimed, and stops by itself.  No assertions: figures only.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import tempfile
import threading
import time

REPO = pathlib.Path(__file__).resolve().parents[2]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

import numpy as np  # noqa: E402

from act_interface.ros import env as ros_env  # noqa: E402

CLK_TCK = os.sysconf('SC_CLK_TCK')
TARGETS = {'call_p50_ratio': 1.3, 'call_p99_ms': 2.0, 'server_cpu_ratio': 1.5,
           'accept_ptp_ms': 1.0, 'accept_path_ms': 5.0, 'loop_p99_ms': 0.3,
           'cycle_cpu_us': 120.0, 'scale_p99_ms': 1.0, 'scale_arms': 8, 'optimality_pct': 1.0,
           'optimality_bind_pct': 5.0}


# ====================================================================== helper processes ====

def _atomic_json(path: str, data) -> None:
    tmp = path + '.tmp'
    with open(tmp, 'w') as f:
        json.dump(data, f)
    os.replace(tmp, path)


class _Harvester(threading.Thread):
    """Copies the node's loop-period ring (4096 samples) out every 0.25 s, with the time."""

    def __init__(self, node, path: str):
        super().__init__(daemon=True)
        self.node, self.path = node, path
        self.chunks = []
        self._seen = node.loop_count
        self.stop = threading.Event()

    def harvest(self):
        n = self.node
        count = n.loop_count
        ring = n.loop_periods
        new = min(count - self._seen, len(ring))
        if new > 0:
            idx = np.arange(count - new, count) % len(ring)
            self.chunks.append([time.monotonic(), ring[idx].tolist()])
        self._seen = count

    def dump(self):
        _atomic_json(self.path, {'cycle_ms': self.node.cfg.cmd_cycle_ms, 'chunks': self.chunks,
                                 'overruns': self.node.loop_overruns, 'pid': os.getpid()})

    def run(self):
        k = 0
        while not self.stop.wait(0.25):
            self.harvest()
            k += 1
            if k % 4 == 0:
                self.dump()


def _stop_after(seconds: float) -> None:
    """SIGINT to this process after ``seconds``: a helper never outlives its benchmark."""
    t = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    t.daemon = True
    t.start()


def serve_node(a) -> int:
    """``act_node`` as node_main runs it (its ``executor`` parameter), plus a harvester of the
    loop statistics."""
    ros_env.configure(force_loopback=True)
    import rclpy
    from rclpy.parameter import Parameter

    from act_interface.ros.node import ActNode
    if a.switch_interval:
        sys.setswitchinterval(a.switch_interval)
    rclpy.init()
    params = [Parameter('robot', value=a.robot), Parameter('cmd_cycle_ms', value=a.cycle_ms),
              Parameter('joint_state_rate_hz', value=0.0),
              Parameter('executor', value=a.executor or 'events')]
    node = ActNode(namespace=a.serve_node, parameter_overrides=params)
    stop = threading.Event()
    spinner = node.spin(on_exit=stop.set)
    import gc
    gc.freeze()   # as act_node (ros/main.py)
    h = _Harvester(node, a.stats)
    h.start()
    _stop_after(a.max_seconds)
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    try:
        while not stop.wait(0.5):
            pass
    finally:
        h.stop.set()
        h.harvest()
        h.dump()
        node.stop_control_loop()
        spinner.stop(5.0)
        node.destroy_node()
        rclpy.try_shutdown()
        gc.unfreeze()
    return 0


def serve_trigger(a) -> int:
    """The baseline server: one std_srvs/Trigger service on the executor ``--executor``
    (``single``: SingleThreadedExecutor; ``events``, ``multi_threaded``: as the node's)."""
    ros_env.configure(force_loopback=True)
    import rclpy
    from rclpy.callback_groups import ReentrantCallbackGroup
    from rclpy.executors import SingleThreadedExecutor
    from std_srvs.srv import Trigger

    from act_interface.ros.executors import Spinner, create_executor
    rclpy.init()
    node = rclpy.create_node('bare_trigger', namespace=a.serve_trigger)

    def cb(_req, resp):
        resp.success = True
        resp.message = 'ok'
        return resp
    group = ReentrantCallbackGroup()
    node.create_service(Trigger, 'trigger', cb, callback_group=group)
    keep = []
    if a.match_entities == 'all':
        # As many services and action servers as the ACT node has (44 + 12), doing nothing:
        # rclpy's wait-set executors' cost of waking up grows with the entities they wait on.
        from rclpy.action import ActionServer

        from act_interface.ros.operations import OPERATIONS, action_class
        for op in OPERATIONS[1:]:
            keep.append(node.create_service(Trigger, f'dummy_{op.service}', cb,
                                            callback_group=group))
        for op in OPERATIONS:
            if op.motion:
                keep.append(ActionServer(node, action_class(op), f'dummy_{op.service}',
                                         execute_callback=lambda gh: None, callback_group=group))
    kind = a.executor or 'single'
    executor = (SingleThreadedExecutor() if kind == 'single'
                else create_executor(kind, num_threads=a.threads))
    executor.add_node(node)
    stop = threading.Event()
    spinner = Spinner(executor, 'bare_trigger', node.get_logger(), on_exit=stop.set).start()
    _stop_after(a.max_seconds)
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    try:
        while not stop.wait(0.5):
            pass
    finally:
        spinner.stop(5.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def bare_loop(a) -> int:
    """The baseline loop: the node's pacing code (sleep to the next deadline), no work."""
    period = a.bare_loop / 1000.0
    n = int(a.seconds / period)
    periods = np.empty(n)
    next_t = time.monotonic()
    last = next_t
    cpu0 = time.process_time()
    for i in range(n):
        now = time.monotonic()
        periods[i] = now - last
        last = now
        next_t += period
        delay = next_t - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        elif delay < -period:
            next_t = time.monotonic()
    cpu = time.process_time() - cpu0
    _atomic_json(a.stats, {'cycle_ms': a.bare_loop, 'periods': periods[1:].tolist(),
                           'cpu_share': cpu / a.seconds})
    return 0


def core_loop(a) -> int:
    """The 7-axis control loop alone in a process (ActCore on the simulation, no ROS), moving,
    paced as the node paces it: the best a controller process of its own could do."""
    import dataclasses
    import gc

    from act_interface.core import ActCore
    from act_interface.robot import load_config
    from act_interface.sim import Simulation
    cfg = dataclasses.replace(load_config('articulated_7axis'), cmd_cycle_ms=a.cycle_ms or 1)
    sim = Simulation(cfg)
    core = ActCore(cfg, sim)
    core.call('servoON')
    core.step()
    core.call('setSpeedJoint', spd_ratio=100)
    home = np.degrees(cfg.home)
    other = home + np.array([40, -20, 25, 20, -30, 30, 40])
    gc.freeze()
    period = cfg.cmd_cycle_ms / 1000.0
    periods = []
    last = next_t = time.monotonic()
    t_end = last + a.seconds
    cpu0 = time.process_time()
    k = 0
    while time.monotonic() < t_end:
        if core.executor.queue_length == 0:
            core.call('movePTPJointAbs', joint_points=list(other if k % 2 == 0 else home))
            k += 1
        core.step()
        now = time.monotonic()
        periods.append(now - last)
        last = now
        next_t += period
        delay = next_t - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        elif delay < -period:
            next_t = time.monotonic()
    cpu = time.process_time() - cpu0
    sim.close()
    _atomic_json(a.stats, {'periods': periods[100:], 'cpu_share': cpu / a.seconds})
    return 0


def load_client(a) -> int:
    """An external client: getState / getFeedbackPosJoint alternately at a fixed rate."""
    ros_env.configure(force_loopback=True)
    import rclpy
    rclpy.init()
    c = RawClient('bench_load')
    names = ['getState', 'getFeedbackPosJoint']
    clients = [c.act(a.load, nm) for nm in names]
    wait_services(c, clients, timeout=30.0)
    lat = []
    dt = 1.0 / a.rate
    t_next = time.monotonic()
    end = t_next + a.seconds
    i = 0
    while time.monotonic() < end:
        lat.append(c.timed(clients[i % 2]))
        i += 1
        t_next += dt
        d = t_next - time.monotonic()
        if d > 0:
            time.sleep(d)
    rate = i / a.seconds
    c.close()
    rclpy.try_shutdown()
    _atomic_json(a.stats, {'latency_ns': lat, 'rate': rate})
    return 0


# ====================================================================== client side =========

class RawClient:
    """A plain rclpy client node spun in a thread of its own: the same client code for the ACT
    node and every bare Trigger server.

    ``kind='fast'`` (the default, the fastest measured here): an ``EventsExecutor``, and
    ``timed`` waits for the future's done callback (a ``threading.Event``).  ``kind='old'``:
    the benchmark client before (a ``MultiThreadedExecutor`` of 4 threads, the future polled
    every 0.1 ms), for the same-run comparison of the clients.
    """

    def __init__(self, name='bench_client', kind='fast'):
        import rclpy

        from act_interface.ros.executors import Spinner, create_executor
        self.kind = kind
        self.node = rclpy.create_node(name)
        self.executor = create_executor('events' if kind == 'fast' else 'multi_threaded',
                                        num_threads=4)
        self.executor.add_node(self.node)
        self.spinner = Spinner(self.executor, f'{name}_executor').start()
        self.requests = {}

    def act(self, ns, idl):
        from act_interface.ros.operations import lookup, srv_class
        op = lookup(idl)
        cl = self.node.create_client(srv_class(op), f'{ns}/{op.service}')
        self.requests[cl] = srv_class(op).Request()
        return cl

    def trigger(self, ns):
        from std_srvs.srv import Trigger
        cl = self.node.create_client(Trigger, f'{ns}/trigger')
        self.requests[cl] = Trigger.Request()
        return cl

    def timed(self, cl, req=None, timeout=10.0) -> int:
        t0 = time.perf_counter_ns()
        fut = cl.call_async(self.requests[cl] if req is None else req)
        if self.kind == 'fast':
            done = threading.Event()
            fut.add_done_callback(lambda _f: done.set())
            if not done.wait(timeout):
                raise RuntimeError(f'no answer within {timeout:g} s')
        else:
            t_end = time.monotonic() + timeout
            while not fut.done():
                if time.monotonic() > t_end:
                    raise RuntimeError(f'no answer within {timeout:g} s')
                time.sleep(0.0001)
        return time.perf_counter_ns() - t0

    def close(self):
        self.spinner.stop(2.0)
        self.node.destroy_node()


class Proc:
    """A helper process of this script (the same interpreter and environment)."""

    def __init__(self, *args, stats=True):
        self.stats = tempfile.mktemp(suffix='.json', prefix='bench_node_') if stats else None
        cmd = [sys.executable, os.path.abspath(__file__), *map(str, args)]
        if self.stats:
            cmd += ['--stats', self.stats]
        self.p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)

    @property
    def pid(self):
        return self.p.pid

    def cpu_s(self) -> float:
        try:
            with open(f'/proc/{self.p.pid}/stat') as f:
                fields = f.read().rsplit(')', 1)[1].split()
            return (int(fields[11]) + int(fields[12])) / CLK_TCK
        except OSError:
            return float('nan')

    def stop(self, timeout=20.0):
        if self.p.poll() is None:
            self.p.send_signal(signal.SIGINT)
            try:
                self.p.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.p.kill()
                self.p.wait()
        err = self.p.stderr.read().decode(errors='replace') if self.p.stderr else ''
        if self.p.returncode not in (0, -2):
            print(f'  [helper {self.p.args[2:5]} exited {self.p.returncode}: {err[-400:]}]')
        return self.p.returncode

    def wait(self, timeout):
        return self.p.wait(timeout=timeout)

    def result(self):
        if not self.stats or not os.path.exists(self.stats):
            return None
        with open(self.stats) as f:
            data = json.load(f)
        os.remove(self.stats)
        return data


def connect(ac, timeout=60.0) -> None:
    """Wait for the node, then for a first answer: a request sent the moment the service is
    discovered can be lost while DDS still matches the response reader (seen here once in
    ~20 starts), so the first getState is retried."""
    from act_interface.ros.client import ActCallError
    if not ac.wait_for_node(timeout):
        raise RuntimeError(f'node {ac.namespace} did not come up within {timeout:g} s')
    for _ in range(10):
        try:
            ac.call('getState', timeout=2.0)
            return
        except ActCallError:
            continue
    raise RuntimeError(f'node {ac.namespace} does not answer')


def node_proc(ns, robot='articulated_6axis', cycle_ms=0, max_seconds=600, switch_interval=0.0,
              executor='events'):
    return Proc('--serve-node', ns, '--robot', robot, '--cycle-ms', cycle_ms,
                '--max-seconds', max_seconds, '--switch-interval', switch_interval,
                '--executor', executor)


def periods_in(stats, t0, t1) -> np.ndarray:
    """Loop periods (s) harvested between monotonic times t0 and t1."""
    out = [p for t, ps in stats['chunks'] if t0 <= t <= t1 for p in ps]
    return np.array(out)


def period_stats(periods_s, cycle_ms) -> dict:
    p = np.asarray(periods_s) * 1e3
    if p.size < 2:
        return {'p50': float('nan'), 'p99': float('nan'), 'max': float('nan'),
                'mean': float('nan'), 'n': int(p.size), 'late': float('nan')}
    err = np.abs(p - cycle_ms)
    return {'p50': float(np.percentile(err, 50)), 'p99': float(np.percentile(err, 99)),
            'max': float(err.max()), 'mean': float(p.mean()), 'n': int(p.size),
            'late': float(np.mean(p > 2 * cycle_ms) * 100.0)}


def pct(a, q):
    return float(np.percentile(np.asarray(a), q))


class Table:
    """The rows of this benchmark: figure, value, baseline, ratio, target, verdict."""

    def __init__(self):
        self.rows = []

    def add(self, section, figure, value, unit='', baseline=None, base_label='', target=None,
            ok=None, note=''):
        ratio = (value / baseline) if (baseline not in (None, 0) and value is not None
                                       and not math.isnan(baseline)) else None
        self.rows.append(dict(section=section, figure=figure, value=value, unit=unit,
                              baseline=baseline, base_label=base_label, ratio=ratio,
                              target=target, ok=ok, note=note))
        print(f'  {figure:<52} {fmt(value, unit):>12}  ' +
              (f'base {fmt(baseline, unit)} ({base_label}) ratio {ratio:.2f}'
               if ratio is not None else '') +
              (f'  target {target}: {"ok" if ok else "MISSED"}' if target is not None else '') +
              (f'  [{note}]' if note else ''), flush=True)


def fmt(v, unit=''):
    if v is None:
        return '-'
    if isinstance(v, str):
        return v
    if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
        return f'{v}{(" " + unit) if unit else ""}'
    a = abs(v)
    s = f'{v:.3g}' if a < 1e3 else f'{v:.0f}'
    if 0 < a < 1e-3:
        s = f'{v:.2e}'
    return s + ((' ' + unit) if unit else '')


# ====================================================================== figure 1 ============

def wait_services(rc, clients, timeout=60.0):
    """Wait for each service and its first answer (retried: see :func:`connect`)."""
    t_end = time.monotonic() + timeout
    for cl in clients:
        if not cl.wait_for_service(timeout_sec=max(0.1, t_end - time.monotonic())):
            raise RuntimeError(f'service {cl.srv_name} did not come up')
        for k in range(10):
            try:
                rc.timed(cl, timeout=2.0)
                break
            except RuntimeError:
                if k == 9:
                    raise


def _loadavg() -> str:
    try:
        return '/'.join(open('/proc/loadavg').read().split()[:3])
    except OSError:
        return '?'


def bench_latency(table, quick):
    from act_interface.ros.client import ActClient
    n = 500 if quick else 2000
    print(f'\n1. call latency: {n} calls each, interleaved blocks of 100, every server in its own '
          f'process, all timed by the same client (EventsExecutor, woken by the done callback)')
    servers = {
        'node': node_proc('/lat'),                                   # the node (events)
        'node_mt': node_proc('/lat_mt', executor='multi_threaded'),  # the node as before
        'st': Proc('--serve-trigger', '/bare_st', '--executor', 'single', stats=False),
        'ev': Proc('--serve-trigger', '/bare_ev', '--executor', 'events', stats=False),
        'mt': Proc('--serve-trigger', '/bare_mt', '--executor', 'multi_threaded',
                   '--threads', 8 + 16, stats=False),
        'ev_m': Proc('--serve-trigger', '/bare_ev_m', '--executor', 'events',
                     '--match-entities', 'all', stats=False),
    }
    rc = RawClient()
    old = RawClient('bench_old_client', kind='old')
    try:
        cl = {'gs': rc.act('/lat', 'getState'), 'gf': rc.act('/lat', 'getFeedbackPosJoint'),
              'gs_mt': rc.act('/lat_mt', 'getState'), 'st': rc.trigger('/bare_st'),
              'ev': rc.trigger('/bare_ev'), 'mt': rc.trigger('/bare_mt'),
              'ev_m': rc.trigger('/bare_ev_m')}
        old_st = old.trigger('/bare_st')
        wait_services(rc, list(cl.values()))
        wait_services(old, [old_st])
        for c in cl.values():          # warm up discovery and caches
            for _ in range(50):
                rc.timed(c)
        procs = list(servers.values())
        # CPU of each server without calls (the nodes: their 250 Hz control loop, publishers)
        c0, t0 = [p.cpu_s() for p in procs], time.monotonic()
        time.sleep(2.0)
        idle = {k: (p.cpu_s() - c) / (time.monotonic() - t0)
                for (k, p), c in zip(servers.items(), c0)}
        lat = {k: [] for k in cl}
        lat['old_st'] = []
        busy = dict.fromkeys(servers, 0.0)
        busy_t = dict.fromkeys(servers, 0.0)
        calls = dict.fromkeys(servers, 0)
        owner = {'gs': 'node', 'gf': 'node', 'gs_mt': 'node_mt', 'st': 'st', 'ev': 'ev',
                 'mt': 'mt', 'ev_m': 'ev_m'}
        load0 = _loadavg()
        for _ in range(n // 100):
            for k in ('st', 'gs', 'ev', 'gs_mt', 'mt', 'gf', 'ev_m', 'old_st'):
                if k == 'old_st':
                    lat[k] += [old.timed(old_st) for _ in range(100)]
                    continue
                p = servers[owner[k]]
                cpu0, w0 = p.cpu_s(), time.monotonic()
                lat[k] += [rc.timed(cl[k]) for _ in range(100)]
                busy[owner[k]] += p.cpu_s() - cpu0
                busy_t[owner[k]] += time.monotonic() - w0
                calls[owner[k]] += 100
        load1 = _loadavg()
        per_call_us = {k: (busy[k] - idle[k] * busy_t[k]) / calls[k] * 1e6 for k in servers}
        # paced calls (a client that calls now and then, not back to back)
        paced = {'gs': [], 'st': []}
        for _ in range(max(50, n // 20)):
            for k in ('st', 'gs'):
                paced[k].append(rc.timed(cl[k]))
                time.sleep(0.02)
        # the project's client against the same request timed raw
        ac = ActClient('/lat', node_name='bench_actclient')
        connect(ac)
        for _ in range(30):
            ac.call('getState')
        ac_ts, raw_ts = [], []
        for _ in range(n // 4):
            t = time.perf_counter_ns()
            ac.call('getState')
            ac_ts.append(time.perf_counter_ns() - t)
            raw_ts.append(rc.timed(cl['gs']))
        ac.close()
    finally:
        rc.close()
        old.close()
        for p in servers.values():
            p.stop()
        servers['node'].result()
        servers['node_mt'].result()
    ms = {k: np.array(v) / 1e6 for k, v in lat.items()}
    b50, b99 = pct(ms['st'], 50), pct(ms['st'], 99)
    load = f'load {load0} -> {load1}'
    for k, name in (('gs', 'getState'), ('gf', 'getFeedbackPosJoint')):
        a50, a99 = pct(ms[k], 50), pct(ms[k], 99)
        table.add('latency', f'{name} round trip p50', a50, 'ms', b50,
                  'bare Trigger p50 (SingleThreadedExecutor)',
                  target=f'<= {TARGETS["call_p50_ratio"]}x',
                  ok=a50 / b50 <= TARGETS['call_p50_ratio'],
                  note=f'{a50 / pct(ms["ev"], 50):.2f} x the bare Trigger on the node\'s '
                       f'executor (events), {a50 / pct(ms["ev_m"], 50):.2f} x the '
                       f'entity-matched one; {load}')
        table.add('latency', f'{name} round trip p99', a99, 'ms', b99,
                  'bare Trigger p99 (SingleThreadedExecutor)',
                  target=f'< {TARGETS["call_p99_ms"]:g} ms', ok=a99 < TARGETS['call_p99_ms'],
                  note=load)
    g50 = pct(ms['gs_mt'], 50)
    table.add('latency', 'previous node (executor:=multi_threaded) getState p50', g50, 'ms', b50,
              'bare Trigger p50 (SingleThreadedExecutor)',
              note=f'p99 {pct(ms["gs_mt"], 99):.2f} ms; the node on events is '
                   f'{pct(ms["gs"], 50) / g50:.2f} x this, same run')
    for k, label in (('ev', 'bare Trigger on EventsExecutor (the node\'s)'),
                     ('mt', 'bare Trigger on MultiThreadedExecutor (24 threads, the old baseline)'),
                     ('ev_m', 'entity-matched Trigger (+ 43 services, 12 action servers), events')):
        table.add('latency', f'{label} p50', pct(ms[k], 50), 'ms', b50,
                  'bare Trigger p50 (SingleThreadedExecutor)',
                  note=f'p99 {pct(ms[k], 99):.2f} vs {b99:.2f} ms')
    table.add('latency', 'bare Trigger (SingleThreaded) p50 timed by the old client '
              '(MultiThreadedExecutor, future polled every 0.1 ms)', pct(ms['old_st'], 50), 'ms',
              b50, 'the same server, the fast client',
              note=f'p99 {pct(ms["old_st"], 99):.2f} vs {b99:.2f} ms')
    pa, pb = np.array(paced['gs']) / 1e6, np.array(paced['st']) / 1e6
    table.add('latency', 'getState p50, paced calls (one per 40 ms, not back to back)',
              pct(pa, 50), 'ms', pct(pb, 50), 'bare Trigger (SingleThreaded), same pacing',
              note=f'p99 {pct(pa, 99):.2f} vs {pct(pb, 99):.2f} ms')
    acm, rawm = np.array(ac_ts) / 1e6, np.array(raw_ts) / 1e6
    table.add('latency', 'getState p50 through ActClient.call (woken by the done callback)',
              pct(acm, 50), 'ms', pct(rawm, 50), 'the fast raw client, interleaved',
              note=f'p99 {pct(acm, 99):.2f} vs {pct(rawm, 99):.2f} ms')
    table.add('latency', 'server CPU per call (above its idle CPU)', per_call_us['node'], 'us',
              per_call_us['st'], 'bare Trigger server (SingleThreadedExecutor)',
              target=f'<= {TARGETS["server_cpu_ratio"]}x',
              ok=per_call_us['node'] / per_call_us['st'] <= TARGETS['server_cpu_ratio'],
              note=f'previous node (multi_threaded) {per_call_us["node_mt"]:.0f} us; bare '
                   f'Trigger on events {per_call_us["ev"]:.0f} us, on multi_threaded '
                   f'{per_call_us["mt"]:.0f} us, entity-matched on events '
                   f'{per_call_us["ev_m"]:.0f} us; idle CPU: node {idle["node"] * 100:.1f} % '
                   f'(250 Hz loop), previous node {idle["node_mt"] * 100:.1f} %; {load}')


# ====================================================================== figure 2 ============

def scenario(kin, cfg):
    """Start joints, PTP goal, 500 mm line, 180 deg arc: the planning benchmark's scenario."""
    from bench_planning import scenario as planning_scenario  # same folder (run as a script)
    _, _, qa, Tl, Tv, Tc, q_ptp = planning_scenario(cfg.name)
    return qa, q_ptp, Tl, Tv, Tc


def _carpos_msg(T, elbow_deg=0.0, flag=0):
    from act_interface_msgs.msg import CarPosWithElbow, HgMatrix
    m = np.array(T, dtype=float)[:3, :4].copy()
    m[:, 3] *= 1000.0
    return CarPosWithElbow(car_pos=HgMatrix(data=[float(v) for v in m.reshape(12)]),
                           elbow=float(elbow_deg), struct_flag=int(flag))


def bench_accept(table, quick):
    from act_interface.core import ActCore
    from act_interface.robot import load_config
    from act_interface.ros.client import ActClient
    from act_interface.sim import Simulation
    reps = 4 if quick else 15
    print(f'\n2. motion acceptance (service call to OK), {reps} calls per motion, node in its '
          f'own process; baselines: getState round trip, and the same call on an ActCore in '
          f'this process (no ROS) right before each node call')
    for robot, ns in (('articulated_6axis', '/acc6'), ('articulated_7axis', '/acc7')):
        cfg = load_config(robot)
        sim = Simulation(cfg)
        core = ActCore(cfg, sim)
        qa, q_ptp, Tl, Tv, Tc = scenario(core.kin, cfg)
        core.call('servoON')
        core.step()
        core.call('setSpeedJoint', spd_ratio=100)
        core.call('setSpeedCartesian', spd_ratio=50)
        fl = 0x40 if cfg.axis_num == 7 else 0
        deg = np.degrees
        calls = {
            'ptp': ('movePTPJointAbs', dict(joint_points=[float(v) for v in deg(q_ptp)])),
            'linear': ('moveLinearCartesianAbs', dict(car_point=_carpos_msg(Tl, 0, fl))),
            'circular': ('moveCircularCartesianAbs',
                         dict(car_point_r=_carpos_msg(Tv, 0, fl),
                              car_point_t=_carpos_msg(Tc, 0, fl))),
        }
        core_args = {
            'ptp': dict(joint_points=[float(v) for v in deg(q_ptp)]),
            'linear': dict(car_point=_cp(Tl, flag=fl)),
            'circular': dict(car_point_r=_cp(Tv, flag=fl), car_point_t=_cp(Tc, flag=fl)),
        }

        def core_alone(kind, collision_check=True, core=core, qa=qa, calls=calls,
                       core_args=core_args):
            core.executor.halt()
            core._records.clear()
            core.executor.reset(qa, core._gripper_measured())
            core.set_collision_check(collision_check)
            c0, t0 = time.thread_time(), time.perf_counter()
            code = core.call(calls[kind][0], **core_args[kind])[0]
            core.set_collision_check(True)
            return (time.perf_counter() - t0) * 1e3, (time.thread_time() - c0) * 1e3, code

        node = node_proc(ns, robot)
        ac = ActClient(ns, node_name='bench_accept')
        try:
            connect(ac)
            ac.call('servoON')
            ac.call('setSpeedJoint', spd_ratio=100)
            ac.call('setSpeedCartesian', spd_ratio=50)
            start = [float(v) for v in deg(qa)]
            gs = []
            for _ in range(60):
                t = time.perf_counter_ns()
                ac.call('getState')
                gs.append(time.perf_counter_ns() - t)
            gs50 = pct(np.array(gs[10:]) / 1e6, 50)
            for kind, (idl, fields) in calls.items():
                ts, alone, alone_cpu, codes, no_check = [], [], [], set(), []
                core_alone(kind)
                for _ in range(reps):
                    ac.call('movePTPJointAbs', joint_points=start)
                    ac.wait_idle(timeout=30.0, poll=0.01)
                    w, c, code = core_alone(kind)
                    alone.append(w)
                    alone_cpu.append(c)
                    codes.add(code)
                    no_check.append(core_alone(kind, collision_check=False)[1])
                    t = time.perf_counter_ns()
                    r = ac.call(idl, **fields)
                    ts.append((time.perf_counter_ns() - t) / 1e6)
                    codes.add(r.return_id.id)
                    if r.return_id.id != 0:
                        print(f'    {idl}: {r.return_id.id} {r.return_id.comment}')
                    ac.call('stop')
                    ac.wait_idle(timeout=30.0, poll=0.01)
                med, mx = float(np.median(ts)), float(np.max(ts))
                base = float(np.median(alone)) + gs50
                tgt = TARGETS['accept_ptp_ms'] if kind == 'ptp' else TARGETS['accept_path_ms']
                table.add('accept', f'{robot} {kind} accept median', med, 'ms', base,
                          'core alone + getState', target=f'< {tgt:g} ms', ok=med < tgt,
                          note=f'max {mx:.1f} ms; core alone {np.median(alone):.2f} ms wall, '
                               f'{np.median(alone_cpu):.2f} ms CPU; getState {gs50:.2f} ms'
                               + ('' if codes == {0} else f'; codes {sorted(codes)}'))
                table.add('accept', f'{robot} {kind} core CPU, collision check on / off',
                          float(np.median(alone_cpu)), 'ms', float(np.median(no_check)),
                          'collision check off',
                          note=f'the planning-time collision check adds '
                               f'{np.median(alone_cpu) - np.median(no_check):.2f} ms CPU')
        finally:
            ac.close()
            node.stop()
            node.result()
            sim.close()


# ====================================================================== figure 3 ============

def _loop_run(secs, label, **node_args):
    """The 7-axis node at 1 kHz, moving: a window without and one with 200 calls/s."""
    from act_interface.ros.client import ActClient
    ns = f'/loop_{label}'
    node = node_proc(ns, 'articulated_7axis', cycle_ms=1,
                     switch_interval=float(os.environ.get('BENCH_SWITCH', '0')), **node_args)
    ac = ActClient(ns, node_name=f'bench_loop_{label}')
    try:
        connect(ac)
        ac.call('servoON')
        ac.call('setSpeedJoint', spd_ratio=100)
        home = list(ac.call('getHome').joint_point)
        other = [h + d for h, d in zip(home, [40, -20, 25, 20, -30, 30, 40])]
        time.sleep(1.0)

        def keep_moving():
            st = ac.call('getState')
            if st.state & 0x08:
                return
            for tgt in (other, home):
                ac.call('movePTPJointAbs', joint_points=tgt)
        keep_moving()
        # first window: arm moving, no external client
        ci0, t0 = node.cpu_s(), time.monotonic()
        while time.monotonic() < t0 + secs / 2:
            keep_moving()
            time.sleep(0.5)
        t1 = time.monotonic()
        cpu_idle = (node.cpu_s() - ci0) / (t1 - t0) * 100
        load = Proc('--load', ns, '--rate', 200, '--seconds', secs + 1)
        time.sleep(1.0)
        c0, lc0 = node.cpu_s(), load.cpu_s()
        t2 = time.monotonic()
        load0 = _loadavg()
        while time.monotonic() < t2 + secs:
            keep_moving()
            time.sleep(0.5)
        t3 = time.monotonic()
        cpu_node = (node.cpu_s() - c0) / (t3 - t2) * 100
        cpu_load = (load.cpu_s() - lc0) / (t3 - t2) * 100
        load.wait(30)
        lres = load.result()
        ac.call('stop')
    finally:
        ac.close()
        node.stop()
    stats = node.result()
    return dict(idle=period_stats(periods_in(stats, t0 + 0.3, t1), 1),
                load=period_stats(periods_in(stats, t2 + 0.3, t3), 1), cpu_idle=cpu_idle,
                cpu_node=cpu_node, cpu_load=cpu_load,
                lat=np.array(lres['latency_ns']) / 1e6, rate=lres['rate'],
                loadavg=f'load {load0} -> {_loadavg()}')


def bench_loop(table, quick):
    secs = 4.0 if quick else 16.0
    print(f'\n3. control loop at 1 kHz, 7-axis arm moving, external client at 200 calls/s, '
          f'{secs:g} s; the node now and with executor:=multi_threaded (as before), same run; '
          f'baseline: bare 1 kHz loop (same pacing, no work) before, between and after')
    base = []

    def bare():
        bl = Proc('--bare-loop', 1, '--seconds', secs / 2)
        bl.wait(secs + 30)
        base.append(bl.result())
    alone = []

    def core_alone():
        cl = Proc('--core-loop', '--cycle-ms', 1, '--seconds', secs / 2)
        cl.wait(secs + 60)
        alone.append(cl.result())
    bare()
    now = _loop_run(secs, 'now')
    core_alone()
    bare()
    before = _loop_run(secs, 'mt', executor='multi_threaded')
    core_alone()
    bare()
    b = period_stats(np.concatenate([r['periods'] for r in base]), 1)
    c = period_stats(np.concatenate([r['periods'] for r in alone]), 1)
    s_load, s_idle = now['load'], now['idle']
    for key in ('p50', 'p99', 'max'):
        table.add('loop', f'1 kHz period error {key}, with 200 calls/s', s_load[key], 'ms',
                  b[key], f'bare loop {key}',
                  target=(f'< {TARGETS["loop_p99_ms"]:g} ms' if key == 'p99' else None),
                  ok=(s_load[key] < TARGETS['loop_p99_ms']) if key == 'p99' else None,
                  note=(f'previous node (executor:=multi_threaded), same run: '
                        f'{before["load"][key]:.3g} ms; {now["loadavg"]}'))
    table.add('loop', '1 kHz period error p99, no external client', s_idle['p99'], 'ms',
              b['p99'], 'bare loop p99',
              note=f'previous node {before["idle"]["p99"]:.3g} ms')
    table.add('loop', '1 kHz period error p99 of the control loop alone in a process (no ROS: '
              'the best a controller process of its own could do)', c['p99'], 'ms', b['p99'],
              'bare loop p99', note=f'p50 {c["p50"]:.3g} ms, max {c["max"]:.3g} ms, mean period '
                                    f'{c["mean"]:.3f} ms, CPU '
                                    f'{np.mean([r["cpu_share"] for r in alone]) * 100:.0f} %; '
                                    f'the node with 200 calls/s is {s_load["p99"] / c["p99"]:.2f}'
                                    f' x this')
    table.add('loop', '1 kHz mean period, with 200 calls/s', s_load['mean'], 'ms', 1.0,
              'cycle', note=f'{s_load["late"]:.2f} % of periods > 2 ms, {s_load["n"]} samples; '
                            f'previous node {before["load"]["mean"]:.3f} ms, '
                            f'{before["load"]["late"]:.2f} % > 2 ms')
    table.add('loop', 'node CPU share (1 kHz, 200 calls/s)', now['cpu_node'], '% of a core',
              before['cpu_node'], 'previous node (multi_threaded), same run',
              note=f'{now["cpu_idle"]:.0f} % without the external client (previous '
                   f'{before["cpu_idle"]:.0f} %); client process {now["cpu_load"]:.0f} %; '
                   f'bare loop {base[0]["cpu_share"] * 100:.1f} %')
    table.add('loop', 'external client call p50 at 1 kHz', pct(now['lat'], 50), 'ms',
              pct(before['lat'], 50), 'previous node',
              note=f'p99 {pct(now["lat"], 99):.2f} ms (previous {pct(before["lat"], 99):.2f}), '
                   f'achieved {now["rate"]:.0f} calls/s')


# ====================================================================== figures 4 and 5 =====

def t_rest_to_rest(D, V, A, J) -> float:
    """Time-optimal rest-to-rest time of a 1-DoF jerk-limited motion over distance D >= 0.

    Independent of Ruckig: an accel phase to peak velocity v lasts ``v/A + A/J`` when it
    reaches A (v >= A^2/J), else ``2 sqrt(v/J)``, and covers ``v * Ta / 2``; the motion is
    accel + cruise + decel, so if ``D >= v_max Ta(v_max)`` it cruises at V, otherwise the peak
    velocity solves ``v Ta(v) = D`` (monotone in v: bisection).
    """
    if D <= 0:
        return 0.0

    def ta(v):
        return v / A + A / J if v >= A * A / J else 2.0 * math.sqrt(v / J)
    if D >= V * ta(V):
        return D / V + ta(V)
    lo, hi = 0.0, V
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid * ta(mid) < D:
            lo = mid
        else:
            hi = mid
    return 2.0 * ta(0.5 * (lo + hi))


def ptp_bound(q0, q1, v, a, j) -> tuple[float, float]:
    """(straight-line joint motion bound, the slowest single axis alone) in s."""
    d = np.abs(np.asarray(q1) - np.asarray(q0))
    m = d > 1e-12
    if not m.any():
        return 0.0, 0.0
    V, A, J = (float(np.min(x[m] / d[m])) for x in (v, a, j))
    alone = max(t_rest_to_rest(float(di), float(vi), float(ai), float(ji))
                for di, vi, ai, ji in zip(d[m], v[m], a[m], j[m]))
    return t_rest_to_rest(1.0, V, A, J), alone


def path_bound(L, phi, core, keep_rotation) -> float:
    settings = core.settings
    vt = settings.cart_max_speed[0] * settings.cart_speed_ratio
    vr = settings.cart_max_speed[1] * settings.cart_speed_ratio
    tau = settings.cart_accel_time
    jt, jr = core.cfg.max_jerk_cartesian
    cands = [(vt / L, vt / tau / L, jt / L)] if L > 1e-9 else []
    if keep_rotation and phi > 1e-9:
        cands.append((vr / phi, vr / tau / phi, jr / phi))
    V, A, J = (min(c[i] for c in cands) for i in range(3))
    return t_rest_to_rest(1.0, V, A, J)


def topp_bound(path, V_cart, A_cart, v, a, n=2000) -> float:
    """Lower bound of the time along a joint path ``u -> (q, dq/du, d2q/du2)`` under the
    joints' velocity and acceleration limits and the Cartesian ``u`` limits (no jerk: a lower
    bound of the jerk-limited optimum): the classical forward-backward pass on ``ud^2``
    (time-optimal path parameterisation, Bobrow / Pfeiffer-Johanni), on a grid of ``n``."""
    us = np.linspace(0.0, 1.0, n + 1)
    du = us[1] - us[0]
    d1 = np.empty((n + 1, len(v)))
    d2 = np.empty_like(d1)
    for k, u in enumerate(us):
        _q, d1[k], d2[k] = path.eval(float(u))
    with np.errstate(divide='ignore', invalid='ignore'):
        x_max = np.minimum(V_cart ** 2, np.min(np.where(np.abs(d1) > 1e-12,
                                                        (v / np.abs(d1)) ** 2, np.inf), axis=1))
        # where a joint's dq/du vanishes, its curvature term alone bounds the speed
        x_max = np.minimum(x_max, np.min(np.where(np.abs(d2) > 1e-12, a / np.abs(d2), np.inf),
                                         axis=1))

    def udd_range(k, x):
        lo, hi = -A_cart, A_cart
        for j in range(len(v)):
            g, h = d1[k, j], d2[k, j] * x
            if abs(g) < 1e-12:
                continue
            b1, b2 = (-a[j] - h) / g, (a[j] - h) / g
            lo, hi = max(lo, min(b1, b2)), min(hi, max(b1, b2))
        return lo, hi

    x = x_max.copy()
    x[0] = x[-1] = 0.0
    for k in range(n):                       # forward: accelerate as hard as allowed
        lo, hi = udd_range(k, x[k])
        x[k + 1] = min(x[k + 1], x[k] + 2.0 * du * max(hi, 0.0))
    for k in range(n, 0, -1):                # backward: brake as hard as allowed
        lo, hi = udd_range(k, x[k])
        x[k - 1] = min(x[k - 1], x[k] - 2.0 * du * min(lo, 0.0))
    r = np.sqrt(np.maximum(x, 0.0))
    return float(np.sum(2.0 * du / np.maximum(r[1:] + r[:-1], 1e-12)))


def rot_angle(Ra, Rb) -> float:
    c = (np.trace(Ra.T @ Rb) - 1.0) / 2.0
    return math.acos(max(-1.0, min(1.0, c)))


def dist_line(p, a, b) -> float:
    d = b - a
    u = np.clip(np.dot(p - a, d) / np.dot(d, d), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + u * d)))


def circle_of(p0, pv, p1):
    """Centre, radius and unit normal of the circle through three points."""
    a, b = pv - p0, p1 - p0
    n = np.cross(a, b)
    c = p0 + (np.dot(b, b) * np.cross(n, a) + np.dot(a, a) * np.cross(b, n)) / (2 * np.dot(n, n))
    return c, float(np.linalg.norm(p0 - c)), n / np.linalg.norm(n)


def dist_circle(p, c, r, n) -> float:
    w = p - c
    h = float(np.dot(w, n))
    rho = float(np.linalg.norm(w - h * n))
    return math.hypot(h, rho - r)


class CoreRun:
    """An ActCore on the simulation, stepped here; records commanded and measured joints."""

    def __init__(self, name):
        from act_interface.core import ActCore
        from act_interface.robot import load_config
        from act_interface.sim import Simulation
        self.cfg = load_config(name)
        self.sim = Simulation(self.cfg)
        self.core = ActCore(self.cfg, self.sim)
        self.kin = self.core.kin
        self.cmd, self.meas = [], []
        ex = self.core.executor
        orig = ex.step

        def step(dt):
            sp = orig(dt)
            self.cmd.append(np.array(sp.q))
            return sp
        ex.step = step
        self.motions = []
        pl = self.core.planner
        for per_type in (pl.ptp, pl.linear, pl.circular):
            f = per_type.plan

            def wrapped(*a, _f=f, **k):
                m = _f(*a, **k)
                self.motions.append(m)
                return m
            per_type.plan = wrapped
        c = self.core
        c.call('servoON')
        c.step()
        c.call('setSpeedJoint', spd_ratio=50)
        c.call('setSpeedCartesian', spd_ratio=50)

    def settle(self, seconds=0.3):
        for _ in range(int(seconds / self.core.cycle_s)):
            self.core.step()

    def run(self, idl, **args):
        """Queue one motion, step to its end; (code, comment, cycles, cmd q, measured q)."""
        c = self.core
        self.cmd.clear()
        meas = []
        code, comment, ans = c.call(idl, **args)
        if code != 0:
            return code, comment, 0, None, None
        rec = ans.record
        n = 0
        while not rec.done.is_set():
            snap = c.step()
            meas.append(snap.q.copy())
            n += 1
            if n > 100000:
                break
        return rec.code, rec.comment, n, np.array(self.cmd[:n]), np.array(meas)

    def close(self):
        self.sim.close()


def _cp(T, units_len=1000.0, flag=0):
    from act_interface.core import CarPos
    m = np.array(T, dtype=float)[:3, :4].copy()
    m[:, 3] *= units_len
    return CarPos([float(v) for v in m.reshape(12)], 0.0, flag)


# Per kind: line offset and circle (via, target) offsets from home, mm, robot frame.
MOTIONS = {
    'cartesian_1axis': None,
    'cartesian_2axis': dict(line=(120, 80, 0), via=(60, 60, 0), end=(120, 0, 0)),
    'cartesian_3axis': dict(line=(120, 80, -60), via=(60, 60, 0), end=(120, 0, 0)),
    'scara_4axis': dict(line=(-60, 100, -50), via=(-50, 50, 0), end=(0, 100, 0)),
    'articulated_5axis': dict(line=(60, 150, -80), via=(50, 50, 0), end=(0, 100, 0)),
    'articulated_6axis': dict(line=(60, 200, -100), via=(75, 75, 0), end=(0, 150, 0)),
    'articulated_7axis': dict(line=(60, 200, -100), via=(75, 75, 0), end=(0, 150, 0)),
}


def kept_rotation_error(name, Ra, Rb) -> float:
    """Orientation error (rad) of the components the kind keeps (contract section 6)."""
    if name.startswith('cartesian'):
        return float('nan')
    if name.startswith('scara'):
        ya, yb = math.atan2(Ra[1, 0], Ra[0, 0]), math.atan2(Rb[1, 0], Rb[0, 0])
        return abs((ya - yb + math.pi) % (2 * math.pi) - math.pi)
    if name == 'articulated_5axis':
        return math.acos(max(-1.0, min(1.0, float(np.dot(Ra[:, 0], Rb[:, 0])))))
    return rot_angle(Ra, Rb)


def bench_accuracy(table, quick):
    from act_interface.robot import available_configs
    print('\n4./5. accuracy and time optimality in the core (PyBullet simulation, stepped each '
          'cycle, speed ratios 50 %); ideal geometry and bounds computed here')
    opt_rows = []
    for name in available_configs():
        r = CoreRun(name)
        try:
            c, kin, cfg = r.core, r.kin, r.cfg
            q_home = np.array(cfg.home, float)
            fk = (lambda q, kin=kin, c=c: kin.tcp_in_robot(
                q, c.settings.robot_in_base, c.settings.tcp_in_flange))
            # PTP joint move (every kind): half-way towards the farther soft limit, joint units
            lim = cfg.joint_soft_limits
            up, down = lim[:, 1] - q_home, q_home - lim[:, 0]
            q1 = q_home + np.where(up > down, 0.4 * up, -0.4 * down)
            r.settle(0.2)
            code, cm, n, qc, qm = r.run('movePTPJointAbs', joint_points=c.joints_from_si(q1))
            r.settle(0.3)
            m = r.motions[-1]
            v = c.settings.joint_max_speed * c.settings.joint_speed_ratio
            a = v / c.settings.joint_accel_time
            jk = np.array([j.max_jerk for j in cfg.joints])
            tb, alone = ptp_bound(q_home, q1, v, a, jk)
            scale = np.array([180 / math.pi if j.kind == 'revolute' else 1000.0
                              for j in cfg.joints])
            qerr = float(np.max(np.abs(c.snapshot().q - q1) * scale))
            opt_rows.append((name, 'ptp', n * c.cycle_s, m.duration, tb, alone, (1.0,),
                             c.cycle_s))
            table.add('accuracy', f'{name} PTP: final joint error (worst axis)', qerr, 'deg|mm',
                      note=f'code {code}' if code else '')
            spec = MOTIONS[name]
            if spec is None:
                r.settle(0.1)
                continue
            # back home, then line and circle relative to home
            r.run('movePTPJointAbs', joint_points=c.joints_from_si(q_home))
            r.settle(0.3)
            for kind in ('line', 'circle'):
                if kind == 'line' and cfg.kind == 'cartesian':
                    continue    # the spec answers NG for linear moves on Cartesian robots
                # the start is the commanded home pose (what the planner starts from)
                T0 = fk(np.array(c.executor.end_state()[0]))
                p0 = T0[:3, 3]
                if kind == 'line':
                    off = np.array(spec['line'], float) / 1000.0
                    Tg = T0.copy()
                    Tg[:3, 3] = p0 + off
                    fl = 0x40 if cfg.axis_num == 7 else 0
                    res = r.run('moveLinearCartesianAbs', car_point=_cp(Tg, flag=fl))
                else:
                    Tv, Tg = T0.copy(), T0.copy()
                    Tv[:3, 3] = p0 + np.array(spec['via'], float) / 1000.0
                    Tg[:3, 3] = p0 + np.array(spec['end'], float) / 1000.0
                    fl = 0x40 if cfg.axis_num == 7 else 0
                    res = r.run('moveCircularCartesianAbs', car_point_r=_cp(Tv, flag=fl),
                                car_point_t=_cp(Tg, flag=fl))
                code, cm, n, qc, qm = res
                if code != 0:
                    table.add('accuracy', f'{name} {kind}', 'refused',
                              note=f'code {code}: {cm[:70]}')
                    r.settle(0.2)
                    continue
                m = r.motions[-1]
                pc = np.array([fk(q)[:3, 3] for q in qc])
                pm = np.array([fk(q)[:3, 3] for q in qm])
                if kind == 'line':
                    dc = max(dist_line(p, p0, Tg[:3, 3]) for p in pc)
                    dm = max(dist_line(p, p0, Tg[:3, 3]) for p in pm)
                    L, phi = float(np.linalg.norm(Tg[:3, 3] - p0)), 0.0
                else:
                    cc, rad, nrm = circle_of(p0, Tv[:3, 3], Tg[:3, 3])
                    dc = max(dist_circle(p, cc, rad, nrm) for p in pc)
                    dm = max(dist_circle(p, cc, rad, nrm) for p in pm)
                    L, phi = m.info.get('length_m', 0.0), 0.0
                r.settle(0.3)
                Tf = fk(c.snapshot().q)
                e_p = float(np.linalg.norm(Tf[:3, 3] - Tg[:3, 3]))
                if name == 'cartesian_2axis':
                    e_p = float(np.linalg.norm(Tf[:2, 3] - Tg[:2, 3]))
                e_r = kept_rotation_error(name, Tf[:3, :3], Tg[:3, :3])
                table.add('accuracy', f'{name} {kind}: max deviation from the ideal path, '
                          f'measured', dm * 1e3, 'mm',
                          note=f'commanded {dc * 1e3:.1e} mm; final error {e_p * 1e3:.1e} mm, '
                               + ('orientation not kept' if math.isnan(e_r) else
                                  f'{math.degrees(e_r):.1e} deg')
                               + f'; planner spline error '
                                 f'{m.info.get("spline_error_m", 0) * 1e3:.1e} mm')
                L = m.info.get('length_m', L)
                phi = m.info.get('angle_rad', 0.0)
                keep_rot = not name.startswith('cartesian')
                tb = path_bound(L, phi, c, keep_rot)
                vt = c.settings.cart_max_speed[0] * c.settings.cart_speed_ratio
                vr = c.settings.cart_max_speed[1] * c.settings.cart_speed_ratio
                V = min([vt / L] + ([vr / phi] if keep_rot and phi > 1e-9 else []))
                A = V / c.settings.cart_accel_time
                jv, ja, _jj = m.joint_limits
                tt = topp_bound(m.path, V, A, np.asarray(jv), np.asarray(ja))
                opt_rows.append((name, kind, n * c.cycle_s, m.duration, max(tb, tt), tb,
                                 m.info, c.cycle_s, steady_jerk_reference(m, V, A)))
                # back home for the next motion
                r.run('movePTPJointAbs', joint_points=c.joints_from_si(q_home))
                r.settle(0.3)
        finally:
            r.close()
    print('   time optimality: executed (cycles x cycle time) against the bound for the same '
          'limits (PTP: jerk-limited straight-line joint motion; Cartesian: max of the '
          'jerk-limited bound on the Cartesian limits and the joint-limited TOPP bound)')
    for name, kind, t_exec, t_plan, tb, other, info, cyc, *ref in opt_rows:
        plan_over = (t_plan / tb - 1.0) * 100.0 if tb > 0 else float('nan')
        note = f'planned {t_plan:.4f} s ({plan_over:+.2f} %); executed rounds up to a cycle'
        binds = False
        if kind == 'ptp':
            note += f'; slowest axis alone {other:.3f} s'
        else:
            law = info.get('time_law', 'cartesian')
            binds = law != 'cartesian'
            note += f'; Cartesian-limit bound {other:.4f} s; time law {law}'
            if law == 'uniform':
                note += (' (u limits V, A, J x '
                         + ', '.join(f'{f:.2f}' for f in info['slowdown_vaj']) + ')')
            if law == 'path':
                note += f' (moving-average window {info["fir_window_s"] * 1e3:.0f} ms)'
            if binds and ref:
                note += (f'; v+a+steady-jerk TOPP {ref[0]:.4f} s (not a bound: the jerk of '
                         'a curve at constant speed, |q\'\'\'| ud^3 <= j)')
        pct_ok = TARGETS['optimality_pct'] if not binds else TARGETS['optimality_bind_pct']
        table.add('optimality', f'{name} {kind} executed duration', t_exec, 's', tb,
                  'time-optimal bound (v+a where a joint binds)',
                  target=f'within {pct_ok:g} %',
                  ok=(t_plan <= tb * (1 + pct_ok / 100.0) and
                      t_exec <= t_plan + cyc + 1e-9) if tb > 0 else None, note=note)


def steady_jerk_reference(m, V, A) -> float:
    """The TOPP profile of the joint path under velocity and acceleration limits with the
    steady-motion jerk cap at the full jerk limit (a reference for where jerk binds)."""
    from act_interface.motion.timing import topp
    jv, ja, jj = (np.asarray(x) for x in m.joint_limits)
    N = 300
    grid = np.linspace(0.0, 1.0, N + 1)
    share = topp.JERK_CAP_SHARE
    topp.JERK_CAP_SHARE = 1.0
    try:
        x = topp.SpeedProfile(*m.path.eval_many(grid), 1.0 / N, jv, ja, jj, V, A).solve()
    finally:
        topp.JERK_CAP_SHARE = share
    return float(topp.profile_times(x, 1.0 / N)[-1])


# ====================================================================== figure 7 ============

def bench_scale(table, quick):
    counts = (1, 2, 4) if quick else (1, 2, 4, 8)
    secs = 3.0 if quick else 10.0
    print(f'\n7. scale: {", ".join(map(str, counts))} arms (6-axis, 4 ms, one act_node process '
          f'each, all moving), {secs:g} s each; getState round robin at 20 calls/s per arm')
    nodes, clients = [], []
    rc = RawClient('bench_scale')
    holds = 0
    all_held = True
    try:
        from act_interface.ros.client import ActClient
        base_lat = None
        for count in counts:
            while len(nodes) < count:
                k = len(nodes) + 1
                nodes.append(node_proc(f'/s{k}'))
                clients.append(ActClient(f'/s{k}', node_name=f'bench_scale_{k}'))
            for c in clients:
                connect(c, 120.0)
            gss = [rc.act(f'/s{k + 1}', 'getState') for k in range(count)]
            wait_services(rc, gss)
            homes = []
            for c in clients:
                c.call('servoON')
                c.call('setSpeedJoint', spd_ratio=100)
                homes.append(list(c.call('getHome').joint_point))

            def keep_moving(homes=homes):
                for c, h in zip(clients, homes):
                    if c.call('getState').state & 0x08:
                        continue
                    other = [v + d for v, d in zip(h, [40, -20, 25, 20, -30, 30])]
                    for _ in range(3):
                        c.call('movePTPJointAbs', joint_points=other)
                        c.call('movePTPJointAbs', joint_points=h)
            keep_moving()
            time.sleep(1.0)
            c0 = [n.cpu_s() for n in nodes]
            bare = Proc('--bare-loop', 4, '--seconds', secs)   # the floor, in the same window
            t0 = time.monotonic()
            lat = []
            i = 0
            next_t = t0
            next_move = t0 + 1.0
            while time.monotonic() < t0 + secs:
                lat.append(rc.timed(gss[i % count]))
                i += 1
                next_t += 1.0 / (20 * count)
                if time.monotonic() > next_move:
                    keep_moving()
                    next_move += 1.0
                d = next_t - time.monotonic()
                if d > 0:
                    time.sleep(d)
            t1 = time.monotonic()
            cpu = [(n.cpu_s() - c) / (t1 - t0) * 100 for n, c in zip(nodes, c0)]
            bare.wait(secs + 30)
            bs = period_stats(bare.result()['periods'], 4)
            time.sleep(0.6)   # let the harvesters write
            per_arm = []
            for n in nodes:
                with open(n.stats) as f:
                    st = json.load(f)
                per_arm.append(period_stats(periods_in(st, t0, t1), 4))
            la = np.array(lat) / 1e6
            p99s = [s['p99'] for s in per_arm]
            means = [s['mean'] for s in per_arm]
            lates = [s['late'] for s in per_arm]
            hold = max(p99s) < TARGETS['scale_p99_ms']
            all_held = all_held and hold
            if all_held:
                holds = count
            if base_lat is None:
                base_lat = (pct(la, 50), max(p99s))
            table.add('scale', f'{count} arm(s): getState p50', pct(la, 50), 'ms', base_lat[0],
                      '1 arm', note=f'p99 {pct(la, 99):.2f} ms')
            table.add('scale', f'{count} arm(s): loop period error p99 (worst arm)', max(p99s),
                      'ms', bs['p99'], 'bare 4 ms loop, same window',
                      target=f'< {TARGETS["scale_p99_ms"]:g} ms', ok=hold,
                      note=f'x{max(p99s) / base_lat[1]:.2f} of 1 arm; '
                           f'mean period {min(means):.3f}..{max(means):.3f} ms, periods > 8 ms '
                           f'{max(lates):.2f} %, CPU {np.mean(cpu):.0f} % per arm '
                           f'({np.sum(cpu):.0f} % total); {_loadavg()}')
        table.add('scale', f'arms that hold the 4 ms cycle (every arm\'s period error p99 < '
                  f'{TARGETS["scale_p99_ms"]:g} ms)', f'{holds}' + (
                      ' (all tested)' if holds == counts[-1] else ''),
                  target=f'{TARGETS["scale_arms"]} of {TARGETS["scale_arms"]}',
                  ok=holds >= TARGETS['scale_arms'])
    finally:
        for c in clients:
            try:
                c.call('stop', timeout=2.0)
            except Exception:  # noqa: BLE001 - best effort before shutdown
                pass
            c.close()
        rc.close()
        for n in nodes:
            n.stop()
            n.result()


# ====================================================================== profile ===========

def bench_cycle(table, quick):
    """Cost of one control cycle in the node (what the loop thread runs), by part, measured
    with perf_counter_ns / thread_time (pyinstrument / line_profiler are not installed:
    cProfile with a CPU clock found the parts, this times them without its overhead); the
    profile-driven cuts are A/B-tested in the same run by putting the previous code back
    (``previous_cycle.py``), in interleaved rounds."""
    import previous_cycle  # same folder (run as a script)
    from rclpy.parameter import Parameter

    from act_interface.core import CarPos
    from act_interface.ros.node import ActNode
    n = 600 if quick else 2000
    print(f'\n0. control cycle cost in the node, 7-axis arm on a 200 mm line (Cartesian '
          f'correction every cycle), {n} cycles per figure')
    node = ActNode(node_name='bench_cycle', namespace='/cycle',
                   parameter_overrides=[Parameter('robot', value='articulated_7axis'),
                                        Parameter('realtime', value=False)])
    node.stop_control_loop()
    core = node.core
    load0 = _loadavg()
    try:
        core.call('servoON')
        core.step()
        core.call('setSpeedCartesian', spd_ratio=20)
        cp = core.carpos_of(core.snapshot())
        hg_a, hg_b = list(cp.hg), list(cp.hg)
        hg_b[7] += 200.0
        targets = [hg_b, hg_a]
        due = {'joint_state_rate_hz': 0.0, 'status_rate_hz': 0.0, 'pose_rate_hz': 0.0}
        k = [0]

        def keep_moving():
            if core.executor.queue_length < 2:
                core.call('moveLinearCartesianAbs',
                          car_point=CarPos(targets[k[0] % 2], cp.elbow, 0))
                k[0] += 1

        def cycles(count, paced=False):
            st, pu, cpu = [], [], []
            nxt = time.monotonic()
            for i in range(count):
                if i % 50 == 0:
                    keep_moving()     # planning: not part of the cycle
                c0 = time.thread_time_ns()
                t0 = time.perf_counter_ns()
                snap = core.step()
                t1 = time.perf_counter_ns()
                node._publish(snap, due)
                st.append(t1 - t0)
                pu.append(time.perf_counter_ns() - t1)
                cpu.append(time.thread_time_ns() - c0)
                if paced:
                    nxt += 1e-3
                    d = nxt - time.monotonic()
                    if d > 0:
                        time.sleep(d)
            assert not core.alarms, core.alarms
            return (float(np.median(st)) / 1e3, float(np.median(pu)) / 1e3,
                    float(np.median(cpu)) / 1e3)
        cycles(200)
        res = {True: [], False: []}
        for r in range(10):
            for on in ((True, False) if r % 2 else (False, True)):
                previous_cycle.use_previous(on)
                res[on].append(cycles(n // 10))
        previous_cycle.use_previous(False)
        now = np.median(np.array(res[False]), axis=0)
        before = np.median(np.array(res[True]), axis=0)
        paced = cycles(n, paced=True)
        parts = {}
        keep_moving()
        for name, fn in (('sim', core.sim.step), ('exec', lambda: core.executor.step(0.0))):
            ts = []
            for _ in range(300):
                t0 = time.perf_counter_ns()
                fn()
                ts.append(time.perf_counter_ns() - t0)
            parts[name] = float(np.median(ts)) / 1e3
    finally:
        previous_cycle.use_previous(False)
        node.destroy_node()
    load = f'load {load0} -> {_loadavg()}'
    table.add('cycle', 'core.step (executor + sim + feedback + safety), median', now[0], 'us',
              before[0], 'previous code, same run',
              note=f'alone: PyBullet step + drives {parts["sim"]:.0f} us, executor step '
                   f'(Cartesian correction) {parts["exec"]:.0f} us; {load}')
    table.add('cycle', 'node publish (joint_states each cycle, pose 50 Hz, status 20 Hz), '
              'median', now[1], 'us', before[1], 'previous code, same run')
    table.add('cycle', 'control cycle CPU (step + publish), back to back, median', now[2], 'us',
              before[2], 'previous code, same run',
              target=f'<= {TARGETS["cycle_cpu_us"]:g} us', ok=now[2] <= TARGETS['cycle_cpu_us'],
              note=load)
    table.add('cycle', 'control cycle CPU, paced at 1 kHz (cold caches between cycles), median',
              paced[2], 'us', 1000.0, 'the 1 ms cycle',
              note=f'core.step {paced[0]:.0f} us, publish {paced[1]:.0f} us (wall medians)')


# ====================================================================== main ================

def bench_blend(table, quick):
    """Figure 8: the demo's pick-and-place queued as one program, without and with
    a 10 mm blend radius: cycle time of the motions (simulated seconds in which a motion runs;
    a planning delay while the queue fills does not count) and wall clock, real time."""
    import rclpy
    from rclpy.executors import MultiThreadedExecutor
    from rclpy.parameter import Parameter

    from act_interface.ros.client import ActClient
    from act_interface.ros.node import ActNode
    from act_interface.tools import demo
    lay = demo.LAYOUTS['default']
    runs = 1 if quick else 3
    print(f'\n8. blending: the demo pick-and-place queued (6-axis, cell with table and part), '
          f'blend radius 0 and 10 mm, {runs} fresh node(s) each, one cycle per node')
    out = {}
    for radius in (0.0, 10.0):
        busy_s, wall_s, blends = [], [], 0
        for k in range(runs):
            ctx = rclpy.Context()
            rclpy.init(context=ctx)
            node = ActNode(context=ctx, namespace=f'/bl{int(radius)}{k}', parameter_overrides=[
                Parameter('robot', value='articulated_6axis'),
                Parameter('objects', value=lay['objects']),
                Parameter('blend_radius_mm', value=radius)])
            ex = MultiThreadedExecutor(num_threads=12, context=ctx)
            ex.add_node(node)
            th = threading.Thread(target=ex.spin, daemon=True)
            th.start()
            client = ActClient(f'/bl{int(radius)}{k}', node_name='bench_blend', context=ctx)
            try:
                client.wait_for_node(timeout=30.0)
                busy = [0.0]
                step = node.core.executor.step

                def counting(dt, step=step, busy=busy):
                    sp = step(dt)
                    if sp.active_id is not None or sp.finished:
                        busy[0] += dt
                    return sp
                node.core.executor.step = counting
                t0 = time.monotonic()
                res = demo.pick_and_place_cycle(client, lay, 1, clock=lambda busy=busy: busy[0])
                wall_s.append(time.monotonic() - t0)
                busy_s.append(res['median_s'])
                blends += node.core.executor.blends_started
                if not res['ok']:
                    print(f'    radius {radius:g}: {res["failures"]}')
            finally:
                client.close()
                ex.shutdown()
                node.destroy_node()
                rclpy.try_shutdown(context=ctx)
                th.join(timeout=5.0)
        out[radius] = (float(np.median(busy_s)), float(np.median(wall_s)), blends)
    b0, b10 = out[0.0], out[10.0]
    table.add('blend', 'pick-and-place cycle, blend 10 mm (motion time)', b10[0], 's', b0[0],
              'blend 0 mm', note=f'{b10[2]} blends in {runs} cycle(s); saved '
                                 f'{b0[0] - b10[0]:.3f} s per cycle')
    table.add('blend', 'pick-and-place cycle, blend 10 mm (wall clock incl. setup)', b10[1], 's',
              b0[1], 'blend 0 mm', note='one call per motion, real time, goHome first')


SECTIONS = {'cycle': bench_cycle, 'latency': bench_latency, 'accept': bench_accept,
            'loop': bench_loop,
            'accuracy': bench_accuracy, 'scale': bench_scale, 'blend': bench_blend}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--quick', action='store_true', help='fewer samples (about a minute)')
    ap.add_argument('--sections', default=','.join(SECTIONS))
    ap.add_argument('--json', default='', help='write the rows to this file')
    # internal modes
    ap.add_argument('--serve-node', default='')
    ap.add_argument('--serve-trigger', default='')
    ap.add_argument('--bare-loop', type=float, default=0.0)
    ap.add_argument('--load', default='')
    ap.add_argument('--core-loop', action='store_true')
    ap.add_argument('--robot', default='articulated_6axis')
    ap.add_argument('--cycle-ms', type=int, default=0)
    ap.add_argument('--threads', type=int, default=24)
    ap.add_argument('--rate', type=float, default=200.0)
    ap.add_argument('--seconds', type=float, default=5.0)
    ap.add_argument('--max-seconds', type=float, default=600.0)
    ap.add_argument('--switch-interval', type=float, default=0.0)
    ap.add_argument('--match-entities', default='', choices=('', 'all'))
    ap.add_argument('--executor', default='')
    ap.add_argument('--stats', default='')
    a = ap.parse_args(argv)
    if a.serve_node:
        return serve_node(a)
    if a.serve_trigger:
        return serve_trigger(a)
    if a.bare_loop:
        return bare_loop(a)
    if a.load:
        return load_client(a)
    if a.core_loop:
        return core_loop(a)

    dom = ros_env.configure(claim_domain=True, force_loopback=True)
    import rclpy
    rclpy.init()
    table = Table()
    print(f'bench_node: ROS_DOMAIN_ID={dom} (loopback), {"quick" if a.quick else "full"} run')
    t_start = time.monotonic()
    failed = []
    try:
        for sec in a.sections.split(','):
            t = time.monotonic()
            try:
                SECTIONS[sec](table, a.quick)
            except Exception as exc:  # noqa: BLE001 - report it, run the other sections
                import traceback
                traceback.print_exc()
                failed.append(sec)
                table.add(sec, f'{sec}: section failed', f'{type(exc).__name__}: {exc}'[:120])
            print(f'   ({sec}: {time.monotonic() - t:.0f} s)')
    finally:
        rclpy.try_shutdown()
    print(f'bench_node: {time.monotonic() - t_start:.0f} s')
    if a.json:
        with open(a.json, 'w') as f:
            json.dump(table.rows, f, default=float)
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
