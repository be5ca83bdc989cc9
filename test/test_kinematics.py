"""Kinematics: FK against independent implementations, offsets, posture, IK per kind.

Independent references:
- PyBullet's own forward kinematics (``getLinkState(..., computeForwardKinematics=True)``,
  the link frame).  PyBullet returns link states in single precision (every value it returns
  is exactly a float32, see ``test_pybullet_link_states_are_single_precision``), so agreement
  to 1e-9 is impossible with it; the tolerance is the float32 bound measured here
  (docs/kinematics.md).
- A double-precision chain of the URDF joints written in this file (XML parsed, transforms
  composed with numpy), which must agree with Pinocchio to 1e-12.
"""

import math
import xml.etree.ElementTree as ET

import numpy as np
import pybullet as pb
import pytest

from act_interface import geometry as geo
from act_interface.errors import ActValueError, JointLimitError, NotSupportedError, UnreachableError
from act_interface.kinematics import Kinematics
from act_interface.robot import (
    ABOVE,
    BELOW,
    ELBOW_FREE,
    FLIP,
    LEFTY,
    NOFLIP,
    RIGHTY,
    available_configs,
    load_config,
)

NAMES = available_configs()
ARMS = [n for n in NAMES if n != 'cartesian_1axis']
# 1e-6 mm and 1e-6 deg (the required bound for the kept components)
POS_OK = 1e-9
ROT_OK = math.radians(1e-6)
# PyBullet (float32 link states): measured worst cases are 1.0e-7 m and 5.9e-7 rad over
# 1000 configurations of each robot; float32 resolution of a 1.3 m coordinate is 1.2e-7 m.
PB_POS_TOL = 3e-7
PB_ROT_TOL = 1.5e-6

_KIN = {}


def kin(name) -> Kinematics:
    if name not in _KIN:
        _KIN[name] = Kinematics(load_config(name))
    return _KIN[name]


def rand_q(k, rng, n=None, margin=0.0):
    lim = k.cfg.joint_soft_limits
    span = lim[:, 1] - lim[:, 0]
    lo, hi = lim[:, 0] + margin * span, lim[:, 1] - margin * span
    return rng.uniform(lo, hi, size=(n, k.n) if n else k.n)


def rand_pose(rng, t_scale=0.1):
    R = geo.exp_so3(rng.normal(size=3))
    return geo.transform(R, rng.uniform(-t_scale, t_scale, 3))


def rot_err(R1, R2):
    return float(np.linalg.norm(geo.log_so3(R1.T @ R2)))


# ------------------------------------------------------------------ FK vs PyBullet
def _pybullet(cfg):
    cid = pb.connect(pb.DIRECT)
    body = pb.loadURDF(str(cfg.urdf_path), useFixedBase=True, physicsClientId=cid)
    joints, links = {}, {}
    for i in range(pb.getNumJoints(body, physicsClientId=cid)):
        info = pb.getJointInfo(body, i, physicsClientId=cid)
        joints[info[1].decode()] = i
        links[info[12].decode()] = i
    return cid, body, joints, links


@pytest.mark.parametrize('name', NAMES)
def test_fk_matches_pybullet(name):
    k = kin(name)
    cfg = k.cfg
    cid, body, joints, links = _pybullet(cfg)
    try:
        rng = np.random.default_rng(100 + len(name))
        lim = cfg.hard_limits
        pmax = rmax = 0.0
        for q in rng.uniform(lim[:, 0], lim[:, 1], size=(1000, k.n)):
            for jn, v in zip(cfg.joint_names, q):
                pb.resetJointState(body, joints[jn], v, physicsClientId=cid)
            st = pb.getLinkState(body, links[cfg.flange_link], computeForwardKinematics=True,
                                 physicsClientId=cid)
            pos = np.array(st[4])
            R = np.array(pb.getMatrixFromQuaternion(st[5])).reshape(3, 3)
            T = k.flange_in_base(q)
            pmax = max(pmax, float(np.abs(T[:3, 3] - pos).max()))
            rmax = max(rmax, rot_err(T[:3, :3], R))
    finally:
        pb.disconnect(cid)
    assert pmax < PB_POS_TOL, pmax
    assert rmax < PB_ROT_TOL, rmax


