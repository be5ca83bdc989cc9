"""joint_trajectory_controller's replacement rules in the core, without ROS: a new trajectory
replaces the one running (from its commanded state, continuously) or waiting at the end of the
queue; ACT motions still go first, in order; a replacement that cannot run still stops what it
replaced; pause, cancel and stop around a replacement; stamped trajectories on the node's
clock; query_state's sampling.  The core and the real simulation, stepped by the test.
"""

import re

import numpy as np
import pytest
from trajectory_helpers import collision_free, curve_distance

from act_interface.core import ActCore, TrajectoryGoal, TrajectoryPoint
from act_interface.core.trajectory_goal import INVALID_GOAL, OLD_HEADER_TIMESTAMP, SUCCESSFUL
from act_interface.core.trajectory_monitor import PREEMPTED_TEXT, SUCCESS_TEXT
from act_interface.robot import load_config
from act_interface.sim import Simulation
from act_interface.units import Units

T0_NS = 1_000_000_000_000      # the test's clock at cycle 0 (as a node's simulated time)


class Arm:
    """A 6-axis core with its simulation, stepped by the test; its clock is the cycle count."""

    def __init__(self):
        self.cfg = load_config('articulated_6axis')
        self.sim = Simulation(self.cfg)
        self.core = ActCore(self.cfg, self.sim, Units('si'))
        self.cycle_ns = int(round(self.core.cycle_s * 1e9))
        self.clock_jump_ns = 0      # added to the clock (a test makes it jump)
        self.core.trajectories.now_ns = lambda: (T0_NS + self.clock_jump_ns
                                                 + self.core.snapshot().cycle * self.cycle_ns)
        self.core.step()
        assert self.core.call('servoON')[0] == 0
        self.core.call('setSpeedJoint', spd_ratio=50)
        self.commands = []
        self.hold(0.02)

    def step(self):
        snap = self.core.step()
        self.commands.append(self.core.executor.command()[0])
        return snap

    def hold(self, seconds):
        for _ in range(int(round(seconds / self.core.cycle_s))):
            self.step()

    def until(self, done, max_s=60.0, every=None):
        for k in range(int(max_s / self.core.cycle_s)):
            if done():
                return k
            if every is not None:
                every(k)
            self.step()
        raise AssertionError('not done in time')

    def until_progress(self, run, u):
        self.until(lambda: self.core.executor.active_id == run.motion_id
                   and self.core.executor.progress >= u)

    def now_ns(self):
        return self.core.trajectories.now_ns()

    def trajectory(self, seed, q_start=None, **kw):
        q0 = self.core.executor.end_state().q if q_start is None else q_start
        return collision_free(self.cfg, q0, seed, **kw)

    def idle(self):
        self.until(lambda: not self.core.executor.queue_length)
        self.hold(0.05)


@pytest.fixture(scope='module')
def arm():
    a = Arm()
    yield a
    a.sim.close()


@pytest.fixture
def idle_arm(arm):
    arm.idle()
    arm.commands.clear()
    return arm


# seeds of the trajectories replacing another are far from the other's: collision_free tries
# seed, seed + 1, ... and two near seeds can give the same waypoints


def ahead(tr, names, lead_s):
    """The trajectory's points ``lead_s`` later: the first is ahead of the takeover (a
    replanning client sends such a trajectory while the arm moves)."""
    goal = tr.goal(names)
    for p in goal.points:
        p.time_s += lead_s
    return goal


def command_rates(commands, dt):
    Q = np.array(commands)
    return np.abs(np.diff(Q, axis=0)) / dt, np.abs(np.diff(Q, 2, axis=0)) / dt ** 2


