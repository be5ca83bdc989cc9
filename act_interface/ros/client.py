"""A small rclpy client of the ACT interface, used by the demo, ``actctl`` and the tests.

``ActClient`` owns a node spun by a background executor (an ``EventsExecutor`` by default,
``ros/executors.py``), so calls block the caller only.  A call's wait ends by the future's
done callback (a ``threading.Event``), not by polling the future.
"""

from __future__ import annotations

import threading
import time
import uuid

import numpy as np
import rclpy
from action_msgs.msg import GoalStatus
from unique_identifier_msgs.msg import UUID

from act_interface import geometry
from act_interface.codes import MOVING
from act_interface.ros.actions import ReliableActionClient
from act_interface.ros.executors import DEFAULT_EXECUTOR, Spinner, create_executor
from act_interface.ros.operations import BY_IDL, OPERATIONS, action_class, lookup, srv_class
from act_interface_msgs.msg import CarPosWithElbow, HgMatrix, LimitValue

__all__ = ['ActCallError', 'ActClient', 'arm_frame_pose', 'carpos', 'hg', 'limits', 'pose_of']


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


def _hg4(data) -> np.ndarray:
    T = np.eye(4)
    T[:3, :4] = np.asarray(data, dtype=float).reshape(3, 4)
    return T


def arm_frame_pose(tcp_in_robot, robot_in_base, tcp_in_flange) -> np.ndarray:
    """The flange pose in the arm's own base frame (4x4, the caller's length unit) from the
    feedback pose and the two offsets (HgMatrix data or 4x4): ``robot_in_base @ tcp_in_robot
    @ inv(tcp_in_flange)``.  On the 2-axis robot this is the frame of its circular commands
    (J1 = X, J2 = Y), while getFeedbackPosCartesian reports the robot frame."""
    T, robot_in_base, tcp_in_flange = (
        np.asarray(x, dtype=float) if np.asarray(x).size == 16 else _hg4(x)
        for x in (tcp_in_robot, robot_in_base, tcp_in_flange))
    return robot_in_base @ T @ geometry.inv_transform(tcp_in_flange)


_TERMINAL = (GoalStatus.STATUS_SUCCEEDED, GoalStatus.STATUS_CANCELED, GoalStatus.STATUS_ABORTED)


class ActCallError(RuntimeError):
    """No answer (service absent, timeout)."""