def test_pybullet_link_states_are_single_precision():
    """Why the PyBullet tolerance is float32: every value of a link state is a float32."""
    cfg = load_config('articulated_6axis')
    cid, body, joints, links = _pybullet(cfg)
    try:
        rng = np.random.default_rng(5)
        values = []
        for _ in range(20):
            for jn in cfg.joint_names:
                pb.resetJointState(body, joints[jn], rng.uniform(-1, 1), physicsClientId=cid)
            st = pb.getLinkState(body, links[cfg.flange_link], computeForwardKinematics=True,
                                 physicsClientId=cid)
            values += list(st[4]) + list(st[5])
        q = pb.getJointState(body, joints['J2'], physicsClientId=cid)[0]
    finally:
        pb.disconnect(cid)
    assert all(float(np.float32(v)) == v for v in values)
    assert float(np.float32(q)) != q      # joint states are double: the limit is link states


def _urdf_chain(cfg):
    root = ET.parse(cfg.urdf_path).getroot()
    by_child = {}
    for j in root.findall('joint'):
        o = j.find('origin')
        xyz = [float(v) for v in o.get('xyz', '0 0 0').split()] if o is not None else [0, 0, 0]
        rpy = [float(v) for v in o.get('rpy', '0 0 0').split()] if o is not None else [0, 0, 0]
        ax = j.find('axis')
        axis = [float(v) for v in ax.get('xyz').split()] if ax is not None else [1, 0, 0]
        by_child[j.find('child').get('link')] = (j.get('name'), j.get('type'),
                                                 j.find('parent').get('link'), xyz, rpy, axis)
    chain, link = [], cfg.flange_link
    while link != cfg.base_link:
        chain.append(by_child[link])
        link = by_child[link][2]
    return chain[::-1]


def _chain_fk(chain, values):
    T = np.eye(4)
    for name, typ, _, xyz, rpy, axis in chain:
        T = T @ geo.transform(geo.rpy_to_matrix(*rpy), xyz)
        if typ in ('revolute', 'continuous'):
            T = T @ geo.transform(geo.exp_so3(np.array(axis) * values[name]))
        elif typ == 'prismatic':
            T = T @ geo.transform(None, np.array(axis) * values[name])
    return T


@pytest.mark.parametrize('name', NAMES)
def test_fk_matches_double_precision_urdf_chain(name):
    k = kin(name)
    chain = _urdf_chain(k.cfg)
    rng = np.random.default_rng(7)
    lim = k.cfg.hard_limits
    for q in rng.uniform(lim[:, 0], lim[:, 1], size=(200, k.n)):
        T = _chain_fk(chain, dict(zip(k.cfg.joint_names, q)))
        np.testing.assert_allclose(k.flange_in_base(q), T, rtol=0, atol=1e-12)


# ------------------------------------------------------------------ offsets, Jacobian
def test_offsets_compose_as_hand_computed_6axis():
    k = kin('articulated_6axis')
    q = np.radians([0, 0, 0, 0, 90, 0])
    # Flange: J5 centre at x = d4 = 0.302, z = d1 + a2 + a3 = 0.63; tool pointing down.
    R_down = geo.rot_y(math.pi)
    F = k.flange_in_base(q)
    np.testing.assert_allclose(F[:3, 3], [0.302, 0.0, 0.558], atol=1e-12)
    np.testing.assert_allclose(F[:3, :3], R_down, atol=1e-12)
    # Control point 100 mm out of the flange (flange +z = down) and 20 mm along flange x.
    tcp = geo.transform(geo.rot_z(math.pi / 2), [0.02, 0.0, 0.1])
    np.testing.assert_allclose(k.tcp_in_robot(q, tcp_in_flange=tcp)[:3, 3],
                               [0.302 - 0.02, 0.0, 0.458], atol=1e-12)
    # Robot frame: origin at (0.5, 0, 0) of the base, turned +90 deg about z.
    rib = geo.transform(geo.rot_z(math.pi / 2), [0.5, 0.0, 0.0])
    T = k.tcp_in_robot(q, rib, tcp)
    # a base point p is (Rz(-90) (p - o)) in the robot frame: (x, y) -> (y, -x)
    np.testing.assert_allclose(T[:3, 3], [0.0, 0.5 - 0.282, 0.458], atol=1e-12)
    np.testing.assert_allclose(T[:3, :3], geo.rot_z(-math.pi / 2) @ R_down @ geo.rot_z(math.pi / 2),
                               atol=1e-12)


