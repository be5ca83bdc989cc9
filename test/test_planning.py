"""Cartesian planning and execution, checked with an FK independent of the planner's.

The independent FK (:class:`UrdfChain`) reads the URDF with ElementTree and composes the
joint origins and axes with numpy; it shares no code with Pinocchio or act_interface.
"""

import dataclasses
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from test_trajectory import analytic_rest_to_rest

from act_interface import errors
from act_interface.executor import MotionExecutor
from act_interface.kinematics import Kinematics
from act_interface.motion import MotionPlanner, MotionSettings
from act_interface.robot import load_config

TOL_M = 1e-6          # 1e-3 mm: points the planner solved (via point, queued end state)
# README "Motion": executed (commanded) paths within 1e-5 mm of the line or circle and
# at the target; seen up to 5.6e-6 mm (an arc of the 5-axis arm), lines up to 1.6e-6 mm.
TOL_PATH_M = 1e-8     # 1e-5 mm
TOL_RAD = math.radians(1e-3)


# ----------------------------------------------------------------- independent FK

def _rpy(r, p, y):
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), \
        math.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _axis_angle(axis, th):
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K


class UrdfChain:
    """FK from the URDF text: base link -> flange link, joint by joint."""

    def __init__(self, urdf_path, base, tip):
        root = ET.parse(urdf_path).getroot()
        by_child = {}
        for j in root.findall('joint'):
            o = j.find('origin')
            xyz = [float(x) for x in (o.get('xyz', '0 0 0') if o is not None else '0 0 0').split()]
            rpy = [float(x) for x in (o.get('rpy', '0 0 0') if o is not None else '0 0 0').split()]
            ax = j.find('axis')
            axis = [float(x) for x in (ax.get('xyz') if ax is not None else '1 0 0').split()]
            T = np.eye(4)
            T[:3, :3] = _rpy(*rpy)
            T[:3, 3] = xyz
            by_child[j.find('child').get('link')] = (j.get('name'), j.get('type'), T,
                                                     np.array(axis), j.find('parent').get('link'))
        chain = []
        link = tip
        while link != base:
            name, typ, T, axis, parent = by_child[link]
            chain.append((name, typ, T, axis))
            link = parent
        self.chain = chain[::-1]

    def flange_in_base(self, q_by_name):
        T = np.eye(4)
        for name, typ, T0, axis in self.chain:
            T = T @ T0
            if typ in ('revolute', 'continuous'):
                M = np.eye(4)
                M[:3, :3] = _axis_angle(axis, q_by_name[name])
                T = T @ M
            elif typ == 'prismatic':
                M = np.eye(4)
                M[:3, 3] = np.asarray(axis) / np.linalg.norm(axis) * q_by_name[name]
                T = T @ M
        return T


class Robot:
    def __init__(self, name, cart_ratio=0.5, joint_ratio=0.5):
        self.cfg = load_config(name)
        self.kin = Kinematics(self.cfg)
        self.planner = MotionPlanner(self.kin, self.cfg)
        self.s = MotionSettings.from_config(self.cfg, joint_ratio, cart_ratio)
        self.fk_chain = UrdfChain(self.cfg.urdf_path, self.cfg.base_link, self.cfg.flange_link)
        self.dt = self.cfg.cmd_cycle_ms / 1000.0

    def tcp(self, q):
        """Control point in the robot frame, by the independent FK."""
        T = self.fk_chain.flange_in_base(dict(zip(self.cfg.joint_names, q)))
        rib = self.s.robot_in_base
        Rb, pb = rib[:3, :3], rib[:3, 3]
        inv = np.eye(4)
        inv[:3, :3] = Rb.T
        inv[:3, 3] = -Rb.T @ pb
        return inv @ T @ self.s.tcp_in_flange

    def executor(self, q0):
        return MotionExecutor(self.cfg, q_initial=q0)


def run(ex, dt, steps=None, max_steps=100000):
    out = []
    for _ in range(steps if steps is not None else max_steps):
        out.append(ex.step(dt))
        if steps is None and ex.active_id is None and ex.queue_length == 0:
            break
    return out


def rot_err(Ra, Rb):
    c = (np.trace(Ra.T @ Rb) - 1) / 2
    return math.acos(max(-1.0, min(1.0, c)))


def slerp_ref(R0, R1, u):
    """Slerp by quaternions (independent of geometry.slerp)."""
    def quat(R):
        w = math.sqrt(max(0.0, 1 + np.trace(R))) / 2
        d = np.diag(R)
        x = math.copysign(math.sqrt(max(0.0, 1 + d[0] - d[1] - d[2])) / 2, R[2, 1] - R[1, 2])
        y = math.copysign(math.sqrt(max(0.0, 1 - d[0] + d[1] - d[2])) / 2, R[0, 2] - R[2, 0])
        z = math.copysign(math.sqrt(max(0.0, 1 - d[0] - d[1] + d[2])) / 2, R[1, 0] - R[0, 1])
        return np.array([w, x, y, z])
    q0, q1 = quat(R0), quat(R1)
    d = float(q0 @ q1)
    if d < 0:
        q1, d = -q1, -d
    th = math.acos(min(1.0, d))
    if th < 1e-12:
        q = q0
    else:
        q = (math.sin((1 - u) * th) * q0 + math.sin(u * th) * q1) / math.sin(th)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def circle_ref(p0, pv, p1):
    """Centre, normal and radius of the circle through three points (a linear solve)."""
    n = np.cross(pv - p0, p1 - p0)
    n /= np.linalg.norm(n)
    A = np.array([2 * (pv - p0), 2 * (p1 - p0), n])
    b = np.array([pv @ pv - p0 @ p0, p1 @ p1 - p0 @ p0, n @ p0])
    c = np.linalg.solve(A, b)
    return c, n, float(np.linalg.norm(p0 - c))