class ActClient:
    """Calls the ACT services and actions of one node namespace.

    Every service and action client is created here, at once, and :meth:`wait_for_node`
    proves that the node has matched all of them before the first call goes out (a request
    sent earlier can have its answer dropped by the server, ``act_interface/ros/actions.py``).

    :param namespace: the arm's namespace (``/arm1``); ``''`` for the root.
    :param context: an initialised rclpy context (the default one if ``None``).
    :param executor: the executor kind of this client's node (``ros/executors.py``).
    """

    #: A goal request unanswered for this long is sent again with the same UUID (the server
    #: answers a repeated request with the same acceptance; the motion runs once).
    GOAL_RETRY_S = 1.0
    #: A result not received this long after the goal's status says it ended is asked again.
    RESULT_RETRY_S = 1.0
    #: How long a goal request is repeated before giving up (no answer at all). On an
    #: overloaded machine the node's DDS was seen to match a client's goal endpoints up to
    #: ~11 s after wait_for_node's proof; the repeats get through as soon as it has.
    GOAL_ANSWER_S = 60.0

    def __init__(self, namespace: str = '', node_name: str = 'act_client', context=None,
                 executor: str = DEFAULT_EXECUTOR):
        self.namespace = namespace.rstrip('/')
        self.node = rclpy.create_node(node_name, context=context)
        self._executor = create_executor(executor, context, num_threads=4)
        self._executor.add_node(self.node)
        self._lock = threading.Lock()
        self._matched = False
        # Actions first, services next, getState last: the node's discovery of the client's
        # endpoints arrives in creation order, so an answer to getState (the last one) shows
        # that the node has matched every reader created before it.
        self._action_clients = {
            op.idl: ReliableActionClient(self.node, action_class(op), self.full_name(op))
            for op in OPERATIONS if op.motion}
        last = BY_IDL['getState']
        self._clients = {op.idl: self.node.create_client(srv_class(op), self.full_name(op))
                         for op in OPERATIONS if op is not last}
        self._clients[last.idl] = self.node.create_client(srv_class(last), self.full_name(last))
        self._spinner = Spinner(self._executor, 'act_client_executor',
                                self.node.get_logger()).start()

    def full_name(self, op) -> str:
        """The service / action name of ``op`` in this client's namespace."""
        return f'{self.namespace}/{op.service}' if self.namespace else op.service

    def service_client(self, op):
        return self._clients[op.idl]

    def action_client(self, op):
        return self._action_clients[op.idl]

    def wait_for_node(self, timeout: float = 30.0) -> bool:
        """Wait until the node has matched every endpoint of this client; False on timeout.

        First every client sees its server (this side's matching), then getState is asked
        until it answers: the node has then matched every endpoint created before it.
        """
        if self._matched:
            return True
        t_end = time.monotonic() + timeout
        pending = [c.service_is_ready for c in self._clients.values()]
        pending += [a.server_is_ready for a in self._action_clients.values()]
        while pending:
            pending = [ready for ready in pending if not ready()]
            if time.monotonic() > t_end:
                return False
            if pending:
                time.sleep(0.01)
        op = BY_IDL['getState']
        c = self._clients[op.idl]
        while True:
            left = t_end - time.monotonic()
            if left <= 0:
                return False
            try:
                self._wait(c.call_async(srv_class(op).Request()), min(1.0, left), op.idl)
                self._matched = True
                return True
            except ActCallError:
                continue  # an answer dropped while the node was still matching: ask again

    def _ensure_matched(self, timeout: float, what: str) -> None:
        if not self._matched and not self.wait_for_node(timeout):
            raise ActCallError(f'{what}: the node {self.namespace or "/"} is not available '
                               f'(no answer within {timeout:g} s; is act_node running in '
                               f'this namespace and ROS_DOMAIN_ID?)')

    def wait_future(self, future, timeout: float, what: str = 'answer'):
        """Block until ``future`` (of one of this client's endpoints) is done; its result.

        :raises ActCallError: no answer within ``timeout`` s (``what`` names the call).
        """
        return self._wait(future, timeout, what)

    @staticmethod
    def _wait(future, timeout: float, what: str):
        # The wait behind every call of this client (a subclass may change it): woken by the
        # future's done callback, which the executor runs as soon as the answer is taken.
        if not future.done() and not _done_event([future]).wait(timeout) and not future.done():
            raise ActCallError(f'{what}: no answer within {timeout:g} s')
        return future.result()

    def call(self, name: str, timeout: float = 10.0, **fields):
        """Call one operation; ``fields`` are the request fields (message values).

        :returns: the response message (``.return_id.id``, ``.return_id.comment``, out-values).
        """
        op = lookup(name)
        self._ensure_matched(timeout, op.idl)
        client = self._clients[op.idl]
        req = srv_class(op).Request(**fields)
        if op.motion:
            # Not idempotent: a repeated request would queue the motion twice.
            return self._wait(client.call_async(req), timeout, op.idl)
        # Every non-motion operation is idempotent: a lost answer is asked again.
        first = min(timeout, 3.0)
        try:
            return self._wait(client.call_async(req), first, op.idl)
        except ActCallError:
            if first >= timeout:
                raise
            return self._wait(client.call_async(req), timeout - first, op.idl)

    def send_motion(self, name: str, feedback=None, timeout: float = GOAL_ANSWER_S, **fields):
        """Send a motion as an action goal; returns the goal handle (accepted or not).

        A goal unanswered for :attr:`GOAL_RETRY_S` is sent again with the same UUID; the node
        answers the repeat with the same acceptance, so the motion is queued once.
        """
        op = lookup(name)
        self._ensure_matched(timeout, op.idl)
        ac = self._action_clients[op.idl]
        goal = action_class(op).Goal(**fields)
        goal_id = UUID(uuid=list(uuid.uuid4().bytes))
        t_end = time.monotonic() + timeout
        futures = []
        answered = threading.Event()
        while True:
            futures.append(ac.send_goal_async(goal, feedback_callback=feedback,
                                              goal_uuid=goal_id))
            futures[-1].add_done_callback(lambda _f: answered.set())
            t_retry = min(t_end, time.monotonic() + self.GOAL_RETRY_S)
            while True:
                for f in futures:
                    if f.done():
                        return f.result()
                left = t_retry - time.monotonic()
                if left <= 0:
                    break
                answered.wait(left)
            if time.monotonic() >= t_end:
                raise ActCallError(f'{op.idl} goal: no answer within {timeout:g} s')

    def result(self, goal_handle, timeout: float = 120.0, what: str = 'motion'):
        """Wait for the result of an accepted goal (``GetResult`` response message).

        The result is asked again when the goal's status says it ended and no answer came.
        """
        t_end = time.monotonic() + timeout
        futures = [goal_handle.get_result_async()]
        answered = _done_event(futures)
        t_ended = None
        while True:
            for f in futures:
                if f.done():
                    return f.result()
            now = time.monotonic()
            if now > t_end:
                raise ActCallError(f'{what} result: no answer within {timeout:g} s')
            if goal_handle.status in _TERMINAL:
                t_ended = t_ended or now
                if now - t_ended > self.RESULT_RETRY_S:
                    futures.append(goal_handle.get_result_async())
                    futures[-1].add_done_callback(lambda _f: answered.set())
                    t_ended = now
            # Woken by an answer at once; otherwise look at the goal's status now and then.
            answered.wait(min(t_end - now, self.RESULT_RETRY_S / 4))

    def move(self, name: str, timeout: float = 120.0, feedback=None, **fields):
        """Run a motion through its action and wait for the result (``Result`` message)."""
        gh = self.send_motion(name, feedback=feedback, **fields)
        return self.result(gh, timeout, name).result

    def arm_frame_pose(self, tcp_in_flange=None, timeout: float = 10.0):
        """``(position, rotation 3x3)`` of the flange in the arm's base frame (the node's ACT
        length unit): the measured pose without the base offset (getBaseOffset) and the control
        point offset (:func:`arm_frame_pose`; the frame of the 2-axis robot's circular
        commands).

        :param tcp_in_flange: the control point offset set with setControlPointOffset
            (HgMatrix data or 4x4; the interface has no getter for it), default identity.
        """
        fb = self.call('getFeedbackPosCartesian', timeout=timeout).pos.car_pos.data
        robot_in_base = self.call('getBaseOffset', timeout=timeout).offset.data
        T = arm_frame_pose(fb, robot_in_base, np.eye(4) if tcp_in_flange is None else tcp_in_flange)
        return T[:3, 3].copy(), T[:3, :3].copy()

    def wait_idle(self, timeout: float = 120.0, poll: float = 0.02) -> int:
        """Poll getState until the MOVING bit is clear and nothing is queued; returns state."""
        t_end = time.monotonic() + timeout
        while True:
            st = self.call('getState').state
            if not st & MOVING:
                return st
            if time.monotonic() > t_end:
                raise ActCallError(f'still moving after {timeout:g} s')
            time.sleep(poll)

    def close(self) -> None:
        self._spinner.stop(timeout=2.0)
        for ac in self._action_clients.values():
            ac.destroy()
        self.node.destroy_node()


def _done_event(futures) -> threading.Event:
    """An event set once any of ``futures`` is done (by their done callbacks)."""
    event = threading.Event()
    for future in futures:
        future.add_done_callback(lambda _f: event.set())
    return event