def test_offsets_compose_as_hand_computed_scara_and_gantry():
    k = kin('scara_4axis')
    q = np.array([math.pi / 2, 0.0, -0.1, math.pi / 4])
    F = k.flange_in_base(q)
    np.testing.assert_allclose(F[:3, 3], [0.0, 0.6, 0.235], atol=1e-12)
    np.testing.assert_allclose(F[:3, :3], geo.rot_z(3 * math.pi / 4) @ geo.rot_x(math.pi),
                               atol=1e-12)
    rib = geo.transform(None, [0.1, 0.2, 0.05])
    tcp = geo.transform(None, [0.0, 0.0, 0.05])
    np.testing.assert_allclose(k.tcp_in_robot(q, rib, tcp)[:3, 3], [-0.1, 0.4, 0.135],
                               atol=1e-12)
    g = kin('cartesian_3axis')
    F = g.flange_in_base([0.1, 0.2, 0.05])
    np.testing.assert_allclose(F[:3, 3], [0.1, 0.2, 0.2], atol=1e-12)
    np.testing.assert_allclose(F[:3, :3], geo.rot_x(math.pi), atol=1e-12)


@pytest.mark.parametrize('name', NAMES)
def test_jacobian_matches_finite_differences(name):
    k = kin(name)
    rng = np.random.default_rng(3)
    rib, tcp = rand_pose(rng, 0.3), rand_pose(rng, 0.1)
    for q in rand_q(k, rng, 5):
        J = k.jacobian(q, rib, tcp)
        T0 = k.tcp_in_robot(q, rib, tcp)
        h = 1e-7
        for i in range(k.n):
            dq = np.zeros(k.n)
            dq[i] = h
            T1 = k.tcp_in_robot(q + dq, rib, tcp)
            v = (T1[:3, 3] - T0[:3, 3]) / h
            w = geo.log_so3(T1[:3, :3] @ T0[:3, :3].T) / h
            np.testing.assert_allclose(J[:3, i], v, atol=1e-6)
            np.testing.assert_allclose(J[3:, i], w, atol=1e-6)


# ------------------------------------------------------------------ posture, elbow
def test_home_postures():
    for name in ('articulated_5axis', 'articulated_6axis', 'articulated_7axis'):
        k = kin(name)
        assert k.posture(k.cfg.home) == RIGHTY | ABOVE | NOFLIP, name
    assert kin('scara_4axis').posture(kin('scara_4axis').cfg.home) == RIGHTY
    assert kin('cartesian_3axis').posture(kin('cartesian_3axis').cfg.home) == 0


def test_posture_definitions_6axis():
    k = kin('articulated_6axis')
    q = np.radians([0, 20, -30, 10, 40, 0])
    assert k.posture(q) == RIGHTY | ABOVE | NOFLIP
    q_flip = q.copy()
    q_flip[4] = -q_flip[4]
    assert k.posture(q_flip) & FLIP
    # Elbow below: the forearm folded up past the shoulder-wrist line.
    S, E, W = k.sew_points(np.radians([0, 60, -100, 0, 30, 0]))
    f = np.array([1.0, 0.0])
    ws, es = (f @ (W - S)[:2], (W - S)[2]), (f @ (E - S)[:2], (E - S)[2])
    below = ws[0] * es[1] - ws[1] * es[0] < 0
    assert bool(k.posture(np.radians([0, 60, -100, 0, 30, 0])) & BELOW) == below
    # Lefty: wrist behind the J1 axis (reaching back over the shoulder).
    assert k.posture(np.radians([0, -80, -40, 0, 30, 0])) & LEFTY


def test_swivel_zero_in_vertical_plane_and_right_handed():
    k = kin('articulated_7axis')
    q = k.cfg.home.copy()            # the arm in the x-z plane, elbow above S-W
    assert k.elbow_angle(q) == pytest.approx(0.0, abs=1e-12)
    S, E, W = k.sew_points(q)
    u = (W - S) / np.linalg.norm(W - S)
    for psi in (0.2, 0.5, -0.3, -0.6):
        r = k.ik(k.tcp_in_robot(q), q, RIGHTY | ABOVE | NOFLIP, psi)
        S2, E2, W2 = k.sew_points(r.q)
        np.testing.assert_allclose(W2, W, atol=1e-12)
        # E2 is E turned by psi about u (right-hand rule): Rodrigues on E - S
        e = geo.exp_so3(u * psi) @ (E - S)
        np.testing.assert_allclose(E2 - S2, e, atol=1e-9)
        assert math.remainder(r.elbow - psi, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)


def test_swivel_vertical_shoulder_wrist_line_uses_base_x():
    k = kin('articulated_7axis')
    # Shoulder tilted forward 30 deg, forearm bent back so that W is exactly above S:
    # 0.42 sin 30 + 0.40 sin(phi) = 0, phi = forearm angle; J4 turns about -y.
    phi = -math.asin(0.42 * 0.5 / 0.40)
    q = np.array([0.0, math.radians(30), 0.0, math.radians(30) - phi, 0.0, 0.0, 0.0])
    S, E, W = k.sew_points(q)
    sw = W - S
    assert abs(sw[0]) < 1e-12 and abs(sw[1]) < 1e-12
    # Reference is the base x axis: E lies towards +x, so the swivel is 0.
    assert E[0] > 0 and k.elbow_angle(q) == pytest.approx(0.0, abs=1e-12)
    q2 = q.copy()
    q2[0] = math.pi / 2                        # the same arm turned to +y: +90 deg about +z
    assert k.elbow_angle(q2) == pytest.approx(math.pi / 2, abs=1e-12)


