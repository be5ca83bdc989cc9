"""Benchmark of the MCAP recorder: write() cost, writer throughput, effect on a 1 kHz loop.

Run: ``python test/benchmarks/bench_recorder.py [--seconds 3]`` (after ``source scripts/env.sh``).
Figures are printed as ratios against baselines measured in the same run:

1. encoding: ``exact_cdr`` vs ``rclpy.serialization.serialize_message`` on the node's
   JointState (7 arm joints + 2 gripper joints, positions, velocities, efforts);
2. caller cost: ``BagRecorder.write()`` vs appending a tuple to a deque (the floor of any
   hand-off to another thread);
3. writer throughput: messages/s the writer thread sustains (zstd, lz4), as a multiple of the
   1 kHz the node needs;
4. control loop: a 1 kHz deadline loop (the node's control thread stand-in, doing some numpy
   work per cycle) without recorder (baseline) and with the recorder taking joint_states every
   cycle, tcp_pose at 100 Hz and status at 10 Hz: lateness percentiles and CPU time.
"""

from __future__ import annotations

import argparse
import collections
import os
import pathlib
import sys
import tempfile
import time

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from act_interface.ros import env as ros_env  # noqa: E402

ros_env.configure(force_loopback=True)

import numpy as np  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from act_interface.recording import BagRecorder, exact_cdr  # noqa: E402
from act_interface_msgs.msg import Status  # noqa: E402

JOINTS = [f'arm_joint_{i}' for i in range(1, 8)] + ['gripper_finger_left', 'gripper_finger_right']


def joint_state(i: int) -> JointState:
    m = JointState()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(1_765_000_000_000_000_000 + i * 10**6,
                                                        10**9)
    m.name = JOINTS
    m.position = [0.1 * k + 1e-3 * i for k in range(9)]
    m.velocity = [0.01 * k for k in range(9)]
    m.effort = [0.5 * k for k in range(9)]
    return m


def per_call_us(fn, n):
    t = time.perf_counter()
    for i in range(n):
        fn(i)
    return (time.perf_counter() - t) / n * 1e6


def bench_encoding(n=20000):
    msg = joint_state(0)
    base = per_call_us(lambda i: serialize_message(msg), n)
    ours = per_call_us(lambda i: exact_cdr(msg), n)
    print('1. encoding one JointState (9 joints)')
    print(f'   rclpy serialize_message   {base:7.2f} us  (baseline)')
    print(f'   exact_cdr                 {ours:7.2f} us  = {ours / base:.2f} x baseline')


def bench_write_cost(tmp, n=20000):
    msgs = [joint_state(i) for i in range(n)]
    q = collections.deque()
    base = per_call_us(lambda i: q.append(('/arm/joint_states', msgs[i], i, i)), n)
    rec = BagRecorder(os.path.join(tmp, 'cost.mcap'), max_queue=n + 1)
    rec.add_topic('/arm/joint_states', JointState, 'sensor')
    # time each call individually too, for the tail
    samples = []
    t_all = time.perf_counter()
    for i in range(n):
        t = time.perf_counter_ns()
        rec.write('/arm/joint_states', msgs[i], 1_765_000_000_000_000_000 + i)
        samples.append(time.perf_counter_ns() - t)
    mean = (time.perf_counter() - t_all) / n * 1e6
    rec.close()
    s = np.array(samples) / 1e3
    print('2. cost of write() seen by the caller (writer thread running meanwhile)')
    print(f'   deque.append(tuple)       {base:7.2f} us  (baseline)')
    print(f'   BagRecorder.write         {mean:7.2f} us  = {mean / base:.2f} x baseline; '
          f'p50 {np.percentile(s, 50):.2f} us, p99 {np.percentile(s, 99):.2f} us, '
          f'max {s.max():.1f} us')


def bench_throughput(tmp, n=60000):
    msgs = [joint_state(i) for i in range(2000)]
    print('3. writer throughput, JointState (9 joints), all queued at once')
    for comp in ('zstd', 'lz4', 'none'):
        path = os.path.join(tmp, f'tp_{comp}.mcap')
        rec = BagRecorder(path, compression=comp, max_queue=n + 1)
        rec.add_topic('/arm/joint_states', JointState, 'sensor')
        t = time.perf_counter()
        for i in range(n):
            rec.write('/arm/joint_states', msgs[i % 2000], 1_765_000_000_000_000_000 + i * 10**6)
        stats = rec.close()
        dt = time.perf_counter() - t
        rate = stats.written / dt
        size = os.path.getsize(path)
        raw = n * len(exact_cdr(msgs[0]))
        print(f'   {comp:5s}: {rate:9.0f} msg/s = {rate / 1000:6.1f} x the 1 kHz needed; '
              f'file {size / n:6.1f} B/msg (CDR {raw / n:.0f} B/msg, ratio {raw / size:.1f}), '
              f'{stats.chunks} chunks, dropped {stats.dropped}')


