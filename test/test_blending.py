"""Blending (opt-in ``blend_radius_mm``): executor, core and node.

Two queued linear moves with a corner: with a radius the tool does not stop at the corner,
leaves the first path within the radius of its target and joins the second, within every
joint's limits, ends on the second target; pause, resume and stop inside the window; without a
radius (the default) nothing changes.  Positions are checked with the independent URDF FK of
test_planning.
"""

import time

import numpy as np
import pytest
from ros_helpers import NodeUnderTest
from test_planning import Robot, joint_limit_check, linear_target, run, start_q

from act_interface import errors
from act_interface.core import ActCore, CarPos
from act_interface.executor import MotionExecutor
from act_interface.motion.planners.blend import plan_blend
from act_interface.robot import load_config
from act_interface.sim import Simulation
from act_interface.tools import demo

R_M = 0.010


@pytest.fixture(scope='module')
def corner():
    r = Robot('articulated_6axis', cart_ratio=0.5)
    q0 = start_q('articulated_6axis')
    Ta = linear_target(r, q0, [0.0, 0.15, 0.0])
    A = r.planner.linear.plan(q0, Ta, r.s)
    Tb = linear_target(r, A.q_end, [0.0, 0.0, -0.15])
    B = r.planner.linear.plan(A.q_end, Tb, r.s)
    blend = plan_blend(A, B, R_M, r.s.joint_limits(),
                       lambda Q: r.planner.linear.batch.positions(Q), r.dt)
    return r, q0, Ta, Tb, A, B, blend


def _run(r, q0, A, B, blend, steps=None):
    ex = MotionExecutor(r.cfg, q_initial=q0)
    ida = ex.enqueue(A)
    idb = ex.enqueue(B, blend=blend)
    return ex, ida, idb, run(ex, r.dt, steps=steps)


def test_blend_does_not_stop_at_the_corner_and_stays_within_the_radius(corner):
    r, q0, Ta, Tb, A, B, blend = corner
    assert blend is not None and blend.info['window_s'] > 0.05
    ex, ida, idb, sps = _run(r, q0, A, B, blend)
    assert ex.blends_started == 1
    P = np.array([r.tcp(sp.q)[:3, 3] for sp in sps])
    speed = np.linalg.norm(np.diff(P, axis=0), axis=1) / r.dt
    near = np.linalg.norm(P[1:] - Ta[:3, 3], axis=1) < 0.03
    assert speed[near].min() > 0.05          # no stop at the corner (> 50 mm/s)
    # off the two lines only near the corner, within the radius of it
    pa, pb = A.cart_path, B.cart_path
    for p in P:
        d_a = np.linalg.norm(np.cross(p - pa.p0, pa.delta)) / np.linalg.norm(pa.delta)
        d_b = np.linalg.norm(np.cross(p - pb.p0, pb.delta)) / np.linalg.norm(pb.delta)
        if min(d_a, d_b) > 1e-6:
            assert np.linalg.norm(p - Ta[:3, 3]) <= R_M + 1e-6
    assert np.linalg.norm(P[-1] - Tb[:3, 3]) < 1e-6
    joint_limit_check(r, sps)
    assert [i for sp in sps for i in sp.finished] == [ida, idb]
    # faster than stopping at the corner, by the window
    plain = _run(r, q0, A, B, None)[3]
    assert len(plain) * r.dt - len(sps) * r.dt == pytest.approx(blend.info['window_s'],
                                                                abs=2 * r.dt)


@pytest.mark.parametrize('what', ['pause', 'stop'])
def test_pause_resume_and_stop_inside_the_window(corner, what):
    r, q0, Ta, Tb, A, B, blend = corner
    steps = int((blend.info['t_leave_s'] + 0.5 * blend.info['window_s']) / r.dt)
    ex, ida, idb, sps = _run(r, q0, A, B, blend, steps=steps)
    assert ex.active_id == idb and ex._active.motion.kind == 'blend'
    path_before = np.array([r.tcp(sp.q)[:3, 3] for sp in sps])
    if what == 'pause':
        assert ex.pause()
        sps += run(ex, r.dt, steps=int(1.0 / r.dt))
        assert ex.paused and np.allclose(sps[-1].qd, 0.0)
        held = r.tcp(sps[-1].q)[:3, 3]
        assert np.linalg.norm(held - Ta[:3, 3]) < 2 * R_M
        ex.resume()
        sps += run(ex, r.dt)
        assert np.linalg.norm(r.tcp(sps[-1].q)[:3, 3] - Tb[:3, 3]) < 1e-6
        assert [i for sp in sps for i in sp.finished] == [ida, idb]
    else:
        assert ex.stop()
        sps += run(ex, r.dt)
        assert np.allclose(sps[-1].qd, 0.0) and ex.queue_length == 0
        ended = [i for sp in sps for i in sp.finished + sp.aborted]
        assert sorted(ended) == [ida, idb] and idb in [i for sp in sps for i in sp.aborted]
    joint_limit_check(r, sps)
    assert len(path_before)