# ------------------------------------------------------------------ IK round trips
def _check(k, r, T, rib=None, tcp=None):
    pe, re = k.kept_error(r.q, T, rib, tcp)
    assert pe < POS_OK and re < ROT_OK, (pe, re)
    lim = k.cfg.joint_soft_limits
    assert np.all(r.q >= lim[:, 0] - 1e-12) and np.all(r.q <= lim[:, 1] + 1e-12)


@pytest.mark.parametrize('name', ARMS)
def test_ik_round_trip_in_the_posture_of_the_target(name):
    k = kin(name)
    rng = np.random.default_rng(11)
    for q in rand_q(k, rng, 150):
        T = k.tcp_in_robot(q)
        flag = k.posture(q)
        r = k.ik(T, k.cfg.home, flag, k.elbow_angle(q))
        _check(k, r, T)
        assert r.struct_flag & flag == flag
        if k.n == 7:
            assert math.remainder(r.elbow - k.elbow_angle(q), 2 * math.pi) == \
                pytest.approx(0.0, abs=1e-9)
        if k.n == 6:
            # unique solution in the branch (up to 2 pi turns of a joint); not so for the
            # 5-axis arm when flange and wrist point lie on opposite sides of the J1 axis
            d = np.remainder(r.q - q + math.pi, 2 * math.pi) - math.pi
            d = np.where(k._revolute, d, r.q - q)
            np.testing.assert_allclose(d, 0.0, atol=1e-7)


@pytest.mark.parametrize('name', ARMS)
def test_ik_nearest_returns_the_nearby_solution(name):
    k = kin(name)
    rng = np.random.default_rng(12)
    for q in rand_q(k, rng, 100, margin=0.02):
        T = k.tcp_in_robot(q)
        # seed noise far below the distance to the other branches (except at singularities)
        r = k.ik(T, q + rng.normal(0, 1e-6, k.n), 0, k.elbow_angle(q))
        _check(k, r, T)
        np.testing.assert_allclose(r.q, q, atol=1e-7)


@pytest.mark.parametrize('name', ['articulated_5axis', 'articulated_6axis', 'articulated_7axis'])
@pytest.mark.parametrize('gripper_tcp', [False, True])
def test_every_branch(name, gripper_tcp):
    """Each of the 8 branches: when it exists inside the limits, it is the one returned."""
    k = kin(name)
    rng = np.random.default_rng(13)
    seen = set()
    flags = [a | b | c for a in (RIGHTY, LEFTY) for b in (ABOVE, BELOW) for c in (NOFLIP, FLIP)]
    # the finger tips as control point, slightly off-centre and turned
    tcp = geo.transform(geo.rot_z(0.3), [0.01, 0.0, 0.106]) if gripper_tcp else None
    solved = 0
    for q in rand_q(k, rng, 60, margin=0.05):
        T = k.tcp_in_robot(q, None, tcp)
        for f in flags:
            try:
                r = k.ik(T, k.cfg.home, f, k.elbow_angle(q), tcp_in_flange=tcp)
            except (UnreachableError, JointLimitError):
                continue
            _check(k, r, T, None, tcp)
            assert r.struct_flag == f
            seen.add(f)
            solved += 1
    assert seen == set(flags)
    print(f'{name}: {solved} of {60 * len(flags)} (pose, branch) pairs solved and checked')
    assert solved >= 120           # seen: 147 (5-axis) .. 418 (7-axis) of 480


def test_scara_both_branches_and_free_pair():
    k = kin('scara_4axis')
    rng = np.random.default_rng(14)
    solved = 0
    for q in rand_q(k, rng, 60, margin=0.05):
        T = k.tcp_in_robot(q)
        got = {}
        for f in (RIGHTY, LEFTY):
            try:
                got[f] = k.ik(T, k.cfg.home, f)
            except (UnreachableError, JointLimitError):
                continue
            _check(k, got[f], T)
            assert got[f].struct_flag == f
        assert k.posture(q) in got
        solved += len(got)
    print(f'scara: {solved} of 120 (pose, branch) pairs solved and checked')
    assert solved >= 90            # the pose's own branch every time, the other often (seen 109)
    # above/below and flip bits mean nothing for a SCARA: ignored
    q = k.cfg.home
    r = k.ik(k.tcp_in_robot(q), q, RIGHTY | BELOW | FLIP)
    np.testing.assert_allclose(r.q, q, atol=1e-9)


