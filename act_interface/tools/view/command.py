"""``actctl view``: its options, and the run (serve until Ctrl-C / SIGTERM).

``actctl view [-n NS ...] [--port 8080] [--host 127.0.0.1] [--token T] [--read-only]``: the
live arms; ``actctl view BAG.mcap [-n NS]``: a recording with a timeline.  The page's address
is printed on the first line of stdout (``view: http://...``), with the token when one is
required.
"""

from __future__ import annotations

import os
import signal
import sys
import threading

__all__ = ['add_parser', 'cmd_view']

EPILOG = ('examples: actctl view -n /demo; actctl view -n /left /right --port 8081; '
          'actctl view bags/demo_articulated_6axis.mcap; actctl view --host 0.0.0.0 '
          '(another computer: a token is printed, needed in the URL); actctl view --read-only')


def add_parser(sub) -> None:
    """Register ``view`` on actctl's subparsers."""
    p = sub.add_parser('view', help='the arms live in 3D in a web page, with their status and '
                       'controls (or a bag with a timeline)',
                       description='Serve a page (http://127.0.0.1:8080/ by default) showing '
                       'each arm in 3D from its robot_description, live from joint_states, '
                       'with its control point\'s trail, the Cartesian soft-limit box, the '
                       'frames robot and tcp, its status, and controls that call the ACT '
                       'services (servo, alarms, pause/resume/stop, home, gripper, speeds, '
                       'jog). With a bag: the recording, from its own robot model, with a '
                       'timeline. Only this computer can open it unless --host says otherwise; '
                       'any other host needs the token.', epilog=EPILOG)
    p.add_argument('bag', nargs='?', help='an MCAP bag to show instead of live arms')
    p.add_argument('--namespace', '-n', nargs='+', action='extend', default=[], metavar='NS',
                   help='the arms\' namespaces (default: every ACT node found; with a bag: '
                   'the bag\'s arm, or the one named)')
    p.add_argument('--port', type=int, default=8080,
                   help='TCP port (default %(default)s; the next free one when busy; 0 any)')
    p.add_argument('--host', default='127.0.0.1',
                   help='address to bind (default %(default)s: this computer only). Any host '
                   'but 127.0.0.1, localhost and ::1 requires a token')
    p.add_argument('--token', default=None,
                   help='the token the page requires (16-128 letters, digits, - and _; '
                   'default: a random one when --host is not loopback)')
    p.add_argument('--read-only', action='store_true',
                   help='show only: no controls, nothing is commanded')
    p.add_argument('--rate', type=float, default=None, metavar='HZ',
                   help='page updates per second at most (default 30)')
    p.add_argument('--package-path', action='append', default=[], metavar='DIR',
                   help='where package:// meshes are (a package folder or a folder of '
                   'them); also ROS_PACKAGE_PATH and the ament index')
    p.add_argument('--timeout', type=float, default=10.0,
                   help='seconds to look for ACT nodes when no -n is given')
    p.add_argument('--duration', type=float, default=None, metavar='S',
                   help='stop after this many seconds (default: until Ctrl-C / SIGTERM)')
    p.set_defaults(func=cmd_view)


def _stop_event(duration_s: float | None) -> threading.Event:
    stop = threading.Event()

    def on_signal(_signum, _frame):
        stop.set()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, on_signal)
    if duration_s is not None:
        threading.Timer(duration_s, stop.set).start()
    return stop


def cmd_view(args) -> int:
    """Serve until a signal; the exit code (0; 2 for bad options, with the reason)."""
    from act_interface.tools.view.access import make_access
    from act_interface.tools.view.errors import ViewError
    from act_interface.tools.view.meshes import MeshResolver
    from act_interface.tools.view.server import start_server
    rate = 30.0 if args.rate is None else args.rate
    if not 0 < rate <= 250:
        print('actctl view: --rate must be in (0, 250] updates per second', file=sys.stderr)
        return 2
    if not 0 <= args.port <= 65535:
        print('actctl view: --port must be 0-65535', file=sys.stderr)
        return 2
    resolver = MeshResolver(tuple(args.package_path))
    try:
        access = make_access(args.host, args.token)
        if args.bag is not None:
            if not os.path.isfile(args.bag):
                raise ViewError(f'no such bag: {args.bag}', 'give the path of an .mcap file')
            from act_interface.tools.view.playback import BagView, load_recording
            recording = load_recording(args.bag, args.namespace[0] if args.namespace else None)
        else:
            from act_interface.ros import env as ros_env
            ros_env.configure()
        server, _refused = start_server(access, args.port, 'act_interface')
    except ViewError as exc:
        print(f'actctl view: {exc}', file=sys.stderr)
        return 2
    stop = _stop_event(args.duration)
    try:
        if args.bag is not None:
            view = BagView(server, recording, resolver).start()
            what = f'bag {args.bag}'
        else:
            from act_interface.tools.view.live_view import LiveView
            view = LiveView(server, args.namespace, args.read_only, resolver, rate_hz=rate,
                            discover_s=args.timeout).start()
            what = 'arms ' + ', '.join(a.namespace or '/' for a in view.arms)
        url = access.url(server.get_port())
        print(f'view: {url}', flush=True)
        print(f'actctl view: {what}' + (' (read-only)' if args.read_only else '') +
              ('' if access.token is None else f'; token required: {access.token}') +
              '; Ctrl-C stops', file=sys.stderr, flush=True)
        stop.wait()
    except ViewError as exc:
        print(f'actctl view: {exc}', file=sys.stderr)
        return 2
    finally:
        try:
            if 'view' in locals():
                view.stop()
        finally:
            server.stop()
    return 0
