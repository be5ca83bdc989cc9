"""Planning time per motion kind on the 6- and 7-axis arms: PTP, 500 mm linear, 180 deg arc.

Run as a script (``python test/benchmarks/bench_planning.py [--repeat N]``).  Prints median
and p99 of the planning time of each kind, wall-clock and this thread's CPU time (the machine
is shared; the target verdict uses CPU time), the target (PTP < 1 ms, linear and circular
< 5 ms: README's planning targets), and each figure as a ratio
against two baselines measured in the same run: one 1-DoF Ruckig calculation and one
``Kinematics.ik_track`` call.  Also prints the executor's per-cycle CPU cost (``step``), the
time law chosen and the planning-time collision check's cost (the collision world's
1 deg / 2 mm sampling, checked configurations) for each kind, and the planning time with
the check (:func:`with_check`: the swept check against the dense one, same run).  No
assertions: figures only.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys
import time

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[2]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from act_interface import geometry  # noqa: E402
from act_interface.collision import CollisionWorld  # noqa: E402
from act_interface.executor import MotionExecutor  # noqa: E402
from act_interface.kinematics import Kinematics  # noqa: E402
from act_interface.motion import MotionPlanner, MotionSettings  # noqa: E402
from act_interface.motion.collision import CollisionCheck  # noqa: E402
from act_interface.motion.timing import trajectory  # noqa: E402
from act_interface.robot import load_config  # noqa: E402

TARGET_MS = {'ptp': 1.0, 'linear': 5.0, 'circular': 5.0}


def timed(fn, repeat):
    """Median and p99 (ms) of wall-clock time, and the median of this thread's CPU time.

    The machine is shared: wall-clock figures include time other processes took; the CPU
    time of this thread does not (it is what the planning itself costs).
    """
    wall, cpu = [], []
    for _ in range(repeat):
        c0 = time.thread_time()
        t0 = time.perf_counter()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
    a = np.array(wall) * 1e3
    return float(np.median(a)), float(np.percentile(a, 99)), float(np.median(cpu) * 1e3), \
        float(np.percentile(np.array(cpu) * 1e3, 99))


def with_check(plan, world, check, repeat):
    """CPU ms (median, p99) of planning alone, planning + swept check, planning + dense check
    (every sample checked: ``dense=True``), and of the two checks alone: each run plans once
    and checks that motion both ways, so the three figures share the machine's load."""
    plan_ms, swept_ms, dense_ms = [], [], []
    for _ in range(repeat):
        c0 = time.thread_time()
        m = plan()
        c1 = time.thread_time()
        check.first_collision(m)
        c2 = time.thread_time()
        world.check_motion(check.path_of(m), leave_start_contacts=True, dense=True)
        c3 = time.thread_time()
        plan_ms.append((c1 - c0) * 1e3)
        swept_ms.append((c2 - c1) * 1e3)
        dense_ms.append((c3 - c2) * 1e3)
    p, s, d = (np.array(v) for v in (plan_ms, swept_ms, dense_ms))
    stat = lambda a: (float(np.median(a)), float(np.percentile(a, 99)))
    return {'plan': stat(p), 'plan+swept': stat(p + s), 'plan+dense': stat(p + d),
            'swept': stat(s), 'dense': stat(d)}


