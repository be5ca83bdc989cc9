"""IK on robot descriptions nobody here wrote (issue 21): UR5, Panda (example-robot-data),
xArm6 and iiwa (pybullet_data), and their rounded copies.

Pure numerical, seeded, no ROS.  Checks: the solver each arm gets (and why), every closed-form
candidate meets the pose to 1e-9 m / 1e-9 rad and the sampled configuration is among them
(every branch found), rounded URDF values (1.5708 for pi/2) keep the closed form, and the
struct_flag read back from a configuration selects that configuration's branch again.
"""

import math
import pathlib

import numpy as np
import pytest

from act_interface import geometry as geo
from act_interface.kinematics import Kinematics
from act_interface.robot import ELBOW_FREE, load_config

ROBOTS = pathlib.Path(__file__).resolve().parent / 'data' / 'robots'
TOL = 1e-9


def _kin(name, urdf=None, tmp_path=None) -> Kinematics:
    path = ROBOTS / f'{name}.yaml'
    if urdf is not None:
        # a copy of the config naming another URDF (written next to it in tmp_path)
        text = path.read_text()
        lines = [f'urdf: {urdf}' if ln.startswith('urdf:') else ln for ln in text.splitlines()]
        path = tmp_path / f'{name}.yaml'
        path.write_text('\n'.join(lines) + '\n')
    return Kinematics(load_config(str(path)))


_CACHE = {}


def kin(name) -> Kinematics:
    if name not in _CACHE:
        _CACHE[name] = _kin(name)
    return _CACHE[name]


def _rand_q(k, rng, n):
    lim = k.cfg.joint_soft_limits
    return rng.uniform(lim[:, 0], lim[:, 1], size=(n, k.n))


def _pose_err(k, q, T):
    F = k.flange_in_base(q)
    return (float(np.linalg.norm(F[:3, 3] - T[:3, 3])),
            float(np.linalg.norm(geo.log_so3(F[:3, :3].T @ T[:3, :3]))))


def _same(q1, q2, tol=1e-7) -> bool:
    d = np.asarray(q1) - np.asarray(q2)
    return float(np.abs(np.remainder(d + math.pi, 2 * math.pi) - math.pi).max()) < tol


@pytest.mark.parametrize('name, solver', [
    ('ur5', 'closed form: subproblem decomposition (EAIK): 6R-THREE_INNER_PARALLEL'),
    ('iiwa', 'closed form: S-R-S at the swivel angle'),
    ('panda', 'closed form J1-J6 (EAIK) + 1-D search of J7 for the swivel'),
    ('xarm6', 'numerical (Levenberg-Marquardt from the closed-form branches'),
])
def test_solver_per_arm_named_with_reason(name, solver):
    k = kin(name)
    assert k.solver_name.startswith(solver), k.solver_name
    assert k.solver_reason
    if name == 'xarm6':
        # why: no decomposition of its chain is known (J5-J6 offset, J2 || J3 || J5)
        assert 'no closed form applies' in k.solver_reason
        assert 'no subproblem decomposition' in k.solver_reason


@pytest.mark.parametrize('name', ['ur5', 'iiwa', 'panda'])
def test_closed_form_candidates_exact_and_every_branch(name):
    """Every candidate of the closed form meets the pose to 1e-9; the configuration the pose
    came from is one of them (so every branch is found)."""
    k = kin(name)
    a = k.analytic
    rng = np.random.default_rng(7)
    n_cand = 0
    for q in _rand_q(k, rng, 60):
        T = k.flange_in_base(q)
        if name == 'ur5':
            cands, miss = a.solve6(T, q)
        elif name == 'panda':
            cands, miss = a.at(T, q[6])        # J1-J6 in closed form at the sampled J7
            cands = list(cands)
        else:
            cands, miss = a.solve(T, k.elbow_angle(q), q)
        assert miss == 0.0 and cands
        for c in cands:
            pe, re = _pose_err(k, c, T)
            assert pe < TOL and re < TOL, (c, pe, re)
        n_cand += len(cands)
        assert any(_same(c, q) for c in cands), 'the sampled branch was not found'
    assert n_cand >= 60 * 4     # UR5 8, iiwa 8, Panda 4-8 branches per pose


