"""The IK's float fast paths against the numpy definitions they replace (seeded, pure).

The closed forms, the branch selection, the pose error and the swivel's gradient run on Python
floats (docs/kinematics.md, "Speed"): each is checked here against a direct numpy
implementation of the same rule, so that the speed changes nothing but the time.
"""

import math

import numpy as np
import pytest

from act_interface import geometry as geo
from act_interface.errors import ActValueError
from act_interface.kinematics import Kinematics, lapack
from act_interface.kinematics.analytic import swivel_angle
from act_interface.kinematics.ik import _orthonormal_error
from act_interface.kinematics.selection import LIMIT_TOL, Selector
from act_interface.kinematics.swivel import swivel_gradient
from act_interface.kinematics.tasks import PoseTask
from act_interface.motion import JointLimits
from act_interface.robot import load_config

TWO_PI = 2.0 * math.pi


def _random_rotation(rng) -> np.ndarray:
    return geo.exp_so3(rng.normal(size=3) * rng.uniform(0.0, math.pi) / math.sqrt(3.0))


def _wrap_reference(C, q_ref, lo, hi, rev):
    """The selection's wrap rule on arrays (as IkSolver.wrap_into): nearest q_ref, then one
    more turn into the limits when it fits."""
    Q = C + rev * (TWO_PI * np.round((q_ref - C) / TWO_PI))
    down = rev & (Q > hi) & (Q - TWO_PI >= lo)
    Q = np.where(down, Q - TWO_PI, Q)
    up = rev & (Q < lo) & (Q + TWO_PI <= hi)
    return np.where(up, Q + TWO_PI, Q)


def test_selector_matches_the_array_rule():
    """Wrap, limits and nearest of the float selection agree with the array definition on
    random candidates, several turns away, with ranges below and above 2 pi."""
    rng = np.random.default_rng(5)
    n = 6
    rev = np.array([True, True, False, True, True, True])
    vmax = rng.uniform(1.0, 3.0, n)
    for _ in range(300):
        half = rng.uniform(0.5, 7.0, n)                 # ranges up to 14 rad (> 4 pi)
        mid = rng.uniform(-1.0, 1.0, n)
        lim = JointLimits(np.column_stack([mid - half, mid + half]))
        sel = Selector(rev, vmax, lambda q: 0)
        q_ref = rng.uniform(mid - half, mid + half)
        C = rng.uniform(-15.0, 15.0, size=(8, n))
        ref = _wrap_reference(C, q_ref, lim.lower, lim.upper, rev)
        for c, r in zip(C, ref):
            assert np.allclose(sel.wrap(c.tolist(), q_ref.tolist(), lim), r, atol=1e-12)
        q, outside = sel.select(C.tolist(), q_ref, lim, 0, 0)
        viol = lim.violation(ref).max(axis=1)
        inside = viol <= LIMIT_TOL
        if inside.any():
            d = np.abs(ref - q_ref) / vmax
            d = d.max(axis=1) + 1e-3 * d.sum(axis=1)
            d[~inside] = np.inf
            assert outside is None and np.allclose(q, ref[int(np.argmin(d))], atol=1e-12)
        else:
            i = int(np.argmin(viol))
            assert q is None and np.allclose(outside[0], ref[i], atol=1e-12)
            assert outside[1] == pytest.approx(viol[i], abs=1e-12)


def test_selector_posture_filter_and_empty():
    sel = Selector([True, True], [1.0, 1.0], lambda q: 1 if q[0] >= 0 else 2)
    lim = JointLimits(np.array([[-3.0, 3.0], [-3.0, 3.0]]))
    assert sel.select([], np.zeros(2), lim, 0, 0) == (None, None)
    q, _ = sel.select([[-0.1, 0.0], [0.5, 0.0]], np.zeros(2), lim, 1, 3)
    assert q.tolist() == [0.5, 0.0]             # the nearer one is in the other posture
    assert sel.select([[-0.1, 0.0]], np.zeros(2), lim, 1, 3) == (None, None)


@pytest.mark.parametrize('angle', [0.0, 1e-13, 1e-9, 1e-5, 0.3, 2.0, math.pi - 1e-5,
                                   math.pi - 1e-9, math.pi])
