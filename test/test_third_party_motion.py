"""The third-party arms move: the core on the PyBullet simulation of each description (its
meshes loaded), with the planning-time collision check on, from the YAML ``actctl
robot-config`` generates.  PTP (joint and Cartesian), linear and circular moves end within
0.01 mm of their targets (measured control point, after 0.3 s)."""

from __future__ import annotations

import numpy as np
import pytest
from arms import ARMS, generated_yaml
from test_accuracy import SteppedArm, carpos

FINAL_ERROR_M = 1e-5          # the 0.01 mm
ELBOW_FREE = 0x40


@pytest.fixture(scope='module', params=ARMS)
def arm(request, tmp_path_factory):
    a = SteppedArm(str(generated_yaml(request.param, tmp_path_factory.mktemp(request.param))))
    assert a.core.checks.collision_check    # the check is on
    yield a
    a.close()


def _directions(arm):
    """Unit vectors: radial (from the base axis to the control point) and up."""
    p = arm.tcp()[:3, 3]
    radial = np.array([p[0], p[1], 0.0])
    return radial / np.linalg.norm(radial), np.array([0.0, 0.0, 1.0])


def test_ptp_joint_move_ends_on_target(arm):
    q1 = arm.cfg.home + np.radians(10.0)
    arm.run('movePTPJointAbs', joint_points=arm.core.joints_from_si(q1))
    q = arm.settle(0.3).q
    assert np.degrees(np.abs(q - q1)).max() < 1e-4


@pytest.mark.parametrize('move', ['linear', 'circular', 'ptp'])
def test_cartesian_moves_end_within_0_01_mm(arm, move):
    arm.run('goHome')          # each move from home: the module's arm is shared
    flag = ELBOW_FREE if arm.cfg.axis_num == 7 else 0
    radial, up = _directions(arm)
    T0 = arm.tcp()
    Tg = T0.copy()
    if move == 'linear':
        Tg[:3, 3] += 0.06 * radial + 0.04 * up
        points = arm.run('moveLinearCartesianAbs', car_point=carpos(Tg, flag))
    elif move == 'circular':
        Tv = T0.copy()
        Tv[:3, 3] += 0.04 * radial + 0.04 * up
        Tg[:3, 3] += 0.08 * up
        points = arm.run('moveCircularCartesianAbs', car_point_r=carpos(Tv, flag),
                         car_point_t=carpos(Tg, flag))
    else:
        Tg[:3, 3] += 0.05 * radial - 0.1 * up
        points = arm.run('movePTPCartesianAbs', car_point=carpos(Tg, flag))
    assert len(points) > 20        # it moved, over cycles
    final = arm.settle(0.3).tcp_in_robot
    assert np.linalg.norm(final[:3, 3] - Tg[:3, 3]) < FINAL_ERROR_M
    assert np.abs(final[:3, :3] - Tg[:3, :3]).max() < 1e-6


def test_a_colliding_move_is_refused_before_anything_moves(arm):
    # joint targets in the floor or in the arm itself (the core's own world says so): each is
    # refused before anything moves (the path's Cartesian box, or the collision check), and
    # the collision check is what refuses some of them
    world = arm.core.checks.collisions.world
    lim = arm.cfg.joint_soft_limits
    rng = np.random.default_rng(5)
    targets = [q for q in (lim[:, 0] + rng.random(arm.cfg.axis_num) * (lim[:, 1] - lim[:, 0])
                           for _ in range(3000)) if world.check(q) is not None][:40]
    before = arm.settle(0.05).q.copy()
    comments = []
    for q in targets:
        code, comment, _ = arm.core.call('movePTPJointAbs',
                                         joint_points=arm.core.joints_from_si(q))
        assert code == -3, comment
        comments.append(comment)
    assert any('would collide' in c for c in comments), comments
    assert np.abs(arm.settle(0.1).q - before).max() < 1e-9
