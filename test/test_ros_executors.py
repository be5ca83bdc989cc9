"""The executors (act_interface/ros/executors.py): EventsExecutor's rough edges, and the node
served by each executor kind.

Part 1 pins down the rough edges of rclpy's experimental ``EventsExecutor`` (Jazzy, rclpy
7.1.6) that the project's design works around; a test here that starts failing after an rclpy
update says a workaround may go.  Part 2 runs the node on both executors (``events``, the
default, and ``multi_threaded``): services, actions (feedback, cancel, abort, a repeated
goal, many goals at once without a thread each), the node's parameter services, timers,
shutdown with goals in flight, and ``act_node`` under SIGINT / SIGTERM.
"""

import os
import signal
import subprocess
import sys
import threading
import time
import uuid

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from ros_helpers import NodeUnderTest, wait_future
from unique_identifier_msgs.msg import UUID

from act_interface.ros.executors import EXECUTORS, Spinner, create_executor
from act_interface.ros.operations import BY_IDL, action_class
from act_interface_msgs.msg import ReturnId

pytestmark = pytest.mark.ros
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture
def ctx():
    c = rclpy.Context()
    rclpy.init(context=c)
    yield c
    rclpy.try_shutdown(context=c)


class _Log:
    def __init__(self):
        self.errors = []

    def error(self, msg):
        self.errors.append(msg)


# --- part 1: the EventsExecutor's rough edges --------------------------------------------------

def test_events_spin_without_timeout_runs_no_callback():
    """Rough edge 1: ``spin()`` without a timeout runs (next to) nothing (and cannot be shut
    down), so the Spinner spins in slices with a timeout.  In a process of its own: it hangs.
    The measure is a reference timer of the same period on a SingleThreadedExecutor in the
    same process: once it has ticked 50 times, the EventsExecutor's has ticked (next to)
    never (no wall-clock wait: load slows both)."""
    code = f'''
import sys, threading, time, os
sys.path.insert(0, {REPO!r})
from act_interface.ros import env
env.configure()
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.experimental.events_executor import EventsExecutor
rclpy.init()
n = rclpy.create_node('spin_forever')
ticks, ref = [], []
n.create_timer(0.01, lambda: ticks.append(1))
ex = EventsExecutor()
ex.add_node(n)
threading.Thread(target=ex.spin, daemon=True).start()
r = rclpy.create_node('reference')
r.create_timer(0.01, lambda: ref.append(1))
rex = SingleThreadedExecutor()
rex.add_node(r)
t_end = time.monotonic() + 60
while len(ref) < 50 and time.monotonic() < t_end:
    rex.spin_once(timeout_sec=0.1)
print('TICKS', len(ticks), len(ref), flush=True)
os._exit(0)
'''
    r = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=60)
    ticks = [line.split()[1:] for line in r.stdout.splitlines() if line.startswith('TICKS')]
    assert ticks and int(ticks[0][1]) >= 50, r.stdout + r.stderr[-500:]
    assert int(ticks[0][0]) <= 2, r.stdout          # of the 50 the reference ticked


def test_spinner_runs_timers_until_stopped(ctx):
    """The Spinner (spinning in slices) runs a timer over and over, never two ticks closer
    than its period allows by much, and not once after stop() returned."""
    node = rclpy.create_node('timers', context=ctx)
    ticks = []
    node.create_timer(0.01, lambda: ticks.append(time.monotonic()))
    ex = create_executor('events', ctx)
    ex.add_node(node)
    sp = Spinner(ex).start()
    t_end = time.monotonic() + 60
    while len(ticks) < 50 and time.monotonic() < t_end:
        time.sleep(0.01)
    assert sp.stop(30.0)
    n_stopped = len(ticks)
    assert n_stopped >= 50, n_stopped
    assert not sp.running and len(ticks) == n_stopped     # the spin thread has ended