def test_pose_miss_and_error_match_log_so3(angle):
    """The float pose miss is the angle of R_t R^T (small angles and angles near pi
    included) and the pose error its rotation vector (as log_so3)."""
    rng = np.random.default_rng(int(angle * 1e6) % 1000)
    task = PoseTask()
    for _ in range(50):
        R = _random_rotation(rng)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        T = geo.transform(R, rng.normal(size=3))
        Tt = geo.transform(geo.exp_so3(axis * angle) @ R, T[:3, 3] + rng.normal(size=3) * 1e-3)
        w = geo.log_so3(Tt[:3, :3] @ R.T)
        pe, re = task.miss(T, Tt)
        assert pe == pytest.approx(np.linalg.norm(Tt[:3, 3] - T[:3, 3]), rel=1e-12, abs=1e-18)
        # the angle itself (log_so3's acos loses digits near pi: 7e-6 at pi - 1e-5)
        assert re == pytest.approx(angle, abs=1e-14)
        e = task.error(T, Tt)
        assert np.allclose(e[:3], Tt[:3, 3] - T[:3, 3], rtol=0, atol=1e-15)
        if angle < math.pi - 1e-3:      # at pi the axis sign is a convention
            assert np.allclose(e[3:], axis * angle, rtol=1e-9, atol=1e-14)
            assert np.allclose(e[3:], w, rtol=1e-9, atol=1e-14)
        else:
            assert np.linalg.norm(e[3:]) == pytest.approx(angle, abs=1e-5)


def test_orthonormal_error_matches_geometry():
    rng = np.random.default_rng(6)
    for scale in (0.0, 1e-9, 1e-7, 1e-5, 1e-2):
        for _ in range(50):
            R = _random_rotation(rng) + rng.normal(size=(3, 3)) * scale
            assert _orthonormal_error(*R.tolist()) == pytest.approx(
                geo.orthonormal_error(R), rel=1e-9, abs=1e-15)
    assert _orthonormal_error([math.nan, 0, 0], [0, 1, 0], [0, 0, 1]) == math.inf


def test_ik_target_checks_keep_their_messages():
    """Non-finite targets and joints are refused by name; huge finite entries (whose sum
    overflows) are not called non-finite."""
    k = Kinematics(load_config('articulated_6axis'))
    T = k.tcp_in_robot(k.cfg.home)
    bad = T.copy()
    bad[0, 3] = math.nan
    with pytest.raises(ActValueError, match='finite'):
        k.ik(bad, k.cfg.home)
    q = k.cfg.home.copy()
    q[2] = math.inf
    with pytest.raises(ActValueError, match='finite joint values'):
        k.ik(T, q)
    huge = T.copy()
    huge[:3, 3] = [1e308, 1e308, 1e308]
    with pytest.raises(Exception) as ei, np.errstate(over='ignore', invalid='ignore'):
        k.ik(huge, k.cfg.home)
    assert 'finite' not in str(ei.value)


def test_swivel_gradient_matches_differences():
    """The analytic gradient of the swivel angle equals central differences on the three
    points; with S -> W vertical (where the reference switches: the swivel jumps with W) the
    elbow's part still does."""
    rng = np.random.default_rng(7)
    S, E, W = np.zeros(3), np.array([0.3, 0.1, 0.4]), np.array([0.0, 0.0, 0.8])
    psi, g = swivel_gradient(S, E, W)
    assert psi == pytest.approx(swivel_angle(S, E, W), abs=1e-12)
    assert np.allclose(g[3:6], [-1.0, 3.0, 0.0], atol=1e-5)     # d atan2(y, x) / dE at (0.3, 0.1)
    for S, E, W in (rng.normal(size=(3, 3)) for _ in range(300)):
        psi, g = swivel_gradient(S, E, W)
        assert psi == pytest.approx(swivel_angle(S, E, W), abs=1e-12)
        ref = np.empty(9)
        h = 1e-6
        for j in range(3):
            for i in range(3):
                P = [S.copy(), E.copy(), W.copy()]
                M = [S.copy(), E.copy(), W.copy()]
                P[j][i] += h
                M[j][i] -= h
                ref[3 * j + i] = math.remainder(swivel_angle(*P) - swivel_angle(*M),
                                                TWO_PI) / (2 * h)
        assert np.allclose(g, ref, rtol=1e-5, atol=1e-5 * max(1.0, np.abs(ref).max()))


def test_lapack_solve_and_singular():
    rng = np.random.default_rng(8)
    A = rng.normal(size=(7, 7))
    b = rng.normal(size=7)
    assert np.allclose(lapack.solve(A, b), np.linalg.solve(A, b), rtol=1e-12, atol=1e-12)
    A[3] = 0.0
    with pytest.raises(lapack.SingularMatrix):
        lapack.solve(A, b)
