"""The page (``actctl view``): joint_states-to-page latency in the browser, and the page
server's CPU per arm.

Run as a script (``python test/benchmarks/bench_view.py [--seconds 20]``).

``act_node`` processes (6-axis, real time: every stamp is the wall clock) move their arm to and
fro; ``actctl view`` serves them; Debian's headless Chromium (Playwright) opens the page, whose
panel shows the stamp of the joint values on screen.  A MutationObserver in the page notes
``Date.now()`` when that stamp changes: latency = the page's receive time - the joint_states
stamp, on the same clock (this machine's).  Baseline in the same run: the same joint_states
received by a plain rclpy subscription in this process (DDS alone).  CPU: user + system time
of the ``actctl view`` process over the window (/proc), with one arm and with two.
"""

from __future__ import annotations

import argparse
import os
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

from view_helpers import Browser, ViewProcess, page_stamp, wait_connected, wait_page  # noqa: E402

OBSERVER_JS = '''() => {
  window.__stamps = [];
  let last = null;
  const look = () => {
    const el = document.querySelector('.act-view-stamp');
    const s = el && el.getAttribute('data-stamp');
    if (s && s !== '-' && s !== last) { last = s; window.__stamps.push([Date.now(), +s]); }
  };
  new MutationObserver(look).observe(document.body,
      {subtree: true, childList: true, characterData: true, attributes: true});
}'''


FRAMES_JS = '''() => {
  window.__frames = 0;
  const count = () => { window.__frames++; requestAnimationFrame(count); };
  requestAnimationFrame(count);
}'''


def _cpu_s(pid: int) -> float:
    fields = open(f'/proc/{pid}/stat').read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def _pct(values, p):
    return float(np.percentile(np.asarray(values, dtype=float), p))


def _mover(namespace: str, stop: threading.Event, context) -> threading.Thread:
    """Move the arm's J1 to and fro until ``stop`` (a real motion: the page has work)."""
    from act_interface.ros.client import ActClient

    def run():
        client = ActClient(namespace, node_name=f'bench_view_mover_{namespace.strip("/")}',
                           context=context)
        try:
            assert client.wait_for_node(timeout=120.0), f'{namespace}: no node'
            client.call('servoON')
            client.call('setSpeedJoint', spd_ratio=30)
            sign = 1.0
            while not stop.is_set():
                client.move('movePTPJointRel', joint_points=[sign * 40.0, 0, 0, 0, 0, 0])
                sign = -sign
        finally:
            client.close()
    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread


def _dds_baseline(context, namespace: str, samples: list) -> object:
    import rclpy
    from sensor_msgs.msg import JointState
    node = rclpy.create_node('bench_view_baseline', context=context)

    def on_joints(msg):
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        samples.append(time.time() - stamp)
    node.create_subscription(JointState, f'{namespace}/joint_states', on_joints, 50)
    return node


def window(browser, namespaces, seconds: float) -> dict:
    """One ``actctl view`` of ``namespaces``: the page's latency and the server's CPU."""
    view = ViewProcess(*(['-n', *namespaces]), '--port', '0')
    try:
        page = browser.page(view.url)
        wait_connected(page)
        wait_page(lambda: page_stamp(page), 'the page shows joint_states')
        page.evaluate(OBSERVER_JS)
        page.evaluate(FRAMES_JS)
        cpu0, t0 = _cpu_s(view.proc.pid), time.monotonic()
        wait_page(lambda: time.monotonic() - t0 >= seconds, 'the window', seconds + 60)
        cpu1, t1 = _cpu_s(view.proc.pid), time.monotonic()
        stamps = page.evaluate('window.__stamps')
        frames = page.evaluate('window.__frames')
        errors = list(page.console_errors)
        page.close()
    finally:
        view.stop()
    received = np.array([r for r, _ in stamps]) / 1000.0
    latency_ms = (received - np.array([s for _, s in stamps])) * 1000.0
    return {'arms': len(namespaces), 'updates': len(stamps),
            'rate_hz': len(stamps) / max(received[-1] - received[0], 1e-9) if len(stamps) > 1
            else 0.0, 'p50_ms': _pct(latency_ms, 50), 'p99_ms': _pct(latency_ms, 99),
            'max_ms': float(latency_ms.max()), 'cpu_pct': 100.0 * (cpu1 - cpu0) / (t1 - t0),
            'frames_hz': frames / (t1 - t0),
            'console_errors': errors}


def _dds_window(context, namespace: str, seconds: float) -> list:
    """joint_states latency of a plain rclpy subscription over ``seconds`` (s, each)."""
    from act_interface.ros.executors import Spinner, create_executor
    samples: list = []
    node = _dds_baseline(context, namespace, samples)
    executor = create_executor('events', context)
    executor.add_node(node)
    spinner = Spinner(executor, 'bench_view_baseline').start()
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        time.sleep(0.1)
    spinner.stop(timeout=2.0)
    node.destroy_node()
    return samples


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seconds', type=float, default=20.0, help='measuring window per case')
    a = ap.parse_args(argv)
    import rclpy

    from act_interface.tools.demo import start_node, stop_node
    # Only the nodes a window needs: on 2 cores every process more takes CPU from the
    # software-rendered browser whose latency is measured.
    nodes = [start_node('articulated_6axis', '/bench_view1', None)]
    context = rclpy.Context()
    rclpy.init(context=context)
    stop = threading.Event()
    movers = [_mover('/bench_view1', stop, context)]
    browser = Browser()
    try:
        one = window(browser, ['/bench_view1'], a.seconds)
        dds = _dds_window(context, '/bench_view1', min(a.seconds, 10.0))   # page closed
        nodes.append(start_node('articulated_6axis', '/bench_view2', None))
        movers.append(_mover('/bench_view2', stop, context))
        two = window(browser, ['/bench_view1', '/bench_view2'], a.seconds)
    finally:
        browser.close()
        stop.set()
        for mover in movers:
            mover.join(timeout=60.0)
        rclpy.try_shutdown(context=context)
        for node in nodes:
            stop_node(node)
    dds_ms = np.asarray(dds) * 1000.0
    print('page latency, joint_states stamp -> the page shows it (browser clock = this '
          'machine\'s)')
    for w in (one, two):
        print(f'  {w["arms"]} arm(s): p50 {w["p50_ms"]:.1f} ms p99 {w["p99_ms"]:.1f} ms max '
              f'{w["max_ms"]:.1f} ms ({w["updates"]} updates, {w["rate_hz"]:.1f} Hz; the page '
              f'drew {w["frames_hz"]:.1f} frames/s); server CPU {w["cpu_pct"]:.1f} % of a core '
              f'= {w["cpu_pct"] / w["arms"]:.1f} % per arm; console errors '
              f'{len(w["console_errors"])}')
    print(f'  baseline: DDS alone (rclpy subscription, same joint_states, page closed): p50 '
          f'{_pct(dds_ms, 50):.2f} ms p99 {_pct(dds_ms, 99):.2f} ms ({len(dds_ms)} messages)')
    print(f'view latency: p50 {one["p50_ms"]:.1f} ms p99 {one["p99_ms"]:.1f} ms; dds p50 '
          f'{_pct(dds_ms, 50):.2f} ms p99 {_pct(dds_ms, 99):.2f} ms; rate {one["rate_hz"]:.1f} '
          f'Hz; cpu per arm {one["cpu_pct"]:.1f} % (1 arm) {two["cpu_pct"] / 2:.1f} % (2 arms)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