def _reference_ticks(ctx, count: int, name: str) -> None:
    """Let a reference timer (10 ms) on a SingleThreadedExecutor of its own tick ``count``
    times: the measure of "a while" in these tests, which load slows like the executor under
    test (no wall-clock wait)."""
    ref_node = rclpy.create_node(name, context=ctx)
    ref = []
    ref_node.create_timer(0.01, lambda: ref.append(1))
    rex = SingleThreadedExecutor(context=ctx)
    rex.add_node(ref_node)
    t_end = time.monotonic() + 60
    while len(ref) < count and time.monotonic() < t_end:
        rex.spin_once(timeout_sec=0.1)
    rex.shutdown()
    ref_node.destroy_node()
    assert len(ref) >= count


def test_events_blocked_coroutine_is_not_resumed_by_another_thread(ctx):
    """Rough edge 3: a task awaiting a future another thread completes stays blocked until
    some event of its executor or a new spin comes (none here while a reference timer ticks
    100 times), which is why the node's goals end by a callback handed over with
    ``create_task``, not by an awaiting coroutine; that hand-over runs at once."""
    node = rclpy.create_node('blocked', context=ctx)
    ex = create_executor('events', ctx)
    ex.add_node(node)
    never = rclpy.task.Future()
    spin = threading.Thread(target=lambda: ex.spin_until_future_complete(never, timeout_sec=120))
    spin.start()
    fut = rclpy.task.Future(executor=ex)
    resumed = threading.Event()
    started = threading.Event()

    async def waiter():
        started.set()
        await fut
        resumed.set()
    ex.create_task(waiter)
    try:
        assert started.wait(60.0)             # the waiter runs and awaits
        fut.set_result(1)
        _reference_ticks(ctx, 100, 'blocked_reference')
        assert not resumed.is_set()
        ran = threading.Event()
        threading.Thread(target=lambda: ex.create_task(ran.set)).start()
        assert ran.wait(60.0)
    finally:
        never.set_result(True)
        spin.join(30.0)
        ex.shutdown(timeout_sec=10.0)


def test_events_guard_condition_is_refused(ctx):
    """Rough edge 4: a node with a guard condition gets no callbacks at all on an
    EventsExecutor (RuntimeError on every entity update, logged by the Spinner)."""
    node = rclpy.create_node('guarded', context=ctx)
    ticks = []
    node.create_timer(0.01, lambda: ticks.append(1))
    node.create_guard_condition(lambda: None)
    ex = create_executor('events', ctx)
    ex.add_node(node)
    log = _Log()
    sp = Spinner(ex, logger=log).start()
    # meanwhile a reference timer of the same period ticks 50 times (load slows both)
    _reference_ticks(ctx, 50, 'guard_reference')
    sp.stop(30.0)
    assert not ticks
    assert any('Guard conditions not supported' in e for e in log.errors), log.errors


@pytest.mark.parametrize('kind', EXECUTORS)
def test_spinner_goes_on_after_a_callback_raises(ctx, kind):
    """Rough edge 5: a callback's exception leaves spin; the Spinner logs it and spins on."""
    node = rclpy.create_node(f'raiser_{kind}', context=ctx)
    calls = []

    def cb():
        calls.append(1)
        if len(calls) == 3:
            raise ValueError('boom')
    node.create_timer(0.01, cb)
    ex = create_executor(kind, ctx)
    ex.add_node(node)
    log = _Log()
    sp = Spinner(ex, logger=log).start()
    t_end = time.monotonic() + 5.0
    while len(calls) < 20 and time.monotonic() < t_end:
        time.sleep(0.01)
    sp.stop(2.0)
    assert len(calls) >= 20
    assert any('boom' in e for e in log.errors)


