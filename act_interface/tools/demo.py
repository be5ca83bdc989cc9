"""The main job: the node on a simulated arm, a pick-and-place program over real ROS 2
services and actions, a bag recorded, a summary printed.

``python -m act_interface.tools.demo [--robot articulated_6axis] [--record bags/demo.mcap]``

The node runs as its own process (``act_node``), exactly as a user would start it; this
program is an ordinary ACT client.  Exit code 0 when every step was accepted, every motion
finished and every measured pose is within 0.5 mm / 0.1 deg of its target.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np

from act_interface.geometry import matrix_to_rpy

__all__ = ['LAYOUTS', 'POS_TOL_MM', 'ROT_TOL_DEG', 'main', 'pick_and_place_cycle', 'run_program',
           'start_node', 'stop_node']

# act_interface.ros.client (it loads rclpy) is imported inside the functions: main() puts DDS
# on loopback first.

POS_TOL_MM = 0.5
ROT_TOL_DEG = 0.1


def _rot_err_deg(Ra, Rb) -> float:
    c = (np.trace(Ra.T @ Rb) - 1.0) / 2.0
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


# Where the program picks and places, relative to the control point's home pose (mm): lateral
# (y), forward (x), the circular via point's forward offset, the heights above and at the pick /
# place points; the control point offset along the flange z axis (the jaws' centre), and the
# objects of the simulated cell for the node (act_interface/sim/scene.py; mm in the base frame).
LAYOUTS = {
    'default': dict(lateral=150.0, forward=58.0, via_forward=138.0, above=-68.0, depth=-148.0,
                    tool_mm=90.0,
                    objects='table 400 0 280 300 500 40 0; part 360 -150 315 30 30 30 0.05'),
    'scara_4axis': dict(lateral=100.0, forward=-60.0, via_forward=20.0, above=-20.0, depth=-80.0,
                        tool_mm=0.0, objects=''),
}


def run_program(client, log=print, layout=None) -> dict:
    """The demo program on a connected :class:`~act_interface.ros.client.ActClient`.

    :param layout: the pick/place geometry (see ``LAYOUTS``; default ``LAYOUTS['default']``).
    :returns: a summary dict (moves, duration_s, errors, ok).
    """
    lay = dict(LAYOUTS['default'], **(layout or {}))
    program = _Program(client, log)
    t_start = time.monotonic()
    home, p0, R0 = _prepare(program, lay)
    _pick_and_place(program, lay, p0, R0)
    _joint_moves_and_home(program, home, p0, R0)
    return _finish(program, home, t_start)


class _Program:
    """The program's calls through one client: counted, failures noted, arrivals measured."""

    def __init__(self, client, log):
        self.client = client
        self.log = log
        self.summary = {'moves': 0, 'calls': 0, 'failures': [], 'checks': []}

    def call(self, name, **kw):
        res = self.client.call(name, **kw)
        self.summary['calls'] += 1
        if res.return_id.id != 0:
            self.summary['failures'].append(f'{name}: {res.return_id.id} '
                                            f'{res.return_id.comment}')
            self.log(f'  {name:<26} -> {res.return_id.id} {res.return_id.comment}')
        return res

    def pose(self):
        """(position, rotation) of the measured control point pose."""
        from act_interface.ros.client import pose_of
        return pose_of(self.call('getFeedbackPosCartesian').pos)

    def move(self, name, target=None, **kw):
        """Run a motion to its end; with ``target`` (position, rotation), measure the arrival."""
        t0 = time.monotonic()
        res = self.client.move(name, **kw)
        self.summary['calls'] += 1
        dt = time.monotonic() - t0
        ok = res.return_id.id == 0
        self.summary['moves'] += ok
        if not ok:
            self.summary['failures'].append(f'{name}: {res.return_id.id} '
                                            f'{res.return_id.comment}')
        line = f'  {name:<26} {"done" if ok else "FAILED"} in {dt:5.2f} s'
        if target is not None and ok:
            p_t, R_t = target
            p, R = self.pose()
            e_p = float(np.linalg.norm(p - p_t))
            e_r = _rot_err_deg(R, R_t)
            self.summary['checks'].append((name, e_p, e_r))
            line += f'   error {e_p:.3f} mm {e_r:.3f} deg'
        self.log(line + ('' if ok else f'   ({res.return_id.comment})'))
        return res


