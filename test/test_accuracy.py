"""Accuracy measured in the simulation, at README's figures.

The core runs on the PyBullet simulation, stepped here cycle by cycle (no ROS).  During each
linear and circular move the *measured* control point (``Snapshot.tcp_in_robot``, the pose
of the measured joints, what ``tcp_pose`` publishes) is recorded every cycle and compared
with the ideal line or circle, computed here from the start pose and the points given.
After each move the arm settles for 0.3 s and the final error is taken.  The moves are the
benchmark's (``test/benchmarks/bench_node.py`` figure 4), at speed ratios of 50 %.

README figures held here:

- "Benchmarks", row 4: measured deviation from the ideal line / circle below 3 um on every
  kind (the benchmark's last run: 0.02-2.8 um);
- "Benchmarks", row 4: final position error below 1e-4 mm on every kind (joint moves: every
  joint within 1e-4 deg | mm).
"""

import math

import numpy as np
import pytest

from act_interface.core import ActCore, CarPos
from act_interface.robot import available_configs, load_config
from act_interface.sim import Simulation

PATH_DEVIATION_M = 3e-6       # README: below 3 um, measured
FINAL_ERROR_M = 1e-7          # README: below 1e-4 mm
FINAL_JOINT_ERROR = 1e-4      # deg | mm (the joint units of the ACT boundary)
ELBOW_FREE = 0x40             # struct_flag bit: the 7-axis swivel angle is free

# Per kind: line offset, circle via and end offsets from home (mm, robot frame); the
# benchmark's moves.  Cartesian robots have no linear moves (NG by the spec's table).
MOVES = {
    'cartesian_1axis': {},
    'cartesian_2axis': {'circle': ((60, 60, 0), (120, 0, 0))},
    'cartesian_3axis': {'circle': ((60, 60, 0), (120, 0, 0))},
    'scara_4axis': {'line': (-60, 100, -50), 'circle': ((-50, 50, 0), (0, 100, 0))},
    'articulated_5axis': {'line': (60, 150, -80), 'circle': ((50, 50, 0), (0, 100, 0))},
    'articulated_6axis': {'line': (60, 200, -100), 'circle': ((75, 75, 0), (0, 150, 0))},
    'articulated_7axis': {'line': (60, 200, -100), 'circle': ((75, 75, 0), (0, 150, 0))},
}


def test_every_kind_has_its_moves():
    assert sorted(MOVES) == sorted(available_configs())
    for name in ('scara_4axis', 'articulated_6axis', 'articulated_7axis'):   # lines and arcs
        assert set(MOVES[name]) == {'line', 'circle'}


def dist_to_segment(p, a, b) -> float:
    d = b - a
    u = np.clip(np.dot(p - a, d) / np.dot(d, d), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + u * d)))


def circle_through(p0, pv, p1):
    """Centre, radius and unit normal of the circle through three points."""
    n = np.cross(pv - p0, p1 - p0)
    n /= np.linalg.norm(n)
    A = np.array([2 * (pv - p0), 2 * (p1 - p0), n])
    b = np.array([pv @ pv - p0 @ p0, p1 @ p1 - p0 @ p0, n @ p0])
    c = np.linalg.solve(A, b)
    return c, float(np.linalg.norm(p0 - c)), n


def dist_to_circle(p, c, r, n) -> float:
    w = p - c
    h = float(w @ n)
    return math.hypot(h, float(np.linalg.norm(w - h * n)) - r)


class SteppedArm:
    """An ActCore on the simulation; the test owns the clock."""

    def __init__(self, name):
        self.name = name
        self.cfg = load_config(name)
        self.sim = Simulation(self.cfg)
        self.core = ActCore(self.cfg, self.sim)
        for idl, kw in (('servoON', {}), ('setSpeedJoint', {'spd_ratio': 50}),
                        ('setSpeedCartesian', {'spd_ratio': 50})):
            code, comment, _ = self.core.call(idl, **kw)
            assert code == 0, (idl, comment)
        self.settle(0.2)

    def settle(self, seconds=0.3):
        for _ in range(int(round(seconds / self.core.cycle_s))):
            snap = self.core.step()
        return snap

    def run(self, idl, **args):
        """Queue one motion and step to its end: the measured control points of every cycle."""
        code, comment, ans = self.core.call(idl, **args)
        assert code == 0, (idl, comment)
        rec, points = ans.record, []
        for _ in range(int(30.0 / self.core.cycle_s)):
            if rec.done.is_set():
                break
            points.append(self.core.step().tcp_in_robot[:3, 3].copy())
        assert rec.done.is_set() and rec.code == 0, (idl, rec.code, rec.comment)
        return np.array(points)

    def tcp(self):
        return self.core.snapshot().tcp_in_robot.copy()

    def close(self):
        self.sim.close()


