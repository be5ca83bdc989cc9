"""The joint-limited time law: TOPP profile, moving average, joint limits.

Seeded random joint paths; the reference for the profile is the ``toppra`` package (an
independent TOPP-RA implementation), the limits are checked by finite differences of the
joint positions along the law, not with the planner's own evaluation.
"""

import math

import numpy as np
import pytest
from test_planning import Robot, joint_limit_check, run, start_q

from act_interface.executor import MotionExecutor
from act_interface.motion import JointSpline
from act_interface.motion.timing.pathlaw import SmoothedLaw, path_time_law
from act_interface.motion.timing.timelaw import cartesian_time_law
from act_interface.motion.timing.topp import SpeedProfile, profile_times


def random_spline(rng, n=4, knots=9, scale=1.0):
    """A smooth random joint path: cumulative sums of random steps, C2 spline."""
    Q = np.cumsum(rng.normal(0.0, 0.4 * scale, (knots, n)), axis=0)
    h = 1.0 / (knots - 1)
    return JointSpline(Q, (Q[1] - Q[0]) / h, (Q[-1] - Q[-2]) / h)


def fd_peaks(spline, law, limits, dt=5e-4):
    """Joint velocity, acceleration and jerk ratios from finite differences of q(u(t))."""
    ts = np.arange(0.0, law.duration + dt, dt)
    U = np.array([law.at(float(t))[0] for t in ts])
    Q = spline.eval_many_q(U)
    v, a, j = limits
    qd = np.diff(Q, axis=0) / dt
    qdd = np.diff(qd, axis=0) / dt
    qddd = np.diff(qdd, axis=0) / dt
    return (np.max(np.abs(qd) / v), np.max(np.abs(qdd) / a), np.max(np.abs(qddd) / j))


def toppra_duration(spline, v, a, grid=400):
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint
    ta.setup_logging('WARNING')
    ss = np.linspace(0.0, 1.0, spline.N)
    # the same C2 cubic through the same samples with the same end slopes
    path = ta.SplineInterpolator(ss, spline.q, bc_type=((1, spline.slopes[0]),
                                                         (1, spline.slopes[-1])))
    vel = constraint.JointVelocityConstraint(np.column_stack([-v, v]))
    acc = constraint.JointAccelerationConstraint(
        np.column_stack([-a, a]), discretization_scheme=constraint.DiscretizationType.Interpolation)
    inst = algo.TOPPRA([vel, acc], path, gridpoints=np.linspace(0.0, 1.0, grid + 1),
                       parametrizer='ParametrizeConstAccel')
    return inst.compute_trajectory().duration


def test_speed_profile_agrees_with_toppra_and_holds_the_limits_at_the_grid():
    rng = np.random.default_rng(7)
    for _ in range(6):
        n = int(rng.integers(2, 7))
        sp = random_spline(rng, n)
        v = rng.uniform(0.5, 2.0, n)
        a = rng.uniform(1.0, 6.0, n)
        N = 300
        grid = np.linspace(0.0, 1.0, N + 1)
        d1, d2, d3 = sp.eval_many(grid)
        x = SpeedProfile(d1, d2, d3, 1.0 / N, v, a, np.full(n, np.inf), 1e6, 1e6).solve()
        t = profile_times(x, 1.0 / N)[-1]
        assert t == pytest.approx(toppra_duration(sp, v, a), rel=0.01)
        udd = np.diff(x) * N / 2.0
        assert np.all(np.abs(d1 * np.sqrt(x)[:, None]) <= v * (1 + 1e-9))
        acc = np.abs(d1[:-1] * udd[:, None] + d2[:-1] * x[:-1, None])
        assert np.all(acc <= a * (1 + 1e-9))
        assert x[0] == 0.0 and x[-1] == 0.0