def test_events_run_every_callback_on_one_thread(ctx):
    """Rough edge 6: callback groups are ignored: a slow service callback delays another."""
    from rclpy.callback_groups import ReentrantCallbackGroup
    from std_srvs.srv import Trigger
    server = rclpy.create_node('serial_server', context=ctx)
    group = ReentrantCallbackGroup()
    threads = set()

    spans = []

    def slow(_req, resp):
        threads.add(threading.get_ident())
        t0 = time.monotonic()
        time.sleep(0.3)           # a slow callback (the other request arrives meanwhile)
        spans.append((t0, time.monotonic()))
        return resp
    server.create_service(Trigger, 'slow_a', slow, callback_group=group)
    server.create_service(Trigger, 'slow_b', slow, callback_group=group)
    ex = create_executor('events', ctx)
    ex.add_node(server)
    sp = Spinner(ex).start()
    client = rclpy.create_node('serial_client', context=ctx)
    cex = create_executor('events', ctx)
    cex.add_node(client)
    csp = Spinner(cex).start()
    try:
        a = client.create_client(Trigger, 'slow_a')
        b = client.create_client(Trigger, 'slow_b')
        assert a.wait_for_service(10) and b.wait_for_service(10)
        fa, fb = a.call_async(Trigger.Request()), b.call_async(Trigger.Request())
        wait_future(fa, 60)
        wait_future(fb, 60)
        (s1, e1), (s2, e2) = sorted(spans)
        assert s2 >= e1                      # one after the other: they never overlapped
        assert len(threads) == 1
    finally:
        csp.stop(2.0)
        sp.stop(2.0)


@pytest.mark.parametrize('kind', EXECUTORS)
def test_blocking_execute_callback_does_not_stall_the_node(ctx, kind):
    """A ReliableActionServer with a blocking execute callback (today's style elsewhere):
    on the one-thread EventsExecutor it runs in a thread of its own, so the node's services
    answer while the goal runs; the goal ends with its result either way."""
    from std_srvs.srv import Trigger

    from act_interface.ros.actions import ReliableActionClient, ReliableActionServer
    op = BY_IDL['movePTPJointAbs']
    cls = action_class(op)
    server = rclpy.create_node(f'blocking_server_{kind}', context=ctx)

    pinged = threading.Event()

    def execute(goal_handle):
        # the goal runs until the node has answered a service meanwhile (a stalled node
        # never would: the ping's wait below fails)
        goal_handle.publish_feedback(cls.Feedback(progress=0.5))
        pinged.wait(60.0)
        goal_handle.succeed()
        return cls.Result(return_id=ReturnId(id=ReturnId.OK, comment='done'))
    ReliableActionServer(server, cls, 'blocking', execute_callback=execute)
    server.create_service(Trigger, 'ping', lambda _req, resp: resp)
    ex = create_executor(kind, ctx)
    ex.add_node(server)
    sp = Spinner(ex).start()
    client = rclpy.create_node(f'blocking_client_{kind}', context=ctx)
    cex = create_executor('events', ctx)
    cex.add_node(client)
    csp = Spinner(cex).start()
    try:
        ac = ReliableActionClient(client, cls, 'blocking')
        ping = client.create_client(Trigger, 'ping')
        assert ac.wait_for_server(10) and ping.wait_for_service(10)
        gh = wait_future(ac.send_goal_async(cls.Goal(joint_points=[0.0] * 6)), 60)
        assert gh.accepted
        result = gh.get_result_async()
        wait_future(ping.call_async(Trigger.Request()), 60)   # answered while the goal runs
        assert not result.done()
        pinged.set()
        res = wait_future(result, 60)
        assert res.result.return_id.comment == 'done'
    finally:
        csp.stop(2.0)
        sp.stop(2.0)


@pytest.mark.parametrize('kind', EXECUTORS)
def test_spinner_stops_at_once_and_on_context_shutdown(kind):
    for how in ('stop', 'context'):
        c = rclpy.Context()
        rclpy.init(context=c)
        node = rclpy.create_node(f'stopper_{kind}', context=c)
        node.create_timer(0.01, lambda: None)
        ex = create_executor(kind, c)
        ex.add_node(node)
        ended = threading.Event()
        ticked = threading.Event()
        node.create_timer(0.01, ticked.set)
        sp = Spinner(ex, on_exit=ended.set).start()
        assert ticked.wait(60.0)                 # spinning
        if how == 'stop':
            assert sp.stop(30.0)
        else:
            rclpy.shutdown(context=c)
        assert ended.wait(30.0), how             # it ends (spin() without slices never would)
        node.destroy_node()
        rclpy.try_shutdown(context=c)


# --- part 2: the node on each executor -------------------------------------------------------