def test_a_new_trajectory_replaces_the_running_one_from_its_state(idle_arm):
    core, cfg = idle_arm.core, idle_arm.cfg
    run_a = core.follow_joint_trajectory(idle_arm.trajectory(11).goal(cfg.joint_names))
    assert run_a.accepted, run_a.error_string
    idle_arm.until_progress(run_a, 0.4)
    k_sent = len(idle_arm.commands)
    tr_b = idle_arm.trajectory(512, q_start=core.executor.command()[0])
    run_b = core.follow_joint_trajectory(ahead(tr_b, cfg.joint_names, 0.5))
    assert run_b.accepted, run_b.error_string
    # A ends preempted (JTC's result), a few cycles later, where B takes over
    cycles = idle_arm.until(lambda: run_a.record.done.is_set())
    assert run_a.result() == (INVALID_GOAL, PREEMPTED_TEXT)
    lead_cycles = core.trajectories.lead_s / core.cycle_s
    assert cycles <= lead_cycles + 1, (cycles, lead_cycles)
    idle_arm.until(lambda: run_b.record.done.is_set())
    assert run_b.result() == (SUCCESSFUL, SUCCESS_TEXT)
    np.testing.assert_allclose(core.snapshot().q, tr_b.q[-1], atol=1e-3)
    # B's reference starts at A's commanded state at the switch: position, velocity and
    # acceleration (the command never jumps)
    switch = k_sent + cycles
    q_b0, qd_b0, _ = run_b.reference.at_time(0.0)
    assert np.abs(q_b0 - idle_arm.commands[switch - 1]).max() < 0.05
    assert np.abs(qd_b0).max() > 0.05                 # taken over moving
    v, acc = command_rates(idle_arm.commands, core.cycle_s)
    v_lim, a_lim, _ = core.settings.joint_limits()
    assert np.all(v <= v_lim * 1.06) and np.all(acc <= a_lim * 1.06 + 1.0)
    # the arm left A's path at the switch
    later = np.array(idle_arm.commands[switch + 25:switch + 50])
    dev = curve_distance(run_a.reference.states(np.linspace(0, run_a.reference_s, 20001))[0],
                         later)
    assert dev > 1e-3, dev
    print(f'\nreplaced {cycles} cycles after the goal (lead {lead_cycles:.1f} cycles); B '
          f'starts at {np.abs(qd_b0).max():.3f} rad/s; command peaks {(v / v_lim).max():.2f} '
          f'of the speed, {(acc / a_lim).max():.2f} of the acceleration limit')


def test_waiting_trajectories_are_replaced_act_motions_go_first(idle_arm):
    core, cfg = idle_arm.core, idle_arm.cfg
    home = np.array(cfg.home)
    away = home + np.array([0.3, 0.1, -0.1, 0.0, 0.2, 0.0])
    ptp = core.call('movePTPJointAbs', joint_points=away.tolist())[2].record
    run_a = core.follow_joint_trajectory(idle_arm.trajectory(21).goal(cfg.joint_names))
    run_b = core.follow_joint_trajectory(
        idle_arm.trajectory(522, q_start=away).goal(cfg.joint_names))
    assert run_a.accepted and run_b.accepted
    after_b = core.call('movePTPJointAbs', joint_points=home.tolist())[2].record
    # an ACT motion follows B: C queues behind it and replaces nothing
    run_c = core.follow_joint_trajectory(
        idle_arm.trajectory(623, q_start=home).goal(cfg.joint_names))
    assert run_c.accepted
    order = []
    for rec in (ptp, run_a.record, run_b.record, after_b, run_c.record):
        rec.add_done_callback(lambda r: order.append(r.motion_id))
    idle_arm.until(lambda: run_c.record.done.is_set())
    assert run_a.result() == (INVALID_GOAL, PREEMPTED_TEXT) and not run_a.started
    assert run_b.result()[0] == SUCCESSFUL and run_c.result()[0] == SUCCESSFUL
    assert ptp.code == 0 and after_b.code == 0
    assert order == [run_a.motion_id, ptp.motion_id, run_b.motion_id, after_b.motion_id,
                     run_c.motion_id]


