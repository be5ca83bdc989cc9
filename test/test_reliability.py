"""No lost goals or answers: the causes found (act_interface/ros/actions.py), each held.

- a goal request repeated with the same UUID (what the client does when an answer is lost)
  is answered again and runs once;
- the client's futures complete even when the answer arrives before the future is
  registered (the rclpy ActionClient race);
- fresh clients that send a goal right after connecting never lose it;
- the demo program, 20 times against fresh nodes (slow).
"""

import os
import subprocess
import sys
import threading
import uuid

import numpy as np
import pytest
from ros_helpers import arm_fixture, wait_future, wait_until
from unique_identifier_msgs.msg import UUID

from act_interface.ros.client import ActClient
from act_interface.ros.operations import BY_IDL, action_class
from act_interface_msgs.msg import ReturnId

pytestmark = pytest.mark.ros
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

arm = arm_fixture('articulated_6axis', '/rel6', time_scale=8.0)


# First in the module: the module's node (the arm fixture, a 2 kHz loop at time_scale 8) does
# not exist yet, so it does not load the machine under the 20 demo processes.
@pytest.mark.slow
def test_demo_program_20_runs_against_fresh_nodes():
    runs = int(os.environ.get('ACT_DEMO_RUNS', '20'))
    failures = []
    for k in range(runs):
        r = subprocess.run([sys.executable, '-m', 'act_interface.tools.demo', '--record', '',
                            '--namespace', f'/demo_rep{k}'], cwd=REPO, capture_output=True,
                           text=True, timeout=300)
        bad = [ln for ln in (r.stdout + r.stderr).splitlines()
               if 'ERROR' in ln or 'Traceback' in ln]
        if r.returncode != 0 or bad:
            failures.append((k, r.returncode, bad, r.stderr[-2000:]))
    assert not failures, failures
    assert runs >= 20 or 'ACT_DEMO_RUNS' in os.environ


def test_repeated_goal_request_is_answered_again_and_runs_once(arm):
    arm.reset()
    q0 = arm.joints()
    op = BY_IDL['movePTPJointRel']
    ac = arm.client.action_client(op)
    goal = action_class(op).Goal(joint_points=[10.0, 0, 0, 0, 0, 0])
    goal_id = UUID(uuid=list(uuid.uuid4().bytes))
    first = wait_future(ac.send_goal_async(goal, goal_uuid=goal_id))
    again = wait_future(ac.send_goal_async(goal, goal_uuid=goal_id))
    assert first.accepted and again.accepted
    assert bytes(again.goal_id.uuid) == bytes(first.goal_id.uuid)
    res = wait_future(first.get_result_async())
    assert res.result.return_id.id == ReturnId.OK
    arm.wait_idle()
    moved = arm.joints() - q0
    # Once: J1 turned by 10 deg, not 20.
    assert abs(moved[0] - 10.0) < 0.01, moved
    assert np.all(np.abs(moved[1:]) < 0.01)


class _WatchedLock:
    """The client's re-entrant lock, counting the acquisitions of threads other than the
    test's (each counted before it waits)."""

    def __init__(self, inner):
        self.inner = inner
        self.owner = threading.get_ident()
        self.others = 0

    def __enter__(self):
        if threading.get_ident() != self.owner:
            self.others += 1
        self.inner.acquire()
        return self

    def __exit__(self, *exc):
        self.inner.release()
        return False


def test_answer_before_the_future_is_registered_still_completes(arm):
    """The client registers the future under a lock the answer handling takes too.

    Holding that lock while a goal is sent and its answer is taken shows the answer waits
    for the registration instead of being dropped ("Ignoring unexpected goal response").
    """
    arm.reset()
    op = BY_IDL['movePTPJointRel']
    ac = arm.client.action_client(op)
    goal = action_class(op).Goal(joint_points=[0.0] * 6)
    done = []
    watched = ac._pending_lock = _WatchedLock(ac._pending_lock)
    try:
        with watched:
            fut = ac.send_goal_async(goal)
            # the answer arrives and its handling waits for the lock (no wall-clock wait)
            wait_until(lambda: watched.others >= 1, what='the answer taken, waiting for the lock')
            fut.add_done_callback(lambda f: done.append(f))
    finally:
        ac._pending_lock = watched.inner
    gh = wait_future(fut)
    assert gh.accepted
    assert wait_future(gh.get_result_async()).result.return_id.id == ReturnId.OK
    assert done


def test_late_repeated_answer_after_the_goal_is_gone_is_dropped(arm):
    """A repeated goal request answered after its caller is done with the goal is dropped.

    Seen in the demo under load: the node matched the client late, then the answers to the
    repeated requests came in a burst; the goal ran and its caller dropped the handle before
    the last of them was handled, while its entry was still in the client's table. rclpy
    raised "Two goals were accepted with the same ID" in the client's executor, which stopped
    spinning: every later call of that client went unanswered. Here that state is made
    directly (an entry whose handle is gone, a repeat's answer pending).
    """
    import gc
    import weakref

    from rclpy.task import Future
    arm.reset()
    op = BY_IDL['movePTPJointRel']
    ac = arm.client.action_client(op)
    impl = action_class(op).Impl
    goal_id = UUID(uuid=list(uuid.uuid4().bytes))

    class Gone:
        pass
    gone = Gone()
    seq = 10 ** 9  # a sequence number this client never uses
    future = Future()
    with ac._pending_lock:
        ac._goal_handles[bytes(goal_id.uuid)] = weakref.ref(gone)
        ac._goal_sequence_number_to_goal_id[seq] = goal_id
        ac._pending_goal_requests[seq] = future
        ac.add_future(future)  # as send_goal_async does
        del gone
        gc.collect()
    answer = impl.SendGoalService.Response(accepted=True)
    coro = ac.execute({'goal': (seq, answer)})
    with pytest.raises(StopIteration):
        coro.send(None)  # handled without raising: the answer is dropped
    assert seq not in ac._pending_goal_requests and not future.done()
    del ac._goal_handles[bytes(goal_id.uuid)]
    res = arm.client.move('movePTPJointRel', joint_points=[1.0] + [0.0] * 5, timeout=60.0)
    assert res.return_id.id == ReturnId.OK, res.return_id.comment


def test_fresh_clients_send_at_once_and_lose_nothing(arm):
    arm.reset()
    answered = 0
    for k in range(12):
        c = ActClient(arm.namespace, node_name=f'fresh_{k}', context=arm.ctx)
        try:
            assert c.wait_for_node(timeout=60.0)
            # The first goal of a client created just now: its endpoints are new to the node.
            res = c.move('movePTPJointRel', joint_points=[1.0 if k % 2 == 0 else -1.0] + [0.0] * 5,
                         timeout=60.0)
            assert res.return_id.id == ReturnId.OK, res.return_id.comment
            answered += 1
        finally:
            c.close()
    assert answered == 12