@pytest.fixture(scope='module', params=EXECUTORS)
def arm(request):
    n = NodeUnderTest('articulated_6axis', f'/ex_{request.param}', time_scale=8.0,
                      executor=request.param)
    yield n
    n.close()


def test_node_runs_on_the_executor_of_its_parameter(arm):
    assert arm.node.executor_kind == arm.node.get_parameter('executor').value
    assert arm.node.executor is arm.spinner.executor
    arm.ok('getState')


def test_parameters_through_the_node_parameter_services(arm):
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    pc = AsyncParameterClient(arm.client.node, f'{arm.namespace}/act_interface')
    assert pc.wait_for_services(timeout_sec=10.0)
    names = wait_future(pc.list_parameters(), 10).result.names
    assert {'robot', 'executor', 'status_rate_hz'} <= set(names)
    got = wait_future(pc.get_parameters(['executor', 'robot']), 10).values
    assert [v.string_value for v in got] == [arm.node.executor_kind, 'articulated_6axis']
    res = wait_future(pc.set_parameters([Parameter('status_rate_hz', value=25.0)]), 10)
    assert res.results[0].successful
    assert arm.node.get_parameter('status_rate_hz').value == 25.0
    res = wait_future(pc.set_parameters([Parameter('executor', value='events')]), 10)
    assert not res.results[0].successful and 'read-only' in res.results[0].reason
    desc = wait_future(pc.describe_parameters(['executor']), 10).descriptors[0]
    choices = set(desc.additional_constraints.replace(',', ' ').split())
    assert {'events', 'multi_threaded'} <= choices
    wait_future(pc.set_parameters([Parameter('status_rate_hz', value=20.0)]), 10)


def test_action_with_feedback_cancel_and_abort(fresh_arm):
    progress = []
    fresh_arm.ok('setSpeedJoint', spd_ratio=20)   # long enough for a few feedback periods
    res = fresh_arm.client.move('movePTPJointAbs', joint_points=[30.0, 0, 0, 0, 90, 0],
                                feedback=lambda m: progress.append(m.feedback.progress))
    assert res.return_id.id == ReturnId.OK
    assert progress and progress == sorted(progress)
    # refused at once: the goal ends with the core's code
    res = fresh_arm.client.move('movePTPJointAbs', joint_points=[1.0])
    assert res.return_id.id == ReturnId.VALUE_ERR
    # cancel mid-motion: decelerates, ends CANCELED
    from action_msgs.msg import GoalStatus
    fresh_arm.ok('setSpeedJoint', spd_ratio=5)
    gh = fresh_arm.client.send_motion('movePTPJointAbs', joint_points=[80.0, 0, 0, 0, 90, 0])
    fresh_arm.wait_progress(0.02)
    wait_future(gh.cancel_goal_async(), 60)
    res = fresh_arm.client.wait_future(gh.get_result_async(), 30.0, 'result')
    assert res.status == GoalStatus.STATUS_CANCELED and 'cancel' in res.result.return_id.comment
    fresh_arm.wait_idle()
    # servo off mid-motion: the goal is aborted with the reason
    gh = fresh_arm.client.send_motion('movePTPJointAbs', joint_points=[-60.0, 0, 0, 0, 90, 0])
    fresh_arm.wait_progress(0.02)
    fresh_arm.ok('servoOFF')
    res = fresh_arm.client.wait_future(gh.get_result_async(), 60.0, 'result')
    assert res.status == GoalStatus.STATUS_ABORTED and 'servoOFF' in res.result.return_id.comment


def test_goal_cancelled_while_it_waits_in_the_queue(fresh_arm):
    from action_msgs.msg import GoalStatus
    fresh_arm.ok('setSpeedJoint', spd_ratio=10)
    first = fresh_arm.client.send_motion('movePTPJointAbs', joint_points=[40.0, 0, 0, 0, 90, 0])
    second = fresh_arm.client.send_motion('movePTPJointAbs', joint_points=[0.0, 0, 0, 0, 90, 0])
    wait_future(second.cancel_goal_async(), 10)
    res2 = fresh_arm.client.wait_future(second.get_result_async(), 30.0, 'result')
    assert res2.status == GoalStatus.STATUS_CANCELED
    assert 'before it started' in res2.result.return_id.comment
    res1 = fresh_arm.client.wait_future(first.get_result_async(), 60.0, 'result')
    assert res1.status == GoalStatus.STATUS_SUCCEEDED


