"""FollowJointTrajectory acceptance and preemption latency, over ROS, as a client of
joint_trajectory_controller sees them.

Run as a script (``python test/benchmarks/bench_trajectory_preempt.py [--goals N]``).  The node
and the client are in this process (DDS on loopback), the arm at ``time_scale`` 1 (a real
arm's time: the replacement's lead is in the arm's time).

1. **Acceptance**: from ``send_goal_async`` to the goal response (accepted) of a MoveIt-like
   50-point trajectory, timed by the future's done callback; baseline in the same run: a
   ``movePTPJointAbs`` action goal's response, measured the same way.
2. **Preemption**: while a trajectory A runs (past 30 % of it), a goal B with its first point
   0.3 s ahead, towards another target: from ``send_goal_async(B)`` to (a) the first control
   cycle commanding B (A's goal aborted, "preempted") and (b) the first cycle whose measured
   joints are more than 1e-4 rad (joint space) off A's path: the arm has left it.  The split:
   B's goal response, then the lead the core plans the takeover at.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import threading
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / 'test'))

from act_interface.ros import env as ros_env  # noqa: E402

ros_env.configure(claim_domain=True, force_loopback=True)

from trajectory_helpers import collision_free, curve_distance, goal_dict  # noqa: E402

ROBOT = 'articulated_6axis'
#: how far off A's path the measured joints must be to have left it (rad, joint space)
LEFT_PATH_RAD = 1e-4


def _pct(values, p):
    return float(np.percentile(np.asarray(values, dtype=float), p))


def _timed_send(client, goal):
    """``(goal handle, s from send to the goal response)``, timed by the done callback."""
    done = threading.Event()
    t0 = time.perf_counter()
    stamp = {}

    def on_done(_f):
        stamp['t'] = time.perf_counter()
        done.set()
    future = client.send_goal_async(goal)
    future.add_done_callback(on_done)
    if not done.wait(30.0):
        raise TimeoutError('no goal response within 30 s')
    return future.result(), stamp['t'] - t0


class Probe:
    """Per control cycle: perf_counter, the active motion, commanded and measured joints."""

    def __init__(self, core):
        self.rows = []
        self._lock = threading.Lock()
        step, on_setpoint = core.step, core.trajectories.on_setpoint
        self._sp = None

        def probed_setpoint(sp):
            self._sp = sp
            on_setpoint(sp)

        def probed_step():
            snap = step()
            sp = self._sp
            with self._lock:
                self.rows.append((time.perf_counter(), None if sp is None else sp.active_id,
                                  None if sp is None else sp.q.copy(), snap.q.copy()))
            return snap
        core.trajectories.on_setpoint = probed_setpoint
        core.step = probed_step

    def since(self, t0):
        with self._lock:
            return [r for r in self.rows if r[0] >= t0]


def run(goals: int) -> dict:
    from control_msgs.action import FollowJointTrajectory
    from ros_helpers import NodeUnderTest, wait_until

    from act_interface.ros.actions import ReliableActionClient
    from act_interface.tools.trajectory_cmd import goal_message, result_of
    n = NodeUnderTest(ROBOT, '/bench_fjt_pre', time_scale=1.0)
    try:
        n.reset()
        core, names = n.node.core, n.cfg.joint_names
        fjt = ReliableActionClient(n.client.node, FollowJointTrajectory,
                                   '/bench_fjt_pre/follow_joint_trajectory')
        assert fjt.wait_for_server(timeout_sec=20.0)
        runs = []
        follow = core.trajectories.follow

        def recorded_follow(goal, source='goal'):
            run = follow(goal, source)
            runs.append(run)
            return run
        core.trajectories.follow = recorded_follow
        probe = Probe(core)
        accept, base, switch, left, response, leads = [], [], [], [], [], []
        for k in range(goals + 1):          # the first one warms up
            tr_a = collision_free(n.cfg, core.executor.end_state().q, 300 + 7 * k, scaling=0.3)
            before = len(runs)
            gh_a, t_acc = _timed_send(fjt, goal_message(goal_dict(tr_a, names)))
            assert gh_a.accepted
            wait_until(lambda b=before: len(runs) > b, 30.0, 'A placed')
            run_a = runs[-1]
            assert run_a.accepted, run_a.error_string
            n.wait_progress(0.3)
            q_now = core.executor.command()[0]
            tr_b = collision_free(n.cfg, q_now, 5000 + 7 * k, scaling=0.3)
            goal_b = goal_message(goal_dict(tr_b, names))
            for p in goal_b.trajectory.points:     # the first point 0.3 s ahead
                t = p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 + 0.3
                p.time_from_start.sec, p.time_from_start.nanosec = int(t), int(t % 1 * 1e9)
            t_send = time.perf_counter()
            gh_b, t_resp = _timed_send(fjt, goal_b)
            assert gh_b.accepted
            wait_until(lambda a=run_a: runs[-1] is not a, 30.0, 'B placed')
            run_b = runs[-1]
            assert run_b.accepted, run_b.error_string
            wait_until(lambda b=run_b: b.started, 30.0, 'B under way')
            res_a = result_of(gh_a, 30.0)
            assert res_a.result.error_code == -1 and 'preempted' in res_a.result.error_string
            n.wait_progress(0.05)
            rows = probe.since(t_send)
            t_switch = next(r[0] for r in rows if r[1] == run_b.motion_id)
            path_a = run_a.reference.states(np.linspace(0.0, run_a.reference_s, 20001))[0]
            t_left = next(r[0] for r in rows if r[1] == run_b.motion_id
                          and curve_distance(path_a, r[3][None, :]) > LEFT_PATH_RAD)
            gh_b.cancel_goal_async()
            result_of(gh_b, 30.0)
            n.wait_idle()
            if k:
                accept.append(t_acc * 1e3)
                response.append(t_resp * 1e3)
                switch.append((t_switch - t_send) * 1e3)
                left.append((t_left - t_send) * 1e3)
                leads.append(core.trajectories.lead_s * 1e3)
        for k in range(goals + 1):
            target = [10.0 * (k % 2), 0, 0, 0, 90, 0]
            t0 = time.perf_counter()
            gh = n.client.send_motion('movePTPJointAbs', joint_points=target)   # accepted
            t1 = time.perf_counter()
            if k:
                base.append((t1 - t0) * 1e3)
            n.client.result(gh, 30.0)
        return {'accept': accept, 'base': base, 'switch': switch, 'left': left,
                'response': response, 'lead': leads}
    finally:
        n.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--goals', type=int, default=20)
    args = ap.parse_args(argv)
    import rclpy  # noqa: F401 - NodeUnderTest inits its own context
    r = run(args.goals)
    print(f'{ROBOT}, time_scale 1, MoveIt-like 50-point trajectories, n={len(r["accept"])}')
    print(f'acceptance send -> goal response: p50 {_pct(r["accept"], 50):.2f} ms p99 '
          f'{_pct(r["accept"], 99):.2f} ms; movePTPJointAbs action send -> goal handle p50 '
          f'{_pct(r["base"], 50):.2f} ms p99 {_pct(r["base"], 99):.2f} ms')
    print(f'preemption send B -> B commanded: p50 {_pct(r["switch"], 50):.2f} ms p99 '
          f'{_pct(r["switch"], 99):.2f} ms; -> measured joints {LEFT_PATH_RAD:g} rad off A\'s '
          f'path: p50 {_pct(r["left"], 50):.2f} ms p99 {_pct(r["left"], 99):.2f} ms; B\'s goal '
          f'response p50 {_pct(r["response"], 50):.2f} ms; takeover lead p50 '
          f'{_pct(r["lead"], 50):.1f} ms')
    return 0


if __name__ == '__main__':
    sys.exit(main())