def carpos(T, flag=0) -> CarPos:
    """A pose (SI, robot frame) as the ACT argument (mm)."""
    m = np.array(T, dtype=float)[:3, :4].copy()
    m[:, 3] *= 1000.0
    return CarPos([float(v) for v in m.reshape(12)], 0.0, flag)


@pytest.fixture(params=available_configs())
def arm(request):
    a = SteppedArm(request.param)
    yield a
    a.close()


def test_joint_move_ends_within_1e_4(arm):
    """PTP joint move to 40 % of the way to the farther soft limit; after 0.3 s every joint
    is within 1e-4 deg | mm of the target."""
    cfg, core = arm.cfg, arm.core
    home = np.array(cfg.home, float)
    lim = cfg.joint_soft_limits
    up, down = lim[:, 1] - home, home - lim[:, 0]
    q1 = home + np.where(up > down, 0.4 * up, -0.4 * down)
    arm.run('movePTPJointAbs', joint_points=core.joints_from_si(q1))
    q = arm.settle(0.3).q
    err = np.abs(np.array(core.joints_from_si(q)) - np.array(core.joints_from_si(q1)))
    assert np.max(err) < FINAL_JOINT_ERROR, err


@pytest.mark.parametrize('kind', ['line', 'circle'])
def test_measured_path_and_final_error(arm, kind):
    """The control point measured every cycle stays within 3 um of the ideal line / circle,
    and ends within 1e-4 mm of the target."""
    spec = MOVES[arm.name]
    if kind not in spec:
        # the spec's table: no linear moves on Cartesian robots, no arcs on one axis
        idl = 'moveLinearCartesianRel' if kind == 'line' else 'moveCircularCartesianRel'
        args = ({'car_point': carpos(np.eye(4))} if kind == 'line' else
                {'car_point_r': carpos(np.eye(4)), 'car_point_t': carpos(np.eye(4))})
        code, _, _ = arm.core.call(idl, **args)
        assert code != 0 and arm.cfg.kind == 'cartesian'
        return
    flag = ELBOW_FREE if arm.cfg.axis_num == 7 else 0
    T0 = arm.tcp()
    p0 = T0[:3, 3].copy()
    if kind == 'line':
        Tg = T0.copy()
        Tg[:3, 3] = p0 + np.array(spec['line'], float) / 1000.0
        points = arm.run('moveLinearCartesianAbs', car_point=carpos(Tg, flag))
        deviation = max(dist_to_segment(p, p0, Tg[:3, 3]) for p in points)
    else:
        via, end = spec['circle']
        Tv, Tg = T0.copy(), T0.copy()
        Tv[:3, 3] = p0 + np.array(via, float) / 1000.0
        Tg[:3, 3] = p0 + np.array(end, float) / 1000.0
        points = arm.run('moveCircularCartesianAbs', car_point_r=carpos(Tv, flag),
                         car_point_t=carpos(Tg, flag))
        c, r, n = circle_through(p0, Tv[:3, 3], Tg[:3, 3])
        deviation = max(dist_to_circle(p, c, r, n) for p in points)
    # the motion really went there: it took cycles and covered the distance
    assert len(points) > 40
    assert np.linalg.norm(points[-1] - Tg[:3, 3]) < 1e-3
    final = arm.settle(0.3).tcp_in_robot[:3, 3]
    axes = slice(0, 2) if arm.cfg.axis_num == 2 else slice(0, 3)   # 2-axis: z is not an axis
    final_error = float(np.linalg.norm(final[axes] - Tg[:3, 3][axes]))
    print(f'\n{arm.name} {kind}: measured deviation '
          f'{deviation * 1e6:.3f} um over {len(points)} cycles, final error '
          f'{final_error * 1e3:.1e} mm')
    assert deviation < PATH_DEVIATION_M, deviation
    assert final_error < FINAL_ERROR_M, final_error