def joint_limit_check(r, sps):
    vj, aj, jj = r.s.joint_limits()
    QD = np.array([sp.qd for sp in sps])
    QDD = np.array([sp.qdd for sp in sps])
    Q = np.array([sp.q for sp in sps])
    assert np.all(np.max(np.abs(QD), axis=0) <= vj * 1.01), np.max(np.abs(QD), axis=0) / vj
    assert np.all(np.max(np.abs(QDD), axis=0) <= aj * 1.01), np.max(np.abs(QDD), axis=0) / aj
    fd = np.diff(Q, axis=0) / r.dt
    assert np.all(np.max(np.abs(fd), axis=0) <= vj * 1.01)
    jerk = np.max(np.abs(np.diff(QDD, axis=0) / r.dt), axis=0)
    assert np.all(np.isfinite(jerk)) and np.all(jerk <= jj * 1.02), jerk / jj
    return np.max(np.abs(QD), axis=0) / vj, np.max(np.abs(QDD), axis=0) / aj


# ----------------------------------------------------------------- fixtures: start poses

def start_q(name):
    cfg = load_config(name)
    if name == 'articulated_6axis':
        return np.radians([0, 10, -20, 0, 60, 0])
    if name == 'articulated_7axis':
        return np.array(cfg.home, dtype=float) + np.radians([10, 0, 0, 15, 0, -10, 20])
    return np.array(cfg.home, dtype=float)


def linear_target(r, q0, dp, rot_deg=(0, 0, 0)):
    T0 = r.tcp(q0)
    T = T0.copy()
    T[:3, 3] += dp
    a = np.radians(rot_deg)
    T[:3, :3] = _rpy(*a) @ T0[:3, :3]
    return T


# ----------------------------------------------------------------- linear

@pytest.mark.parametrize('name,dp,rot', [
    ('articulated_6axis', [0.0, 0.25, -0.1], (0, 0, 30)),
    ('articulated_6axis', [-0.15, -0.2, 0.1], (20, -10, 0)),
    ('articulated_7axis', [0.0, 0.2, -0.1], (0, 15, 20)),
])
def test_linear_stays_on_the_line_and_the_slerp(name, dp, rot):
    r = Robot(name)
    q0 = start_q(name)
    Tg = linear_target(r, q0, dp, rot)
    m = r.planner.linear.plan(q0, Tg, r.s)
    ex = r.executor(q0)
    ex.enqueue(m)
    sps = run(ex, r.dt)
    T0 = r.tcp(q0)
    pos_err = rot_errs = 0.0
    for sp in sps:
        T = r.tcp(sp.q)
        u = sp.progress if sp.active_id is not None else 1.0
        # distance to the segment and to the point at the same path parameter
        d = T[:3, 3] - T0[:3, 3]
        L = Tg[:3, 3] - T0[:3, 3]
        w = np.clip(d @ L / (L @ L), 0, 1)
        pos_err = max(pos_err, float(np.linalg.norm(d - w * L)))
        pos_err = max(pos_err, float(np.linalg.norm(T[:3, 3] - (T0[:3, 3] + u * L))))
        rot_errs = max(rot_errs, rot_err(T[:3, :3], slerp_ref(T0[:3, :3], Tg[:3, :3], u)))
    assert pos_err < TOL_PATH_M, pos_err
    assert rot_errs < TOL_RAD, math.degrees(rot_errs)
    Tend = r.tcp(sps[-1].q)
    assert np.linalg.norm(Tend[:3, 3] - Tg[:3, 3]) < TOL_PATH_M
    assert rot_err(Tend[:3, :3], Tg[:3, :3]) < TOL_RAD
    joint_limit_check(r, sps)


def test_linear_scara_keeps_position_and_yaw():
    r = Robot('scara_4axis')
    q0 = start_q('scara_4axis')
    Tg = linear_target(r, q0, [-0.08, 0.05, -0.02], (0, 0, 30))
    m = r.planner.linear.plan(q0, Tg, r.s)
    ex = r.executor(q0)
    ex.enqueue(m)
    sps = run(ex, r.dt)
    T0 = r.tcp(q0)
    for sp in sps:
        T = r.tcp(sp.q)
        u = sp.progress if sp.active_id is not None else 1.0
        assert np.linalg.norm(T[:3, 3] - (T0[:3, 3] + u * (Tg[:3, 3] - T0[:3, 3]))) < TOL_PATH_M
        assert rot_err(T[:3, :3], slerp_ref(T0[:3, :3], Tg[:3, :3], u)) < TOL_RAD
    joint_limit_check(r, sps)


def test_linear_5axis_keeps_position_and_tool_x_direction():
    r = Robot('articulated_5axis')
    q0 = start_q('articulated_5axis')
    q1 = q0 + np.radians([20, 10, -10, 15, 30])
    Tg = r.tcp(q1)
    m = r.planner.linear.plan(q0, Tg, r.s)
    ex = r.executor(q0)
    ex.enqueue(m)
    sps = run(ex, r.dt)
    T0 = r.tcp(q0)
    for sp in sps:
        T = r.tcp(sp.q)
        u = sp.progress if sp.active_id is not None else 1.0
        assert np.linalg.norm(T[:3, 3] - (T0[:3, 3] + u * (Tg[:3, 3] - T0[:3, 3]))) < TOL_PATH_M
        x_ref = slerp_ref(T0[:3, :3], Tg[:3, :3], u)[:, 0]
        assert math.acos(min(1.0, float(T[:3, 0] @ x_ref))) < TOL_RAD
    joint_limit_check(r, sps)


