"""MoveIt-like joint trajectories for the FollowJointTrajectory tests and benchmark.

A smooth geometric path through waypoints (a cubic spline in the path parameter ``s``), timed
by a jerk-limited rest-to-rest profile of ``s`` within the joints' speed and acceleration
limits times a scaling factor (as MoveIt's time parameterisation with velocity and
acceleration scaling), resampled at equal times (as MoveIt's TOTG resamples): each point has
positions, velocities and accelerations, the first one at time 0 is the start state.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from act_interface.core.trajectory_goal import TrajectoryGoal, TrajectoryPoint
from act_interface.motion.timing import trajectory

__all__ = ['MoveItLikeTrajectory', 'collision_free', 'curve_distance', 'goal_dict',
           'moveit_like', 'waypoints_in_limits']


class MoveItLikeTrajectory:
    """``times`` (m,), ``q``, ``qd``, ``qdd`` (m, n); ``reference(t)`` the exact timed path."""

    def __init__(self, spline, prof, times):
        self.spline = spline
        self.prof = prof
        self.times = np.asarray(times, dtype=float)
        self.q, self.qd, self.qdd = self.reference(self.times)
        self.duration = float(prof.duration)

    def reference(self, times):
        """The timed path itself at ``times`` (q, qd, qdd), each (len, n)."""
        P, V, A = self.prof.sample(np.clip(times, 0.0, self.prof.duration))
        s, sd, sdd = P[:, 0], V[:, 0], A[:, 0]
        d0, d1, d2 = self.spline(s), self.spline(s, 1), self.spline(s, 2)
        return d0, d1 * sd[:, None], d2 * (sd * sd)[:, None] + d1 * sdd[:, None]

    def goal(self, names, joints=None, **kw) -> TrajectoryGoal:
        """The core's goal (``joints``: indices of the joints sent, default all)."""
        idx = list(range(self.q.shape[1])) if joints is None else list(joints)
        pts = [TrajectoryPoint(float(t), self.q[i, idx].tolist(), self.qd[i, idx].tolist(),
                               self.qdd[i, idx].tolist()) for i, t in enumerate(self.times)]
        return TrajectoryGoal([names[j] for j in idx], pts, **kw)


def waypoints_in_limits(cfg, q_start, rng, count=3, frac=0.6, moving=None):
    """``count`` random waypoints after ``q_start`` inside ``frac`` of the soft ranges (only
    the joints ``moving``, default all, move)."""
    lim = cfg.joint_soft_limits
    mid, half = lim.mean(axis=1), (lim[:, 1] - lim[:, 0]) / 2
    q0 = np.asarray(q_start, dtype=float)
    keep = np.ones(len(mid), bool) if moving is None else np.isin(np.arange(len(mid)), moving)
    return [q0] + [np.where(keep, mid + frac * half * rng.uniform(-1, 1, len(mid)), q0)
                   for _ in range(count)]


def moveit_like(cfg, waypoints, points=50, scaling=0.5) -> MoveItLikeTrajectory:
    """A timed path through ``waypoints`` within ``scaling`` of each joint's speed and
    acceleration limit, resampled into ``points`` equally spaced points."""
    W = np.asarray(waypoints, dtype=float)
    s_knots = np.linspace(0.0, 1.0, len(W))
    spline = CubicSpline(s_knots, W, bc_type='clamped')
    s = np.linspace(0.0, 1.0, 2001)
    d1 = np.abs(spline(s, 1)).max(axis=0)
    d2 = np.abs(spline(s, 2)).max(axis=0)
    vmax = np.array([j.max_speed for j in cfg.joints]) * scaling
    amax = np.array([j.max_speed / j.min_accel_time for j in cfg.joints]) * scaling
    moving = d1 > 1e-9
    V = float(np.min(vmax[moving] / d1[moving]))
    # the path's curvature takes at most 70 % of the acceleration at full speed
    with np.errstate(divide='ignore'):
        V = min(V, float(np.min(np.sqrt(0.7 * amax / np.maximum(d2, 1e-12)))))
    A = float(np.min((amax[moving] - d2[moving] * V * V) / d1[moving]))
    prof = trajectory.plan_position(0.0, 1.0, V, A, A / 0.05)
    return MoveItLikeTrajectory(spline, prof, np.linspace(0.0, prof.duration, points))


_WORLDS = {}


def collision_free(cfg, q_start, seed=0, scaling=0.5, margin_m=0.01, objects='',
                   tries=50, moving=None) -> MoveItLikeTrajectory:
    """A MoveIt-like trajectory from ``q_start`` whose path is free of self / floor / cell
    collisions (``objects``: the node parameter's boxes, parts included) with ``margin_m``
    clearance (as a planner would give), from the first seed ``seed, seed + 1, ...`` that
    gives one."""
    from act_interface.collision import CollisionWorld
    key = (cfg.name, margin_m, objects)
    if key not in _WORLDS:
        _WORLDS[key] = CollisionWorld(cfg, objects=objects, margin_m=margin_m,
                                      include_parts=True)
    world = _WORLDS[key]
    for k in range(tries):
        rng = np.random.default_rng(seed + k)
        tr = moveit_like(cfg, waypoints_in_limits(cfg, q_start, rng, moving=moving),
                         scaling=scaling)
        if world.check_motion(lambda u, tr=tr: tr.spline(float(u))) is None:
            return tr
    raise RuntimeError(f'no collision-free trajectory in {tries} tries')


def goal_dict(tr, names, joints=None) -> dict:
    """The trajectory as the plain dict of a trajectory file (``actctl trajectory``)."""
    idx = list(range(tr.q.shape[1])) if joints is None else list(joints)
    return {'joint_names': [names[j] for j in idx],
            'points': [{'positions': tr.q[i, idx].tolist(), 'velocities': tr.qd[i, idx].tolist(),
                        'accelerations': tr.qdd[i, idx].tolist(), 'time_from_start': float(t)}
                       for i, t in enumerate(tr.times)]}


def curve_distance(dense, Q) -> float:
    """Largest distance (joint space, Euclidean) of the rows of ``Q`` from the curve through
    the rows of ``dense`` (each point projected onto the chords next to its nearest sample)."""
    from scipy.spatial import cKDTree
    _, idx = cKDTree(dense).query(Q)
    worst = 0.0
    for q, k in zip(Q, idx):
        best = np.linalg.norm(q - dense[k])
        for j in (k - 1, k + 1):
            if 0 <= j < len(dense):
                a, d = dense[k], dense[j] - dense[k]
                s = np.clip((q - a) @ d / max(d @ d, 1e-30), 0.0, 1.0)
                best = min(best, np.linalg.norm(q - (a + s * d)))
        worst = max(worst, best)
    return float(worst)
