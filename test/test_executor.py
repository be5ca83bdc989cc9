"""The motion executor on PTP and gripper motions of the real robot configs.

Cartesian pause / resume (the tool stays on the line or arc) is in test_planning.py, next to
the independent FK.
"""

import dataclasses
import math

import numpy as np
import pytest
from test_trajectory import analytic_rest_to_rest

from act_interface import errors
from act_interface.executor import MotionExecutor
from act_interface.kinematics import Kinematics
from act_interface.motion import MotionPlanner, MotionSettings
from act_interface.robot import load_config


def make(name, ratio=0.5):
    cfg = load_config(name)
    planner = MotionPlanner(Kinematics(cfg), cfg)
    s = MotionSettings.from_config(cfg, joint_speed_ratio=ratio, cart_speed_ratio=ratio)
    ex = MotionExecutor(cfg, q_initial=cfg.home)
    return cfg, planner, s, ex


def run(ex, dt, max_steps=200000, until_idle=True, steps=None):
    """Step the executor, return arrays of q, qd, qdd and the setpoints."""
    out = []
    for _ in range(max_steps if steps is None else steps):
        sp = ex.step(dt)
        out.append(sp)
        if until_idle and steps is None and ex.active_id is None and ex.queue_length == 0:
            break
    Q = np.array([sp.q for sp in out])
    return Q, np.array([sp.qd for sp in out]), np.array([sp.qdd for sp in out]), out


def target_in_limits(cfg, rng, frac=0.8):
    lim = np.array([[j.soft_lower, j.soft_upper] for j in cfg.joints])
    mid = lim.mean(axis=1)
    half = (lim[:, 1] - lim[:, 0]) / 2 * frac
    return mid + rng.uniform(-1, 1, cfg.axis_num) * half


@pytest.mark.parametrize('name', ['articulated_6axis', 'articulated_7axis', 'scara_4axis',
                                  'cartesian_3axis'])