def test_linear_duration_is_time_optimal_for_the_path_length():
    r = Robot('articulated_6axis', cart_ratio=0.3)
    q0 = start_q('articulated_6axis')
    Tg = linear_target(r, q0, [0.0, 0.3, -0.1])
    m = r.planner.linear.plan(q0, Tg, r.s)
    assert m.info['slowdown'] == 1.0
    L = float(np.linalg.norm(Tg[:3, 3] - r.tcp(q0)[:3, 3]))
    vt = r.cfg.max_speed_cartesian[0] * 0.3
    at = vt / r.s.cart_accel_time
    jt = r.cfg.max_jerk_cartesian[0]
    assert m.duration == pytest.approx(analytic_rest_to_rest(L, vt, at, jt), rel=0.01)


def test_linear_with_rotation_starts_and_ends_together_within_both_limits():
    r = Robot('articulated_6axis', cart_ratio=0.2)
    q0 = start_q('articulated_6axis')
    Tg = linear_target(r, q0, [0.0, 0.1, 0.0], (0, 0, 60))
    m = r.planner.linear.plan(q0, Tg, r.s)
    L, phi = m.info['length_m'], m.info['angle_rad']
    vt, vr = (x * 0.2 for x in r.cfg.max_speed_cartesian)
    tau = r.s.cart_accel_time
    jt, jr = r.cfg.max_jerk_cartesian
    lower = max(analytic_rest_to_rest(L, vt, vt / tau, jt),
                analytic_rest_to_rest(phi, vr, vr / tau, jr))
    sync = analytic_rest_to_rest(1.0, min(vt / L, vr / phi), min(vt / L, vr / phi) / tau,
                                 min(jt / L, jr / phi))
    assert m.duration >= lower * (1 - 1e-9)
    assert m.duration == pytest.approx(sync, rel=0.01)
    ex = r.executor(q0)
    ex.enqueue(m)
    sps = run(ex, r.dt)
    P = np.array([r.tcp(sp.q)[:3, 3] for sp in sps])
    v = np.linalg.norm(np.diff(P, axis=0), axis=1) / r.dt
    assert np.max(v) <= vt * 1.01


def test_fast_linear_is_slowed_for_the_joints_not_rejected():
    r = Robot('articulated_6axis', cart_ratio=1.0)
    q0 = start_q('articulated_6axis')
    Tg = linear_target(r, q0, [-0.2, 0.1, -0.2])
    m = r.planner.linear.plan(q0, Tg, r.s)
    assert m.info['slowdown'] < 1.0
    assert max(m.info['joint_peaks_cartesian']) > 1.0   # the Cartesian limits would exceed
    assert max(m.info['joint_peaks']) <= 1.0
    ex = r.executor(q0)
    ex.enqueue(m)
    sps = run(ex, r.dt)
    rv, ra = joint_limit_check(r, sps)
    # the slowdown is just enough: some joint runs at (nearly) its velocity, acceleration
    # or jerk limit
    _, _, jj = r.s.joint_limits()
    QDD = np.array([sp.qdd for sp in sps])
    rj = np.max(np.abs(np.diff(QDD, axis=0)) / r.dt, axis=0) / jj
    assert max(np.max(rv), np.max(ra), np.max(rj)) > 0.9
    # the uniformly lowered law has the duration of the time-optimal profile at the lowered
    # limits; the law chosen is never slower (the path law follows the joint-limited
    # speed curve where that is faster)
    fv, fa, fj = m.info['slowdown_vaj'] if m.info['time_law'] == 'uniform' else \
        m.info['uniform_slowdown_vaj']
    L = float(np.linalg.norm(Tg[:3, 3] - r.tcp(q0)[:3, 3]))
    vt = r.cfg.max_speed_cartesian[0]
    assert m.info['duration_uniform_s'] == pytest.approx(analytic_rest_to_rest(
        L, vt * fv, vt / r.s.cart_accel_time * fa, r.cfg.max_jerk_cartesian[0] * fj), rel=0.01)
    assert m.duration <= m.info['duration_uniform_s'] * (1 + 1e-9)


# ----------------------------------------------------------------- circular

def arc_points(r, q0, radius=0.1, sweep_deg=180.0, via_frac=0.4, plane='xy'):
    T0 = r.tcp(q0)
    p0 = T0[:3, 3]
    e1 = np.array([1.0, 0, 0]) if plane in ('xy', 'xz') else np.array([0, 1.0, 0])
    e2 = {'xy': np.array([0, 1.0, 0]), 'xz': np.array([0, 0, 1.0]),
          'yz': np.array([0, 0, 1.0])}[plane]
    c = p0 - radius * e1
    pt = lambda th: c + radius * (math.cos(th) * e1 + math.sin(th) * e2)
    th = math.radians(sweep_deg)
    Tv = T0.copy()
    Tv[:3, 3] = pt(via_frac * th)
    Tg = T0.copy()
    Tg[:3, 3] = pt(th)
    return Tv, Tg


@pytest.mark.parametrize('name,rot', [('articulated_6axis', (0, 0, 40)),
                                      ('articulated_7axis', (10, 0, 0)),
                                      ('articulated_6axis', (0, 0, 0))])