def test_unset_pair_is_free():
    k = kin('articulated_6axis')
    rng = np.random.default_rng(15)
    solved = nearest = 0
    for q in rand_q(k, rng, 40, margin=0.05):
        T = k.tcp_in_robot(q)
        for f in (RIGHTY, ABOVE, FLIP, LEFTY | NOFLIP):
            try:
                r = k.ik(T, q, f)
            except (UnreachableError, JointLimitError):
                continue
            assert r.struct_flag & f == f
            solved += 1
            if k.posture(q) & f == f:     # the target's own posture qualifies: nearest = q
                np.testing.assert_allclose(r.q, q, atol=1e-7)
                nearest += 1
    print(f'unset pair: {solved} of 160 solved, {nearest} of them in the pose\'s own posture')
    # not a vacuous pass: most calls solved, and both cases (own posture or not) occur
    assert solved >= 120 and 40 <= nearest < solved, (solved, nearest)   # seen 132, 84


@pytest.mark.parametrize('name', ARMS)
def test_ik_with_base_and_control_point_offsets(name):
    k = kin(name)
    rng = np.random.default_rng(16)
    for i, q in enumerate(rand_q(k, rng, 40, margin=0.05)):
        rib = geo.transform(geo.rot_z(rng.uniform(-3, 3)), rng.uniform(-0.3, 0.3, 3))
        if k.kind == 'scara' and i % 2:      # tilted robot frame: the numerical path
            rib = rib @ geo.transform(geo.rot_x(0.05))
        tcp = rand_pose(rng, 0.05)
        if k.kind == 'scara':                # keep the tool X axis away from vertical
            tcp = geo.transform(geo.rot_z(rng.uniform(-3, 3)) @ geo.rot_x(0.2), tcp[:3, 3])
        T = k.tcp_in_robot(q, rib, tcp)
        r = k.ik(T, q + rng.normal(0, 0.01, k.n), 0, k.elbow_angle(q), rib, tcp)
        _check(k, r, T, rib, tcp)


# ------------------------------------------------------------------ ignored components
def _rpy_variants(T, rng, keep):
    """Copies of T whose rotation Rz(c) Ry(b) Rx(a) changes in the components not kept."""
    a, b, c = geo.matrix_to_rpy(T[:3, :3])
    out = []
    for _ in range(4):
        aa = a if 'a' in keep else rng.uniform(-3, 3)
        bb = b if 'b' in keep else rng.uniform(-1.5, 1.5)
        cc = c if 'c' in keep else rng.uniform(-3, 3)
        out.append(geo.transform(geo.rpy_to_matrix(aa, bb, cc), T[:3, 3]))
    return out


@pytest.mark.parametrize('name,keep', [('scara_4axis', 'c'), ('articulated_5axis', 'bc'),
                                       ('cartesian_3axis', ''), ('cartesian_2axis', '')])
@pytest.mark.parametrize('offsets', [False, True])
def test_ignored_rotation_components_change_nothing(name, keep, offsets):
    k = kin(name)
    rng = np.random.default_rng(17)
    for q in rand_q(k, rng, 30, margin=0.05):
        rib = tcp = None
        if offsets:
            rib = geo.transform(geo.rot_z(rng.uniform(-3, 3)), rng.uniform(-0.2, 0.2, 3))
            tcp = geo.transform(geo.rot_z(rng.uniform(-3, 3)) @ geo.rot_x(0.2),
                                rng.uniform(-0.05, 0.05, 3))
        T = k.tcp_in_robot(q, rib, tcp)
        r0 = k.ik(T, q, 0, robot_in_base=rib, tcp_in_flange=tcp)
        np.testing.assert_allclose(r0.q, q, atol=1e-9)
        for Tv in _rpy_variants(T, rng, keep):
            if name == 'cartesian_2axis':
                # z of the arm frame is ignored too: move the target along the base z axis
                z_base_in_robot = (np.eye(3) if rib is None else rib[:3, :3].T)[:, 2]
                Tv[:3, 3] += z_base_in_robot * rng.uniform(-0.2, 0.2)
            r = k.ik(Tv, q, 0, robot_in_base=rib, tcp_in_flange=tcp)
            np.testing.assert_allclose(r.q, r0.q, atol=1e-9)
            pe, re = k.kept_error(r.q, Tv, rib, tcp)
            assert pe < POS_OK and re < ROT_OK