def test_no_blend_without_a_radius_or_across_a_gripper_motion():
    cfg = load_config('articulated_6axis')
    sim = Simulation(cfg)
    core = ActCore(cfg, sim, collision_check=False)
    try:
        core.call('servoON')
        core.step()
        core.call('setSpeedCartesian', spd_ratio=50)
        T0 = core.kin.tcp_in_robot(core.snapshot().q)

        def lin(dy, dz):
            M = T0.copy()
            M[1, 3] += dy
            M[2, 3] += dz
            m = M[:3, :4].copy()
            m[:, 3] *= 1000.0
            return CarPos([float(v) for v in m.reshape(12)], 0.0, 0)

        for radius, expect in ((0.0, 0), (0.01, 1)):
            core.set_blend_radius(radius)
            n0 = core.executor.blends_started
            assert core.call('moveLinearCartesianAbs', car_point=lin(0.1, 0.0))[0] == errors.OK
            assert core.call('moveLinearCartesianAbs', car_point=lin(0.1, -0.1))[0] == errors.OK
            core.call('closeGripper')     # a gripper motion between: no blend across it
            assert core.call('moveLinearCartesianAbs', car_point=lin(0.0, -0.1))[0] == errors.OK
            core.call('openGripper')
            assert core.call('moveLinearCartesianAbs', car_point=lin(0.0, 0.0))[0] == errors.OK
            for _ in range(20000):
                core.step()
                if not core.executor.queue_length:
                    break
            assert core.executor.blends_started - n0 == expect
            assert not core.alarms
        with pytest.raises(errors.ActValueError):
            core.set_blend_radius(-1.0)
    finally:
        core.close()
        sim.close()


def busy_clock(node):
    """Simulated seconds in which the node's executor runs a motion (a planning delay while the
    queue fills does not count: the figure is the motions' own cycle time)."""
    ex = node.core.executor
    busy = [0.0]
    step = ex.step

    def counting(dt):
        sp = step(dt)
        if sp.active_id is not None or sp.finished:
            busy[0] += dt
        return sp
    ex.step = counting
    return lambda: busy[0]


@pytest.mark.ros
def test_demo_pick_and_place_cycle_is_shorter_with_a_10mm_blend():
    lay = demo.LAYOUTS['default']
    cycles = {}
    for radius in (0.0, 10.0):
        n = NodeUnderTest('articulated_6axis', f'/blend{int(radius)}', time_scale=2.0,
                          objects=lay['objects'], blend_radius_mm=radius)
        try:
            out = demo.pick_and_place_cycle(n.client, lay, repeats=1, clock=busy_clock(n.node))
            assert out['ok'], out['failures']
            cycles[radius] = (out['median_s'], n.node.core.executor.blends_started)
            assert not n.ok('getActiveAlarm').alarms
        finally:
            n.close()
    assert cycles[0.0][1] == 0 and cycles[10.0][1] >= 2
    assert cycles[10.0][0] < cycles[0.0][0] - 0.1


@pytest.mark.ros
def test_pause_resume_and_stop_inside_a_blend_through_the_node():
    from ros_helpers import carpos, rpy_deg
    n = NodeUnderTest('articulated_6axis', '/blendp', time_scale=2.0, blend_radius_mm=30.0)
    try:
        n.reset()
        n.ok('setSpeedCartesian', spd_ratio=10)
        ex = n.node.core.executor
        for what in ('pause', 'stop'):
            p, R = n.pose()
            rpy = rpy_deg(R)
            corner, end = p + [0.0, 80.0, 0.0], p + [0.0, 80.0, -80.0]
            n.ok('moveLinearCartesianAbs', car_point=carpos(corner, rpy))
            n.ok('moveLinearCartesianAbs', car_point=carpos(end, rpy))
            t_end = time.monotonic() + 30.0
            while not (ex._active is not None and ex._active.blend_prev is not None):
                assert time.monotonic() < t_end, 'no blend'
                time.sleep(0.002)
            n.ok(what)              # inside the window: both motions still running
            if what == 'pause':
                t_end = time.monotonic() + 10.0
                while not n.ok('getState').state & 0x10 or ex.moving:
                    assert time.monotonic() < t_end
                    time.sleep(0.01)
                held = n.pose()[0]
                n.wait_sim(0.2)        # it holds for 0.2 s of simulated time
                np.testing.assert_allclose(n.pose()[0], held, atol=1e-3)
                assert np.linalg.norm(held - corner) < 2 * 30.0
                n.ok('resume')
                n.wait_idle()
                np.testing.assert_allclose(n.pose()[0], end, atol=1e-3)
            else:
                n.wait_idle()
                st = n.ok('getState').state
                assert not st & 0x1a and ex.queue_length == 0
                assert np.linalg.norm(n.pose()[0] - end) > 1.0      # it did not go on
            assert not n.ok('getActiveAlarm').alarms
            n.ok('goHome')
            n.wait_idle()
    finally:
        n.close()
