"""FollowJointTrajectory on the 6-axis arm: goal acceptance latency and tracking error.

Run as a script (``python test/benchmarks/bench_trajectory.py [--goals N] [--trajectories M]``).

1. **Acceptance latency** over ROS (node and client in this process, DDS on loopback): from
   ``send_goal_async`` to the trajectory queued in the core (goal response, the goal's checks,
   interpolation, the limit and box checks, queueing), for MoveIt-like 50-point trajectories
   (velocities and accelerations), each cancelled once queued.  Baseline in the same run: a
   ``movePTPJointAbs`` action goal measured the same way (send -> queued).  Also the core's
   ``follow_joint_trajectory`` alone (CPU time).
2. **Tracking error** without ROS (the core and the simulation stepped here): per command
   cycle while the reference plays, the largest joint error of the measured joints against the
   interpolated reference (what the node commands), and against the time parameterisation
   the points were sampled from (interpolation error included); p50 / p99 / max over ``M``
   trajectories, and the final error.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / 'test'))

from act_interface.ros import env as ros_env  # noqa: E402

ros_env.configure(claim_domain=True, force_loopback=True)

from trajectory_helpers import collision_free, goal_dict  # noqa: E402

ROBOT = 'articulated_6axis'


def _pct(values, p):
    return float(np.percentile(np.asarray(values, dtype=float), p))


def _instrument(core):
    """Record when the core has queued a trajectory / an ACT motion (perf_counter)."""
    stamps = {'traj': [], 'act': []}
    follow, call = core.trajectories.follow, core.call

    def timed_follow(goal, source='goal'):
        run = follow(goal, source)
        stamps['traj'].append((time.perf_counter(), run))
        return run

    def timed_call(idl, **kw):
        out = call(idl, **kw)
        if idl == 'movePTPJointAbs':
            stamps['act'].append(time.perf_counter())
        return out
    core.trajectories.follow, core.call = timed_follow, timed_call
    return stamps


def acceptance(goals: int) -> dict:
    """Send -> queued over ROS, FollowJointTrajectory and the movePTPJointAbs baseline."""
    from control_msgs.action import FollowJointTrajectory
    from ros_helpers import NodeUnderTest

    from act_interface.ros.actions import ReliableActionClient
    from act_interface.tools.trajectory_cmd import goal_message, result_of, send_goal
    n = NodeUnderTest(ROBOT, '/bench_fjt', time_scale=4.0)
    try:
        n.reset()
        core = n.node.core
        fjt = ReliableActionClient(n.client.node, FollowJointTrajectory,
                                   '/bench_fjt/follow_joint_trajectory')
        assert fjt.wait_for_server(timeout_sec=20.0)
        stamps = _instrument(core)
        lat, resp = [], []
        for k in range(goals + 1):          # the first one warms up
            tr = collision_free(n.cfg, core.executor.end_state().q, 100 * k)
            goal = goal_message(goal_dict(tr, n.cfg.joint_names))
            t0 = time.perf_counter()
            gh = send_goal(fjt, goal)         # polls every 2 ms: the response time is coarse
            t_resp = time.perf_counter()
            while len(stamps['traj']) <= k:
                time.sleep(0.0002)
            t_q, run = stamps['traj'][k]
            assert run.accepted, run.error_string
            if k:
                lat.append((t_q - t0) * 1e3)
                resp.append((t_resp - t0) * 1e3)
            gh.cancel_goal_async()
            result_of(gh, 30.0)
            n.wait_idle()
        base = []
        for k in range(goals + 1):
            target = [10.0 * (k % 2), 0, 0, 0, 90, 0]
            t0 = time.perf_counter()
            gh = n.client.send_motion('movePTPJointAbs', joint_points=target)
            while len(stamps['act']) <= k:
                time.sleep(0.0002)
            if k:
                base.append((stamps['act'][k] - t0) * 1e3)
            n.client.result(gh, 30.0)
        return {'lat': lat, 'resp': resp, 'base': base}
    finally:
        n.close()


def core_alone(repeat: int) -> list[float]:
    """CPU ms of ActCore.follow_joint_trajectory (check + plan + queue), 50 points."""
    from act_interface.core import ActCore
    from act_interface.robot import load_config
    from act_interface.sim import Simulation
    cfg = load_config(ROBOT)
    sim = Simulation(cfg)
    core = ActCore(cfg, sim)
    core.step()
    core.call('servoON')
    core.step()
    tr = collision_free(cfg, core.executor.end_state().q, 0)
    goal = tr.goal(cfg.joint_names)
    out = []
    for _ in range(repeat + 1):
        c0 = time.thread_time()
        run = core.follow_joint_trajectory(goal)
        out.append((time.thread_time() - c0) * 1e3)
        assert run.accepted, run.error_string
        core.cancel_motion(run.motion_id)
        for _ in range(3):
            core.step()
    sim.close()
    return out[1:]


def tracking(trajectories: int) -> dict:
    """Measured vs interpolated reference and vs the time parameterisation, per cycle."""
    from act_interface.core import ActCore
    from act_interface.robot import load_config
    from act_interface.sim import Simulation
    cfg = load_config(ROBOT)
    sim = Simulation(cfg)
    core = ActCore(cfg, sim)
    core.step()
    core.call('servoON')
    core.step()
    e_ref, e_par, final = [], [], []
    for k in range(trajectories):
        tr = collision_free(cfg, core.executor.end_state().q, 1000 + 100 * k)
        run = core.follow_joint_trajectory(tr.goal(cfg.joint_names))
        assert run.accepted, run.error_string
        while not run.record.done.is_set():
            snap = core.step()
            if core.executor.active_id != run.motion_id or snap.progress >= 1.0:
                continue
            t = snap.progress * run.reference_s
            e_ref.append(np.max(np.abs(snap.q - run.reference.at_time(t)[0])))
            e_par.append(np.max(np.abs(snap.q - tr.reference(np.array([t]))[0][0])))
        assert run.result()[0] == 0, run.result()
        final.append(float(np.max(np.abs(core.snapshot().q - tr.q[-1]))))
    sim.close()
    return {'ref': e_ref, 'par': e_par, 'final': final, 'n': trajectories}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--goals', type=int, default=10)
    ap.add_argument('--trajectories', type=int, default=5)
    args = ap.parse_args(argv)
    import rclpy  # noqa: F401 - NodeUnderTest inits its own context
    acc = acceptance(args.goals)
    lat, resp, base = acc['lat'], acc['resp'], acc['base']
    print(f'{ROBOT}, MoveIt-like 50-point trajectories (velocities, accelerations)')
    print(f'acceptance send -> queued: median {_pct(lat, 50):.2f} ms p99 {_pct(lat, 99):.2f} '
          f'ms (n={len(lat)}); goal response median {_pct(resp, 50):.2f} ms; movePTPJointAbs '
          f'action median {_pct(base, 50):.2f} ms p99 {_pct(base, 99):.2f} ms; ratio '
          f'{_pct(lat, 50) / _pct(base, 50):.2f}')
    cpu = core_alone(max(args.goals, 10))
    print(f'core follow_joint_trajectory (checks + plan + queue): CPU median {_pct(cpu, 50):.2f}'
          f' ms p99 {_pct(cpu, 99):.2f} ms')
    tr = tracking(args.trajectories)
    for key, what in (('ref', 'interpolated reference'), ('par', 'time parameterisation')):
        e = tr[key]
        print(f'tracking vs {what}: p50 {_pct(e, 50):.3g} rad p99 {_pct(e, 99):.3g} rad max '
              f'{max(e):.3g} rad ({len(e)} cycles, {tr["n"]} trajectories)')
    print(f'final error max {max(tr["final"]):.3g} rad')
    return 0


if __name__ == '__main__':
    sys.exit(main())