def test_circular_stays_on_the_circle_and_passes_the_via_point(name, rot):
    r = Robot(name)
    q0 = start_q(name)
    Tv, Tg = arc_points(r, q0, radius=0.12, sweep_deg=180.0)
    Tg[:3, :3] = _rpy(*np.radians(rot)) @ Tg[:3, :3]
    m = r.planner.circular.plan(q0, Tv, Tg, r.s)
    T0 = r.tcp(q0)
    c, n, rad = circle_ref(T0[:3, 3], Tv[:3, 3], Tg[:3, 3])
    ex = r.executor(q0)
    ex.enqueue(m)
    sps = run(ex, r.dt)
    worst = worst_rot = 0.0
    for sp in sps:
        T = r.tcp(sp.q)
        d = T[:3, 3] - c
        off_plane = d @ n
        in_plane = d - off_plane * n
        worst = max(worst, math.hypot(off_plane, np.linalg.norm(in_plane) - rad))
        u = sp.progress if sp.active_id is not None else 1.0
        worst_rot = max(worst_rot, rot_err(T[:3, :3], slerp_ref(T0[:3, :3], Tg[:3, :3], u)))
    assert worst < TOL_PATH_M, worst
    assert worst_rot < TOL_RAD
    # the via point, on the planned joint path at its parameter
    qv = m.joints_at(m.cart_path.via_u)[0]
    assert np.linalg.norm(r.tcp(qv)[:3, 3] - Tv[:3, 3]) < TOL_M
    # and the executed motion passes it: some cycle lands within one cycle's travel of it
    P = np.array([r.tcp(sp.q)[:3, 3] for sp in sps])
    step = np.max(np.linalg.norm(np.diff(P, axis=0), axis=1))
    assert np.min(np.linalg.norm(P - Tv[:3, 3], axis=1)) <= step
    Tend = r.tcp(sps[-1].q)
    assert np.linalg.norm(Tend[:3, 3] - Tg[:3, 3]) < TOL_PATH_M
    joint_limit_check(r, sps)
    # (durations: test_circular_duration_is_time_optimal_for_the_arc_length)


@pytest.mark.parametrize('name', ['cartesian_3axis', 'cartesian_2axis', 'scara_4axis',
                                  'articulated_5axis'])
def test_circular_on_other_kinds(name):
    r = Robot(name)
    q0 = start_q(name)
    Tv, Tg = arc_points(r, q0, radius=0.05, sweep_deg=120.0)
    m = r.planner.circular.plan(q0, Tv, Tg, r.s)
    c, n, rad = circle_ref(r.tcp(q0)[:3, 3], Tv[:3, 3], Tg[:3, 3])
    ex = r.executor(q0)
    ex.enqueue(m)
    sps = run(ex, r.dt)
    for sp in sps:
        d = r.tcp(sp.q)[:3, 3] - c
        assert math.hypot(d @ n, np.linalg.norm(d - (d @ n) * n) - rad) < TOL_PATH_M
    joint_limit_check(r, sps)


# ----------------------------------------------------------------- pause / resume / stop

@pytest.mark.parametrize('kind', ['linear', 'circular'])
def test_pause_stays_on_the_path_and_resume_reaches_the_target(kind):
    r = Robot('articulated_6axis', cart_ratio=0.6)
    q0 = start_q('articulated_6axis')
    T0 = r.tcp(q0)
    if kind == 'linear':
        Tg = linear_target(r, q0, [0.0, 0.25, -0.1], (0, 0, 30))
        m = r.planner.linear.plan(q0, Tg, r.s)
        def off_path(p):
            L = Tg[:3, 3] - T0[:3, 3]
            d = p - T0[:3, 3]
            return float(np.linalg.norm(d - np.clip(d @ L / (L @ L), 0, 1) * L))
    else:
        Tv, Tg = arc_points(r, q0, radius=0.12, sweep_deg=180.0)
        m = r.planner.circular.plan(q0, Tv, Tg, r.s)
        c, n, rad = circle_ref(T0[:3, 3], Tv[:3, 3], Tg[:3, 3])
        def off_path(p):
            d = p - c
            return math.hypot(d @ n, np.linalg.norm(d - (d @ n) * n) - rad)
    ex = r.executor(q0)
    mid = ex.enqueue(m)
    sps = run(ex, r.dt, steps=int(0.5 * m.duration / r.dt))
    assert ex.pause()
    brake = run(ex, r.dt, steps=int(1.0 / r.dt))
    assert ex.paused and not ex.moving and ex.active_id == mid
    assert np.allclose(brake[-1].qd, 0.0)
    u_stop = brake[-1].progress
    assert 0.5 < u_stop < 1.0
    worst = max(off_path(r.tcp(sp.q)[:3, 3]) for sp in sps + brake)
    assert worst < TOL_PATH_M, worst
    joint_limit_check(r, sps + brake)
    ex.resume()
    rest = run(ex, r.dt)
    assert [i for sp in rest for i in sp.finished] == [mid]
    assert max(off_path(r.tcp(sp.q)[:3, 3]) for sp in rest) < TOL_PATH_M
    Tend = r.tcp(rest[-1].q)
    assert np.linalg.norm(Tend[:3, 3] - Tg[:3, 3]) < TOL_PATH_M
    assert rot_err(Tend[:3, :3], Tg[:3, :3]) < TOL_RAD
    # stop: on the path while braking, then the queue is empty
    Ts = r.tcp(rest[-1].q)
    Tt = linear_target(r, rest[-1].q, [0.1, 0, 0])
    ex.enqueue(r.planner.linear.plan(ex.end_state().q, Tt, r.s))
    ex.enqueue(r.planner.ptp.plan(ex.end_state().q, q0, r.s))
    run(ex, r.dt, steps=30)
    assert ex.stop()
    out = run(ex, r.dt)
    assert ex.queue_length == 0 and len([i for sp in out for i in sp.aborted]) == 2
    for sp in out:
        p = r.tcp(sp.q)[:3, 3]
        d = p - Ts[:3, 3]
        L = Tt[:3, 3] - Ts[:3, 3]
        assert np.linalg.norm(d - np.clip(d @ L / (L @ L), 0, 1) * L) < TOL_PATH_M
    assert np.allclose(out[-1].qd, 0.0)
    np.testing.assert_allclose(ex.end_state().q, out[-1].q, atol=1e-9)


