"""The topics of the control loop: joint_states (SI), tcp_pose (m, robot frame), status, tf,
/diagnostics and /clock.

Each topic has its own rate (a node parameter; 0 = every command cycle); the loop calls
:meth:`LoopPublishers.publish` once per cycle with the core's snapshot.  Every message goes
out through the node's ``send`` (publish, count, record).  Stamps come from the node's
:class:`~act_interface.ros.clock.StampClock` (wall clock or simulated time); ``tcp_pose`` and
``status`` are in the arm's ``<frame_prefix>robot`` frame, the frame of the TF tree.
"""

from __future__ import annotations

import time

from geometry_msgs.msg import PoseStamped
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState

from act_interface import geometry
from act_interface.codes import ALARM_RECORDER_FAULT, WARNING
from act_interface.ros.clock import stamp_msg
from act_interface.ros.convert import carpos_msg
from act_interface_msgs.msg import Alarm, Status

__all__ = ['JOINT_STATES_QOS', 'LoopPublishers']

#: What the joint_states publisher offers (reliable, volatile, depth 50); a bag records it so.
JOINT_STATES_QOS = QoSProfile(depth=50)


class LoopPublishers:
    """Publishers of joint_states, tcp_pose and status, and the loop's share of tf,
    /diagnostics and /clock, for one node.

    :param node: the rclpy node that owns the publishers (its ``send``, ``clock``).
    :param core: the :class:`~act_interface.core.ActCore` (ACT units of the status message).
    :param frame_id: the frame of tcp_pose and status (``<frame_prefix>robot``).
    :param rates: ``{rate parameter name: Hz}``, read every cycle (a parameter change applies
        at once).
    :param frames: the node's :class:`~act_interface.ros.frames.FramePublishers` or ``None``.
    :param diagnostics: the node's :class:`~act_interface.ros.diagnostics.Diagnostics` or
        ``None``.
    :param joint_states: publish ``joint_states`` (false: the ros2_control backend reads the
        arm's own on that topic; one publisher per joint_states topic).
    """

    def __init__(self, node, core, frame_id: str, rates: dict, frames=None, diagnostics=None,
                 joint_states: bool = True):
        self.node = node
        self.core = core
        self.cfg = core.cfg
        self.frame_id = frame_id
        self.rates = rates
        self.send = node.send
        self.clock = node.clock
        self.frames = frames
        self.diagnostics = diagnostics
        self.pub_joint_states = (node.create_publisher(JointState, 'joint_states',
                                                       JOINT_STATES_QOS)
                                 if joint_states else None)
        self.pub_status = node.create_publisher(Status, 'status', 10)
        self.pub_pose = node.create_publisher(PoseStamped, 'tcp_pose', 10)
        self.joint_names = [j.name for j in self.cfg.joints]
        if self.cfg.gripper is not None:
            self.joint_names.append(self.cfg.gripper.joints[0])

    def publishers(self) -> dict:
        """``{key: publisher}`` of the topics this object records."""
        pubs = {'joint_states': self.pub_joint_states, 'tcp_pose': self.pub_pose,
                'status': self.pub_status}
        return {key: pub for key, pub in pubs.items() if pub is not None}

    def publish(self, snap, due: dict) -> None:
        """Publish what is due at this cycle; ``due`` holds each rate's next time (monotonic s)."""
        now = time.monotonic()

        def is_due(key: str) -> bool:
            rate = self.rates[key]
            if rate <= 0.0:
                return True
            nxt = due.get(key, 0.0)
            if now >= nxt:
                due[key] = max(nxt + 1.0 / rate, now)
                return True
            return False

        self.clock.tick(snap)
        stamp = stamp_msg(self.clock.stamp_ns(snap))
        if self.pub_joint_states is not None and is_due('joint_state_rate_hz'):
            self.send('joint_states', self.pub_joint_states, self.joint_state_msg(snap, stamp),
                      snap.stamp_ns)
        if is_due('pose_rate_hz'):
            self.send('tcp_pose', self.pub_pose, self.pose_msg(snap, stamp), snap.stamp_ns)
        if is_due('status_rate_hz'):
            st = self.status_msg(snap)
            st.header.stamp = stamp
            self.send('status', self.pub_status, st, snap.stamp_ns)
        if self.frames is not None:
            self.frames.update_static(snap.stamp_ns)
            if is_due('tf_rate_hz'):
                self.frames.publish_moving(snap, stamp)
        if self.diagnostics is not None and is_due('diagnostics_rate_hz'):
            self.send('diagnostics', self.diagnostics.pub, self.diagnostics.message(snap, stamp),
                      snap.stamp_ns)

    def joint_state_msg(self, snap, stamp) -> JointState:
        """The arm's joints (rad, m) and the gripper's first joint, as measured."""
        js = JointState()
        js.header.stamp = stamp
        js.name = self.joint_names
        pos, vel, eff = snap.q.tolist(), snap.qd.tolist(), snap.effort.tolist()
        if len(snap.gripper_q):
            pos.append(float(snap.gripper_q[0]))
            vel.append(float(snap.gripper_qd[0]))
            eff.append(float(snap.gripper_effort[0]))
        js.position, js.velocity, js.effort = pos, vel, eff
        return js

    def pose_msg(self, snap, stamp) -> PoseStamped:
        """The control point's pose in the robot coordinate system (m, quaternion)."""
        ps = PoseStamped()
        ps.header.stamp = stamp
        ps.header.frame_id = self.frame_id
        T = snap.tcp_in_robot
        ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = (float(v) for v in T[:3, 3])
        (ps.pose.orientation.x, ps.pose.orientation.y, ps.pose.orientation.z,
         ps.pose.orientation.w) = geometry.matrix_to_quat(T[:3, :3])
        return ps

    def status_msg(self, snap) -> Status:
        """The status message (ACT units) of a snapshot, without its stamp."""
        core = self.core
        st = Status()
        st.header.frame_id = self.frame_id
        st.state = snap.state
        st.alarms = [Alarm(code=a.code, type=a.type, description=a.description)
                     for a in snap.alarms]
        recorder = self.node.recorder   # the recording's failure, if it failed
        failure = recorder.failure if recorder is not None else ''
        if failure:
            st.alarms.append(Alarm(code=ALARM_RECORDER_FAULT, type=WARNING,
                                   description=f'recording failed: {failure}'))
        st.queue_length = snap.queue_length
        st.queue_depth = self.cfg.queue_depth
        st.progress = snap.progress
        st.joint_pos = core.joints_from_si(snap.q)
        if self.cfg.gripper is not None and len(snap.gripper_q):
            st.gripper_ratio = float(self.cfg.gripper.ratio(float(snap.gripper_q[0])))
        st.car_pos = carpos_msg(core.carpos_of(snap))
        st.spd_ratio_joint = core.settings_ops.speed_ratio_pct('joint')
        st.spd_ratio_cartesian = core.settings_ops.speed_ratio_pct('cart')
        st.units = core.units.mode
        return st
