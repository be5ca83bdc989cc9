"""``make view``: the node on the simulated arm, the demo's pick-and-place in a loop, and the
page, with its address printed; Ctrl-C stops all three.

``python -m act_interface.tools.view.session [--robot articulated_6axis] [--port 8080]``

The node (``act_node``) and the page (``actctl view``) run as their own processes, as a user
would start them; this program is the demo's ACT client, looping
:func:`act_interface.tools.demo.pick_and_place_cycle` (the part carried to and fro).  The page's
controls act on the same node: a Servo OFF or Stop clicked there ends the cycle under way (its
failures are printed) and the next cycle starts again with servo on.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import time

__all__ = ['main']

NAMESPACE = '/demo'


def _start_view(port: int) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen([sys.executable, '-m', 'act_interface.tools.cli', 'view', '-n',
                             NAMESPACE, '--port', str(port)], stdout=subprocess.PIPE,
                            text=True, start_new_session=True)
    line = proc.stdout.readline()
    match = re.match(r'view: (http://\S+)', line)
    if not match:
        proc.wait(timeout=30)
        raise SystemExit(f'make view: actctl view did not start (exit {proc.returncode})')
    return proc, match.group(1)


def _stop(proc: subprocess.Popen) -> int:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--robot', default='articulated_6axis')
    ap.add_argument('--port', type=int, default=8080)
    ap.add_argument('--cycles', type=int, default=0, help='stop after this many loops '
                    '(default 0: until Ctrl-C)')
    args = ap.parse_args(argv)
    from act_interface.ros import env as ros_env
    ros_env.configure(claim_domain=True)     # loopback (forced by the Makefile), own domain
    from act_interface.tools.demo import LAYOUTS, pick_and_place_cycle, start_node, stop_node
    layout = LAYOUTS.get(args.robot, LAYOUTS['default'])
    extra = ['-p', f'objects:={layout["objects"]}'] if layout.get('objects') else []
    node = start_node(args.robot, NAMESPACE, None, extra=extra)
    view, url = _start_view(args.port)
    print(f'\n    the page: {url}\n', flush=True)

    def interrupt(_signum, _frame):
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, interrupt)     # as Ctrl-C: the finally below stops all
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from act_interface.ros.client import ActCallError, ActClient
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    client = ActClient(NAMESPACE, node_name='act_view_demo')
    loops = 0
    try:
        if not client.wait_for_node(timeout=120.0):
            print('make view: the node did not come up', file=sys.stderr)
            return 1
        while not args.cycles or loops < args.cycles:
            t0 = time.monotonic()
            try:
                result = pick_and_place_cycle(client, layout, repeats=2)
            except ActCallError as exc:
                print(f'demo loop: {exc}', file=sys.stderr)
                time.sleep(1.0)
                continue
            loops += 1
            state = 'ok' if result['ok'] else 'failed: ' + '; '.join(result['failures'][:3])
            print(f'demo loop {loops}: 2 pick-and-place cycles in {time.monotonic() - t0:.1f} s '
                  f'({state})', flush=True)
        return 0
    except KeyboardInterrupt:
        return 0
    finally:
        client.close()
        rclpy.try_shutdown()
        _stop(view)
        stop_node(node)
        print('make view: stopped', file=sys.stderr)


if __name__ == '__main__':
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    sys.exit(main())