# ----------------------------------------------------------------- relative moves

def test_end_state_chains_relative_moves():
    r = Robot('articulated_6axis')
    q0 = start_q('articulated_6axis')
    ex = r.executor(q0)
    q, tcp = ex.end_state().q, ex.end_state().tcp
    assert tcp is None and np.allclose(q, q0)
    T = r.tcp(q0)
    for dp in ([0.05, 0, 0], [0, 0.05, 0], [0, 0, -0.05]):
        Tg = T.copy()
        Tg[:3, 3] += dp
        m = r.planner.linear.plan(ex.end_state().q, Tg, r.s)
        ex.enqueue(m)
        es = ex.end_state()
        assert np.linalg.norm(es.tcp[:3, 3] - Tg[:3, 3]) < 1e-9
        assert np.linalg.norm(r.tcp(es.q)[:3, 3] - Tg[:3, 3]) < TOL_M
        T = es.tcp
    sps = run(ex, r.dt)
    p_end = r.tcp(q0)[:3, 3] + [0.05, 0.05, -0.05]
    assert np.linalg.norm(r.tcp(sps[-1].q)[:3, 3] - p_end) < TOL_PATH_M


# ----------------------------------------------------------------- rejections

def test_bad_input_is_rejected_with_the_right_code():
    r = Robot('articulated_6axis')
    q0 = start_q('articulated_6axis')
    Tg = linear_target(r, q0, [0, 0.1, 0])
    bad = Tg.copy()
    bad[0, 3] = math.nan
    cases = [
        (lambda: r.planner.linear.plan(q0, bad, r.s), errors.VALUE_ERR, 'NaN'),
        (lambda: r.planner.linear.plan(q0, Tg[:3], r.s), errors.VALUE_ERR, '4x4'),
    ]
    skew = Tg.copy()
    skew[:3, :3] *= 1.01
    cases.append((lambda: r.planner.linear.plan(q0, skew, r.s), errors.VALUE_ERR, 'orthonormal'))
    for ch, code, needle in [
            (dict(cart_speed_ratio=0.0), errors.STATUS_ERR, 'setSpeedCartesian'),
            (dict(cart_speed_ratio=1.5), errors.VALUE_ERR, '150'),
            (dict(cart_accel_time=0.1), errors.VALUE_ERR, 'below the minimum')]:
        s2 = dataclasses.replace(r.s, **ch)
        cases.append((lambda s2=s2: r.planner.linear.plan(q0, Tg, s2), code, needle))
    ex = r.executor(q0)
    for fn, code, needle in cases:
        with pytest.raises(errors.ActError) as ei:
            ex.enqueue(fn())
        assert ei.value.code == code, ei.value.message
        assert needle in ei.value.message, ei.value.message
    assert ex.queue_length == 0


def test_collinear_and_coincident_points_are_rejected():
    r = Robot('articulated_6axis')
    q0 = start_q('articulated_6axis')
    T0 = r.tcp(q0)
    Tv = T0.copy()
    Tv[:3, 3] += [0, 0.05, 0]
    Tg = T0.copy()
    Tg[:3, 3] += [0, 0.1, 0]
    with pytest.raises(errors.ActValueError, match='collinear'):
        r.planner.circular.plan(q0, Tv, Tg, r.s)
    with pytest.raises(errors.ActValueError, match='distinct'):
        r.planner.circular.plan(q0, T0, Tg, r.s)
    with pytest.raises(errors.ActValueError, match='distinct'):
        r.planner.circular.plan(q0, Tv, Tv, r.s)


def test_cartesian_soft_limit_mid_path_is_rejected_with_the_place():
    r = Robot('articulated_6axis')
    q0 = start_q('articulated_6axis')
    T0 = r.tcp(q0)
    # an arc whose end points are inside the box but whose middle dips below its z floor
    box = r.s.cart_soft_limits.copy()
    box[2, 0] = T0[2, 3] - 0.05
    r.s = dataclasses.replace(r.s, cart_soft_limits=box)
    c = T0[:3, 3] + np.array([0.0, 0.1, 0.0])
    # a vertical circle of radius 100 mm about c; the start is its -y point: via the bottom
    # (100 mm below c, 50 mm below the floor set here) to the +y point
    Tv = T0.copy()
    Tv[:3, 3] = c + 0.1 * np.array([0, 0.0, -1.0])
    Tg = T0.copy()
    Tg[:3, 3] = c + 0.1 * np.array([0, 1.0, 0.0])
    with pytest.raises(errors.CartesianLimitError) as ei:
        r.planner.circular.plan(q0, Tv, Tg, r.s)
    assert ei.value.axis == 'z' and '%' in ei.value.message and 'mm' in ei.value.message


