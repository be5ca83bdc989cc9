"""A small rclpy client of the ACT interface, used by the demo, ``actctl`` and the tests.

``ActClient`` owns a node spun by a background executor, so calls block the caller only.
"""

from __future__ import annotations

import threading
import time

import numpy as np
import rclpy
from rclpy.action import ActionClient
from rclpy.executors import MultiThreadedExecutor

from act_interface import geometry
from act_interface.operations import BY_IDL, action_class, lookup, srv_class
from act_interface_msgs.msg import CarPosWithElbow, HgMatrix, LimitValue


def hg(xyz, rpy_deg=(0.0, 0.0, 0.0)) -> HgMatrix:
    """An HgMatrix from a position (ACT length units) and roll/pitch/yaw in degrees."""
    R = geometry.rpy_to_matrix(*np.radians(rpy_deg))
    m = np.hstack([R, np.asarray(xyz, dtype=float).reshape(3, 1)])
    return HgMatrix(data=[float(v) for v in m.reshape(12)])


def carpos(xyz, rpy_deg=(0.0, 0.0, 0.0), elbow: float = 0.0, struct_flag: int = 0):
    """A CarPosWithElbow from a position and roll/pitch/yaw in degrees."""
    return CarPosWithElbow(car_pos=hg(xyz, rpy_deg), elbow=float(elbow),
                           struct_flag=int(struct_flag))


def limits(pairs) -> list[LimitValue]:
    """LimitValue list from ``[(lower, upper), ...]``."""
    return [LimitValue(lower=float(lo), upper=float(hi)) for lo, hi in pairs]


def pose_of(car_pos: CarPosWithElbow) -> tuple[np.ndarray, np.ndarray]:
    """(position, rotation 3x3) of a CarPosWithElbow."""
    m = np.asarray(car_pos.car_pos.data, dtype=float).reshape(3, 4)
    return m[:, 3].copy(), m[:, :3].copy()


class ActCallError(RuntimeError):
    """No answer (service absent, timeout)."""


class ActClient:
    """Calls the ACT services and actions of one node namespace.

    :param namespace: the arm's namespace (``/arm1``); ``''`` for the root.
    :param context: an initialised rclpy context (the default one if ``None``).
    """

    def __init__(self, namespace: str = '', node_name: str = 'act_client', context=None):
        self.namespace = namespace.rstrip('/')
        self.node = rclpy.create_node(node_name, context=context)
        self._executor = MultiThreadedExecutor(num_threads=4, context=context)
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._executor.spin, daemon=True)
        self._thread.start()
        self._clients = {}
        self._action_clients = {}
        self._lock = threading.Lock()

    def _name(self, op) -> str:
        return f'{self.namespace}/{op.service}' if self.namespace else op.service

    def service_client(self, op):
        with self._lock:
            if op.idl not in self._clients:
                self._clients[op.idl] = self.node.create_client(srv_class(op), self._name(op))
            return self._clients[op.idl]

    def action_client(self, op):
        with self._lock:
            if op.idl not in self._action_clients:
                self._action_clients[op.idl] = ActionClient(self.node, action_class(op),
                                                            self._name(op))
            return self._action_clients[op.idl]

    def wait_for_node(self, timeout: float = 30.0) -> bool:
        """Wait until the node's getState service answers."""
        t_end = time.monotonic() + timeout
        op = BY_IDL['getState']
        c = self.service_client(op)
        if not c.wait_for_service(timeout_sec=timeout):
            return False
        # The first request can go unanswered: right after discovery the server may not yet
        # have matched this client's reply reader and drops the reply (rmw_fastrtps waits
        # ~100 ms for it; seen once in ~20 starts on a loaded machine).  Ask again.
        while True:
            left = t_end - time.monotonic()
            if left <= 0:
                return False
            try:
                self._wait(c.call_async(srv_class(op).Request()), min(2.0, left), op.idl)
                return True
            except ActCallError:
                continue

    @staticmethod
    def _wait(future, timeout: float, what: str):
        # Poll every 0.2 ms for the first 20 ms (a service answers in 1-3 ms; a done callback
        # would be no faster: the executor runs it one spin after the result arrives), then
        # back off to 5 ms: a long wait (a motion's result) must not keep taking the GIL from
        # a node's control loop in the same process.
        t0 = time.monotonic()
        t_end = t0 + timeout
        while not future.done():
            now = time.monotonic()
            if now > t_end:
                raise ActCallError(f'{what}: no answer within {timeout:g} s')
            time.sleep(0.0002 if now - t0 < 0.02 else 0.005)
        return future.result()

    def call(self, name: str, timeout: float = 10.0, **fields):
        """Call one operation; ``fields`` are the request fields (message values).

        :returns: the response message (``.return_id.id``, ``.return_id.comment``, out-values).
        """
        op = lookup(name)
        client = self.service_client(op)
        if not client.service_is_ready() and not client.wait_for_service(timeout_sec=timeout):
            raise ActCallError(f'{self._name(op)}: service not available')
        req = srv_class(op).Request(**fields)
        if op.motion:
            # Not idempotent: a lost reply must not queue the motion twice.
            return self._wait(client.call_async(req), timeout, op.idl)
        # Fast DDS can drop the first reply of a service while the client's reply reader is
        # still being matched; every non-motion operation is idempotent, so ask again.
        first = min(timeout, 3.0)
        try:
            return self._wait(client.call_async(req), first, op.idl)
        except ActCallError:
            if first >= timeout:
                raise
            return self._wait(client.call_async(req), timeout - first, op.idl)

    def send_motion(self, name: str, feedback=None, timeout: float = 10.0, **fields):
        """Send a motion as an action goal; returns the goal handle (accepted or not)."""
        op = lookup(name)
        ac = self.action_client(op)
        if not ac.server_is_ready() and not ac.wait_for_server(timeout_sec=timeout):
            raise ActCallError(f'{self._name(op)}: action server not available')
        goal = action_class(op).Goal(**fields)
        return self._wait(ac.send_goal_async(goal, feedback_callback=feedback), timeout,
                          op.idl + ' goal')

    def move(self, name: str, timeout: float = 120.0, feedback=None, **fields):
        """Run a motion through its action and wait for the result (``Result`` message)."""
        gh = self.send_motion(name, feedback=feedback, **fields)
        res = self._wait(gh.get_result_async(), timeout, name + ' result')
        return res.result

    def wait_idle(self, timeout: float = 120.0, poll: float = 0.02) -> int:
        """Poll getState until the MOVING bit is clear and nothing is queued; returns state."""
        t_end = time.monotonic() + timeout
        while True:
            st = self.call('getState').state
            if not st & 0x02:
                return st
            if time.monotonic() > t_end:
                raise ActCallError(f'still moving after {timeout:g} s')
            time.sleep(poll)

    def close(self) -> None:
        self._executor.shutdown()
        for ac in self._action_clients.values():
            ac.destroy()
        self.node.destroy_node()
        self._thread.join(timeout=2.0)