def test_a_replacement_that_cannot_run_still_stops_the_one_it_replaces(idle_arm):
    core, cfg = idle_arm.core, idle_arm.cfg
    run_a = core.follow_joint_trajectory(idle_arm.trajectory(31).goal(cfg.joint_names))
    idle_arm.until_progress(run_a, 0.3)
    k = len(idle_arm.commands)
    over = core.executor.command()[0].copy()
    over[1] = np.radians(115)                          # J2's soft limit is 110 deg
    run_b = core.follow_joint_trajectory(
        TrajectoryGoal(list(cfg.joint_names), [TrajectoryPoint(2.0, over.tolist())]))
    assert not run_b.accepted and run_b.error_code == INVALID_GOAL
    assert 'soft limit' in run_b.error_string and 'rad' in run_b.error_string
    idle_arm.until(lambda: run_a.record.done.is_set())
    assert run_a.result() == (INVALID_GOAL, PREEMPTED_TEXT)
    idle_arm.idle()
    # it decelerated on A's path (as a cancel), short of A's end
    Q = np.array(idle_arm.commands[k:])
    dev = curve_distance(run_a.reference.states(np.linspace(0, run_a.reference_s, 20001))[0], Q)
    assert dev < 1e-6 and np.abs(Q[-1] - run_a.reference.q_end).max() > 0.05


def test_replacing_a_paused_trajectory_waits_for_resume(idle_arm):
    core, cfg = idle_arm.core, idle_arm.cfg
    run_a = core.follow_joint_trajectory(idle_arm.trajectory(41).goal(cfg.joint_names))
    idle_arm.until_progress(run_a, 0.3)
    assert core.call('pause')[0] == 0
    idle_arm.until(lambda: not core.executor.moving)
    held = core.executor.command()[0].copy()
    run_b = core.follow_joint_trajectory(
        idle_arm.trajectory(542, q_start=held).goal(cfg.joint_names))
    assert run_b.accepted, run_b.error_string
    idle_arm.until(lambda: run_a.record.done.is_set())
    assert run_a.result() == (INVALID_GOAL, PREEMPTED_TEXT)
    idle_arm.hold(0.2)
    np.testing.assert_allclose(core.executor.command()[0], held, atol=1e-12)   # still paused
    assert core.call('resume')[0] == 0
    idle_arm.until(lambda: run_b.record.done.is_set())
    assert run_b.result()[0] == SUCCESSFUL


@pytest.mark.parametrize('how', ['pause', 'cancel', 'stop'])
def test_pause_cancel_and_stop_while_a_replacement_waits_for_its_switch(idle_arm, how):
    core, cfg = idle_arm.core, idle_arm.cfg
    run_a = core.follow_joint_trajectory(idle_arm.trajectory(51).goal(cfg.joint_names))
    idle_arm.until_progress(run_a, 0.3)
    k = len(idle_arm.commands)
    tr_b = idle_arm.trajectory(552, q_start=core.executor.command()[0])
    run_b = core.follow_joint_trajectory(ahead(tr_b, cfg.joint_names, 0.5))
    assert run_b.accepted and core.executor.active_id == run_a.motion_id   # not switched
    if how == 'pause':       # the switch happens, then B brakes on its path and holds
        assert core.call('pause')[0] == 0
        idle_arm.until(lambda: run_a.record.done.is_set())
        idle_arm.until(lambda: not core.executor.moving)
        assert core.executor.active_id == run_b.motion_id
        assert core.call('resume')[0] == 0
        idle_arm.until(lambda: run_b.record.done.is_set())
        assert run_b.result()[0] == SUCCESSFUL
    else:                    # B never starts; A decelerates on its path
        if how == 'cancel':
            assert core.cancel_motion(run_b.motion_id)
        else:
            assert core.call('stop')[0] == 0
        idle_arm.until(lambda: run_a.record.done.is_set() and run_b.record.done.is_set())
        assert run_b.result()[0] == INVALID_GOAL and not run_b.started
        Q = np.array(idle_arm.commands[k:])
        ref = run_a.reference.states(np.linspace(0, run_a.reference_s, 20001))[0]
        assert curve_distance(ref, Q) < 1e-6, how
    assert run_a.result() == (INVALID_GOAL, PREEMPTED_TEXT), how
    v, acc = command_rates(idle_arm.commands[k:], core.cycle_s)
    v_lim, a_lim, _ = core.settings.joint_limits()
    assert np.all(v <= v_lim * 1.06) and np.all(acc <= a_lim * 1.06 + 1.0), how
    idle_arm.idle()


