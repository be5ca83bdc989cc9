"""``actctl trajectory FILE`` and ``actctl gripper POS``: the standard control_msgs actions
of an ACT node from a shell.

Trajectory files (SI: rad, m, s):

- YAML: ``joint_names`` and ``points`` (each ``positions``, optional ``velocities``,
  ``accelerations``, and ``time_from_start`` in s or as ``{sec, nanosec}``), as a
  ``trajectory_msgs/JointTrajectory`` or under a ``trajectory:`` key as a FollowJointTrajectory
  goal; optional ``path_tolerance`` / ``goal_tolerance`` (lists of ``{name, position, velocity,
  acceleration}``) and ``goal_time_tolerance`` (s).
- CSV: a header ``time,J1,J2,...`` (positions), optional columns ``J1.velocity`` and
  ``J1.acceleration``; one row per point.
"""

from __future__ import annotations

import csv
import math
import sys
import time
import uuid

from act_interface.tools.call_options import UsageError
from act_interface.tools.progress import ProgressBar
from act_interface.tools.session import EXIT_NG, EXIT_NO_NODE, EXIT_OK, start_ros
from act_interface.units import MM_PER_M

__all__ = ['GOAL_RETRY_S', 'cmd_gripper', 'cmd_trajectory', 'goal_message', 'load_trajectory',
           'result_of', 'send_goal']

#: an unanswered goal request is sent again (same UUID) after this long
GOAL_RETRY_S = 1.0


class TrajectoryFileError(ValueError):
    """The trajectory file cannot be read (the message says where)."""


def _duration(value):
    from builtin_interfaces.msg import Duration
    if isinstance(value, dict):
        return Duration(sec=int(value.get('sec', 0)), nanosec=int(value.get('nanosec', 0)))
    t = float(value)
    if not math.isfinite(t):
        raise TrajectoryFileError(f'time_from_start {value!r} is not a finite number')
    sec = math.floor(t)
    return Duration(sec=int(sec), nanosec=int(round((t - sec) * 1e9)))


def goal_message(data: dict):
    """A FollowJointTrajectory goal from the plain dict of a trajectory file."""
    from control_msgs.action import FollowJointTrajectory
    from control_msgs.msg import JointTolerance
    from trajectory_msgs.msg import JointTrajectoryPoint
    traj = data.get('trajectory', data)
    goal = FollowJointTrajectory.Goal()
    goal.trajectory.joint_names = [str(n) for n in traj.get('joint_names', [])]
    for i, p in enumerate(traj.get('points', [])):
        if 'time_from_start' not in p:
            raise TrajectoryFileError(f'point {i}: no time_from_start')
        goal.trajectory.points.append(JointTrajectoryPoint(
            positions=[float(v) for v in p.get('positions', [])],
            velocities=[float(v) for v in p.get('velocities', [])],
            accelerations=[float(v) for v in p.get('accelerations', [])],
            time_from_start=_duration(p['time_from_start'])))
    for key in ('path_tolerance', 'goal_tolerance'):
        setattr(goal, key, [JointTolerance(name=str(t['name']),
                                           position=float(t.get('position', 0.0)),
                                           velocity=float(t.get('velocity', 0.0)),
                                           acceleration=float(t.get('acceleration', 0.0)))
                            for t in data.get(key, [])])
    if 'goal_time_tolerance' in data:
        goal.goal_time_tolerance = _duration(data['goal_time_tolerance'])
    return goal


def _read_csv(path) -> dict:
    with open(path, newline='') as f:
        rows = [r for r in csv.reader(f) if r and not r[0].lstrip().startswith('#')]
    if not rows or rows[0][0].strip() != 'time':
        raise TrajectoryFileError(f'{path}: the first row must be a header starting with "time"')
    head = [h.strip() for h in rows[0]]
    names = [h for h in head[1:] if '.' not in h]
    points = []
    for k, row in enumerate(rows[1:], start=2):
        if len(row) != len(head):
            raise TrajectoryFileError(f'{path}:{k}: {len(row)} values for {len(head)} columns')
        try:
            vals = dict(zip(head, (float(v) for v in row)))
        except ValueError:
            raise TrajectoryFileError(f'{path}:{k}: every value must be a number') from None
        p = {'time_from_start': vals['time'], 'positions': [vals[n] for n in names]}
        for field in ('velocity', 'acceleration'):
            cols = [f'{n}.{field}' for n in names]
            if all(c in vals for c in cols):
                p[field + ('ies' if field == 'velocity' else 's')] = [vals[c] for c in cols]
        points.append(p)
    return {'joint_names': names, 'points': points}