def test_unreachable_point_mid_path_is_rejected_with_the_place():
    r = Robot('articulated_6axis')
    # a horizontal circle, centre (450, 0, 450) mm, radius 250 mm: start, via point and
    # target are reachable, the far side (700, 0, 450) mm is beyond the arm's reach
    c = np.array([0.45, 0.0, 0.45])
    q_guess = start_q('articulated_6axis')
    T0 = r.tcp(q_guess)
    T0[:3, 3] = c + [-0.25, 0.0, 0.0]
    q0 = r.kin.ik(T0, q_guess).q
    Tv = T0.copy()
    Tg = T0.copy()
    Tv[:3, 3] = c + [0.0, 0.25, 0.0]
    Tg[:3, 3] = c + [0.0, -0.25, 0.0]
    r.kin.ik(Tv, q0)   # both reachable on their own
    r.kin.ik(Tg, q0)
    ex = r.executor(q0)
    with pytest.raises((errors.UnreachableError, errors.JointLimitError,
                        errors.SingularityError)) as ei:
        ex.enqueue(r.planner.circular.plan(q0, Tv, Tg, r.s))
    assert ei.value.code == errors.VALUE_ERR
    assert 'circular path at' in ei.value.message and '% (' in ei.value.message, ei.value.message
    assert ex.queue_length == 0


def test_linear_is_not_available_on_cartesian_robots():
    r = Robot('cartesian_3axis')
    q0 = start_q('cartesian_3axis')
    with pytest.raises(errors.NotSupportedError) as ei:
        r.planner.linear.plan(q0, r.tcp(q0), r.s)
    assert ei.value.code == errors.NG


def test_path_through_the_wrist_singularity_is_rejected_with_the_place():
    r = Robot('articulated_6axis')
    qa = np.radians([0, 20, 0, 0, 30, 0])
    qb = np.radians([0, 20, 0, 0, -30, 0])   # the line between them straightens the wrist
    with pytest.raises(errors.SingularityError) as ei:
        r.planner.linear.plan(qa, r.tcp(qb), r.s)
    assert ei.value.code == errors.VALUE_ERR
    assert 'linear path at 50.0 %' in ei.value.message and 'mm' in ei.value.message


def test_wrist_flip_on_the_path_is_rejected():
    r = Robot('articulated_6axis')
    qa = np.radians([0, 20, 0, 10, 20, 0])
    qb = np.radians([0, 20, 0, -10, -20, 0])
    with pytest.raises(errors.ActValueError) as ei:
        r.planner.linear.plan(qa, r.tcp(qb), r.s)
    assert 'path at' in ei.value.message


def test_7axis_linear_with_an_elbow_target_interpolates_the_swivel():
    r = Robot('articulated_7axis')
    q0 = start_q('articulated_7axis')
    Tg = linear_target(r, q0, [0.0, 0.1, -0.05], (0, 0, 10))
    e0 = r.kin.elbow_angle(q0)
    m = r.planner.linear.plan(q0, Tg, r.s, elbow=e0 + math.radians(30.0))
    ex = r.executor(q0)
    ex.enqueue(m)
    sps = run(ex, r.dt)
    T0 = r.tcp(q0)
    for sp in sps[::5]:
        u = sp.progress if sp.active_id is not None else 1.0
        T = r.tcp(sp.q)
        assert np.linalg.norm(T[:3, 3] - (T0[:3, 3] + u * (Tg[:3, 3] - T0[:3, 3]))) < TOL_PATH_M
        assert abs(r.kin.elbow_angle(sp.q) - (e0 + u * math.radians(30.0))) < math.radians(0.5)
    assert r.kin.elbow_angle(sps[-1].q) == pytest.approx(e0 + math.radians(30.0),
                                                          abs=math.radians(0.01))
    joint_limit_check(r, sps)


def test_a_cartesian_path_cannot_change_posture():
    r = Robot('articulated_6axis')
    q0 = np.radians([0, 10, -20, 30, 60, 0])  # the flipped wrist (J4 - 180) is within limits
    have = r.kin.posture(q0)
    flip = 0x20 if have & 0x10 else 0x10    # ask for the other wrist posture
    Tg = linear_target(r, q0, [0.0, 0.05, 0.0])
    with pytest.raises(errors.ActValueError, match='posture'):
        r.planner.linear.plan(q0, Tg, r.s, struct_flag=flip)
    # the current posture is fine
    r.planner.linear.plan(q0, Tg, r.s, struct_flag=have & 0x30)


# ----------------------------------------------------------------- path geometry units