def test_smoothed_law_is_exact_and_jerk_limited():
    t = np.array([0.0, 0.3, 0.8, 1.1])
    ud = np.array([0.0, 0.6, 0.6, 0.0])
    udd = np.diff(ud) / np.diff(t)
    u = np.concatenate([[0.0], np.cumsum(ud[:-1] * np.diff(t) + udd * np.diff(t) ** 2 / 2)])
    u, ud, udd = u / u[-1], ud / u[-1], udd / u[-1]
    law = SmoothedLaw(t, u, ud, udd, 0.1)
    assert law.duration == pytest.approx(1.2)
    assert law.at(0.0) == (0.0, 0.0, 0.0)
    assert law.at(law.duration)[0] == pytest.approx(1.0, abs=1e-12)
    ts = np.linspace(0.0, law.duration, 4801)
    S = np.array([law.at(float(x)) for x in ts])
    U, UD, UDD, UDDD = law.states(ts)[:4]
    np.testing.assert_allclose(S, np.column_stack([U, UD, UDD]), atol=1e-12)
    dt = ts[1] - ts[0]
    np.testing.assert_allclose(np.diff(U) / dt, (UD[1:] + UD[:-1]) / 2, atol=1e-6)
    np.testing.assert_allclose(np.diff(UD) / dt, (UDD[1:] + UDD[:-1]) / 2, atol=1e-4)
    assert np.max(np.abs(UDDD)) <= 2 * np.max(np.abs(udd)) / 0.1 + 1e-9
    # a trapezoid averaged over A / J is the S-curve: its jerk is exactly J
    assert np.max(np.abs(UDDD)) == pytest.approx(np.max(np.abs(udd)) / 0.1, rel=1e-9)
    slow = law.scaled(0.5)
    assert slow.duration == pytest.approx(2.4)
    assert slow.at(1.0)[1] == pytest.approx(0.5 * law.at(0.5)[1])


@pytest.mark.parametrize('seed', [1, 2, 3, 4])
def test_path_law_holds_every_joint_limit(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 7))
    sp = random_spline(rng, n, knots=13)
    v = rng.uniform(0.5, 2.0, n)
    a = rng.uniform(2.0, 8.0, n)
    j = a * rng.uniform(8.0, 40.0, n)
    law, info = path_time_law(sp, (3.0, 20.0, 400.0), (v, a, j))
    rv, ra, rj = fd_peaks(sp, law, (v, a, j))
    assert rv <= 1.01 and ra <= 1.01 and rj <= 1.02, (rv, ra, rj, info)
    assert max(info['joint_peaks']) <= 1.0
    # never faster than the velocity + acceleration bound (toppra, no jerk)
    assert law.duration >= toppra_duration(sp, v, a) * 0.99
    assert law.at(law.duration)[0] == pytest.approx(1.0, abs=1e-12)


def test_cartesian_law_is_never_slower_than_the_uniform_slowdown():
    rng = np.random.default_rng(21)
    for _ in range(5):
        n = int(rng.integers(3, 7))
        sp = random_spline(rng, n, knots=17, scale=0.5)
        limits = (rng.uniform(0.5, 2.0, n), rng.uniform(2.0, 8.0, n), rng.uniform(40, 200, n))
        law, (V, A, J), info = cartesian_time_law(sp, 0.5, 0.0, (1.0, 1.0, 0.2, 20.0, 20.0),
                                                  limits)
        if info['time_law'] == 'cartesian':
            continue
        assert law.duration <= info['duration_uniform_s'] * (1 + 1e-9)
        assert max(fd_peaks(sp, law, limits)[:2]) <= 1.01
        assert V >= law.at(law.duration / 2)[1] - 1e-12