def scenario(name):
    """Start joints and the three motions' targets for one arm (all reachable)."""
    cfg = load_config(name)
    kin = Kinematics(cfg)
    if name == 'articulated_6axis':
        q0 = np.radians([0.0, 10.0, -20.0, 0.0, 60.0, 0.0])
    else:
        q0 = np.array(cfg.home) + np.radians([10.0, 0.0, 0.0, 15.0, 0.0, -10.0, 20.0])
    T0 = kin.tcp_in_robot(q0)
    # 500 mm line: from y = -250 mm to +250 mm at the start's x, z, turning 30 deg about z
    Ta = T0.copy()
    Ta[1, 3] = -0.25
    qa = kin.ik(Ta, q0).q
    Tl = Ta.copy()
    Tl[1, 3] = 0.25
    Tl[:3, :3] = geometry.rot_z(math.radians(30.0)) @ Ta[:3, :3]
    # 180 deg arc of radius 150 mm in the horizontal plane, via point at 90 deg
    c = Ta[:3, 3] + np.array([0.0, 0.15, 0.0])
    Tv = Ta.copy()
    Tv[:3, 3] = c + np.array([-0.15, 0.0, 0.0])
    Tc = Ta.copy()
    Tc[:3, 3] = c + np.array([0.0, 0.15, 0.0])
    q_ptp = qa + np.radians([40.0] + [-20.0, 25.0, 30.0, -30.0, 45.0, 20.0][:cfg.axis_num - 1])
    return cfg, kin, qa, Tl, Tv, Tc, q_ptp


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--repeat', type=int, default=200)
    args = ap.parse_args()
    print(f'planning benchmark, {args.repeat} runs per figure (ms: median / p99)')
    for name in ('articulated_6axis', 'articulated_7axis'):
        cfg, kin, qa, Tl, Tv, Tc, q_ptp = scenario(name)
        planner = MotionPlanner(kin, cfg)
        s = MotionSettings.from_config(cfg, joint_speed_ratio=0.5, cart_speed_ratio=0.5)
        ruck = timed(lambda: trajectory.plan_position(0.0, 1.0, 1.0, 2.0, 30.0), args.repeat * 5)
        T_probe = kin.tcp_in_robot(qa)
        ikt = timed(lambda kin=kin, T=T_probe, q=qa: kin.ik_track(T, q + 1e-3), args.repeat)
        print(f'\n{name}: baselines (CPU median)  ruckig 1-DoF {ruck[2] * 1e3:.1f} us, '
              f'ik_track {ikt[2] * 1e3:.1f} us')
        plans = {
            'ptp': lambda p=planner, q=qa, g=q_ptp, s=s: p.ptp.plan(q, g, s),
            'linear': lambda p=planner, q=qa, g=Tl, s=s: p.linear.plan(q, g, s),
            'circular': lambda p=planner, q=qa, v=Tv, g=Tc, s=s: p.circular.plan(q, v, g, s),
        }
        print(f'  {"kind":9s} {"wall med":>8s} {"p99":>7s} {"cpu med":>8s} {"p99":>7s} '
              f'{"target":>6s}  {"x ruckig":>8s} {"x ik_track":>10s}  {"samples":>7s} '
              f'{"motion s":>8s} {"step us":>7s} {"law":>9s} {"coll ms":>7s} {"checked":>7s}')
        world = CollisionWorld(cfg)
        check = CollisionCheck(world, planner.joint_limits)
        for kind, fn in plans.items():
            m = fn()
            med, p99, cmed, cp99 = timed(fn, args.repeat)
            ex = MotionExecutor(cfg, q_initial=qa)
            ex.enqueue(m)
            dt = cfg.cmd_cycle_ms / 1000.0
            n = 0
            c0 = time.thread_time()
            while ex.queue_length:
                ex.step(dt)
                n += 1
            step_us = (time.thread_time() - c0) / max(n, 1) * 1e6
            ok = 'ok' if cp99 < TARGET_MS[kind] else ('median ok' if cmed < TARGET_MS[kind]
                                                       else 'MISSED')
            coll = timed(lambda c=check, m=m: c.first_collision(m), max(3, args.repeat // 20))
            checked = len(world.sample(check.path_of(m)))
            print(f'  {kind:9s} {med:8.3f} {p99:7.3f} {cmed:8.3f} {cp99:7.3f} '
                  f'{TARGET_MS[kind]:6.1f}  {cmed / ruck[2]:8.0f} {cmed / ikt[2]:10.1f}  '
                  f'{m.info.get("segments", 0):7d} {m.duration:8.3f} {step_us:7.1f} '
                  f'{m.info.get("time_law", "-"):>9s} {coll[2]:7.2f} {checked:7d}  {ok}')
        print(f'  planning with the collision check, CPU ms median / p99 ({args.repeat} runs, '
              f'each checked both ways):')
        print(f'  {"":9s} {"plan":>13s} {"plan + swept":>13s} {"plan + dense":>13s} '
              f'{"swept check":>13s} {"dense check":>13s} {"dense/swept":>11s}')
        for kind, fn in plans.items():
            r = with_check(fn, world, check, args.repeat)
            cells = ' '.join(f'{f"{a:.2f} / {b:.2f}":>13s}' for a, b in r.values())
            print(f'  with {kind:9s}{cells} {r["plan+dense"][0] / r["plan+swept"][0]:8.1f}x')
        world.close()


if __name__ == '__main__':
    main()