def test_joint_spline_interpolates_and_is_c2():
    from act_interface.motion import JointSpline
    rng = np.random.default_rng(3)
    Q = np.cumsum(rng.normal(size=(12, 3)), axis=0)
    sp = JointSpline(Q, np.array([1.0, -2.0, 0.5]), np.array([0.0, 0.3, -1.0]))
    us = np.linspace(0, 1, 12)
    for u, q in zip(us, Q):
        np.testing.assert_allclose(sp.eval(float(u))[0], q, atol=1e-12)
    np.testing.assert_allclose(sp.eval(0.0)[1], [1.0, -2.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(sp.eval(1.0)[1], [0.0, 0.3, -1.0], atol=1e-12)
    for u in us[1:-1]:   # first and second derivatives continuous across the knots
        a, b = sp.eval(float(u) - 1e-11), sp.eval(float(u) + 1e-11)
        np.testing.assert_allclose(a[1], b[1], atol=1e-6)
        np.testing.assert_allclose(a[2], b[2], atol=1e-5)
    # the analytic bounds hold the densely sampled derivatives, and eval_many agrees
    grid = np.linspace(0, 1, 5001)
    d1, d2, d3 = sp.eval_many(grid)
    b1, b2, b3 = sp.derivative_bounds()
    assert np.all(np.abs(d1).max(axis=0) <= b1 + 1e-9)
    assert np.all(np.abs(d1).max(axis=0) >= b1 * 0.999)
    assert np.all(np.abs(d2).max(axis=0) <= b2 + 1e-9)
    np.testing.assert_allclose(d1[1234], sp.eval(grid[1234])[1], atol=1e-12)


def test_arc_geometry():
    from act_interface.motion import ArcPath
    rng = np.random.default_rng(5)
    for _ in range(20):
        p0, pv, p1 = rng.normal(size=(3, 3))
        arc = ArcPath(p0, pv, p1, np.eye(3), np.eye(3))
        c, n, rad = circle_ref(p0, pv, p1)
        np.testing.assert_allclose(arc.center, c, atol=1e-9)
        assert arc.radius_m == pytest.approx(rad, rel=1e-9)
        np.testing.assert_allclose(arc.position(0.0), p0, atol=1e-9)
        np.testing.assert_allclose(arc.position(arc.via_u), pv, atol=1e-9)
        np.testing.assert_allclose(arc.position(1.0), p1, atol=1e-9)
        assert 0.0 < arc.via_u < 1.0
        P = np.array([arc.position(u) for u in np.linspace(0, 1, 20001)])
        lo, hi = arc.position_extrema()
        np.testing.assert_allclose(lo, P.min(axis=0), atol=1e-7)
        np.testing.assert_allclose(hi, P.max(axis=0), atol=1e-7)
        # constant speed along the arc: |dp/du| = arc length
        v = arc.velocity(0.37)[:3]
        assert np.linalg.norm(v) == pytest.approx(arc.length_m, rel=1e-9)


def test_circular_duration_is_time_optimal_for_the_arc_length():
    r = Robot('articulated_6axis', cart_ratio=0.3)
    q0 = start_q('articulated_6axis')
    Tv, Tg = arc_points(r, q0, radius=0.12, sweep_deg=180.0, plane='xz')
    m = r.planner.circular.plan(q0, Tv, Tg, r.s)
    assert m.info['slowdown'] == 1.0 and m.info['angle_rad'] < 1e-9
    vt = r.cfg.max_speed_cartesian[0] * 0.3
    L = 0.12 * math.pi
    assert m.info['length_m'] == pytest.approx(L, rel=1e-9)
    assert m.duration == pytest.approx(
        analytic_rest_to_rest(L, vt, vt / r.s.cart_accel_time, r.cfg.max_jerk_cartesian[0]),
        rel=0.01)


def test_only_the_binding_limit_is_lowered():
    # a slow arc whose joint jerk (from the Cartesian jerk limit) is too high: only the
    # jerk of the time law is lowered, the speed and acceleration stay the Cartesian ones
    r = Robot('articulated_6axis', cart_ratio=0.1)
    q0 = start_q('articulated_6axis')
    Tv, Tg = arc_points(r, q0, radius=0.12, sweep_deg=180.0)
    m = r.planner.circular.plan(q0, Tv, Tg, r.s)
    fv, fa, fj = m.info['slowdown_vaj']
    assert max(m.info['joint_peaks_cartesian']) > 1.0
    assert fj < 0.9 and fv == pytest.approx(1.0, abs=1e-9) and fa == pytest.approx(1.0, abs=1e-9)
    assert max(m.info['joint_peaks']) <= 1.0
    ex = r.executor(q0)
    ex.enqueue(m)
    joint_limit_check(r, run(ex, r.dt))


@pytest.mark.parametrize('kind', ['linear', 'circular'])
def test_paths_with_base_and_tool_offsets(kind):
    from act_interface import geometry
    r = Robot('articulated_6axis')
    r.s = dataclasses.replace(
        r.s, robot_in_base=geometry.transform(geometry.rot_z(math.radians(30.0)),
                                              [0.1, -0.05, 0.02]),
        tcp_in_flange=geometry.transform(geometry.rot_y(math.radians(20.0)), [0.0, 0.0, 0.08]))
    q0 = start_q('articulated_6axis')
    T0 = r.tcp(q0)
    if kind == 'linear':
        Tg = linear_target(r, q0, [-0.05, 0.15, -0.05], (0, 0, 20))
        m = r.planner.linear.plan(q0, Tg, r.s)
    else:
        Tv, Tg = arc_points(r, q0, radius=0.08, sweep_deg=150.0)
        m = r.planner.circular.plan(q0, Tv, Tg, r.s)
        c, n, rad = circle_ref(T0[:3, 3], Tv[:3, 3], Tg[:3, 3])
    ex = r.executor(q0)
    ex.enqueue(m)
    sps = run(ex, r.dt)
    for sp in sps:
        T = r.tcp(sp.q)
        u = sp.progress if sp.active_id is not None else 1.0
        if kind == 'linear':
            p_ref = T0[:3, 3] + u * (Tg[:3, 3] - T0[:3, 3])
            assert np.linalg.norm(T[:3, 3] - p_ref) < TOL_PATH_M
        else:
            d = T[:3, 3] - c
            assert math.hypot(d @ n, np.linalg.norm(d - (d @ n) * n) - rad) < TOL_PATH_M
        assert rot_err(T[:3, :3], slerp_ref(T0[:3, :3], Tg[:3, :3], u)) < TOL_RAD
    Tend = r.tcp(sps[-1].q)
    assert np.linalg.norm(Tend[:3, 3] - Tg[:3, 3]) < TOL_PATH_M
    np.testing.assert_allclose(m.tcp_end[:3, 3], Tg[:3, 3], atol=1e-9)


def test_brake_and_resume_profiles_respect_the_joint_limits():
    """A path whose joint speed per unit u is 5x higher mid-path than at the ends: the time
    law's own accelerations happen at the ends, a brake mid-path decelerates where dq/du is
    large. The brake must be softened to keep the joint within its acceleration limit."""
    import dataclasses

    from act_interface.motion import JointSpline, Motion, TimeLaw, joint_peaks
    from act_interface.motion.timing import trajectory
    us = np.linspace(0.0, 1.0, 41)
    q = (us + 2.0 * (us - np.sin(2 * np.pi * us) / (2 * np.pi)))[:, None]  # q' = 3 - 2 cos
    spline = JointSpline(q, np.array([1.0]), np.array([1.0]))
    limits = (np.array([10.0]), np.array([20.0]), np.array([2000.0]))
    V, A, J = 1.0, 8.0, 200.0
    prof = trajectory.plan_position(0.0, 1.0, V, A, J)
    assert max(joint_peaks(spline, prof, J, limits)) <= 1.0       # the motion itself fits
    m = Motion('linear', TimeLaw(prof), spline, prof.duration, (V, A, J), q[0], q[-1],
               joint_limits=limits)
    t_mid = next(t for t in np.linspace(0, prof.duration, 2001) if prof.at(t)[0][0] > 0.4)
    u, ud, udd = TimeLaw(prof).at(float(t_mid))
    raw = dataclasses.replace(m, joint_limits=None).plan_brake(u, ud, udd)
    assert joint_peaks(spline, raw, J, limits)[1] > 1.2            # an unchecked brake would not
    brake = m.plan_brake(u, ud, udd)
    assert joint_peaks(spline, brake, J, limits)[1] <= 1.0
    assert brake.duration > raw.duration and brake.target[0] < 1.0
    res = m.plan_resume(float(brake.target[0]))
    assert max(joint_peaks(spline, res, J, limits)) <= 1.0
    assert res.at(res.duration)[0][0] == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize('name', ['articulated_6axis', 'articulated_7axis', 'scara_4axis'])
def test_random_moves_either_plan_and_hold_or_are_rejected_cleanly(name):
    """Seeded random linear and circular moves: each is either rejected with an ActError that
    says what and where, or executes on its path within every joint's limits."""
    r = Robot(name, cart_ratio=0.8)
    rng = np.random.default_rng(11)
    q0 = start_q(name)
    ok = rejected = 0
    for k in range(8):
        T0 = r.tcp(q0)
        dp = rng.uniform(-0.15, 0.15, 3) * (np.array([1, 1, 0.3]) if name == 'scara_4axis' else 1)
        rot = rng.uniform(-30, 30, 3) * (np.array([0, 0, 1]) if name == 'scara_4axis' else 1)
        Tg = linear_target(r, q0, dp, tuple(rot))
        try:
            if k % 2:
                Tv = T0.copy()
                Tv[:3, 3] = (T0[:3, 3] + Tg[:3, 3]) / 2 + rng.uniform(-0.05, 0.05, 3)
                m = r.planner.circular.plan(q0, Tv, Tg, r.s)
            else:
                m = r.planner.linear.plan(q0, Tg, r.s)
        except errors.ActError as exc:
            assert exc.code in (errors.VALUE_ERR, errors.NG) and exc.message
            rejected += 1
            continue
        ex = r.executor(q0)
        ex.enqueue(m)
        sps = run(ex, r.dt)
        joint_limit_check(r, sps)
        for sp in sps[::7]:
            p = r.tcp(sp.q)[:3, 3]
            u = sp.progress if sp.active_id is not None else 1.0
            assert np.linalg.norm(p - m.cart_path.position(u)) < TOL_PATH_M
        assert np.linalg.norm(r.tcp(sps[-1].q)[:3, 3] - Tg[:3, 3]) < TOL_PATH_M
        q0 = sps[-1].q
        ok += 1
    assert ok + rejected == 8 and ok >= 6, (ok, rejected)   # seen: 8, 7, 8 executed


def test_pure_reorientation_keeps_the_point_still():
    r = Robot('articulated_6axis', cart_ratio=0.5)
    q0 = start_q('articulated_6axis')
    Tg = linear_target(r, q0, [0.0, 0.0, 0.0], (0, 0, 45))
    m = r.planner.linear.plan(q0, Tg, r.s)
    assert m.info['length_m'] == 0.0 and m.info['angle_rad'] == pytest.approx(math.pi / 4)
    vr = r.cfg.max_speed_cartesian[1] * 0.5
    assert m.info['slowdown'] == 1.0
    assert m.duration == pytest.approx(analytic_rest_to_rest(
        math.pi / 4, vr, vr / r.s.cart_accel_time, r.cfg.max_jerk_cartesian[1]), rel=0.01)
    ex = r.executor(q0)
    ex.enqueue(m)
    sps = run(ex, r.dt)
    T0 = r.tcp(q0)
    for sp in sps:
        T = r.tcp(sp.q)
        u = sp.progress if sp.active_id is not None else 1.0
        assert np.linalg.norm(T[:3, 3] - T0[:3, 3]) < TOL_PATH_M
        assert rot_err(T[:3, :3], slerp_ref(T0[:3, :3], Tg[:3, :3], u)) < TOL_RAD
    joint_limit_check(r, sps)