def _prepare(program, lay):
    """Servo on, speeds, the tool, home; returns (home joints, home position, home rotation)."""
    call = program.call
    info = call('getManipInfo').m_info
    program.log(f'robot: {info.manufactur} / {info.type}, {info.axis_num} axes, '
                f'cycle {info.cmd_cycle} ms')
    call('servoON')
    call('setSpeedJoint', spd_ratio=60)
    call('setSpeedCartesian', spd_ratio=40)
    if lay['tool_mm']:
        from act_interface.ros.client import hg
        call('setControlPointOffset', offset=hg([0.0, 0.0, lay['tool_mm']]))
    home = list(call('getHome').joint_point)
    program.move('goHome')
    p0, R0 = program.pose()
    program.log(f'  home pose: x {p0[0]:.1f} y {p0[1]:.1f} z {p0[2]:.1f} mm')
    return home, p0, R0


def _pick_and_place(program, lay, p0, R0):
    """Pick the part beside the home pose, carry it over an arc, place it on the other side."""
    from act_interface.ros.client import carpos
    move = program.move
    rpy = _rpy_deg(R0)

    def target(dx, dy, dz):
        return _near_home(p0, R0, dx, dy, dz)

    fw, lat, up, down = lay['forward'], lay['lateral'], lay['above'], lay['depth']
    above_pick, pick = target(fw, -lat, up), target(fw, -lat, down)
    above_place, place = target(fw, lat, up), target(fw, lat, down)
    via = target(lay['via_forward'], 0, up)
    lift = up - down
    move('movePTPCartesianAbs', above_pick, car_point=carpos(above_pick[0], rpy))
    move('openGripper')
    move('moveLinearCartesianAbs', pick, car_point=carpos(pick[0], rpy))
    move('closeGripper')
    jaw = float(program.call('getFeedbackPosJoint').pos[-1])
    program.summary['gripper_closed_at_mm'] = jaw
    program.log(f'  gripper closed at {jaw:.2f} mm' +
                (' (on an object)' if jaw > 1.0 else ' (empty)'))
    move('moveLinearCartesianRel', above_pick, car_point=carpos((0, 0, lift)))
    move('moveCircularCartesianAbs', above_place, car_point_r=carpos(via[0], rpy),
         car_point_t=carpos(above_place[0], rpy))
    move('moveLinearCartesianAbs', place, car_point=carpos(place[0], rpy))
    move('moveGripper', angle_ratio=80)  # wide enough to let go of the part
    move('moveLinearCartesianRel', above_place, car_point=carpos((0, 0, lift)))


def pick_and_place_cycle(client, layout=None, repeats: int = 3, clock=time.monotonic) -> dict:
    """The pick-and-place of :func:`run_program` queued as one program (every motion queued
    by its service, which answers once it is queued, in order; then the robot awaited idle),
    timed from the first call to the end; the node's ``blend_radius_mm`` decides whether
    consecutive arm motions blend.  Every other cycle carries the part back (so each cycle
    picks where a part stands).  (Action goals sent back to back are accepted before they are
    queued, so their order is not guaranteed: services here.)

    :param clock: seconds (default wall clock; a benchmark passes the node's simulated time).
    :returns: ``{'cycle_s': [...], 'median_s': ..., 'ok': bool, 'failures': [...]}``.
    """
    lay = dict(LAYOUTS['default'], **(layout or {}))
    program = _Program(client, lambda *_: None)
    _prepare(program, lay)
    p0, R0 = program.pose()
    cycles, failures = [], []
    for k in range(repeats):
        steps = _queued_steps(lay, p0, R0, -1.0 if k % 2 == 0 else 1.0)
        program.move('goHome')
        t0 = clock()
        for name, kw in steps:
            res = client.call(name, **kw)
            if res.return_id.id != 0:
                failures.append(f'{name}: {res.return_id.id} {res.return_id.comment}')
        client.wait_idle(timeout=120.0)
        cycles.append(clock() - t0)
        if client.call('getActiveAlarm').alarms:
            failures.append('alarm: ' + '; '.join(
                f'0x{a.code:x} {a.description}' for a in client.call('getActiveAlarm').alarms))
            break
    return {'cycle_s': cycles, 'median_s': float(np.median(cycles)), 'ok': not failures,
            'failures': failures}