def test_ur5_all_eight_branches_distinct_postures():
    """The UR5's 8 branches of a generic pose carry the 8 posture bit combinations."""
    k = kin('ur5')
    rng = np.random.default_rng(3)
    full = 0
    for q in _rand_q(k, rng, 40):
        cands, _ = k.analytic.solve6(k.flange_in_base(q), q)
        if len(cands) == 8:
            full += 1
            assert len({k.posture(c) for c in cands}) == 8
    assert full >= 20


@pytest.mark.parametrize('name', ['ur5', 'iiwa', 'panda', 'xarm6'])
def test_ik_meets_pose_inside_limits(name):
    """Kinematics.ik (flag 0, 7-axis swivel free) from the mid-range seed: the pose to 1e-9
    and inside the soft limits, for every sampled reachable pose."""
    k = kin(name)
    lim = k.cfg.joint_soft_limits
    mid = lim.mean(axis=1)
    rng = np.random.default_rng(11)
    flag = ELBOW_FREE if k.n == 7 else 0
    for q in _rand_q(k, rng, 40):
        T = k.tcp_in_robot(q)
        r = k.ik(T, mid, flag)
        pe, re = k.kept_error(r.q, T)
        assert pe < TOL and re < TOL
        assert np.all(r.q >= lim[:, 0] - 1e-12) and np.all(r.q <= lim[:, 1] + 1e-12)


@pytest.mark.parametrize('name', ['ur5', 'iiwa', 'panda', 'xarm6', 'articulated_5axis',
                                  'articulated_6axis', 'articulated_7axis', 'scara_4axis'])
def test_posture_fed_back_returns_the_branch(name):
    """For random q: IK of FK(q) with struct_flag = posture(q) (and the 7-axis swivel of q)
    returns a solution in q's branch; with a closed form, q itself."""
    path = ROBOTS / f'{name}.yaml'
    k = kin(name) if path.is_file() else Kinematics(load_config(name))
    rng = np.random.default_rng(5)
    mid = k.cfg.joint_soft_limits.mean(axis=1)
    same = found = 0
    n = 40
    for q in _rand_q(k, rng, n):
        T = k.tcp_in_robot(q)
        flag = k.posture(q)
        elbow = k.elbow_angle(q) if k.n == 7 else 0.0
        try:
            r = k.ik(T, mid, flag, elbow)
        except Exception:
            continue
        found += 1
        assert k.posture(r.q) == flag
        pe, re = k.kept_error(r.q, T)
        assert pe < TOL and re < TOL
        if k.n == 7:
            assert abs(math.remainder(k.elbow_angle(r.q) - elbow, 2 * math.pi)) < 1e-8
        same += _same(r.q, q, 1e-6)
    exact = name not in ('xarm6', 'panda')
    # closed forms: every q is found again (its branch is unique); the J7 search of the Panda
    # misses a few near-singular samples (docs/kinematics.md), the xArm6 is numerical
    assert found >= (n if exact else 0.8 * n)
    if exact:
        assert same == n


def _rounded_copy(k, tmp_path, subs) -> pathlib.Path:
    """The arm's URDF as the loader wrote it (meshes as absolute URIs) with ``subs`` made;
    attributes are compared whitespace-blind (the loader writes ``<origin ... />``)."""
    text = pathlib.Path(k.cfg.urdf_path).read_text().replace(' />', '/>')
    for old, new in subs:
        assert old in text, old
        text = text.replace(old, new)
    out = tmp_path / 'rounded.urdf'
    out.write_text(text)
    return out


