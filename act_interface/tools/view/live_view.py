"""``actctl view [-n NS ...]``: the page of live arms.

One rclpy context of its own: a node for the subscriptions (every arm's topics and TF) spun by
one executor thread, an :class:`~act_interface.ros.client.ActClient` and a
:class:`~act_interface.tools.view.caller.Caller` per arm, and the update loop, which sends each
arm's newest joint values at ``rate_hz`` at most (only when new ones came), the status and the
trail at 5 Hz.
"""

from __future__ import annotations

import sys
import threading
import time

__all__ = ['DEFAULT_RATE_HZ', 'LiveView']

#: Page updates per second at most (each sends the newest joint values of every arm).
DEFAULT_RATE_HZ = 30.0


class LiveView:
    """The live page.

    :param server: the running ``viser.ViserServer`` (:func:`~.server.start_server`).
    :param namespaces: the arms; empty: every ACT node found within ``discover_s``.
    :param read_only: no controls, nothing commanded.
    :param resolver: a :class:`~act_interface.tools.view.meshes.MeshResolver`.
    """

    def __init__(self, server, namespaces, read_only: bool, resolver,
                 rate_hz: float = DEFAULT_RATE_HZ, discover_s: float = 10.0):
        import rclpy  # noqa: PLC0415

        from act_interface.ros.executors import Spinner, create_executor
        from act_interface.tools.view.live import discover_arms, subscribe_tf
        from act_interface.tools.view.tf_tree import TfTree
        self.server = server
        self.period_s = 1.0 / rate_hz
        self.read_only = read_only
        self.resolver = resolver
        self._rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('act_view', context=self.context)
        self.tf = TfTree()
        self._tf_subs = subscribe_tf(self.node, self.tf)
        self._executor = create_executor('events', self.context)
        self._executor.add_node(self.node)
        self._spinner = Spinner(self._executor, 'act_view_executor',
                                self.node.get_logger()).start()
        if not namespaces:
            namespaces = discover_arms(self.node, discover_s)
            if not namespaces:
                print(f'actctl view: no ACT node found within {discover_s:g} s; waiting for '
                      f'one in the root namespace (give -n NS for another)', file=sys.stderr)
                namespaces = ['']
        self.arms = [self._arm(ns, i == 0) for i, ns in enumerate(namespaces)]
        self._stopping = threading.Event()
        self._thread = threading.Thread(target=self._loop, name='act_view_loop', daemon=True)
        self.updates = 0          # page updates with new joint values (for the bench's log)

    def _arm(self, namespace: str, frame: bool):
        from act_interface.ros.client import ActClient
        from act_interface.tools.view.caller import Caller
        from act_interface.tools.view.live import ArmFeed
        from act_interface.tools.view.live_arm import LiveArm
        ns = '/' + namespace.strip('/') if namespace.strip('/') else ''
        feed = ArmFeed(self.node, ns)
        client = ActClient(ns, node_name='act_view_client', context=self.context)
        caller = Caller(client, read_only=self.read_only).start()
        return LiveArm(self.server, feed, caller, self.resolver, frame)

    def start(self) -> LiveView:
        self._thread.start()
        return self

    def _loop(self) -> None:
        next_t = time.monotonic()
        while not self._stopping.is_set():
            now = time.monotonic()
            for arm in self.arms:
                try:
                    if arm.update(self.tf, now):
                        self.updates += 1
                        self.server.flush()     # no 16 ms window: the page gets it now
                except Exception as exc:  # noqa: BLE001 - one arm's fault: said, page goes on
                    print(f'actctl view: {arm.namespace or "/"}: update failed: '
                          f'{type(exc).__name__}: {exc}', file=sys.stderr)
                    time.sleep(1.0)
            next_t += self.period_s
            delay = next_t - time.monotonic()
            if delay < 0:            # behind (a loaded machine): no catching up in a burst
                next_t = time.monotonic()
            self._stopping.wait(max(0.0, delay))

    def stop(self) -> None:
        self._stopping.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)
        for arm in self.arms:
            arm.close()
            arm.caller.client.close()
        self._spinner.stop(timeout=2.0)
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)