def _queued_steps(lay, p0, R0, side: float):
    """The pick-and-place motions from the ``side`` (-1: as :func:`run_program`) to the other."""
    from act_interface.ros.client import carpos
    rpy = _rpy_deg(R0)
    fw, lat, up, down = lay['forward'], lay['lateral'] * side, lay['above'], lay['depth']
    t = lambda dx, dy, dz: carpos(_near_home(p0, R0, dx, dy, dz)[0], rpy)
    return [('movePTPCartesianAbs', {'car_point': t(fw, lat, up)}), ('openGripper', {}),
            ('moveLinearCartesianAbs', {'car_point': t(fw, lat, down)}), ('closeGripper', {}),
            ('moveLinearCartesianAbs', {'car_point': t(fw, lat, up)}),
            ('moveCircularCartesianAbs', {'car_point_r': t(lay['via_forward'], 0, up),
                                          'car_point_t': t(fw, -lat, up)}),
            ('moveLinearCartesianAbs', {'car_point': t(fw, -lat, down)}),
            ('moveGripper', {'angle_ratio': 80}),
            ('moveLinearCartesianAbs', {'car_point': t(fw, -lat, up)}), ('goHome', {})]


def _joint_moves_and_home(program, home, p0, R0):
    """Joint moves, a relative half circle, and back home (measured there)."""
    from act_interface.ros.client import carpos
    move = program.move
    move('movePTPJointRel', joint_points=[0.0] * (len(home) - 1) + [30.0])
    move('movePTPJointAbs', joint_points=home)
    # A half circle of radius 50 mm in the horizontal plane, relative to the home pose.
    move('moveCircularCartesianRel', _near_home(p0, R0, 0, 100, 0),
         car_point_r=carpos((50, 50, 0)), car_point_t=carpos((0, 100, 0)))
    move('goHome', (p0, R0))


def _near_home(p0, R0, dx, dy, dz):
    """The target (position, rotation) offset by (dx, dy, dz) mm from the home pose."""
    return p0 + np.array([dx, dy, dz], dtype=float), R0


def _finish(program, home, t_start) -> dict:
    """Servo off; the summary with the worst errors and the verdict against the tolerances."""
    summary = program.summary
    q = list(program.call('getFeedbackPosJoint').pos)[:len(home)]
    summary['final_joint_error_deg'] = float(max(abs(a - b) for a, b in zip(q, home)))
    program.call('servoOFF')
    summary['duration_s'] = time.monotonic() - t_start
    worst_p = max((c[1] for c in summary['checks']), default=0.0)
    worst_r = max((c[2] for c in summary['checks']), default=0.0)
    summary['worst_pos_error_mm'] = worst_p
    summary['worst_rot_error_deg'] = worst_r
    summary['ok'] = (not summary['failures'] and worst_p <= POS_TOL_MM and
                     worst_r <= ROT_TOL_DEG and summary['final_joint_error_deg'] <= ROT_TOL_DEG)
    return summary


def _rpy_deg(R):
    return [math.degrees(v) for v in matrix_to_rpy(R)]


def start_node(robot: str, namespace: str, record: str | None, realtime: bool = True,
               extra=()) -> subprocess.Popen:
    """Start ``act_node`` as a process (inherits the loopback DDS environment).

    In a session of its own: a Ctrl-C in the terminal reaches this program only, which then
    stops the node with one signal (a second one would make the node exit at once).
    """
    args = [sys.executable, '-m', 'act_interface.ros.main', '--ros-args',
            '-r', f'__ns:={namespace}', '-p', f'robot:={robot}',
            '-p', f'realtime:={"true" if realtime else "false"}']
    if record:
        args += ['-p', f'record:={os.path.abspath(record)}']
    args += list(extra)
    return subprocess.Popen(args, start_new_session=True)


def stop_node(proc: subprocess.Popen, timeout: float = 20.0) -> int:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