def load_trajectory(path):
    """The FollowJointTrajectory goal of a ``.yaml`` / ``.yml`` / ``.csv`` file."""
    if str(path).lower().endswith('.csv'):
        data = _read_csv(path)
    else:
        import yaml
        with open(path) as f:
            data = yaml.safe_load(f)
        if not isinstance(data, dict):
            raise TrajectoryFileError(f'{path}: expected a mapping with joint_names and points')
    return goal_message(data)


def send_goal(action_client, goal, feedback=None, timeout: float = 10.0):
    """Send a goal, again with the same UUID while unanswered (the node's servers answer a
    repeated request once); returns the goal handle."""
    from unique_identifier_msgs.msg import UUID
    goal_id = UUID(uuid=list(uuid.uuid4().bytes))
    t_end = time.monotonic() + timeout
    futures = []
    while time.monotonic() < t_end:
        futures.append(action_client.send_goal_async(goal, feedback_callback=feedback,
                                                     goal_uuid=goal_id))
        t_retry = min(t_end, time.monotonic() + GOAL_RETRY_S)
        while time.monotonic() < t_retry:
            for f in futures:
                if f.done():
                    return f.result()
            time.sleep(0.002)
    raise TimeoutError(f'no answer to the goal within {timeout:g} s')


def result_of(goal_handle, timeout: float):
    """The GetResult response of an accepted goal (asked again once the goal has ended)."""
    from action_msgs.msg import GoalStatus
    ended = (GoalStatus.STATUS_SUCCEEDED, GoalStatus.STATUS_CANCELED, GoalStatus.STATUS_ABORTED)
    t_end = time.monotonic() + timeout
    futures = [goal_handle.get_result_async()]
    t_ended = None
    while time.monotonic() < t_end:
        for f in futures:
            if f.done():
                return f.result()
        if goal_handle.status in ended:
            t_ended = t_ended or time.monotonic()
            if time.monotonic() - t_ended > GOAL_RETRY_S:
                futures.append(goal_handle.get_result_async())
                t_ended = time.monotonic()
        time.sleep(0.005)
    raise TimeoutError(f'no result within {timeout:g} s')


def _run_action(args, action_type, name: str, goal, feedback=None):
    """Start ROS, send ``goal`` to ``<namespace>/<name>``; ``(status, result)`` or None."""
    rclpy = start_ros()
    from rclpy.executors import MultiThreadedExecutor

    from act_interface.ros.actions import ReliableActionClient
    node = rclpy.create_node('actctl_action')
    ex = MultiThreadedExecutor(num_threads=2)
    ex.add_node(node)
    import threading
    spin = threading.Thread(target=ex.spin, daemon=True)
    spin.start()
    full = f'{args.namespace.rstrip("/")}/{name}' if args.namespace else name
    client = ReliableActionClient(node, action_type, full)
    try:
        if not client.wait_for_server(timeout_sec=min(args.timeout, 10.0)):
            print(f'actctl: no action server {full} (is act_node running in namespace '
                  f'{args.namespace or "/"}? same ROS_DOMAIN_ID?)', file=sys.stderr)
            return None
        gh = send_goal(client, goal, feedback, timeout=min(args.timeout, 10.0))
        if not gh.accepted:
            print(f'actctl: {full} rejected the goal (the node logs why, on /rosout)',
                  file=sys.stderr)
            return None
        res = result_of(gh, args.timeout)
        return res.status, res.result
    except TimeoutError as exc:
        print(f'actctl: {full}: {exc}', file=sys.stderr)
        return None
    finally:
        ex.shutdown()
        spin.join(timeout=2.0)
        client.destroy()
        node.destroy_node()
        rclpy.try_shutdown()


