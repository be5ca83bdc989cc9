"""The ros2_control backend against the simulation backend, same run, same moves.

Run as a script (``python test/benchmarks/bench_backend.py [--time-scale S] [--repeat N]``).

Three arms do the same program on the 6-axis config: the simulation backend (the baseline),
and the ros2_control backend in ``stream`` and in ``goal`` mode, each against a stand-in
robot (``test/standin.py``: the project's own node in another process, over DDS on loopback).
The ACT node runs in this process (its control loop is hooked to record, every cycle, the
command and the feedback); the *measured* arm is read from the arm's own joint_states (the
stand-in's, or the simulation node's) with the config's kinematics.  Per arm:

- **end pose error**: the control point at the end of a PTP, a linear and a circular move
  against its target (mm), read by getFeedbackPosCartesian once the action has answered;
- **line deviation**: the largest distance of the measured control point from the line during
  linear moves, and during a linear move paused at 40 % and resumed (mm);
- **command-to-feedback latency**: for each cycle of the moves, how many cycles before the
  feedback the command it matches was issued (the nearest command of the last 50 cycles),
  p50 / p99; the simulation backend's is 0 by construction (it measures the cycle's command).

Both nodes run at ``--time-scale`` (1.0: the real-time figures; the latency is in cycles).
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import tempfile
import threading
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / 'test'))

from act_interface.ros import env as ros_env  # noqa: E402

ros_env.configure(claim_domain=True, force_loopback=True)

ROBOT = 'articulated_6axis'
START = [0.0, 20.0, 30.0, 0.0, 40.0, 0.0]
LATENCY_SEARCH = 50          # cycles searched back for the command a feedback matches


class Recorder:
    """The measured control point from an arm's joint_states, and the core's per-cycle
    command / feedback (a hook on ``core.step``)."""

    def __init__(self, n, joint_states_topic: str):
        from sensor_msgs.msg import JointState
        self.kin = n.node.core.kin
        self.names = list(n.cfg.joint_names)
        self.lock = threading.Lock()
        self.points = []            # measured control point (mm), while recording
        self.cycles = []            # (commanded q, measured q) per cycle, while recording
        self.on = False
        n.client.node.create_subscription(JointState, joint_states_topic, self._js, 200)
        core = n.node.core
        step = core.step

        def hooked():
            snap = step()
            if self.on:
                with self.lock:
                    self.cycles.append((core.executor.command()[0], snap.q.copy()))
            return snap
        core.step = hooked

    def _js(self, msg) -> None:
        if not self.on:
            return
        idx = {name: i for i, name in enumerate(msg.name)}
        q = np.array([msg.position[idx[name]] for name in self.names])
        with self.lock:
            self.points.append(self.kin.tcp_in_robot(q)[:3, 3] * 1000.0)

    def start(self) -> None:
        with self.lock:
            self.points, self.cycles = [], []
        self.on = True

    def stop(self) -> tuple[np.ndarray, list]:
        self.on = False
        with self.lock:
            return np.array(self.points), list(self.cycles)


def _line_deviation(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    d = (b - a) / np.linalg.norm(b - a)
    rel = points - a
    off = rel - np.outer(rel @ d, d)
    return float(np.max(np.linalg.norm(off, axis=1))) if len(points) else float('nan')


def _latencies(cycles: list) -> list[int]:
    """Per cycle in motion: cycles back to the command the feedback matches."""
    cmd = np.array([c for c, _ in cycles])
    meas = np.array([m for _, m in cycles])
    out = []
    for k in range(LATENCY_SEARCH, len(cycles)):
        if np.max(np.abs(cmd[k] - cmd[k - 1])) < 1e-5:   # at rest: nothing to match
            continue
        back = cmd[k - LATENCY_SEARCH:k + 1][::-1]
        out.append(int(np.argmin(np.max(np.abs(back - meas[k]), axis=1))))
    return out


def _carpos(xyz_mm, R):
    """A CarPosWithElbow at a position (mm) with a rotation matrix."""
    from act_interface_msgs.msg import CarPosWithElbow, HgMatrix
    m = np.hstack([R, np.asarray(xyz_mm, dtype=float).reshape(3, 1)])
    return CarPosWithElbow(car_pos=HgMatrix(data=[float(v) for v in m.reshape(12)]))


def _pose(n):
    from act_interface.ros.client import pose_of
    return pose_of(n.ok('getFeedbackPosCartesian').pos)


def _target_error(n, xyz_mm) -> float:
    return float(np.linalg.norm(_pose(n)[0] - np.asarray(xyz_mm)))


def program(n, rec: Recorder, repeat: int) -> dict:
    """The same moves on one arm; its figures."""
    from ros_helpers import WAIT_S

    out = {'ptp': [], 'linear': [], 'circular': [], 'line': [], 'pause': [], 'lat': []}
    # (a pause that fails ends the repeats: its reason is the figure)
    for _ in range(repeat):
        res = n.client.move('movePTPJointAbs', joint_points=START, timeout=2 * WAIT_S)
        assert res.return_id.id == 0, res.return_id.comment
        p0, R0 = _pose(n)
        rec.start()
        target = [20.0, 10.0, 40.0, 10.0, 50.0, -20.0]
        res = n.client.move('movePTPJointAbs', joint_points=target, timeout=2 * WAIT_S)
        assert res.return_id.id == 0, res.return_id.comment
        want = n.node.core.kin.tcp_in_robot(np.radians(target))[:3, 3] * 1000.0
        out['ptp'].append(_target_error(n, want))
        out['lat'] += _latencies(rec.stop()[1])
        res = n.client.move('movePTPJointAbs', joint_points=START, timeout=2 * WAIT_S)
        a = _pose(n)[0]
        b = a + np.array([0.0, 200.0, -80.0])
        rec.start()
        res = n.client.move('moveLinearCartesianAbs',
                            car_point=_carpos(b, R0), timeout=2 * WAIT_S)
        assert res.return_id.id == 0, res.return_id.comment
        out['linear'].append(_target_error(n, b))
        points, cycles = rec.stop()
        out['line'].append(_line_deviation(points, a, b))
        out['lat'] += _latencies(cycles)
        # a circle back: through a via point to the start of the line
        rec.start()
        via = (a + b) / 2 + np.array([0.0, 0.0, 60.0])
        res = n.client.move('moveCircularCartesianAbs', car_point_r=_carpos(via, R0),
                            car_point_t=_carpos(a, R0), timeout=2 * WAIT_S)
        assert res.return_id.id == 0, res.return_id.comment
        out['circular'].append(_target_error(n, a))
        out['lat'] += _latencies(rec.stop()[1])
        # the line again, paused at 40 % and resumed
        n.ok('setSpeedCartesian', spd_ratio=30)
        try:
            rec.start()
            gh = n.client.send_motion('moveLinearCartesianAbs', car_point=_carpos(b, R0))
            n.wait_progress(0.4)
            n.ok('pause')
            n.wait_held()
            n.wait_sim(0.3)
            n.ok('resume')
            res = n.client.result(gh, 2 * WAIT_S).result
            assert res.return_id.id == 0, res.return_id.comment
            points, cycles = rec.stop()
            out['pause'].append(_line_deviation(points, a, b))
        except AssertionError as exc:       # the figure is the failure, the others stand
            rec.stop()
            out['pause_failed'] = str(exc)[:200]
            n.call('stop')
            n.call('clearAlarms')
            n.call('servoON')
            break
        n.ok('setSpeedCartesian', spd_ratio=60)
    return out


def run_arm(label: str, time_scale: float, repeat: int, tmp: pathlib.Path) -> dict:
    from ros_helpers import NodeUnderTest, wait_until
    from standin import StandIn, act_params
    robot = None
    n = None
    try:
        if label == 'simulation':
            n = NodeUnderTest(ROBOT, '/bsim', time_scale=time_scale)
            topic = '/bsim/joint_states'
        else:
            mode = label.split()[-1]
            robot = StandIn(ROBOT, tmp / f'{mode}.log', namespace='/brobot',
                            time_scale=time_scale)
            n = NodeUnderTest(ROBOT, '/bact', time_scale=time_scale,
                              **act_params('/brobot', mode=mode, timeout_s=0.5,
                                           window_s=1.0))
            wait_until(lambda: n.node.core.snapshot().feedback_fresh, what='feedback')
            n.call('clearAlarms')
            topic = '/brobot/joint_states'
        n.reset()
        rec = Recorder(n, topic)
        time.sleep(0.5)   # the subscription matched (the figures need no message before)
        return program(n, rec, repeat)
    finally:
        if n is not None:
            n.close()
        if robot is not None:
            robot.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--time-scale', type=float, default=1.0)
    ap.add_argument('--repeat', type=int, default=2)
    ap.add_argument('--arms', default='simulation,stream,goal',
                    help='comma-separated subset of simulation, stream, goal')
    args = ap.parse_args(argv)
    import rclpy  # noqa: F401 - NodeUnderTest inits its own context
    tmp = pathlib.Path(tempfile.mkdtemp(prefix='act_bench_backend_'))
    failed = False
    print(f'{ROBOT}, time scale {args.time_scale:g}, {args.repeat} repeats; the stand-in is '
          f'the project\'s node (simulation backend) in another process')
    for arm in args.arms.split(','):
        label = arm if arm == 'simulation' else f'ros2_control {arm}'
        try:
            r = run_arm(label, args.time_scale, args.repeat, tmp)
        except Exception as exc:  # noqa: BLE001 - one arm's failure is its row, not the run's
            print(f'backend {label}: failed: {type(exc).__name__}: {exc}', flush=True)
            failed = True
            continue
        lat = r['lat'] or [0]
        pause = (f'{max(r["pause"]):.5f} mm' if r['pause'] else
                 f'failed ({r.get("pause_failed", "no run")})')
        print(f'backend {label}: end error ptp {max(r["ptp"]):.5f} mm linear '
              f'{max(r["linear"]):.5f} mm circular {max(r["circular"]):.5f} mm; line deviation '
              f'{max(r["line"]):.5f} mm, with pause/resume {pause}; latency '
              f'p50 {np.percentile(lat, 50):.0f} p99 {np.percentile(lat, 99):.0f} cycles '
              f'({len(lat)} cycles)', flush=True)
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