def test_a_stamped_trajectory_reaches_its_first_point_at_stamp_plus_its_time(idle_arm):
    core, cfg = idle_arm.core, idle_arm.cfg
    q0 = core.executor.end_state().q
    q1 = q0 + np.array([0.2, 0.0, 0.1, 0.0, 0.0, 0.0])
    stamp = idle_arm.now_ns() + 500_000_000                    # 0.5 s ahead on the node's clock
    goal = TrajectoryGoal(list(cfg.joint_names), [
        TrajectoryPoint(0.25, q1.tolist(), [0.0] * 6),
        TrajectoryPoint(1.0, (q1 + 0.1).tolist(), [0.0] * 6)], start_stamp_ns=stamp)
    run = core.follow_joint_trajectory(goal)
    assert run.accepted, run.error_string
    # as JTC: from the state to the first point, arriving at stamp + 0.25 s
    t_first = run.reference.knot_times[1] + run.time_offset_s
    # taken over a few cycles ahead (the lead), its time 0 still the stamp
    assert -0.5 <= run.time_offset_s <= -0.5 + 10 * core.cycle_s
    assert t_first == pytest.approx(0.25, abs=1e-9)
    k0 = core.snapshot().cycle
    idle_arm.until(lambda: run.record.done.is_set())
    assert run.result()[0] == SUCCESSFUL
    at = (stamp + 250_000_000 - T0_NS) // idle_arm.cycle_ns - k0     # the cycle of stamp + 0.25 s
    np.testing.assert_allclose(idle_arm.commands[at], q1, atol=0.01)
    # a stamp whose trajectory has ended: rejected before anything moves
    old = TrajectoryGoal(list(cfg.joint_names), [TrajectoryPoint(0.5, q1.tolist())],
                         start_stamp_ns=idle_arm.now_ns() - 1_000_000_000)
    run = core.follow_joint_trajectory(old)
    assert run.error_code == OLD_HEADER_TIMESTAMP and not run.accepted
    # one that came 0.4 s late, when its hold at the start had ended: it could only jump
    # to its path; refused, the message says how late it was taken and received
    late = TrajectoryGoal(list(cfg.joint_names), [
        TrajectoryPoint(0.3, q0.tolist(), [0.0] * 6),
        TrajectoryPoint(0.45, q1.tolist(), [0.0] * 6),
        TrajectoryPoint(1.0, (q1 + 0.05).tolist(), [0.0] * 6)],
        start_stamp_ns=idle_arm.now_ns() - 400_000_000)
    run = core.follow_joint_trajectory(late)
    assert run.error_code == INVALID_GOAL and not run.accepted
    taken = re.search(r'taken over ([0-9.]+) s after its header.stamp; received \+([0-9.]+) s '
                      r'after it\)$', run.error_string)
    assert 'above its limit' in run.error_string and taken, run.error_string
    assert 0.4 <= float(taken.group(1)) < 0.45 and float(taken.group(2)) == pytest.approx(0.4)


def test_a_stamp_after_the_clock_jumped_mid_motion_is_on_the_new_clock(idle_arm):
    """The node's clock jumps 1000 s (a simulator's /clock reset, use_sim_time switched on)
    while an ACT motion runs, which holds the clock offset; a goal stamped on the new clock
    still reaches its first point at stamp + its time, not 1000 s later."""
    core, cfg = idle_arm.core, idle_arm.cfg
    assert core.call('movePTPJointRel', joint_points=[0.05, 0, 0, 0, 0, 0])[0] == 0
    idle_arm.until(lambda: core.executor.moving)
    idle_arm.hold(0.02)
    idle_arm.clock_jump_ns += 1000 * 1_000_000_000
    idle_arm.hold(0.02)
    q_end = core.executor.end_state().q
    q1 = q_end + np.array([0.0, 0.0, 0.1, 0.0, 0.0, 0.0])
    stamp = idle_arm.now_ns() + 2_000_000_000                  # after the PTP has ended
    goal = TrajectoryGoal(list(cfg.joint_names), [
        TrajectoryPoint(0.25, q1.tolist(), [0.0] * 6)], start_stamp_ns=stamp)
    run = core.follow_joint_trajectory(goal)
    assert run.accepted, run.error_string
    k0 = core.snapshot().cycle
    idle_arm.until(lambda: run.record.done.is_set(), max_s=10.0)
    assert run.result()[0] == SUCCESSFUL
    at = (stamp + 250_000_000 - T0_NS - idle_arm.clock_jump_ns) // idle_arm.cycle_ns - k0
    np.testing.assert_allclose(idle_arm.commands[at], q1, atol=0.01)
    idle_arm.clock_jump_ns = 0   # back (a jump too): the module's other tests on the old clock
    idle_arm.hold(0.02)