def test_ptp_all_joints_start_and_end_together(name):
    cfg, planner, s, ex = make(name)
    rng = np.random.default_rng(1)
    q1 = target_in_limits(cfg, rng)
    m = planner.ptp.plan(cfg.home, q1, s)
    ex.enqueue(m)
    dt = cfg.cmd_cycle_ms / 1000.0
    Q, QD, QDD, sps = run(ex, dt)
    q0 = cfg.home
    moving = np.abs(q1 - q0) > 1e-9
    # first cycle that moved and the first cycle at the target, per joint
    frac = (Q - q0) / np.where(moving, q1 - q0, 1.0)
    first = [int(np.argmax(np.abs(frac[:, j]) > 1e-9)) for j in np.flatnonzero(moving)]
    done = [int(np.argmax(np.abs(frac[:, j] - 1.0) < 1e-12)) for j in np.flatnonzero(moving)]
    assert len(set(first)) == 1 and len(set(done)) == 1, (first, done)
    assert sps[done[0]].finished == [1] or any(sp.finished == [1] for sp in sps)
    # straight line in joint space: every sample's fraction is the same for all axes
    assert np.allclose(frac[:, moving], frac[:, moving][:, :1], atol=1e-9)
    # accel / decel phases: the same jerk phase durations for every axis (exact), and the
    # cycles at which each axis stops accelerating / starts decelerating agree within one
    pt = m.info['profile'].phase_times()
    assert np.allclose(pt[moving], pt[moving][0], atol=1e-9)
    acc = np.abs(QDD[:, moving]) / np.max(np.abs(QDD[:, moving]), axis=0)
    ends = [int(np.flatnonzero(acc[: len(acc) // 2, k] > 1e-6)[-1]) for k in range(acc.shape[1])]
    starts = [int(np.flatnonzero(acc[len(acc) // 2:, k] > 1e-6)[0]) for k in range(acc.shape[1])]
    assert max(ends) - min(ends) <= 1 and max(starts) - min(starts) <= 1
    np.testing.assert_allclose(Q[-1], q1, atol=1e-12)


@pytest.mark.parametrize('name', ['articulated_6axis', 'articulated_5axis', 'scara_4axis'])
def test_ptp_limits_and_time_optimality(name):
    cfg, planner, s, ex = make(name, ratio=0.7)
    s = dataclasses.replace(s, joint_accel_time=0.3)
    rng = np.random.default_rng(2)
    dt = cfg.cmd_cycle_ms / 1000.0
    v = s.joint_max_speed * 0.7
    a = v / 0.3
    j = s.joint_max_jerk
    for _ in range(4):
        q0 = ex.end_state().q
        q1 = target_in_limits(cfg, rng)
        m = planner.ptp.plan(q0, q1, s)
        # the bound, independently: the straight-line joint motion is limited by the
        # tightest axis; closed-form time-optimal duration of the normalised parameter
        d = np.abs(q1 - q0)
        T_opt = analytic_rest_to_rest(1.0, np.min(v / d), np.min(a / d), np.min(j / d))
        assert m.duration == pytest.approx(T_opt, rel=1e-3)
        # and no shorter than any single axis alone could manage
        T_axis = max(analytic_rest_to_rest(d[k], v[k], a[k], j[k]) for k in range(len(d)))
        assert m.duration >= T_axis * (1 - 1e-9)
        ex.enqueue(m)
        Q, QD, QDD, _ = run(ex, dt)
        assert np.all(np.max(np.abs(QD), axis=0) <= v * 1.01)
        assert np.all(np.max(np.abs(QDD), axis=0) <= a * 1.01)
        # finite differences of the commanded positions agree (the setpoint is consistent)
        fd = np.diff(Q, axis=0) / dt
        assert np.all(np.max(np.abs(fd), axis=0) <= v * 1.01)
        jerk = np.diff(QDD, axis=0) / dt
        assert np.all(np.max(np.abs(jerk), axis=0) <= j * 1.01)


def test_pause_resume_stop_on_ptp():
    cfg, planner, s, ex = make('articulated_6axis', ratio=0.3)
    dt = cfg.cmd_cycle_ms / 1000.0
    q0 = cfg.home.copy()
    q1 = q0 + np.radians([60, -30, 40, 90, -45, 120])
    q2 = q0
    m1 = planner.ptp.plan(q0, q1, s)
    id1 = ex.enqueue(m1)
    id2 = ex.enqueue(planner.ptp.plan(q1, q2, s))
    run(ex, dt, steps=int(0.4 * m1.duration / dt))
    assert ex.pause() is True
    assert ex.pause() is False                      # already paused: ignored
    Q, QD, QDD, sps = run(ex, dt, steps=int(1.0 / dt))
    dq = q1 - q0
    frac = (Q - q0) / dq
    assert np.allclose(frac, frac[:, :1], atol=1e-9)  # stays on the joint line
    assert np.all(np.diff(frac[:, 0]) >= -1e-12)      # never backwards
    assert np.allclose(QD[-1], 0.0) and not ex.moving and ex.paused
    assert ex.active_id == id1 and ex.queue_length == 2
    assert np.all(np.max(np.abs(QD), axis=0) <= s.joint_max_speed * 0.3 * 1.01)
    held = Q[-1]
    Q, _, _, _ = run(ex, dt, steps=20)
    assert np.allclose(Q, held)
    assert ex.resume() is True and ex.resume() is False
    Q, _, _, sps = run(ex, dt)
    finished = [i for sp in sps for i in sp.finished]
    assert finished == [id1, id2]
    np.testing.assert_allclose(Q[-1], q2, atol=1e-12)
    # stop: decelerates, drops the queue, reports the ids
    id3 = ex.enqueue(planner.ptp.plan(q2, q1, s))
    id4 = ex.enqueue(planner.ptp.plan(q1, q2, s))
    run(ex, dt, steps=50)
    assert ex.stop() is True
    assert ex.queue_length == 1                      # only the braking motion remains
    Q, QD, _, sps = run(ex, dt)
    aborted = [i for sp in sps for i in sp.aborted]
    assert sorted(aborted) == [id3, id4]
    assert ex.queue_length == 0 and not ex.paused
    assert np.allclose(QD[-1], 0.0)
    assert np.allclose(ex.end_state().q, Q[-1])
    assert ex.stop() is False                        # idle: ignored


def test_pause_near_the_end_lets_the_motion_finish_then_holds_the_queue():
    cfg, planner, s, ex = make('articulated_6axis', ratio=0.3)
    dt = cfg.cmd_cycle_ms / 1000.0
    q1 = cfg.home + np.radians([20, 0, 0, 0, 0, 0])
    m = planner.ptp.plan(cfg.home, q1, s)
    ex.enqueue(m)
    ex.enqueue(planner.ptp.plan(q1, cfg.home, s))
    run(ex, dt, steps=int((m.duration - 2 * dt) / dt))
    ex.pause()
    Q, _, _, sps = run(ex, dt, steps=int(0.5 / dt))
    assert [i for sp in sps for i in sp.finished] == [1]
    np.testing.assert_allclose(Q[-1], q1, atol=1e-12)  # stopped at the target, next not started
    assert ex.queue_length == 1 and ex.paused
    ex.resume()
    Q, _, _, sps = run(ex, dt)
    np.testing.assert_allclose(Q[-1], cfg.home, atol=1e-12)


def test_halt_freezes_at_once_and_aborts_everything():
    cfg, planner, s, ex = make('articulated_6axis', ratio=0.5)
    dt = cfg.cmd_cycle_ms / 1000.0
    q1 = cfg.home + np.radians([60, 20, 0, 0, 0, 0])
    ex.enqueue(planner.ptp.plan(cfg.home, q1, s))
    ex.enqueue(planner.gripper.plan(cfg.gripper.open, cfg.gripper.closed))
    Q, _, _, _ = run(ex, dt, steps=40)
    ids = ex.halt()
    assert ids == [1, 2]
    Q2, QD2, _, sps = run(ex, dt, steps=5)
    assert np.allclose(Q2, Q[-1]) and np.allclose(QD2, 0.0)
    assert sps[0].aborted == [1, 2] and ex.queue_length == 0
    assert np.allclose(ex.end_state().q, Q[-1])


def test_gripper_moves_in_the_same_queue_in_order():
    cfg, planner, s, ex = make('scara_4axis', ratio=0.5)
    dt = cfg.cmd_cycle_ms / 1000.0
    g = cfg.gripper
    q1 = cfg.home + np.array([0.3, -0.2, 0.02, 0.5])
    m1 = planner.ptp.plan(cfg.home, q1, s)
    mg = planner.gripper.plan(ex.end_state().gripper, g.closed)
    m2 = planner.ptp.plan(q1, cfg.home, s)
    for m in (m1, mg, m2):
        ex.enqueue(m)
    assert ex.end_state().gripper == pytest.approx(g.closed)
    Q, QD, _, sps = run(ex, dt)
    G = np.array([sp.gripper for sp in sps])
    n1 = int(math.ceil(m1.duration / dt))
    ng = int(math.ceil(mg.duration / dt))
    # the gripper does not move while the arm moves, the arm holds while the gripper moves
    assert np.allclose(G[:n1 - 1], g.open)
    assert np.allclose(Q[n1 + 1:n1 + ng - 1], q1)
    assert np.allclose(G[n1 + ng + 1:], g.closed)
    gv = np.array([sp.gripper_velocity for sp in sps])
    assert np.max(np.abs(gv)) <= g.max_speed * 1.01
    assert [i for sp in sps for i in sp.finished] == [1, 2, 3]
    # the duration is the time-optimal one for the gripper's limits
    d = abs(g.open - g.closed)
    import act_interface.motion as planning
    amax = g.max_speed / planning.GRIPPER_ACCEL_TIME
    assert mg.duration == pytest.approx(
        analytic_rest_to_rest(d, g.max_speed, amax, amax / planning.GRIPPER_JERK_TIME), rel=1e-6)


def test_queue_depth_and_full_queue():
    cfg, planner, s, _ = make('articulated_6axis')
    ex = MotionExecutor(cfg, queue_depth=3, q_initial=cfg.home)
    q = cfg.home
    for _ in range(3):
        q1 = q + np.radians([5, 0, 0, 0, 0, 0])
        ex.enqueue(planner.ptp.plan(q, q1, s))
        q = q1
    assert ex.queue_full
    with pytest.raises(errors.QueueFullError) as ei:
        ex.enqueue(planner.ptp.plan(q, cfg.home, s))
    assert errors.to_return_id(ei.value)[0] == errors.FULL_MOTION_QUEUE_ERR
    assert ex.queue_length == 3
    np.testing.assert_allclose(ex.end_state().q, q)


def test_a_motion_must_start_where_the_queue_ends():
    cfg, planner, s, ex = make('articulated_6axis')
    with pytest.raises(errors.StatusError):
        ex.enqueue(planner.ptp.plan(cfg.home + 0.1, cfg.home, s))
    assert ex.queue_length == 0


def test_remove_and_stop_current():
    cfg, planner, s, ex = make('articulated_6axis', ratio=0.5)
    dt = cfg.cmd_cycle_ms / 1000.0
    q = [cfg.home]
    for _ in range(4):
        q.append(q[-1] + np.radians([10, 0, 0, 0, 0, 0]))
        ex.enqueue(planner.ptp.plan(q[-2], q[-1], s))
    run(ex, dt, steps=10)
    assert ex.remove(3) == [3, 4]
    np.testing.assert_allclose(ex.end_state().q, q[2])
    assert ex.stop_current() == [1, 2]
    _, QD, _, sps = run(ex, dt)
    assert sorted(i for sp in sps for i in sp.aborted) == [1, 2, 3, 4]
    assert np.allclose(QD[-1], 0.0)


@pytest.mark.parametrize('change,code', [
    (dict(joint_speed_ratio=0.0), errors.STATUS_ERR),
    (dict(joint_speed_ratio=1.2), errors.VALUE_ERR),
    (dict(joint_speed_ratio=math.nan), errors.VALUE_ERR),
    (dict(joint_accel_time=0.05), errors.VALUE_ERR),
])
def test_ptp_bad_settings(change, code):
    cfg, planner, s, ex = make('articulated_6axis')
    s = dataclasses.replace(s, **change)
    with pytest.raises(errors.ActError) as ei:
        planner.ptp.plan(cfg.home, cfg.home + 0.1, s)
    assert ei.value.code == code and ei.value.message
    assert ex.queue_length == 0


def test_ptp_bad_targets():
    cfg, planner, s, _ = make('articulated_6axis')
    with pytest.raises(errors.ActValueError):
        planner.ptp.plan(cfg.home, [0, 0, math.nan, 0, 0, 0], s)
    with pytest.raises(errors.ActValueError):
        planner.ptp.plan(cfg.home, [0, 0, 0], s)
    with pytest.raises(errors.JointLimitError) as ei:
        planner.ptp.plan(cfg.home, cfg.home + np.radians([0, 0, 100, 0, 0, 0]), s)
    assert 'J3' in ei.value.message and 'deg' in ei.value.message


def test_ptp_path_and_time_law_equal_the_multi_dof_trajectory():
    """The executor plays PTP as path(u(t)); that must be Ruckig's phase-synchronised
    multi-DoF trajectory itself, and equal to the same call on the raw per-axis limits
    whenever Ruckig synchronises those in phase."""
    from act_interface.motion.timing import trajectory
    cfg, planner, s, ex = make('articulated_7axis', ratio=0.4)
    rng = np.random.default_rng(7)
    dt = cfg.cmd_cycle_ms / 1000.0
    equal_raw = 0
    for _ in range(5):
        q0 = ex.end_state().q
        q1 = target_in_limits(cfg, rng)
        m = planner.ptp.plan(q0, q1, s)
        prof = m.info['profile']
        ex.enqueue(m)
        Q, QD, QDD, sps = run(ex, dt)
        ts = np.minimum(np.arange(1, len(Q) + 1) * dt, prof.duration)
        P, V, A = prof.sample(ts)
        np.testing.assert_allclose(Q, P, atol=1e-9)
        np.testing.assert_allclose(QD, V, atol=1e-9)
        np.testing.assert_allclose(QDD, A, atol=1e-7)
        v, a, j = m.info['joint_limits']
        raw = trajectory.plan_phase_synchronized(q0, q1, v, a, j)
        pt = raw.phase_times()
        if np.allclose(pt, pt[0], atol=1e-9):
            equal_raw += 1
            assert raw.duration == pytest.approx(m.duration, rel=1e-9)
        else:   # Ruckig fell back to time synchronisation: not a straight line, never faster
            assert m.duration >= raw.duration - 1e-9
    assert equal_raw >= 3   # seen: 5 of 5 with these seeds


def test_state_bits():
    cfg, planner, s, _ = make('articulated_6axis')
    ex = MotionExecutor(cfg, queue_depth=2, q_initial=cfg.home)
    assert ex.state_bits() == 0
    q1 = cfg.home + np.radians([30, 0, 0, 0, 0, 0])
    ex.enqueue(planner.ptp.plan(cfg.home, q1, s))
    ex.step(0.004)
    assert ex.state_bits() == 0x02
    ex.enqueue(planner.ptp.plan(q1, cfg.home, s))
    assert ex.state_bits() == 0x02 | 0x08
    ex.pause()
    run(ex, 0.004, steps=400)
    assert ex.state_bits() == 0x08 | 0x10
    ex.stop()
    run(ex, 0.004, steps=5)
    assert ex.state_bits() == 0


def test_resume_while_still_braking_and_stop_while_pausing():
    cfg, planner, s, ex = make('articulated_6axis', ratio=0.5)
    dt = cfg.cmd_cycle_ms / 1000.0
    q0 = cfg.home.copy()
    q1 = q0 + np.radians([90, -30, 40, 0, 0, 0])
    m = planner.ptp.plan(q0, q1, s)
    mid = ex.enqueue(m)
    run(ex, dt, steps=int(0.4 * m.duration / dt))
    ex.pause()
    run(ex, dt, steps=5)                      # still braking
    assert ex.moving and ex.paused
    assert ex.resume()
    Q, QD, QDD, sps = run(ex, dt)
    assert [i for sp in sps for i in sp.finished] == [mid]
    np.testing.assert_allclose(Q[-1], q1, atol=1e-12)
    frac = (Q - q0) / (q1 - q0 + (q1 == q0))
    moving = q1 != q0
    assert np.allclose(frac[:, moving], frac[:, moving][:, :1], atol=1e-9)
    v = s.joint_max_speed * 0.5
    assert np.all(np.max(np.abs(QD), axis=0) <= v * 1.01)
    assert np.all(np.max(np.abs(QDD), axis=0) <= v / s.joint_accel_time * 1.01)
    # stop while a pause is braking: the motion ends aborted, at rest, on the joint line
    mid2 = ex.enqueue(planner.ptp.plan(q1, q0, s))
    run(ex, dt, steps=int(0.3 * m.duration / dt))
    ex.pause()
    run(ex, dt, steps=3)
    assert ex.stop() and not ex.paused
    Q, QD, _, sps = run(ex, dt)
    assert [i for sp in sps for i in sp.aborted] == [mid2]
    assert np.allclose(QD[-1], 0.0) and ex.queue_length == 0
    frac = (Q - q1) / (q0 - q1 + (q1 == q0))
    assert np.allclose(frac[:, moving], frac[:, moving][:, :1], atol=1e-9)


def test_zero_length_motion_finishes_at_once():
    cfg, planner, s, ex = make('articulated_6axis')
    mid = ex.enqueue(planner.ptp.plan(cfg.home, cfg.home, s))
    sp = ex.step(0.004)
    assert sp.finished == [mid] and ex.queue_length == 0


def test_pause_and_resume_a_gripper_motion():
    cfg, planner, s, ex = make('articulated_6axis')
    g = cfg.gripper
    m = planner.gripper.plan(g.open, g.closed)
    mid = ex.enqueue(m)
    dt = cfg.cmd_cycle_ms / 1000.0
    run(ex, dt, steps=int(0.5 * m.duration / dt))
    ex.pause()
    _, _, _, sps = run(ex, dt, steps=int(0.5 / dt))
    G = np.array([sp.gripper for sp in sps])
    assert ex.paused and sps[-1].gripper_velocity == 0.0
    assert g.closed < G[-1] < g.open and np.all(np.diff(G) <= 1e-15)   # closing, never back
    ex.resume()
    _, _, _, sps = run(ex, dt)
    assert [i for sp in sps for i in sp.finished] == [mid]
    assert sps[-1].gripper == pytest.approx(g.closed, abs=1e-12)


def test_pause_before_a_motion_starts_holds_the_queue_and_bad_dt_is_refused():
    cfg, planner, s, ex = make('articulated_6axis')
    mid = ex.enqueue(planner.ptp.plan(cfg.home, cfg.home + 0.1, s))
    assert ex.pause()
    sp = ex.step(0.004)
    assert sp.active_id is None and ex.queue_length == 1 and np.allclose(sp.q, cfg.home)
    ex.resume()
    assert ex.step(0.004).active_id == mid
    with pytest.raises(errors.ActValueError):
        ex.step(math.nan)
    with pytest.raises(errors.ActValueError):
        ex.step(-0.004)


def test_remove_while_a_gripper_motion_runs_keeps_its_end_as_the_tail():
    cfg, planner, s, ex = make('articulated_6axis')
    g = cfg.gripper
    q1 = cfg.home + np.radians([10, 0, 0, 0, 0, 0])
    ex.enqueue(planner.gripper.plan(g.open, g.closed))
    id2 = ex.enqueue(planner.ptp.plan(cfg.home, q1, s))
    run(ex, 0.004, steps=5)            # the gripper motion is running
    assert ex.remove(id2) == [id2]
    es = ex.end_state()
    np.testing.assert_allclose(es.q, cfg.home)
    assert es.gripper == pytest.approx(g.closed)