class _Signals:
    """SIGINT/SIGTERM for the demo: the first ends the program (KeyboardInterrupt in the main
    thread; the node is then stopped and the bag finalised), one during that shutdown is
    noted, and another exits at once (the node gets its second signal: it exits at once too).

    rclpy's own handlers are off: they would shut the ROS context down under a waiting call.
    """

    def __init__(self, node: subprocess.Popen):
        self.node = node
        self.received: list[int] = []
        self.stopping = False
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, self._on_signal)

    def _on_signal(self, signum, _frame):
        self.received.append(signum)
        if len(self.received) > 1:
            if self.node.poll() is None:
                self.node.send_signal(signal.SIGINT)
            os._exit(128 + self.received[0])
        if not self.stopping:
            raise KeyboardInterrupt

    @property
    def exit_code(self) -> int | None:
        """128 + the first signal's number; None when no signal came."""
        return 128 + self.received[0] if self.received else None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--robot', default='articulated_6axis')
    ap.add_argument('--namespace', default='/demo')
    ap.add_argument('--record', default='bags/demo_articulated_6axis.mcap',
                    help='bag path ("" = no recording)')
    ap.add_argument('--blend-radius-mm', type=float, default=0.0,
                    help='the node\'s blend_radius_mm (default 0: stop at every target)')
    ap.add_argument('--cycles', type=int, default=0,
                    help='after the program, time the pick-and-place queued as one program '
                    'this many times (the cycle time; default 0: not measured)')
    args = ap.parse_args(argv)

    from act_interface.ros import env as ros_env
    ros_env.configure(claim_domain=True)  # the user's discovery settings, else loopback
    print(f'act_interface demo: robot {args.robot}, namespace {args.namespace}, '
          f'{ros_env.describe_discovery(os.environ)}')
    if args.record and os.path.exists(args.record):
        os.remove(args.record)
    layout = LAYOUTS.get(args.robot, LAYOUTS['default'] if args.robot == 'articulated_6axis'
                         else {'tool_mm': 0.0, 'objects': ''})
    extra = ['-p', f'objects:={layout["objects"]}'] if layout.get('objects') else []
    if args.blend_radius_mm:
        extra += ['-p', f'blend_radius_mm:={float(args.blend_radius_mm)}']
    node = start_node(args.robot, args.namespace, args.record, extra=extra)
    signals = _Signals(node)
    import rclpy
    rc = 1
    try:
        rc = _run_client(args.namespace, layout, args.cycles, args.blend_radius_mm)
    except KeyboardInterrupt:
        signals.stopping = True
        print(f'demo: interrupted by {signal.Signals(signals.received[0]).name}; stopping the '
              f'node', file=sys.stderr)
    finally:
        signals.stopping = True
        rclpy.try_shutdown()
        node_rc = stop_node(node)
        if node_rc != 0:
            print(f'demo: the node exited with {node_rc}', file=sys.stderr)
            rc = rc or 1
    rc = signals.exit_code or rc
    if args.record and os.path.exists(args.record):
        from act_interface.recording import bag
        inf = bag.info(args.record)
        print(f'bag: {args.record} ({os.path.getsize(args.record) / 1e6:.2f} MB)')
        for t in inf.get('topics', []):
            print(f'  {t["name"]:<24} {t["type"]:<40} {t["count"]} messages')
    return rc


def _run_client(namespace: str, layout: dict, cycles: int = 0,
                blend_radius_mm: float = 0.0) -> int:
    """Connect, run the program (and the timed cycles), print the summary; the exit code
    (0: every check passed)."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from act_interface.ros.client import ActClient
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    client = ActClient(namespace, node_name='act_demo')
    cyc = None
    try:
        if not client.wait_for_node(timeout=60.0):
            print('demo: the node did not come up', file=sys.stderr)
            return 1
        summary = run_program(client, layout=layout)
        if cycles:
            cyc = pick_and_place_cycle(client, layout, cycles)
    finally:
        client.close()
    print(f'summary: {summary["moves"]} moves, {summary["calls"]} calls, '
          f'{summary["duration_s"]:.1f} s, worst pose error '
          f'{summary["worst_pos_error_mm"]:.3f} mm / {summary["worst_rot_error_deg"]:.3f} deg, '
          f'final joint error {summary["final_joint_error_deg"]:.4f} deg')
    for f in summary['failures']:
        print(f'  failure: {f}')
    rc = 0 if summary['ok'] else 1
    if cyc is not None:
        runs = ', '.join(f'{c:.3f}' for c in cyc['cycle_s'])
        print(f'pick-and-place queued, blend radius {blend_radius_mm:g} mm: cycle '
              f'median {cyc["median_s"]:.3f} s ({runs})')
        rc = rc or (0 if cyc['ok'] else 1)
    return rc


if __name__ == '__main__':
    sys.exit(main())