def test_5axis_keeps_the_tool_x_direction():
    k = kin('articulated_5axis')
    rng = np.random.default_rng(18)
    for q in rand_q(k, rng, 50, margin=0.05):
        T = k.tcp_in_robot(q)
        Tv = T.copy()
        Tv[:3, :3] = T[:3, :3] @ geo.rot_x(rng.uniform(-3, 3))   # roll about the tool X
        r = k.ik(Tv, q, 0)
        F = k.tcp_in_robot(r.q)
        np.testing.assert_allclose(F[:3, 0], T[:3, 0], atol=1e-9)
        np.testing.assert_allclose(F[:3, 3], T[:3, 3], atol=1e-9)


def test_elbow_value_ignored_except_7axis_and_with_elbow_free():
    rng = np.random.default_rng(19)
    for name in ARMS:
        k = kin(name)
        q = rand_q(k, rng, margin=0.1)
        T = k.tcp_in_robot(q)
        flag = ELBOW_FREE if k.n == 7 else 0
        r0 = k.ik(T, q, flag, 0.0)
        for e in (-2.0, 1.0, 3.0):
            np.testing.assert_allclose(k.ik(T, q, flag, e).q, r0.q, atol=1e-12)
    # 7-axis, elbow free and the current joints solve the target: they come back unchanged
    k = kin('articulated_7axis')
    for q in rand_q(k, rng, 20, margin=0.05):
        r = k.ik(k.tcp_in_robot(q), q, ELBOW_FREE, 123.0)
        np.testing.assert_allclose(r.q, q, atol=1e-9)


def test_7axis_elbow_values():
    k = kin('articulated_7axis')
    rng = np.random.default_rng(20)
    done = 0
    for q in rand_q(k, rng, 40, margin=0.05):
        T = k.tcp_in_robot(q)
        psi_q = k.elbow_angle(q)
        for d in (-0.4, -0.1, 0.1, 0.4):
            try:
                r = k.ik(T, q, k.posture(q), psi_q + d)
            except (UnreachableError, JointLimitError):
                continue
            _check(k, r, T)
            assert math.remainder(r.elbow - (psi_q + d), 2 * math.pi) == \
                pytest.approx(0.0, abs=1e-9)
            done += 1
    assert done > 100


# ------------------------------------------------------------------ failures
def test_out_of_reach_reports_the_miss():
    k = kin('articulated_6axis')
    q = np.radians([30, 20, -20, 0, 40, 0])
    T = k.tcp_in_robot(q)
    a = k.analytic
    W = T[:3, 3] + T[:3, :3] @ a.c_f
    d = W - a.S
    T2 = T.copy()
    T2[:3, 3] += d / np.linalg.norm(d) * (a.rmax - np.linalg.norm(d) + 0.1)
    with pytest.raises(UnreachableError) as ei:
        k.ik(T2, q)
    assert ei.value.position_miss_m == pytest.approx(0.1, abs=1e-9)
    assert '100 mm' in str(ei.value)
    k7 = kin('articulated_7axis')
    T = geo.transform(None, [0.0, 0.0, 0.36 + 0.82 + 0.126 + 0.05])
    with pytest.raises(UnreachableError) as ei:
        k7.ik(T @ geo.transform(geo.rot_x(0.0)), k7.cfg.home, ELBOW_FREE)
    assert ei.value.position_miss_m == pytest.approx(0.05, abs=1e-9)


def test_joint_limits_reported_with_joint_and_act_units():
    k = kin('cartesian_3axis')
    T = k.tcp_in_robot([0.3, 0.2, 0.1])
    T[0, 3] = 0.75
    with pytest.raises(JointLimitError) as ei:
        k.ik(T, k.cfg.home)
    assert ei.value.joint == 'J1' and ei.value.value == pytest.approx(750.0)
    assert 'mm' in str(ei.value) and '600' in str(ei.value)
    s = kin('scara_4axis')
    T = s.tcp_in_robot(s.cfg.home)
    T[2, 3] = 0.05                        # below the J3 stroke
    with pytest.raises(JointLimitError) as ei:
        s.ik(T, s.cfg.home)
    assert ei.value.joint == 'J3'


def test_branch_without_solution_in_limits():
    k = kin('articulated_6axis')
    q = k.cfg.home
    T = k.tcp_in_robot(q)
    # lefty reaching back to the front pose needs J2/J3 beyond their ranges
    with pytest.raises((JointLimitError, UnreachableError)) as ei:
        k.ik(T, q, LEFTY | BELOW)
    assert 'posture 0x0a' in str(ei.value)