@pytest.mark.parametrize('name, subs, family', [
    # every pi/2 and pi written with 4 decimals, as the xArm6 description does
    ('iiwa', [('1.57079632679', '1.5708'), ('3.14159265359', '3.1416')], 'S-R-S'),
])
def test_rounded_urdf_keeps_the_closed_form(name, subs, family, tmp_path):
    """URDF values a rounding away from the structure: the chain is snapped, the closed form
    kept, and the answers refined to the real (rounded) model's FK within 1e-9, in the
    sampled branch.  (The UR5 written with 1.5708 stays exactly three-parallel: rounding a
    joint's rpy turns the axes after it alike; see test_tilted_ur5_still_exact.)"""
    k0 = kin(name)
    urdf = _rounded_copy(k0, tmp_path, subs)
    k = _kin(name, urdf=urdf, tmp_path=tmp_path)
    assert family in k.solver_name and 'snapped' in k.solver_name, k.solver_name
    rng = np.random.default_rng(2)
    mid = k.cfg.joint_soft_limits.mean(axis=1)
    for q in _rand_q(k, rng, 30):
        T = k.tcp_in_robot(q)
        flag = k.posture(q)
        elbow = k.elbow_angle(q) if k.n == 7 else 0.0
        r = k.ik(T, mid, flag, elbow)
        pe, re = k.kept_error(r.q, T)
        assert pe < TOL and re < TOL
        assert k.posture(r.q) == flag
        if k.n == 7:
            # refined on the real chain with the swivel kept (Newton on pose + swivel)
            assert abs(math.remainder(k.elbow_angle(r.q) - elbow, 2 * math.pi)) < 1e-9


def test_tilted_ur5_still_exact(tmp_path):
    """The UR5's elbow axis tilted by 5e-5 rad (J2 || J3 || J4 broken at the scale of a
    rounding): whatever solver the chain gets (the snapped closed form only if its branches
    land next to the real ones), every answer meets the real FK to 1e-9 in q's branch."""
    k0 = kin('ur5')
    urdf = _rounded_copy(k0, tmp_path, [(
        '<origin rpy="0.0 0.0 0.0" xyz="0.0 -0.1197 0.425"',       # either "/>" or " />"
        '<origin rpy="0.00005 0.0 0.0" xyz="0.0 -0.1197 0.425"')])
    k = _kin('ur5', urdf=urdf, tmp_path=tmp_path)
    rng = np.random.default_rng(4)
    mid = k.cfg.joint_soft_limits.mean(axis=1)
    for q in _rand_q(k, rng, 20):
        T = k.tcp_in_robot(q)
        r = k.ik(T, mid, k.posture(q))
        pe, re = k.kept_error(r.q, T)
        assert pe < TOL and re < TOL
        assert k.posture(r.q) == k.posture(q)


def test_panda_swivel_given_is_met():
    """Panda with a given swivel: the 1-D search of J7 meets the swivel to 1e-9 rad where it
    finds a solution; it finds 18 of these 20 (near-singular samples can be missed: a limit
    of the search written in docs/kinematics.md)."""
    k = kin('panda')
    rng = np.random.default_rng(9)
    mid = k.cfg.joint_soft_limits.mean(axis=1)
    ok = 0
    for q in _rand_q(k, rng, 20):
        T = k.tcp_in_robot(q)
        psi = k.elbow_angle(q)
        try:
            r = k.ik(T, mid, 0, psi)
        except Exception:
            continue
        ok += 1
        assert abs(math.remainder(k.elbow_angle(r.q) - psi, 2 * math.pi)) < 1e-9
        pe, re = k.kept_error(r.q, T)
        assert pe < TOL and re < TOL
    assert ok >= 18


def test_kinematics_needs_no_meshes():
    """The third-party URDFs name meshes by package:// URIs nobody resolves here: the
    kinematics (Pinocchio's model only) loads them anyway."""
    for name in ('ur5', 'panda', 'xarm6', 'iiwa'):
        text = pathlib.Path(kin(name).cfg.urdf_path).read_text()
        assert '<mesh' in text