def _name(prefix: str, name: str) -> str:
    prefix = prefix.strip('/')
    return f'{prefix}/{name}' if prefix else name


def cmd_trajectory(args) -> int:
    try:
        goal = load_trajectory(args.file)
    except (TrajectoryFileError, ValueError, TypeError, KeyError) as exc:
        raise UsageError(f'{args.file}: {exc}') from None
    from control_msgs.action import FollowJointTrajectory
    pts = goal.trajectory.points
    t_last = (pts[-1].time_from_start.sec + pts[-1].time_from_start.nanosec * 1e-9) if pts else 0

    with ProgressBar() as bar:      # the fraction of the trajectory's time the feedback says
        def feedback(msg):
            t = msg.feedback.desired.time_from_start
            bar.show((t.sec + t.nanosec * 1e-9) / t_last if t_last > 0 else 1.0)
        out = _run_action(args, FollowJointTrajectory, _name(args.prefix, args.action_name),
                          goal, feedback)
        if bar.shown and out is not None and out[1].error_code == 0:
            bar.show(1.0)
    if out is None:
        return EXIT_NO_NODE
    _status, res = out
    from act_interface.core.trajectory_goal import FJT_CODE_NAMES
    print(f'FollowJointTrajectory: {FJT_CODE_NAMES.get(res.error_code, res.error_code)} '
          f'({res.error_code})' + (f' - {res.error_string}' if res.error_string else ''))
    return EXIT_OK if res.error_code == 0 else EXIT_NG


def cmd_gripper(args) -> int:
    from action_msgs.msg import GoalStatus
    from control_msgs.action import GripperCommand

    goal = GripperCommand.Goal()
    goal.command.position = float(args.position)
    goal.command.max_effort = float(args.max_effort)
    out = _run_action(args, GripperCommand, _name(args.prefix, args.action_name), goal)
    if out is None:
        return EXIT_NO_NODE
    status, res = out
    ok = status == GoalStatus.STATUS_SUCCEEDED
    print(f'GripperCommand: {"succeeded" if ok else "aborted"} - position '
          f'{res.position * MM_PER_M:.3f} mm, effort {res.effort:.2f} N, stalled {res.stalled}, '
          f'reached_goal {res.reached_goal}')
    return EXIT_OK if ok else EXIT_NG


def add_parsers(sub) -> None:
    """The ``trajectory`` and ``gripper`` subcommands of actctl."""
    import argparse
    p = sub.add_parser('trajectory', help='send a FollowJointTrajectory goal from a YAML / CSV '
                       'file and wait for its result',
                       description='Send a FollowJointTrajectory goal (progress bar) and print '
                       'its result.\n\n' + __doc__[__doc__.index('Trajectory files'):],
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog='example: actctl trajectory wave.yaml -n /arm1')
    p.add_argument('file', help='.yaml / .yml (JointTrajectory or goal) or .csv, SI units')
    _common(p, 'follow_joint_trajectory', 120.0)
    p.set_defaults(func=cmd_trajectory)
    p = sub.add_parser('gripper', help='send a GripperCommand goal: the gripper axis to POS m',
                       epilog='example: actctl gripper 0.005 --max-effort 15')
    p.add_argument('position', type=float, help='the gripper axis position, m')
    p.add_argument('--max-effort', type=float, default=0.0,
                   help='force limit, N (default 0: the gripper\'s max force)')
    _common(p, 'gripper_cmd', 30.0)
    p.set_defaults(func=cmd_gripper)


def _common(p, action_name: str, timeout: float) -> None:
    p.add_argument('--namespace', '-n', default='')
    p.add_argument('--prefix', default='', help='the node\'s controller prefix parameter '
                   '(e.g. arm_controller)')
    p.add_argument('--action-name', default=action_name,
                   help='the action name parameter (default %(default)s)')
    p.add_argument('--timeout', type=float, default=timeout)
