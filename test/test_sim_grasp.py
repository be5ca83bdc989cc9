"""A part held in the closed gripper stays where it is in the jaws however long it is held,
and is let go when the gripper opens: the simulation (and ActCore on it) stepped directly, so
simulated time alone decides, never the wall clock.

Before the friction anchor on free parts (act_interface/sim/boxes.py) a held part crept in the
jaws with time, and the demo's pick-and-place placed the part further off the longer the arm
stood still between its moves (docs/simulation.md, "Friction").  The fingers are geared like
parallel jaws (act_interface/sim/gripper.py), so part and fingers cannot shift together.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_sim import hold, move, move_gripper

from act_interface.core import ActCore, CarPos
from act_interface.robot import load_config
from act_interface.sim import Simulation
from act_interface.sim.scene import add_objects, parse_objects
from act_interface.tools.demo import LAYOUTS
from act_interface.units import Units

DEG = math.pi / 180.0
MM = 1e-3
PART_M = 0.03          # the demo's part: a 30 mm cube of 50 g
PART_KG = 0.05
HELD_S = 20.0          # simulated seconds the part is held still
# creep allowed over HELD_S (measured < 0.0001; before the anchors 3.6 mm, jaws down)
CREEP_MM = 0.01
CREEP_DEG = 0.01


def part_in_hand(sim) -> np.ndarray:
    """The part's pose in the gripper body's frame (4x4, m)."""
    return np.linalg.inv(sim.link_in_world('gripper_body')) @ sim.box_in_world('part')


def angle_deg(T_a, T_b) -> float:
    c = (np.trace(T_a[:3, :3].T @ T_b[:3, :3]) - 1.0) / 2.0
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def grasp_at_home(sim):
    """A free part standing on a fixed table between the open jaws at home (5 mm of it below
    the finger tips); the gripper closes on it, the table goes: the part hangs in the jaws."""
    g = sim.cfg.gripper
    q = np.asarray(sim.cfg.home, float)
    hold(sim, q, 0.1, g.open)
    lo_a, hi_a = sim.link_aabb(sim.finger_links[0])
    lo_b, hi_b = sim.link_aabb(sim.finger_links[1])
    centre = (np.minimum(lo_a, lo_b) + np.maximum(hi_a, hi_b)) / 2
    centre[2] = min(lo_a[2], lo_b[2]) - 0.005 + PART_M / 2
    sim.add_box([PART_M] * 3, centre, mass_kg=PART_KG, name='part')
    sim.add_box([0.2, 0.2, 0.02], centre - [0.0, 0.0, PART_M / 2 + 0.01], name='table')
    fb = move_gripper(sim, q, g.closed, seconds_after=0.3)
    assert fb.gripper_blocked
    sim.remove_box('table')
    return hold(sim, q, 0.5, g.closed)


@pytest.mark.parametrize('wrist_deg', [
    (0.0, 0.0, 0.0),       # jaws pointing down: gravity along the pads' faces
    (40.0, -40.0, 30.0),   # tilted: gravity has a part along every axis of the hand
])
def test_held_part_does_not_creep_and_is_let_go(wrist_deg):
    cfg = load_config('articulated_6axis')
    g = cfg.gripper
    with Simulation(cfg) as sim:
        sim.set_servo(True)
        grasp_at_home(sim)
        q = np.asarray(cfg.home, float) + np.r_[0.0, 0.0, 0.0, np.asarray(wrist_deg)] * DEG
        move(sim, q, speed_ratio=0.3, gripper=g.closed)
        fb0 = hold(sim, q, 0.5, g.closed)
        T0 = part_in_hand(sim)
        worst_mm = worst_deg = worst_finger_mm = 0.0
        for _ in range(int(HELD_S)):
            fb = hold(sim, q, 1.0, g.closed)
            T = part_in_hand(sim)
            worst_mm = max(worst_mm, float(np.linalg.norm(T[:3, 3] - T0[:3, 3])) / MM)
            worst_deg = max(worst_deg, angle_deg(T, T0))
            worst_finger_mm = max(worst_finger_mm, abs(fb.gripper - fb0.gripper) / MM)
            assert fb.gripper_blocked
        print(f'\nwrist {wrist_deg}: over {HELD_S:.0f} s the part moved {worst_mm:.4f} mm, '
              f'{worst_deg:.4f} deg in the jaws; the jaw {worst_finger_mm:.4f} mm')
        assert worst_mm < CREEP_MM and worst_deg < CREEP_DEG
        assert worst_finger_mm < CREEP_MM
        # Jaws down again, open to 80 % (the demo's moveGripper): the part drops out of the
        # jaws to the floor.  (Tilted, it may lie on the lower pad: friction 1.5 holds it up
        # to 56 deg.)
        q = np.asarray(cfg.home, float)
        move(sim, q, speed_ratio=0.3, gripper=g.closed)
        hold(sim, q, 0.5, g.closed)
        z_held = sim.box_in_world('part')[2, 3]
        fb = move_gripper(sim, q, g.closed + 0.8 * (g.open - g.closed), seconds_after=1.0)
        assert not fb.gripper_blocked
        assert sim.box_in_world('part')[2, 3] < min(z_held - 0.1, PART_M)


def _demo_pick_and_place(pause_s: float) -> np.ndarray:
    """The demo's pick-and-place (act_interface/tools/demo.py, its cell and moves) on ActCore
    stepped directly, standing still ``pause_s`` simulated seconds after every move; the part's
    final position (mm, base frame)."""
    lay = LAYOUTS['default']
    cfg = load_config('articulated_6axis')
    with Simulation(cfg) as sim:
        add_objects(sim, parse_objects(lay['objects']))
        core = ActCore(cfg, sim, Units('mm_deg'))
        core.step()

        def ok(idl, **kw):
            code, comment, ans = core.call(idl, **kw)
            assert code == 0, (idl, code, comment)
            return ans.values if ans else {}

        def run(idl, **kw):
            ok(idl, **kw)
            limit = int(60.0 / core.cycle_s)
            while core.executor.moving or core.executor.queue_length:
                core.step()
                limit -= 1
                assert limit > 0, f'{idl} still moving after 60 s'
            for _ in range(int(round(pause_s / core.cycle_s))):
                core.step()

        def hg(p, R=None):
            R = np.eye(3) if R is None else R
            return [float(v) for v in np.hstack([R, np.reshape(p, (3, 1))]).reshape(12)]

        ok('servoON')
        ok('setSpeedJoint', spd_ratio=60)
        ok('setSpeedCartesian', spd_ratio=40)
        ok('setControlPointOffset', offset=hg([0.0, 0.0, lay['tool_mm']]))
        run('goHome')
        m = np.asarray(ok('getFeedbackPosCartesian')['pos'].hg).reshape(3, 4)
        p0, R0 = m[:, 3], m[:, :3]

        def at(dx, dy, dz):
            return CarPos(hg(p0 + [dx, dy, dz], R0))

        fw, lat, up, down = lay['forward'], lay['lateral'], lay['above'], lay['depth']
        lift = CarPos(hg([0.0, 0.0, up - down]))
        run('movePTPCartesianAbs', car_point=at(fw, -lat, up))
        run('openGripper')
        run('moveLinearCartesianAbs', car_point=at(fw, -lat, down))
        run('closeGripper')
        run('moveLinearCartesianRel', car_point=lift)
        run('moveCircularCartesianAbs', car_point_r=at(lay['via_forward'], 0.0, up),
            car_point_t=at(fw, lat, up))
        run('moveLinearCartesianAbs', car_point=at(fw, lat, down))
        run('moveGripper', angle_ratio=80)
        run('moveLinearCartesianRel', car_point=lift)
        run('goHome')
        return sim.box_in_world('part')[:3, 3] / MM


@pytest.mark.slow
def test_demo_placement_does_not_depend_on_standstill():
    """The experiment of the CI failure, deterministic: the same pick-and-place with no pause
    and with 3 s of standstill after every move places the part at the same spot, at its place
    (measured 0.003 and 0.007 mm; anchored but with independent fingers 0.151 and 0.152 mm;
    before the anchors 0.85 and 4.58 mm)."""
    place = np.array([360.0, 150.0, 315.0])
    no_pause = _demo_pick_and_place(0.0)
    paused = _demo_pick_and_place(3.0)
    print(f'\nplaced {np.linalg.norm(no_pause - place):.3f} mm from its place without pauses, '
          f'{np.linalg.norm(paused - place):.3f} mm with 3 s pauses '
          f'({np.linalg.norm(paused - no_pause):.3f} mm apart)')
    assert np.linalg.norm(paused - no_pause) < 0.05
    assert np.linalg.norm(no_pause - place) < 0.5


def test_fingers_are_geared_like_parallel_jaws():
    """A fixed box off-centre, on finger 0's side between the open jaws: finger 0 stops at its
    face and the mirror finger, geared to it, stops at the same travel (independent fingers:
    the mirror closed fully, 15 mm further)."""
    cfg = load_config('articulated_6axis')
    g = cfg.gripper
    q = np.asarray(cfg.home, float)
    with Simulation(cfg) as sim:
        sim.set_servo(True)
        hold(sim, q, 0.1, g.open)
        (lo_a, hi_a), (lo_b, hi_b) = (sim.link_aabb(link) for link in sim.finger_links)
        centre = (np.minimum(lo_a, lo_b) + np.maximum(hi_a, hi_b)) / 2
        side = (lo_a + hi_a) / 2 - centre
        side /= np.linalg.norm(side)              # from the centre towards finger 0
        assert abs(side[1]) > 0.99                # the jaw axis is the base y axis at home
        # 16 mm wide, from the centre towards finger 0: its face 8 mm short of finger 0's
        # open face; the mirror finger never reaches it.
        sim.add_box([0.01, 0.016, 0.01], centre + side * 0.008, name='block')
        fb = move_gripper(sim, q, g.closed, seconds_after=0.3)
        hand = sim.link_in_world('gripper_body')[:3, 3]
        # each finger's distance from the hand along the jaw axis
        travel = [abs((sim.link_in_world(link)[:3, 3] - hand) @ side)
                  for link in sim.finger_links]
        print(f'\nfinger 0 at {fb.gripper / MM:.3f} mm, the fingers {travel[0] / MM:.3f} and '
              f'{travel[1] / MM:.3f} mm from the hand along the jaw axis')
        assert fb.gripper_blocked
        assert fb.gripper == pytest.approx(0.015, abs=0.05 * MM)
        assert travel[0] == pytest.approx(travel[1], abs=0.05 * MM)
