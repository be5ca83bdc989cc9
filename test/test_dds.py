"""A round trip through real DDS on loopback: an ACT service and an ACT action.

Uses the harness in conftest.py (loopback discovery, a domain of its own).
"""

import os
import threading
import time

import pytest
import rclpy
from rclpy.action import ActionClient, ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from ros_helpers import WAIT_S, wait_future, wait_until

from act_interface_msgs.action import MovePTPJointAbs as MovePTPJointAbsAction
from act_interface_msgs.msg import ReturnId
from act_interface_msgs.srv import MovePTPJointAbs, ServoON

pytestmark = pytest.mark.ros


@pytest.fixture
def ros():
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    server = rclpy.create_node('dds_test_server', context=ctx)
    client = rclpy.create_node('dds_test_client', context=ctx)
    ex = MultiThreadedExecutor(num_threads=4, context=ctx)
    ex.add_node(server)
    ex.add_node(client)
    spin = threading.Thread(target=ex.spin, daemon=True)
    spin.start()
    yield server, client
    ex.shutdown()
    # the spin thread first: a node destroyed while it still waits frees the action client
    # under it ("action client pointer is invalid", seen in CI)
    spin.join(timeout=5)
    # action clients and servers too, only now: destroyed while the executor spins, one can be
    # freed between the executor collecting it and adding it to its wait set (the same error)
    for node in (server, client):
        for waitable in list(node.waitables):
            waitable.destroy()
    server.destroy_node()
    client.destroy_node()
    rclpy.try_shutdown(context=ctx)


def test_environment_is_loopback(ros_domain_id):
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert os.environ['ROS_DOMAIN_ID'] == str(ros_domain_id)


def test_service_round_trip(ros):
    server, client = ros

    def servo_on(req, res):
        res.return_id = ReturnId(id=ReturnId.OK, comment='servo on')
        return res

    def move(req, res):
        if len(req.joint_points) != 6:
            res.return_id = ReturnId(
                id=ReturnId.VALUE_ERR,
                comment=f'expected 6 joint values, got {len(req.joint_points)}')
        else:
            res.return_id = ReturnId(id=ReturnId.OK, comment='')
        return res

    server.create_service(ServoON, 'servo_on', servo_on)
    server.create_service(MovePTPJointAbs, 'move_ptp_joint_abs', move)
    c1 = client.create_client(ServoON, 'servo_on')
    c2 = client.create_client(MovePTPJointAbs, 'move_ptp_joint_abs')
    assert c1.wait_for_service(timeout_sec=WAIT_S) and c2.wait_for_service(timeout_sec=WAIT_S)
    assert wait_future(c1.call_async(ServoON.Request())).return_id.id == ReturnId.OK
    bad = wait_future(c2.call_async(MovePTPJointAbs.Request(joint_points=[1.0, 2.0])))
    assert bad.return_id.id == ReturnId.VALUE_ERR and 'got 2' in bad.return_id.comment
    good = wait_future(c2.call_async(MovePTPJointAbs.Request(joint_points=[0.0] * 6)))
    assert good.return_id.id == ReturnId.OK


def test_action_feedback_and_cancel(ros):
    server, client = ros
    group = ReentrantCallbackGroup()
    cancelled = threading.Event()

    def execute(goal_handle):
        steps = int(goal_handle.request.joint_points[0])
        for i in range(steps):
            if goal_handle.is_cancel_requested:
                goal_handle.canceled()
                cancelled.set()
                return MovePTPJointAbsAction.Result(
                    return_id=ReturnId(id=ReturnId.OK, comment='stopped by cancel'))
            fb = MovePTPJointAbsAction.Feedback(progress=(i + 1) / steps,
                                                joint_pos=[float(i)] * 6)
            goal_handle.publish_feedback(fb)
            time.sleep(0.02)
        goal_handle.succeed()
        return MovePTPJointAbsAction.Result(return_id=ReturnId(id=ReturnId.OK, comment='done'))

    ActionServer(server, MovePTPJointAbsAction, 'move_ptp_joint_abs', execute,
                 goal_callback=lambda g: GoalResponse.ACCEPT,
                 cancel_callback=lambda g: CancelResponse.ACCEPT, callback_group=group)
    ac = ActionClient(client, MovePTPJointAbsAction, 'move_ptp_joint_abs')
    assert ac.wait_for_server(timeout_sec=WAIT_S)

    # A goal that runs to the end, with feedback.
    feedback = []
    gh = wait_future(ac.send_goal_async(MovePTPJointAbsAction.Goal(joint_points=[5.0] * 6),
                                  feedback_callback=lambda m: feedback.append(m.feedback.progress)))
    assert gh.accepted
    res = wait_future(gh.get_result_async())
    assert res.result.return_id.comment == 'done'
    # Feedback and result travel on different topics: the last feedback may come after.
    wait_until(lambda: feedback and feedback[-1] >= 1.0 - 1e-9, what='the last feedback')
    assert feedback == sorted(feedback) and feedback[-1] == pytest.approx(1.0)

    # A long goal cancelled part-way.
    feedback.clear()
    gh = wait_future(ac.send_goal_async(MovePTPJointAbsAction.Goal(joint_points=[500.0] * 6),
                                        feedback_callback=lambda m: feedback.append(1)))
    wait_until(lambda: feedback, what='the long goal under way')
    cancel = wait_future(gh.cancel_goal_async())
    assert len(cancel.goals_canceling) == 1
    res = wait_future(gh.get_result_async())
    assert cancelled.is_set() and res.result.return_id.comment == 'stopped by cancel'