def control_loop(seconds, rec=None, work_n=64):
    """A 1 kHz deadline loop; returns lateness and cycle-body durations (us), CPU seconds."""
    period = 1e-3
    n = int(seconds / period)
    late = np.empty(n)
    body = np.empty(n)
    a = np.random.default_rng(0).normal(size=(work_n, work_n))
    cpu0 = time.process_time()
    t0 = time.monotonic()
    for i in range(n):
        due = t0 + i * period
        while True:
            wait = due - time.monotonic()
            if wait <= 0:
                break
            time.sleep(wait if wait > 2e-4 else 0)
        t_start = time.monotonic()
        late[i] = (t_start - due) * 1e6
        np.dot(a, a)                     # the loop's own work (a small kinematics-sized job)
        # the node builds these messages anyway (to publish them): in both configurations
        t_ns = time.time_ns()
        js = joint_state(i)
        pose = PoseStamped() if i % 10 == 0 else None
        st = Status(joint_pos=[0.0] * 7, units='mm_deg') if i % 100 == 0 else None
        if rec is not None:
            rec.write('/arm/joint_states', js, t_ns)
            if pose is not None:
                rec.write('/arm/tcp_pose', pose, t_ns)
            if st is not None:
                rec.write('/arm/status', st, t_ns)
        body[i] = (time.monotonic() - t_start) * 1e6
    cpu = time.process_time() - cpu0
    return late, body, cpu


def bench_loop(tmp, seconds, rounds=4):
    print(f'4. 1 kHz control loop, {seconds:.0f} s per configuration in {rounds} interleaved '
          f'rounds (lateness of each cycle behind its deadline; the machine is shared, so '
          f'compare within a run)')
    configs = (('no recorder', None), ('recorder zstd', 'zstd'), ('recorder lz4', 'lz4'))
    results = {label: ([], [], 0.0, []) for label, _ in configs}
    for r in range(rounds):
        for label, comp in configs:
            rec = None
            if comp is not None:
                rec = BagRecorder(os.path.join(tmp, f'loop_{comp}_{r}.mcap'), compression=comp)
                rec.add_topic('/arm/joint_states', JointState, 'sensor')
                rec.add_topic('/arm/tcp_pose', PoseStamped)
                rec.add_topic('/arm/status', Status)
            late, body, cpu = control_loop(seconds / rounds, rec)
            lates, bodies, cpus, stats = results[label]
            lates.append(late)
            bodies.append(body)
            if rec is not None:
                stats.append(rec.close())
            results[label] = (lates, bodies, cpus + cpu, stats)
    base_late = np.concatenate(results['no recorder'][0])
    base_body = np.concatenate(results['no recorder'][1])
    base_cpu = results['no recorder'][2]
    b50, b99 = np.percentile(base_late, 50), np.percentile(base_late, 99)
    c50, c99 = np.percentile(base_body, 50), np.percentile(base_body, 99)
    for label, (lates, bodies, cpu, stats) in results.items():
        late = np.concatenate(lates)
        bd = np.concatenate(bodies)
        print(f'   {label:14s} cycle body (work + messages + write) p50 '
              f'{np.percentile(bd, 50):5.0f} us ({np.percentile(bd, 50) / c50:4.2f} x)  p99 '
              f'{np.percentile(bd, 99):5.0f} us ({np.percentile(bd, 99) / c99:4.2f} x)  max '
              f'{bd.max():6.0f} us')
        p50, p99, mx = np.percentile(late, 50), np.percentile(late, 99), late.max()
        missed = int(np.sum(late > 1000))
        extra = '' if not stats else (
            f'; {sum(s.written for s in stats)} msgs written, '
            f'{sum(s.dropped for s in stats)} dropped, queue max '
            f'{max(s.max_queued for s in stats)}')
        print(f'   {"":14s} lateness p50 {p50:6.0f} us ({p50 / b50:4.2f} x)  p99 {p99:6.0f} us '
              f'({p99 / b99:4.2f} x)  max {mx:6.0f} us  cycles >1 ms late '
              f'{missed / len(late) * 100:5.2f} %  CPU {cpu / seconds * 100:5.1f} % '
              f'({cpu / base_cpu:4.2f} x){extra}')


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seconds', type=float, default=8.0,
                    help='loop time per configuration (split into rounds)')
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        bench_encoding()
        bench_write_cost(tmp)
        bench_throughput(tmp)
        bench_loop(tmp, args.seconds)


if __name__ == '__main__':
    main()
