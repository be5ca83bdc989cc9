"""What the trajectory controller tells of itself, as joint_trajectory_controller (JTC) does:
the ``controller_state`` topic (control_msgs/JointTrajectoryControllerState) at a steady rate
whether a trajectory runs or not, and the ``query_state`` service
(control_msgs/QueryTrajectoryState: the running trajectory's reference at a given time).

The message shapes are JTC's with a position command interface and position + velocity state
interfaces: ``reference`` has positions, velocities and accelerations, ``feedback`` and
``error`` positions and velocities, ``output`` the commanded positions.  Stamps and the time of
a query are the node's clock (:class:`~act_interface.ros.clock.StampClock`).
"""

from __future__ import annotations

from builtin_interfaces.msg import Duration
from control_msgs.msg import JointTrajectoryControllerState
from control_msgs.srv import QueryTrajectoryState
from rclpy.callback_groups import ReentrantCallbackGroup
from trajectory_msgs.msg import JointTrajectoryPoint

__all__ = ['TrajectoryState', 'duration_msg', 'point_msg']


def duration_msg(t_s: float) -> Duration:
    """A ``builtin_interfaces/Duration`` of ``t_s`` seconds; negative before a trajectory's
    stamp (as JTC's time_from_start: ``sec`` < 0, ``nanosec`` in [0, 1e9))."""
    ns = int(round(t_s * 1e9))
    return Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def point_msg(q, qd=None, qdd=None, t_s: float | None = None) -> JointTrajectoryPoint:
    """A trajectory point of the given fields (``None``: left empty)."""
    p = JointTrajectoryPoint(positions=[float(v) for v in q])
    if qd is not None:
        p.velocities = [float(v) for v in qd]
    if qdd is not None:
        p.accelerations = [float(v) for v in qdd]
    if t_s is not None:
        p.time_from_start = duration_msg(t_s)
    return p


class TrajectoryState:
    """The controller_state publisher and the query_state service of one arm.

    :param node: the rclpy node (its ``clock``, ``send`` is not used: not recorded).
    :param core: the :class:`~act_interface.core.ActCore`.
    :param prefix_name: ``name -> topic name`` beside the action.
    :param rates: the node's run-time rates (``controller_state_rate_hz``: 0 = every cycle).
    """

    def __init__(self, node, core, prefix_name, rates: dict):
        self.node = node
        self.core = core
        self.rates = rates
        self.joint_names = list(core.cfg.joint_names)
        self.pub = node.create_publisher(JointTrajectoryControllerState,
                                         prefix_name('controller_state'), 10)
        self.srv = node.create_service(QueryTrajectoryState, prefix_name('query_state'),
                                       self._query, callback_group=ReentrantCallbackGroup())
        self.published = 0
        self._due = 0.0
        self._t_s = 0.0      # the trajectory time of the last reference (JTC keeps it)

    def publish(self, snap, now: float) -> None:
        """controller_state when due (the control loop calls it each cycle; ``now``:
        monotonic s)."""
        rate = self.rates.get('controller_state_rate_hz', 0.0)
        if rate > 0.0:
            if now < self._due:
                return
            self._due = max(self._due + 1.0 / rate, now)
        traj = self.core.trajectories
        fb = None
        run = traj.active_run()
        if run is not None:
            fb = run.feedback()
        if fb is not None:
            desired, self._t_s = fb.desired, fb.t_s
        elif traj.last_command is not None:
            desired = traj.last_command
        else:
            q = self.core.executor.command()[0]
            desired = (q, 0.0 * q, 0.0 * q)
        msg = JointTrajectoryControllerState()
        msg.header.stamp = self.node.clock.now_msg()
        msg.joint_names = self.joint_names
        msg.reference = point_msg(*desired, t_s=self._t_s)
        msg.feedback = point_msg(snap.q, snap.qd, t_s=self._t_s)
        msg.error = point_msg(desired[0] - snap.q, desired[1] - snap.qd, t_s=self._t_s)
        msg.output = point_msg(desired[0])   # position-controlled drives: the command
        msg.speed_scaling_factor = 1.0
        self.pub.publish(msg)
        self.published += 1

    def _query(self, request, response):
        """The running trajectory's reference at ``request.time`` (the node's clock)."""
        response.name = self.joint_names
        t_ns = request.time.sec * 1_000_000_000 + request.time.nanosec
        answer = self.core.trajectories.query(t_ns)
        if isinstance(answer, str):
            response.success, response.message = False, answer
            snap = self.core.snapshot()   # JTC answers the measured state (no accelerations)
            q, qd, qdd = snap.q, snap.qd, []
        else:
            response.success, response.message = True, ''
            q, qd, qdd = answer
        response.position = [float(v) for v in q]
        response.velocity = [float(v) for v in qd]
        response.acceleration = [float(v) for v in qdd]
        return response