def test_joint_limited_arc_runs_on_the_path_law_within_the_limits():
    """The benchmark's 180 deg arc on the 7-axis arm at 50 %: joints bind, the path law is
    faster than the uniform slowdown, the executed motion stays on the arc and within every
    joint's limits, pause and resume inside it keep the path and reach the target."""
    r = Robot('articulated_7axis', cart_ratio=0.5)
    Ta = r.tcp(start_q('articulated_7axis'))
    Ta[1, 3] = -0.25
    q0 = r.kin.ik(Ta, start_q('articulated_7axis')).q
    c = Ta[:3, 3] + [0.0, 0.15, 0.0]
    Tv, Tg = Ta.copy(), Ta.copy()
    Tv[:3, 3] = c + [-0.15, 0.0, 0.0]
    Tg[:3, 3] = c + [0.0, 0.15, 0.0]
    m = r.planner.circular.plan(q0, Tv, Tg, r.s)
    assert m.info['time_law'] == 'path', m.info
    assert m.duration < m.info['duration_uniform_s']
    ex = MotionExecutor(r.cfg, q_initial=q0)
    ex.enqueue(m)
    sps = run(ex, r.dt)
    joint_limit_check(r, sps)
    for sp in sps[::9]:
        u = sp.progress if sp.active_id is not None else 1.0
        assert np.linalg.norm(r.tcp(sp.q)[:3, 3] - m.cart_path.position(u)) < 1e-6
    # pause at 40 % of the time, hold, resume
    ex = MotionExecutor(r.cfg, q_initial=q0)
    ex.enqueue(m)
    sps = run(ex, r.dt, steps=int(0.4 * m.duration / r.dt))
    ex.pause()
    sps += run(ex, r.dt, steps=int(1.0 / r.dt))
    assert ex.paused and np.allclose(sps[-1].qd, 0.0)
    ex.resume()
    sps += run(ex, r.dt)
    joint_limit_check(r, sps)
    assert np.linalg.norm(r.tcp(sps[-1].q)[:3, 3] - Tg[:3, 3]) < 1e-6
    for sp in sps[::9]:
        if sp.active_id is not None:
            assert np.linalg.norm(r.tcp(sp.q)[:3, 3] - m.cart_path.position(sp.progress)) < 1e-6
    assert math.isfinite(m.info['fir_window_s'])


@pytest.mark.ros
def test_joint_limited_arc_through_the_node_holds_the_joint_limits():
    """The same arc through the node: accepted with the path law's duration (shorter than the
    uniform slowdown), the commanded joints within every joint's limits, the target reached."""
    import re

    from ros_helpers import NodeUnderTest, carpos, rpy_deg
    n = NodeUnderTest('articulated_7axis', '/tlaw', time_scale=2.0)
    try:
        n.reset()
        n.ok('setSpeedCartesian', spd_ratio=50)
        core = n.node.core
        q0 = core.snapshot().q.copy()
        p, R = n.pose()
        rpy = rpy_deg(R)
        via, tgt = p + [-150.0, 150.0, 0.0], p + [0.0, 300.0, 0.0]
        s = core.settings
        T = lambda x: np.vstack([np.hstack([R, (x / 1000.0).reshape(3, 1)]), [0, 0, 0, 1]])
        m = core.planner.circular.plan(q0, T(via), T(tgt), s, struct_flag=0x40)
        sps = []
        step = core.executor.step
        core.executor.step = lambda dt: sps.append(step(dt)) or sps[-1]
        res = n.ok('moveCircularCartesianAbs', car_point_r=carpos(via, rpy, struct_flag=0x40),
                   car_point_t=carpos(tgt, rpy, struct_flag=0x40))
        n.wait_idle()
        core.executor.step = step
        dur = float(re.search(r'([0-9.]+) s\)', res.return_id.comment).group(1))
        assert m.info['time_law'] == 'path' and dur == pytest.approx(m.duration, abs=2e-3)
        assert dur < m.info['duration_uniform_s']
        r = Robot('articulated_7axis')
        r.dt = core.cycle_s
        moving = [sp for sp in sps if sp.active_id is not None]
        joint_limit_check(r, moving)
        np.testing.assert_allclose(n.pose()[0], tgt, atol=1e-3)
        assert not n.ok('getActiveAlarm').alarms
    finally:
        n.close()