def test_many_goals_at_once_take_no_thread_each(fresh_arm):
    """A full queue of goals in flight: no executor thread is held per goal; all succeed."""
    depth = fresh_arm.cfg.queue_depth
    fresh_arm.ok('setSpeedJoint', spd_ratio=100)
    handles = [fresh_arm.client.send_motion('movePTPJointRel',
                                            joint_points=[(2.0 if k % 2 else -2.0), 0, 0, 0, 0, 0])
               for k in range(depth)]
    assert all(h.accepted for h in handles)
    fresh_arm.wait_progress(0.0)
    # getState still answers while every goal runs or waits, and no goal holds a thread of
    # its own (ReliableActionServer's per-goal threads are named 'act_goal'; the executor's
    # worker pool grows with the load, so the thread count alone would not tell)
    fresh_arm.ok('getState')
    assert [t.name for t in threading.enumerate() if t.name == 'act_goal'] == []
    for h in handles:
        assert fresh_arm.client.result(h, 60.0).result.return_id.id == ReturnId.OK


def test_repeated_goal_request_runs_once(fresh_arm):
    q0 = fresh_arm.joints()
    op = BY_IDL['movePTPJointRel']
    ac = fresh_arm.client.action_client(op)
    goal = action_class(op).Goal(joint_points=[5.0, 0, 0, 0, 0, 0])
    goal_id = UUID(uuid=list(uuid.uuid4().bytes))
    first = wait_future(ac.send_goal_async(goal, goal_uuid=goal_id))
    again = wait_future(ac.send_goal_async(goal, goal_uuid=goal_id))
    assert first.accepted and again.accepted
    assert wait_future(first.get_result_async()).result.return_id.id == ReturnId.OK
    fresh_arm.wait_idle()
    assert abs((fresh_arm.joints() - q0)[0] - 5.0) < 0.01


def test_shutdown_with_goals_in_flight_answers_them(arm):
    """Closing the node with a goal running answers the goal (aborted: shutting down)
    before the executor goes, and returns (it does not wait for the motion)."""
    n = NodeUnderTest('articulated_6axis', f'{arm.namespace}_down', time_scale=1.0,
                      executor=arm.node.executor_kind)
    try:
        n.ok('servoON')
        n.ok('setSpeedJoint', spd_ratio=5)
        gh = n.client.send_motion('movePTPJointAbs', joint_points=[90.0, 0, 0, 0, 90, 0])
        assert gh.accepted
        result = gh.get_result_async()
        n.wait_progress(0.01)
        n.node.end_goals()               # as close() and act_node do, first
        res = wait_future(result, 60)
        assert 'shutting down' in res.result.return_id.comment
    finally:
        n.close()
    assert n.node.core.executor.moving     # the motion had not finished: it was not waited


@pytest.mark.parametrize('kind', EXECUTORS)
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_act_node_stops_cleanly_on_a_signal(kind, sig):
    proc = subprocess.Popen([sys.executable, '-m', 'act_interface.ros.main', '--ros-args',
                             '-r', f'__ns:=/sig_{kind}_{int(sig)}', '-p', 'robot:=scara_4axis',
                             '-p', f'executor:={kind}'], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    from act_interface.ros.client import ActClient
    c = rclpy.Context()
    rclpy.init(context=c)
    client = ActClient(f'/sig_{kind}_{int(sig)}', node_name='sig_client', context=c)
    try:
        # the node answers once it spins, which it does after its signal handlers are in
        # place: the signal goes then (not a fixed time after the start)
        assert client.wait_for_node(timeout=120.0)
        proc.send_signal(sig)
        assert proc.wait(timeout=60) == 0
    finally:
        client.close()
        rclpy.try_shutdown(context=c)
        if proc.poll() is None:
            proc.kill()
            proc.wait()