def test_custom_limits_are_respected():
    k = kin('articulated_6axis')
    q = np.radians([10, 10, -10, 30, 40, 20])
    T = k.tcp_in_robot(q)
    lim = k.cfg.joint_soft_limits.copy()
    lim[3] = [math.radians(-160), math.radians(20)]     # J4 may not be at 30 deg
    r = k.ik(T, q, 0, limits=lim)
    assert r.q[3] <= lim[3, 1] and r.struct_flag & FLIP     # the wrist turned over instead
    _check_pose = k.kept_error(r.q, T)
    assert _check_pose[0] < POS_OK and _check_pose[1] < ROT_OK


def test_1axis_and_cartesian_motion_table():
    k1 = kin('cartesian_1axis')
    with pytest.raises(NotSupportedError):
        k1.ik(k1.tcp_in_robot(k1.cfg.home), k1.cfg.home)
    table = {n: tuple(kin(n).supports_cartesian_motion(op) for op in ('linear', 'ptp', 'circular'))
             for n in NAMES}
    assert table['cartesian_1axis'] == (False, False, False)
    assert table['cartesian_2axis'] == (False, False, True)
    assert table['cartesian_3axis'] == (False, False, True)
    for n in NAMES[3:]:
        assert table[n] == (True, True, True)
    with pytest.raises(ActValueError):
        k1.supports_cartesian_motion('spline')


@pytest.mark.parametrize('flag', [0x03, 0x0C, 0x30, 0x80, -1, 1.5])
def test_bad_struct_flag(flag):
    k = kin('articulated_6axis')
    with pytest.raises(ActValueError):
        k.ik(k.tcp_in_robot(k.cfg.home), k.cfg.home, flag)


def test_bad_inputs():
    k = kin('articulated_6axis')
    T = k.tcp_in_robot(k.cfg.home)
    with pytest.raises(ActValueError):
        k.ik(T[:3], k.cfg.home)
    bad = T.copy()
    bad[0, 3] = math.nan
    with pytest.raises(ActValueError):
        k.ik(bad, k.cfg.home)
    with pytest.raises(ActValueError):
        k.ik(T, k.cfg.home[:5])
    skew = T.copy()
    skew[:3, :3] *= 1.01                      # not a rotation
    with pytest.raises(ActValueError, match='orthonormal'):
        k.ik(skew, k.cfg.home)
    g = kin('cartesian_3axis')                # rotation ignored: not checked
    Tg = g.tcp_in_robot(g.cfg.home)
    Tg[:3, :3] *= 1.01
    g.ik(Tg, g.cfg.home)


