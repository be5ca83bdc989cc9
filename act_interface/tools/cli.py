"""``actctl``: drive and inspect ACT nodes from a shell, without any ROS command-line tools.

Subcommands: ``call``, ``list``, ``status``, ``info``, ``plot``, ``replay``, ``rerun``,
``conformance``, ``render``, ``up``, ``trajectory`` and ``gripper`` (the control_msgs
actions), ``robot-config`` (a robot YAML from a URDF), ``view`` (the web page:
``act_interface/tools/view/``).
Exit codes: 0 success, 1 the node answered an error / a check failed, 2 bad arguments,
3 no node answered.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

from act_interface.codes import state_names
from act_interface.tools.call_options import UsageError, add_call_options, build_request
from act_interface.tools.progress import ProgressBar, bar_text
from act_interface.tools.session import EXIT_NG, EXIT_NO_NODE, EXIT_OK, EXIT_USAGE, start_ros

__all__ = ['EXIT_NG', 'EXIT_NO_NODE', 'EXIT_OK', 'EXIT_USAGE', 'UsageError', 'build_request',
           'format_value', 'main', 'make_parser', 'render_status', 'state_text']


# --------------------------------------------------------------------------------------------
# printing

def _code_name(code: int) -> str:
    from act_interface.errors import CODE_NAMES
    return CODE_NAMES.get(code, str(code))


def format_value(v) -> str:
    """Readable rendering of an out-value (poses as xyz + rpy)."""
    from act_interface.ros.convert import message_to_text
    name = type(v).__name__
    if name == 'HgMatrix':
        return _fmt_hg(v.data)
    if name == 'CarPosWithElbow':
        return f'{_fmt_hg(v.car_pos.data)} elbow {v.elbow:.3f} struct_flag 0x{v.struct_flag:x}'
    if name == 'LimitValue':
        return f'[{v.lower:.6g} .. {v.upper:.6g}]'
    if isinstance(v, (list, tuple)) and v and type(v[0]).__name__ == 'LimitValue':
        return ' '.join(format_value(x) for x in v)
    if isinstance(v, (list, tuple)) or hasattr(v, 'tolist'):
        seq = v.tolist() if hasattr(v, 'tolist') else list(v)
        if all(isinstance(x, float) for x in seq):
            return '[' + ', '.join(f'{x:.4f}' for x in seq) + ']'
        return '[' + ', '.join(message_to_text(x) for x in seq) + ']'
    if name == 'Alarm':
        return f'0x{v.code:x} {v.description}'
    return message_to_text(v)


def _fmt_hg(data) -> str:
    import numpy as np

    from act_interface.geometry import matrix_to_rpy
    m = np.asarray(data, dtype=float).reshape(3, 4)
    rpy = [math.degrees(a) for a in matrix_to_rpy(m[:, :3])]
    return (f'xyz ({m[0, 3]:.3f}, {m[1, 3]:.3f}, {m[2, 3]:.3f}) '
            f'rpy ({rpy[0]:.3f}, {rpy[1]:.3f}, {rpy[2]:.3f})')


def state_text(state: int) -> str:
    names = state_names(state)
    return f'0x{state:02x} ({" | ".join(names) or "idle, servo off"})'


# --------------------------------------------------------------------------------------------
# subcommands

def cmd_list(args) -> int:
    from act_interface.ros.operations import OPERATIONS, srv_class
    for op in OPERATIONS:
        fields = srv_class(op).Request.get_fields_and_field_types()
        req = ', '.join(f'{k}: {v.replace("act_interface_msgs/", "")}' for k, v in fields.items())
        print(f'{op.idl:<26} {op.service:<30} {"action" if op.motion else "      "}  ({req})')
    return EXIT_OK


def cmd_call(args) -> int:
    from act_interface.ros.operations import lookup
    try:
        op = lookup(args.operation)
    except KeyError as exc:
        raise UsageError(str(exc.args[0])) from None
    fields = build_request(op, args)
    if args.wait and not op.motion:
        raise UsageError(f'--wait is for motion operations; {op.idl} is not one')
    rclpy = start_ros()
    from act_interface.ros.client import ActCallError, ActClient
    client = ActClient(args.namespace, node_name='actctl')
    try:
        if args.wait:
            with ProgressBar() as bar:
                res = client.move(op.idl, timeout=args.timeout,
                                  feedback=lambda msg: bar.show(msg.feedback.progress), **fields)
                if res.return_id.id == 0:
                    bar.show(1.0)
            rid = res.return_id
            values = {}
        else:
            res = client.call(op.idl, timeout=args.timeout, **fields)
            rid = res.return_id
            values = {k: getattr(res, k) for k in res.get_fields_and_field_types()
                      if k != 'return_id'}
    except ActCallError as exc:
        print(f'actctl: {exc} (is a node running in namespace {args.namespace or "/"}? '
              f'same ROS_DOMAIN_ID?)', file=sys.stderr)
        return EXIT_NO_NODE
    finally:
        client.close()
        rclpy.try_shutdown()
    print(f'{op.idl}: {_code_name(rid.id)} ({rid.id})' +
          (f' - {rid.comment}' if rid.comment else ''))
    for k, v in values.items():
        text = state_text(v) if k == 'state' else format_value(v)
        print(f'  {k}: {text}')
    return EXIT_OK if rid.id == 0 else EXIT_NG


def cmd_status(args) -> int:
    rclpy = start_ros()
    from act_interface_msgs.msg import Status
    node = rclpy.create_node('actctl_status')
    topic = f'{args.namespace.rstrip("/")}/status' if args.namespace else 'status'
    latest = {}
    node.create_subscription(Status, topic, lambda m: latest.__setitem__('m', m), 10)
    t_end = time.monotonic() + args.timeout
    shown = 0
    try:
        while True:
            rclpy.spin_once(node, timeout_sec=0.1)
            m = latest.pop('m', None)
            if m is None:
                if not shown and time.monotonic() > t_end:
                    print(f'actctl: no status on {topic} within {args.timeout:g} s',
                          file=sys.stderr)
                    return EXIT_NO_NODE
                continue
            text = render_status(m)
            if args.once:
                print(text)
                return EXIT_OK
            sys.stdout.write('\x1b[H\x1b[2J' + text + '\n')
            sys.stdout.flush()
            shown += 1
            time.sleep(max(0.0, 1.0 / args.rate - 0.1))
    except KeyboardInterrupt:
        return EXIT_OK
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def render_status(m) -> str:
    lines = [f'state     {state_text(m.state)}',
             f'queue     {m.queue_length} waiting / depth {m.queue_depth}   progress '
             f'{bar_text(m.progress, 20)}',
             f'joints    {format_value(list(m.joint_pos))}   gripper {m.gripper_ratio:.1f} %',
             f'pose      {format_value(m.car_pos)}',
             f'speed     joint {m.spd_ratio_joint} %  Cartesian {m.spd_ratio_cartesian} %'
             f'   units {m.units}']
    for a in m.alarms:
        lines.append(f'ALARM     0x{a.code:x} {a.description}')
    return '\n'.join(lines)


def cmd_arm_pose(args) -> int:
    rclpy = start_ros()
    from act_interface.ros.client import ActClient, hg
    client = ActClient(args.namespace, node_name='actctl_arm_pose')
    try:
        if not client.wait_for_node(timeout=args.timeout):
            print(f'actctl: no node answers in {args.namespace or "/"}', file=sys.stderr)
            return EXIT_NO_NODE
        tool = None if args.tool_xyz is None else hg(args.tool_xyz, args.tool_rpy).data
        p, R = client.arm_frame_pose(tool, timeout=args.timeout)
    finally:
        client.close()
        rclpy.try_shutdown()
    print('flange in the arm base frame (no base / control point offset; the 2-axis robot\'s '
          'circular commands use it: J1 = X, J2 = Y)')
    print(f'  xyz {format_value([float(v) for v in p])}')
    print(f'  rotation {format_value([float(v) for v in R.reshape(9)])}')
    return EXIT_OK


def cmd_info(args) -> int:
    from act_interface.recording import bag
    print(bag.format_info(bag.info(args.bag)))
    return EXIT_OK


def cmd_plot(args) -> int:
    from act_interface.recording import bag
    res = bag.plot(args.bag, args.output)
    print(f'wrote {args.output}' + (f' ({res})' if res else ''))
    return EXIT_OK


def cmd_replay(args) -> int:
    from act_interface.ros import env as ros_env
    ros_env.configure()
    from act_interface.ros.replay import replay

    with ProgressBar() as bar:
        def progress(i, total, t, duration):
            bar.show(t / duration if duration > 0 else 1.0,
                     f'{i}/{total} messages  {t:6.2f} / {duration:.2f} s')
        res = replay(args.bag, rate=args.rate, loop=args.loop, topics=args.topics,
                     progress=progress)
    print(f'replayed: {res}')
    return EXIT_OK


def cmd_conformance(args) -> int:
    from act_interface.tools.conformance import Conformance, format_table
    rclpy = start_ros()
    from act_interface.ros.client import ActClient
    client = ActClient(args.namespace, node_name='actctl_conformance')
    try:
        results = Conformance(client).run()
    finally:
        client.close()
        rclpy.try_shutdown()
    print(format_table(results))
    if len(results) == 1 and not results[0].passed:
        return EXIT_NO_NODE
    return EXIT_NG if any(r.passed is False for r in results) else EXIT_OK


def cmd_rerun(args) -> int:
    from act_interface.tools import rerun
    rclpy = start_ros()
    try:
        report = rerun.rerun_bag(args.bag, args.namespace, rate=args.rate, timeout=args.timeout)
    finally:
        rclpy.try_shutdown()
    print(rerun.format_report(report))
    if report['no_node']:
        return EXIT_NO_NODE
    return EXIT_OK if not report['differences'] else EXIT_NG


def cmd_render(args) -> int:
    from act_interface.errors import ActValueError
    from act_interface.tools.render.options import CameraSpec, RenderOptions, parse_size
    try:     # every option checked before the bag is read
        camera = CameraSpec(args.camera_distance, args.camera_yaw, args.camera_pitch,
                            tuple(args.camera_target) if args.camera_target else None)
        options = RenderOptions(args.output, fps=args.fps, speed=args.speed,
                                max_frames=args.max_frames, frames=args.frames,
                                size_px=parse_size(args.size), camera=camera,
                                namespace=args.namespace, tip_link=args.tip_link)
    except ActValueError as exc:
        raise UsageError(str(exc)) from None
    from act_interface.tools.render import render
    res = render(args.bag, options)
    if res.ignored_joints:
        print(f'actctl: note: joint_states names without a movable URDF joint, not drawn: '
              f'{", ".join(res.ignored_joints)}', file=sys.stderr)
    print(f'wrote {args.output} ({res})')
    return EXIT_OK


def _add_render_parser(sub) -> None:
    from act_interface.tools.render.options import CameraSpec, RenderOptions
    p = sub.add_parser('render', help='draw the arm of a bag: an animation or key frames',
                       description='Draw the arm from the bag itself (its robot_description '
                       'and joint_states) with PyBullet\'s offscreen renderer (headless): .gif '
                       'or .mp4 an animation of the run, .png a strip of key frames; the '
                       'control point\'s path and the time drawn over it.',
                       epilog='examples: actctl render run.mcap -o run.gif; actctl render '
                       'run.mcap -o run.png --frames 8; actctl render two_arms.mcap -n /arm2 -o '
                       'arm2.mp4 --speed 2 --camera-yaw 120 --camera-pitch -35')
    p.add_argument('bag')
    p.add_argument('-o', '--output', required=True,
                   help='.gif or .mp4 (animation; .mp4 needs imageio-ffmpeg or ffmpeg), '
                   '.png (strip of key frames)')
    p.add_argument('--namespace', '-n', default=None,
                   help='the arm\'s namespace, when the bag holds several arms')
    p.add_argument('--fps', type=float, default=RenderOptions.fps,
                   help='animation frames per second (default %(default)s)')
    p.add_argument('--speed', type=float, default=RenderOptions.speed,
                   help='bag seconds per second of animation (default %(default)s: real time)')
    p.add_argument('--max-frames', type=int, default=RenderOptions.max_frames,
                   help='animation frames at most; beyond, spread over the run '
                   '(default %(default)s)')
    p.add_argument('--frames', type=int, default=RenderOptions.frames,
                   help='.png: key frames, evenly spaced in time (default %(default)s)')
    p.add_argument('--size', default='x'.join(map(str, RenderOptions.size_px)),
                   metavar='WxH', help='pixels of one frame (default %(default)s)')
    p.add_argument('--camera-distance', type=float, default=CameraSpec.distance_m,
                   metavar='M', help='m from the target (default: framed on the arm\'s reach)')
    p.add_argument('--camera-yaw', type=float, default=CameraSpec.yaw_deg, metavar='DEG',
                   help='turn about the vertical (default %(default)s)')
    p.add_argument('--camera-pitch', type=float, default=CameraSpec.pitch_deg, metavar='DEG',
                   help='tilt, -89 .. 89, negative looks down (default %(default)s)')
    p.add_argument('--camera-target', type=float, nargs=3, metavar=('X', 'Y', 'Z'),
                   help='m, point looked at (default: the centre of the arm\'s reach)')
    p.add_argument('--tip-link', default=None, metavar='LINK',
                   help='URDF link whose path is drawn (default: tool0, tcp, flange, else the '
                   'last link)')
    p.set_defaults(func=cmd_render)


def cmd_up(args) -> int:
    from act_interface.ros.params_file import ParamsFileError
    from act_interface.tools.up import up
    try:
        return up(args.params_file, namespace=args.namespace, record_dir=args.record_dir,
                  duration=args.duration, ready_timeout=args.timeout)
    except ParamsFileError as exc:
        print(f'actctl up: {exc} (nothing was started)', file=sys.stderr)
        return EXIT_USAGE


# --------------------------------------------------------------------------------------------

def make_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='actctl', description=__doc__.split('\n\n')[0])
    sub = ap.add_subparsers(dest='command', metavar='COMMAND')
    sub.required = True
    from act_interface.tools.robot_config import add_parsers as _add_robot_config
    from act_interface.tools.trajectory_cmd import add_parsers as _add_standard_actions
    from act_interface.tools.view.command import add_parser as _add_view
    for add in (_add_list, _add_call, _add_status, _add_arm_pose, _add_info, _add_plot,
                _add_replay, _add_conformance, _add_rerun, _add_render_parser, _add_up,
                _add_standard_actions, _add_robot_config, _add_view):
        add(sub)
    return ap


def _add_list(sub) -> None:
    p = sub.add_parser('list', help='list the 44 operations with their request fields')
    p.set_defaults(func=cmd_list)


def _add_call(sub) -> None:
    p = sub.add_parser('call', help='call one ACT operation on a running node',
                       description='Call one ACT operation (IDL name, service name or type '
                       'name; case-insensitive) and print its ReturnId and out-values. Values '
                       'are in the node\'s ACT units (mm, deg by default).',
                       epilog='examples: actctl call servoON; '
                       'actctl call setSpeedJoint --value 50; '
                       'actctl call movePTPJointAbs --joints 0 30 30 0 60 0 --wait; '
                       'actctl call moveLinearCartesianAbs --xyz 400 0 300 --rpy 180 0 0 --wait; '
                       'actctl call moveCircularCartesianRel --via-xyz 50 50 0 --xyz 0 100 0')
    p.add_argument('operation')
    add_call_options(p)
    p.set_defaults(func=cmd_call)


def _add_status(sub) -> None:
    p = sub.add_parser('status', help='live state of a node (refreshing in place)')
    p.add_argument('--namespace', '-n', default='')
    p.add_argument('--once', action='store_true', help='print one status and exit')
    p.add_argument('--rate', type=float, default=5.0, help='refreshes per second')
    p.add_argument('--timeout', type=float, default=10.0)
    p.set_defaults(func=cmd_status)


def _add_arm_pose(sub) -> None:
    p = sub.add_parser('arm-pose', help='the measured pose in the arm\'s own base frame',
                       description='getFeedbackPosCartesian without the base offset and the '
                       'control point offset: the frame of the 2-axis robot\'s circular '
                       'commands (its feedback is in the robot frame).')
    p.add_argument('--namespace', '-n', default='')
    p.add_argument('--tool-xyz', type=float, nargs=3, metavar=('X', 'Y', 'Z'), default=None,
                   help='the control point offset you set (setControlPointOffset has no getter)')
    p.add_argument('--tool-rpy', type=float, nargs=3, metavar=('R', 'P', 'Y'),
                   default=(0.0, 0.0, 0.0))
    p.add_argument('--timeout', type=float, default=10.0)
    p.set_defaults(func=cmd_arm_pose)


def _add_info(sub) -> None:
    p = sub.add_parser('info', help='topics, counts, duration of a bag (like ros2 bag info)')
    p.add_argument('bag')
    p.set_defaults(func=cmd_info)


def _add_plot(sub) -> None:
    p = sub.add_parser('plot', help='plot joints over time and the control point path')
    p.add_argument('bag')
    p.add_argument('-o', '--output', required=True, help='PNG file to write')
    p.set_defaults(func=cmd_plot)


def _add_replay(sub) -> None:
    p = sub.add_parser('replay', help='publish a bag\'s topics with the original timing')
    p.add_argument('bag')
    p.add_argument('--rate', type=float, default=1.0, help='speed factor')
    p.add_argument('--loop', action='store_true')
    p.add_argument('--topics', nargs='+', help='only these topics')
    p.set_defaults(func=cmd_replay)


def _add_conformance(sub) -> None:
    p = sub.add_parser('conformance', help='black-box conformance checks of a live ACT node',
                       description='Checks presence and types of the 44 services and 12 actions, '
                       'answers to good and bad input, the per-kind rules and the state machine. '
                       'It moves the robot a little: use a simulated arm or a cleared cell.')
    p.add_argument('--namespace', '-n', default='')
    p.set_defaults(func=cmd_conformance)


def _add_rerun(sub) -> None:
    p = sub.add_parser('rerun', help='send a bag\'s ACT calls again to a live node, compare')
    p.add_argument('bag')
    p.add_argument('--namespace', '-n', default='')
    p.add_argument('--rate', type=float, default=1.0,
                   help='speed factor on the recorded gaps between calls')
    p.add_argument('--timeout', type=float, default=120.0)
    p.set_defaults(func=cmd_rerun)


def _add_up(sub) -> None:
    p = sub.add_parser('up', help='start every arm of a params file, each its own act_node; '
                       'Ctrl-C stops them all',
                       description='Start the arms of a ros__parameters file (one per '
                       '/NAMESPACE/NODE entry; a file with only /** starts one arm in '
                       '--namespace) as separate act_node processes, wait until each answers, '
                       'and stop them all cleanly on Ctrl-C / SIGTERM / --duration. The file '
                       'is checked first: a bad one starts nothing.',
                       epilog='example: actctl up config/params/two_arms.yaml')
    p.add_argument('params_file')
    p.add_argument('--namespace', '-n', default='',
                   help='namespace of the arm of a file without arm entries')
    p.add_argument('--record-dir', help='record each arm to DIR/NAMESPACE.mcap')
    p.add_argument('--duration', type=float, help='stop after this many seconds')
    p.add_argument('--timeout', type=float, default=60.0,
                   help='seconds for every arm to answer')
    p.set_defaults(func=cmd_up)


def main(argv=None) -> int:
    ap = make_parser()
    args = ap.parse_args(argv)
    if getattr(args, 'wait', False) and args.timeout == 10.0:
        args.timeout = 120.0
    if getattr(args, 'rate', 1.0) is not None and getattr(args, 'rate', 1.0) <= 0:
        ap.error('--rate must be > 0')
    try:
        return args.func(args)
    except BrokenPipeError:  # e.g. `actctl list | head`
        sys.stderr.close()
        return EXIT_OK
    except UsageError as exc:
        ap.error(str(exc))  # exits 2 with the usage line
    except FileNotFoundError as exc:
        print(f'actctl: {exc}', file=sys.stderr)
        return EXIT_USAGE
    except RuntimeError as exc:
        from act_interface.ros.env import NetworkDiscoveryError
        if isinstance(exc, NetworkDiscoveryError):
            print(f'actctl: {exc}', file=sys.stderr)
            return EXIT_USAGE
        raise
    except Exception as exc:  # noqa: BLE001 - a clean message, not a traceback
        from act_interface.errors import ActError
        if isinstance(exc, ActError):
            print(f'actctl: {exc}', file=sys.stderr)
            return EXIT_NG
        raise
    return EXIT_OK


if __name__ == '__main__':
    sys.exit(main())