def test_query_samples_the_running_trajectory_on_the_node_clock(idle_arm):
    core, cfg = idle_arm.core, idle_arm.cfg
    assert core.trajectories.query(idle_arm.now_ns()) == 'no trajectory is running'
    run = core.follow_joint_trajectory(idle_arm.trajectory(61).goal(cfg.joint_names))
    idle_arm.until_progress(run, 0.3)
    t_now = run.progress * run.reference_s
    q, qd, _ = core.trajectories.query(idle_arm.now_ns() + 200_000_000)
    want = run.reference.at_time(t_now + 0.2)
    np.testing.assert_allclose(q, want[0], atol=1e-12)
    np.testing.assert_allclose(qd, want[1], atol=1e-12)
    assert 'before' in core.trajectories.query(idle_arm.now_ns() - int((t_now + 0.1) * 1e9))
    assert 'after the end' in core.trajectories.query(
        idle_arm.now_ns() + int((run.reference_s + 1.0) * 1e9))
    idle_arm.until(lambda: run.record.done.is_set())


def test_a_topic_trajectory_carries_the_goal_on(idle_arm):
    core, cfg = idle_arm.core, idle_arm.cfg
    run_a = core.follow_joint_trajectory(idle_arm.trajectory(71).goal(cfg.joint_names))
    idle_arm.until_progress(run_a, 0.3)
    tr_t = idle_arm.trajectory(572, q_start=core.executor.command()[0])
    run_t = core.trajectories.follow(ahead(tr_t, cfg.joint_names, 0.5), source='topic')
    assert run_t.accepted, run_t.error_string
    idle_arm.until(lambda: run_a.record.done.is_set())
    # the goal is not aborted: it goes on with the topic's trajectory (JTC)
    assert run_a.error_code is None and run_a.successor is run_t and run_t.carries_goal
    assert run_t.goal is run_a.goal and run_t.path is run_a.path
    idle_arm.until(lambda: run_t.record.done.is_set())
    assert run_t.result() == (SUCCESSFUL, SUCCESS_TEXT)
    # without a goal to carry, a topic trajectory checks no goal tolerance
    run_u = core.trajectories.follow(idle_arm.trajectory(673).goal(cfg.joint_names), source='topic')
    assert run_u.accepted and run_u.goal is None and not run_u.carries_goal
    idle_arm.until(lambda: run_u.record.done.is_set())
    assert run_u.result()[0] == SUCCESSFUL


def test_a_third_goal_replaces_one_still_waiting_for_its_switch(idle_arm):
    core, cfg = idle_arm.core, idle_arm.cfg
    run_a = core.follow_joint_trajectory(idle_arm.trajectory(81).goal(cfg.joint_names))
    idle_arm.until_progress(run_a, 0.3)
    q_now = core.executor.command()[0]
    run_b = core.follow_joint_trajectory(ahead(idle_arm.trajectory(582, q_start=q_now),
                                               cfg.joint_names, 0.5))
    run_c = core.follow_joint_trajectory(ahead(idle_arm.trajectory(683, q_start=q_now),
                                               cfg.joint_names, 0.5))
    assert run_b.accepted and run_c.accepted, (run_b.error_string, run_c.error_string)
    idle_arm.until(lambda: run_c.record.done.is_set())
    assert run_a.result() == (INVALID_GOAL, PREEMPTED_TEXT)
    assert run_b.result() == (INVALID_GOAL, PREEMPTED_TEXT) and not run_b.started
    assert run_c.result() == (SUCCESSFUL, SUCCESS_TEXT)
    v, acc = command_rates(idle_arm.commands, core.cycle_s)
    v_lim, a_lim, _ = core.settings.joint_limits()
    assert np.all(v <= v_lim * 1.06) and np.all(acc <= a_lim * 1.06 + 1.0)