def test_concurrent_threads_get_their_own_scratch_data():
    import threading
    k = kin('articulated_7axis')
    rng = np.random.default_rng(23)
    qs = rand_q(k, rng, 200)
    want = [k.flange_in_base(q) for q in qs]
    bad = []

    def work(order):
        for i in order:
            if not np.array_equal(k.flange_in_base(qs[i]), want[i]):
                bad.append(i)

    ts = [threading.Thread(target=work, args=(rng.permutation(len(qs)),)) for _ in range(4)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert not bad


# ------------------------------------------------------------------ singularities, limits
def test_wrist_and_shoulder_singularities_6axis():
    k = kin('articulated_6axis')
    for q in (np.radians([20, 10, -20, 30, 0, -40]),          # wrist: J5 = 0
              np.array([0, 0, k.analytic.gam, 0, 0.5, 0])):          # elbow stretched
        T = k.tcp_in_robot(q)
        r = k.ik(T, q + 0.01, 0)
        _check(k, r, T)
    # wrist point on the J1 axis: J1 is free, the current one is kept
    a = k.analytic
    q3 = math.radians(-60)
    c, s_ = math.cos(a.s3 * q3), math.sin(a.s3 * q3)
    K = (a.u0[0] + a.f0[0] * c + a.f0[1] * s_, a.u0[1] - a.f0[0] * s_ + a.f0[1] * c)
    t2 = math.atan2(K[1], K[0]) - math.pi / 2          # turns K to straight up
    q = np.array([math.radians(25), a.s2 * t2, q3, 0.3, 0.7, -0.2])
    S, E, W = k.sew_points(q)
    assert math.hypot(W[0], W[1]) < 1e-12
    T = k.tcp_in_robot(q)
    q0 = q + 0.01
    r = k.ik(T, q0, 0)
    _check(k, r, T)
    assert r.q[0] == pytest.approx(q0[0], abs=1e-12)


def test_7axis_straight_arm_and_wrist_singularity():
    k = kin('articulated_7axis')
    for q in (np.radians([10, 20, 30, 0, 10, 30, 10]),        # elbow straight
              np.radians([10, 20, 30, -60, 10, 0, 10])):       # wrist J6 = 0
        T = k.tcp_in_robot(q)
        r = k.ik(T, q + 0.01, ELBOW_FREE)
        _check(k, r, T)
        r = k.ik(T, q + 0.01, 0, k.elbow_angle(q))
        _check(k, r, T)


@pytest.mark.parametrize('name', ARMS)
def test_targets_at_the_joint_limits(name):
    k = kin(name)
    rng = np.random.default_rng(21)
    lim = k.cfg.joint_soft_limits
    for _ in range(20):
        q = rand_q(k, rng, margin=0.05)
        i = rng.integers(k.n)
        q[i] = lim[i, rng.integers(2)]
        T = k.tcp_in_robot(q)
        r = k.ik(T, q, k.posture(q), k.elbow_angle(q))
        _check(k, r, T)


# ------------------------------------------------------------------ ik_track
@pytest.mark.parametrize('name', ARMS)
def test_ik_track_follows_a_line_continuously(name):
    k = kin(name)
    rng = np.random.default_rng(22)
    q = rand_q(k, rng, margin=0.25)
    if k.n == 5:
        q[2] = 1.0    # away from the straight elbow
    if k.kind == 'scara':
        q[1] = 1.2    # away from the stretched arm
    T0 = k.tcp_in_robot(q)
    d = rng.normal(size=3)
    d *= 0.05 / np.linalg.norm(d)
    post = k.posture(q)
    for s in np.linspace(0, 1, 51)[1:]:
        T = T0.copy()
        T[:3, 3] += s * d
        r = k.ik_track(T, q)
        _check(k, r, T)
        assert np.max(np.abs(r.q - q)) < 0.05
        assert r.struct_flag == post
        q = r.q


# ------------------------------------------------------------------ README's IK figure
# README ("Robot models and kinematics", the IK table): 100 % of 10,000 poses per robot, by
# the TRAC-IK evaluation method (random joints uniformly inside the soft limits -> FK -> IK
# from the mid-range seed; a success is a solution inside the limits whose kept components
# meet the tolerance).  The poses are bench_ik.py's (seed 1); the tolerance here is this
# file's (1e-9 m, 1e-6 deg), far below the benchmark's 1e-5 m / 1e-5 rad.
IK_POSES = 10_000


@pytest.mark.slow   # a sweep of 10,000 poses per arm (~10 s each)
@pytest.mark.parametrize('name', ['scara_4axis', 'articulated_5axis', 'articulated_6axis',
                                  'articulated_7axis'])
def test_ik_solves_all_of_10000_random_poses(name):
    from act_interface.errors import ActError
    k = kin(name)
    lim = k.cfg.joint_soft_limits
    qs = np.random.default_rng(1).uniform(lim[:, 0], lim[:, 1], size=(IK_POSES, k.n))
    seed = lim.mean(axis=1)
    flag = ELBOW_FREE if k.n == 7 else 0      # the table's 7-axis row: swivel free
    failed, worst_p, worst_r = [], 0.0, 0.0
    for i, q in enumerate(qs):
        T = k.tcp_in_robot(q)
        try:
            r = k.ik(T, seed, flag, 0.0)
        except ActError as exc:
            failed.append((i, str(exc)[:80]))
            continue
        pe, re = k.kept_error(r.q, T)
        worst_p, worst_r = max(worst_p, pe), max(worst_r, re)
        inside = np.all(r.q >= lim[:, 0] - 1e-12) and np.all(r.q <= lim[:, 1] + 1e-12)
        if not (pe < POS_OK and re < ROT_OK and inside):
            failed.append((i, f'kept error {pe:.2e} m {re:.2e} rad, inside {inside}'))
    print(f'{name}: {IK_POSES - len(failed)} of {IK_POSES} solved, worst kept error '
          f'{worst_p:.1e} m {worst_r:.1e} rad')
    assert len(qs) == IK_POSES and failed == [], failed[:5]


def test_every_builtin_robot_gets_its_closed_form():
    """The solver each built-in robot gets (logged by the node at start): its closed form,
    on the chain as written (no snapping), with the reason."""
    expect = {'cartesian_1axis': 'linear', 'cartesian_2axis': 'linear',
              'cartesian_3axis': 'linear', 'scara_4axis': 'closed form: SCARA',
              'articulated_5axis': 'closed form: 5-axis planar arm',
              'articulated_6axis': 'closed form: planar arm, spherical wrist',
              'articulated_7axis': 'closed form: S-R-S at the swivel angle'}
    for name in NAMES:
        k = kin(name)
        assert k.solver_name.startswith(expect[name]), (name, k.solver_name)
        assert 'snapped' not in k.solver_name and k.solver_reason
