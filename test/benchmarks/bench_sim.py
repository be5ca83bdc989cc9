"""Cost of one control cycle of the simulation, and its tracking accuracy, per robot config.

Run as a script (``python test/benchmarks/bench_sim.py [--cycles N]``).  For each of the seven
configs it drives a full-speed minimum-jerk move (out to half-way to the soft limits and back)
and prints:

- ``cycle``: median and p99 wall time of ``command + step + feedback`` (what the node calls
  every command cycle), and with ``collisions()`` added;
- the same as ratios against a baseline measured in the same run: a bare PyBullet loop on
  the same URDF (``setJointMotorControlArray + stepSimulation + getJointStates`` with
  PyBullet's default solver settings), and against the command cycle itself (the fraction of
  real time the simulation needs) and against 1 ms (a 1 kHz cycle);
- the tracking error during the move and the error at standstill 0.3 s after it (deg | mm).

Finally: all seven arms stepped in one loop (one process, seven physics clients).
No assertions: figures only.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys
import time

import numpy as np
import pybullet as pb

REPO = pathlib.Path(__file__).resolve().parents[2]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from act_interface.robot import available_configs, load_config  # noqa: E402
from act_interface.sim import Simulation  # noqa: E402


def min_jerk(q0, q1, T, dt):
    n = max(1, int(math.ceil(T / dt)))
    for k in range(1, n + 1):
        u = min(k * dt / T, 1.0)
        h = 10 * u**3 - 15 * u**4 + 6 * u**5
        hd = (30 * u**2 - 60 * u**3 + 30 * u**4) / T
        yield q0 + (q1 - q0) * h, (q1 - q0) * hd


def setpoints(cfg, dt, cycles):
    """Full-speed moves home -> half-way to the soft limits -> home, repeated to ``cycles``."""
    lim = cfg.joint_soft_limits
    q0 = np.asarray(cfg.home, float)
    up, down = lim[:, 1] - q0, q0 - lim[:, 0]
    q1 = q0 + np.where(up > down, 0.5 * up, -0.5 * down)
    d = np.abs(q1 - q0)
    T = max(np.max(1.875 * d / cfg.max_speeds), np.max(np.sqrt(5.774 * d / cfg.max_accels)))
    out = []
    while len(out) < cycles:
        out += list(min_jerk(q0, q1, T, dt)) + [(q1, np.zeros_like(q1))] * int(0.3 / dt)
        out += list(min_jerk(q1, q0, T, dt)) + [(q0, np.zeros_like(q0))] * int(0.3 / dt)
    return out[:cycles], q1, T


def bare_loop(cfg, sp):
    """Baseline: the same URDF and command stream in a bare PyBullet client."""
    pc = pb.connect(pb.DIRECT)
    try:
        pb.setGravity(0, 0, -9.81, physicsClientId=pc)
        pb.setTimeStep(cfg.cmd_cycle_ms / 1000.0, physicsClientId=pc)
        r = pb.loadURDF(str(cfg.urdf_path), useFixedBase=True,
                        flags=pb.URDF_USE_SELF_COLLISION, physicsClientId=pc)
        names = {pb.getJointInfo(r, j, physicsClientId=pc)[1].decode(): j
                 for j in range(pb.getNumJoints(r, physicsClientId=pc))}
        idx = [names[j.name] for j in cfg.joints]
        for j, v in zip(idx, cfg.home):
            pb.resetJointState(r, j, float(v), physicsClientId=pc)
        forces = [j.max_effort for j in cfg.joints]
        times = []
        for q, qd in sp:
            t0 = time.perf_counter()
            pb.setJointMotorControlArray(r, idx, pb.POSITION_CONTROL, targetPositions=q.tolist(),
                                         targetVelocities=qd.tolist(), forces=forces,
                                         physicsClientId=pc)
            pb.stepSimulation(physicsClientId=pc)
            pb.getJointStates(r, idx, physicsClientId=pc)
            times.append(time.perf_counter() - t0)
        return np.array(times)
    finally:
        pb.disconnect(physicsClientId=pc)


def sim_loop(cfg, sp, q_far, with_collisions):
    sim = Simulation(cfg)
    try:
        sim.set_servo(True)
        times, err, err_stand = [], [], None
        for k, (q, qd) in enumerate(sp):
            t0 = time.perf_counter()
            sim.command(q, qd)
            sim.step()
            fb = sim.feedback()
            if with_collisions:
                sim.collisions()
            times.append(time.perf_counter() - t0)
            e = np.abs(fb.q - q)
            if np.any(qd != 0):
                err.append(e)
            elif np.array_equal(q, q_far) and err_stand is None and k + 1 < len(sp) \
                    and np.array_equal(sp[k + 1][0], q_far) is False:
                err_stand = e   # last cycle of the standstill at the far pose
        return np.array(times), np.max(err, axis=0), err_stand
    finally:
        sim.close()


def executor_tracking(cfgs):
    """The real command stream: the planner's jerk-limited PTP at 100 % speed, stepped by
    the executor, out and back; tracking error and cycle cost with the executor included."""
    try:
        from act_interface.executor import MotionExecutor
        from act_interface.kinematics import Kinematics
        from act_interface.motion import MotionPlanner, MotionSettings
    except ImportError as exc:  # the motion core is another module; report, do not fail
        print(f'executor tracking skipped: {exc}')
        return
    print('planner PTP at 100 % speed through the executor (home -> half-way -> home):')
    for cfg in cfgs:
        dt = cfg.cmd_cycle_ms / 1000.0
        planner = MotionPlanner(Kinematics(cfg), cfg)
        settings = MotionSettings.from_config(cfg, joint_speed_ratio=1.0, cart_speed_ratio=1.0)
        ex = MotionExecutor(cfg, cfg.queue_depth)
        g = cfg.gripper.open if cfg.gripper else None
        ex.reset(cfg.home, g)
        lim = cfg.joint_soft_limits
        q0 = np.asarray(cfg.home, float)
        up, down = lim[:, 1] - q0, q0 - lim[:, 0]
        q1 = q0 + np.where(up > down, 0.5 * up, -0.5 * down)
        ex.enqueue(planner.ptp.plan(q0, q1, settings))
        ex.enqueue(planner.ptp.plan(q1, q0, settings))
        sim = Simulation(cfg)
        try:
            sim.set_servo(True)
            err, times, saturated = [], [], 0
            while ex.moving or not err:
                t0 = time.perf_counter()
                sp = ex.step(dt)
                sim.command(sp.q, sp.qd, sp.gripper)
                sim.step()
                fb = sim.feedback()
                sim.collisions()
                times.append(time.perf_counter() - t0)
                err.append(np.abs(fb.q - sp.q))
                saturated += int(fb.saturated.any())
            scale = np.array([180 / math.pi if j.kind == 'revolute' else 1000.0
                              for j in cfg.joints])
            m, p = stats(np.array(times))
            print(f'  {cfg.name:18s} {len(err) * dt:5.2f} s of motion, tracking max '
                  f'{np.max(np.array(err) * scale):.4f} (deg|mm), saturated cycles {saturated}, '
                  f'executor+sim {m:.0f}/{p:.0f} us median/p99')
        finally:
            sim.close()


def holding_a_part(cfgs):
    """Cycle cost and arm error while the closed gripper holds a free 50 g part at home
    (contacts every step: the solver runs its capped contact iterations)."""
    print('holding a free 50 g part at home (contacts in every step):')
    for cfg in cfgs:
        g = cfg.gripper
        sim = Simulation(cfg)
        try:
            sim.set_servo(True)
            a, b = (sim.link_aabb(link) for link in sim.finger_links[:2])
            centre = (a[0] + a[1] + b[0] + b[1]) / 4
            # the jaws' gap direction is the line between the two finger boxes
            d = (b[0] + b[1]) / 2 - (a[0] + a[1]) / 2
            axis = int(np.argmax(np.abs(d)))
            size = [0.008] * 3
            size[axis] = 0.6 * sim.finger_gap()
            sim.add_box(size, centre, mass_kg=0.05, name='part')
            q = np.asarray(cfg.home, float)
            for _ in range(int(0.3 / sim.dt)):
                sim.command(q, None, g.closed)
                sim.step()
            times, err = [], 0.0
            for _ in range(int(1.0 / sim.dt)):
                t0 = time.perf_counter()
                sim.command(q, None, g.closed)
                sim.step()
                fb = sim.feedback()
                sim.collisions()
                times.append(time.perf_counter() - t0)
                err = max(err, float(np.max(np.abs(fb.q - q))))
            scale = 180 / math.pi if cfg.joints[0].kind == 'revolute' else 1000.0
            m, p = stats(np.array(times))
            print(f'  {cfg.name:18s} held {fb.gripper_blocked}, part z '
                  f'{sim.box_in_world("part")[2, 3] * 1000:6.1f} mm, arm error max '
                  f'{err * scale:.1e} (deg|mm), {m:.0f}/{p:.0f} us median/p99')
        finally:
            sim.close()


def stats(a):
    return float(np.median(a) * 1e6), float(np.percentile(a, 99) * 1e6)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--cycles', type=int, default=1500)
    args = ap.parse_args()
    print(f'pybullet {pb.getAPIVersion()}, {args.cycles} cycles per config; times in us')
    print(f'{"config":18s} {"cycle":>5s} {"bare":>13s} {"sim":>13s} {"sim+coll":>13s} '
          f'{"sim/bare":>8s} {"/cycle":>7s} {"/1ms":>6s}   tracking max | standstill (deg|mm)')
    cfgs = [load_config(n) for n in available_configs()]
    for cfg in cfgs:
        dt = cfg.cmd_cycle_ms / 1000.0
        sp, q_far, _ = setpoints(cfg, dt, args.cycles)
        bare = bare_loop(cfg, sp)
        t_sim, track, stand = sim_loop(cfg, sp, q_far, with_collisions=False)
        t_coll, _, _ = sim_loop(cfg, sp, q_far, with_collisions=True)
        b, s, c = stats(bare), stats(t_sim), stats(t_coll)
        scale = np.array([180 / math.pi if j.kind == 'revolute' else 1000.0 for j in cfg.joints])
        stand_s = 'n/a' if stand is None else f'{np.max(stand * scale):.1e}'
        print(f'{cfg.name:18s} {cfg.cmd_cycle_ms:3d}ms {b[0]:6.0f}/{b[1]:6.0f} '
              f'{s[0]:6.0f}/{s[1]:6.0f} {c[0]:6.0f}/{c[1]:6.0f} {c[0] / b[0]:8.2f} '
              f'{c[0] * 1e-6 / dt:7.3f} {c[0] / 1000:6.3f}   '
              f'{np.max(track * scale):.4f} | {stand_s}')
    executor_tracking(cfgs)
    holding_a_part(cfgs)
    # Seven arms in one process, each with its own client, stepped in one loop.
    sims = [Simulation(cfg) for cfg in cfgs]
    try:
        streams = [setpoints(cfg, cfg.cmd_cycle_ms / 1000.0, 500)[0] for cfg in cfgs]
        for s in sims:
            s.set_servo(True)
        t = []
        for k in range(500):
            t0 = time.perf_counter()
            for s, sp in zip(sims, streams):
                s.command(*sp[k])
                s.step()
                s.feedback()
                s.collisions()
            t.append(time.perf_counter() - t0)
        m, p = stats(np.array(t))
        print(f'all seven arms, one loop: {m:.0f} us median, {p:.0f} us p99 per cycle '
              f'({m / 1000:.3f} of a 1 ms cycle)')
    finally:
        for s in sims:
            s.close()


if __name__ == '__main__':
    main()
