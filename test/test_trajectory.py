"""The Ruckig wrapper: phase synchronisation, time optimality, brakes, error mapping."""

import math

import numpy as np
import pytest

from act_interface import errors
from act_interface.motion.timing import trajectory


def analytic_rest_to_rest(d, v, a, j):
    """Time-optimal duration of a rest-to-rest jerk-limited 1-D move (closed form)."""
    d = abs(d)
    if d == 0.0:
        return 0.0
    # acceleration phase to a velocity w: its duration and distance
    def accel(w):
        if w * j >= a * a:          # acceleration limit reached
            return w / a + a / j, w * (w / a + a / j) / 2.0
        tj = math.sqrt(w / j)       # triangular acceleration
        return 2.0 * tj, w * tj
    ta, da = accel(v)
    if 2.0 * da <= d:                # cruise at v
        return 2.0 * ta + (d - 2.0 * da) / v
    # peak velocity below v: solve 2 * dist(w) = d
    if d >= 2.0 * a ** 3 / j ** 2:   # acceleration limit reached
        w = (-a * a / j + math.sqrt(a ** 4 / j ** 2 + 4.0 * a * d)) / 2.0
        return 2.0 * (w / a + a / j)
    return 4.0 * (d / (2.0 * j)) ** (1.0 / 3.0)


@pytest.mark.parametrize('d,v,a,j', [
    (1.0, 1.0, 2.0, 20.0),     # cruise, acceleration-limited
    (1.0, 1.0, 2.0, 2.0),      # cruise, jerk-limited acceleration
    (0.05, 1.0, 2.0, 20.0),    # no cruise, acceleration reached
    (0.001, 1.0, 2.0, 20.0),   # jerk-only
    (2.5, 0.3, 5.0, 100.0),
])
def test_1d_duration_matches_closed_form(d, v, a, j):
    prof = trajectory.plan_position(0.0, d, v, a, j)
    assert prof.duration == pytest.approx(analytic_rest_to_rest(d, v, a, j), rel=1e-6)
    ts = np.linspace(0.0, prof.duration, 801)
    P, V, A = prof.sample(ts)
    assert P[-1, 0] == pytest.approx(d, abs=1e-12)
    assert np.max(np.abs(V)) <= v * (1 + 1e-9)
    assert np.max(np.abs(A)) <= a * (1 + 1e-9)
    jerk = np.diff(A[:, 0]) / np.diff(ts)
    assert np.max(np.abs(jerk)) <= j * (1 + 1e-6)


def test_phase_synchronised_is_a_straight_line_with_equal_phases():
    rng = np.random.default_rng(4)
    for _ in range(20):
        n = 6
        q0 = rng.uniform(-2, 2, n)
        q1 = rng.uniform(-2, 2, n)
        # consistent limits (proportional to the displacement) as the planner gives them
        ad = np.abs(q1 - q0)
        prof = trajectory.plan_phase_synchronized(q0, q1, 0.8 * ad, 3.0 * ad, 40.0 * ad)
        pt = prof.phase_times()
        assert np.allclose(pt, pt[0], atol=1e-9), pt
        ts = np.linspace(0.0, prof.duration, 301)
        P, V, A = prof.sample(ts)
        frac = (P - q0) / (q1 - q0)
        assert np.allclose(frac, frac[:, :1], atol=1e-9)
        assert np.allclose(P[-1], q1, atol=1e-12)


def test_phase_synchronisation_on_raw_limits_keeps_each_axis_within_its_own():
    q0 = np.zeros(3)
    q1 = np.array([1.0, -0.5, 0.2])
    v, a, j = np.array([1.0, 0.4, 2.0]), np.array([2.0, 3.0, 1.0]), np.array([20.0, 20, 20])
    prof = trajectory.plan_phase_synchronized(q0, q1, v, a, j)
    assert prof.duration >= max(prof.independent_min_durations()) - 1e-12
    ts = np.linspace(0.0, prof.duration, 1001)
    _, V, A = prof.sample(ts)
    assert np.all(np.max(np.abs(V), axis=0) <= v * (1 + 1e-9))
    assert np.all(np.max(np.abs(A), axis=0) <= a * (1 + 1e-9))


@pytest.mark.parametrize('state', [(0.3, 0.8, 0.5), (0.3, 0.8, -1.5), (0.0, 1.4, 0.0),
                                   (0.5, 0.01, 0.0)])
def test_brake_reaches_rest_without_reversing(state):
    p, v, a = state
    prof = trajectory.plan_brake(p, v, a, 1.0, 2.0, 20.0)
    ts = np.linspace(0.0, prof.duration, 501)
    P, V, A = prof.sample(ts)
    assert V[-1, 0] == pytest.approx(0.0, abs=1e-12)
    assert A[-1, 0] == pytest.approx(0.0, abs=1e-12)
    assert np.min(V) >= -1e-9               # never runs backwards along the path
    assert np.all(np.diff(P[:, 0]) >= -1e-12)
    assert prof.target[0] == pytest.approx(P[-1, 0], abs=1e-12)


@pytest.mark.parametrize('kwargs,needle', [
    (dict(p_start=math.nan, p_goal=1.0, v_max=1, a_max=1, j_max=1), 'finite'),
    (dict(p_start=0.0, p_goal=math.inf, v_max=1, a_max=1, j_max=1), 'finite'),
    (dict(p_start=0.0, p_goal=1.0, v_max=0.0, a_max=1, j_max=1), 'max velocity'),
    (dict(p_start=0.0, p_goal=1.0, v_max=1, a_max=-1.0, j_max=1), 'max acceleration'),
    (dict(p_start=0.0, p_goal=1.0, v_max=1, a_max=1, j_max=math.nan), 'max jerk'),
])
def test_bad_input_maps_to_trajectory_error(kwargs, needle):
    with pytest.raises(errors.TrajectoryError) as ei:
        trajectory.plan_position(**kwargs)
    assert ei.value.code == errors.VALUE_ERR
    assert needle in ei.value.message


def test_ruckig_error_is_mapped():
    # bypass the wrapper's own checks: Ruckig itself raises RuckigError on a zero limit
    import ruckig
    inp = ruckig.InputParameter(2)
    inp.current_position = [0.0, 0.0]
    inp.target_position = [1.0, 1.0]
    inp.max_velocity = [1.0, 0.0]
    inp.max_acceleration = [1.0, 1.0]
    inp.max_jerk = [1.0, 1.0]
    with pytest.raises(errors.TrajectoryError) as ei:
        trajectory._calculate(inp, 2, 'test')
    assert ei.value.message.startswith('trajectory (test): ')
    assert 'ruckig' not in ei.value.message.splitlines()[0][:25]
    assert errors.to_return_id(ei.value)[0] == errors.VALUE_ERR


def test_length_mismatch_is_rejected():
    with pytest.raises(errors.TrajectoryError):
        trajectory.plan_phase_synchronized([0, 0], [1, 1, 1], 1, 1, 1)
