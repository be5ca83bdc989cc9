"""IK benchmark, method of the TRAC-IK evaluation (Beeson & Ames 2015), TRAC-IK in the same run.

For each arm (the built-in SCARA, 5-, 6- and 7-axis and the third-party descriptions of
test/data/robots: UR5, xArm6, iiwa, Panda): random joint configurations uniformly inside the
soft joint limits (seeded) -> forward kinematics -> solve from the mid-range seed; success = a
solution inside the soft limits whose kept components meet 1e-5 m and 1e-5 rad.  Rows:

- ``ik``: ``Kinematics.ik`` with struct_flag 0 (7-axis: 0x40, swivel free, as TRAC-IK solves
  the pose only); the solver the arm got is printed (closed form or numerical);
- ``ik, elbow given``: 7-axis with the swivel of the sampled configuration;
- ``ik_track, 1 mm steps``: 50 mm lines from random configurations;
- ``TRAC-IK``: ``pytracik`` 0.0.3 on the same poses from the same seed, alternating with
  ``ik`` pose by pose (both see the same load of the shared machine),
  ``TRAC_IK(base, tip, urdf, 0.005, 1e-5, SolveType.Speed)`` (5 ms timeout, the ROS default),
  its joint limits set to the same soft limits; success checked by our FK as ours.

Run:  python test/benchmarks/bench_ik.py [--n 10000] [--trac-n 10000] [--n-elbow 1000] [--seed 1]
[--robots ...]
Target (issue 21): >= 99.9 % on every arm, mean <= 0.05 ms where a closed form applies and
<= 0.5 ms elsewhere, ahead of TRAC-IK on every arm in the same run.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys
import time

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from act_interface.errors import ActError  # noqa: E402
from act_interface.kinematics import Kinematics  # noqa: E402
from act_interface.robot import ELBOW_FREE, load_config  # noqa: E402

TOL = 1e-5
THIRD_PARTY = REPO / 'test' / 'data' / 'robots'
ROBOTS = ['scara_4axis', 'articulated_5axis', 'articulated_6axis', 'articulated_7axis',
          'ur5', 'xarm6', 'iiwa', 'panda']


def config_of(name: str):
    path = THIRD_PARTY / f'{name}.yaml'
    return load_config(str(path) if path.is_file() else name)


def _ok(k, q, T, lim):
    pe, re = k.kept_error(q, T)
    inside = np.all(q >= lim[:, 0] - 1e-12) and np.all(q <= lim[:, 1] + 1e-12)
    return pe <= TOL and re <= TOL and inside


def run_ik(k, targets, seed_q, flag, elbows=None):
    lim = k.cfg.joint_soft_limits
    times, cpu = np.empty(len(targets)), np.empty(len(targets))
    ok = 0
    for i, T in enumerate(targets):
        e = 0.0 if elbows is None else elbows[i]
        c0, t0 = time.process_time(), time.perf_counter()
        try:
            r = k.ik(T, seed_q, flag, e)
            good = True
        except ActError:
            good = False
        times[i], cpu[i] = time.perf_counter() - t0, time.process_time() - c0
        ok += good and _ok(k, r.q, T, lim)
    return ok / len(targets), times, cpu


def quaternion_xyzw(R) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) of a rotation matrix (Shepperd's method)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        return ((R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s,
                0.25 * s)
    i = int(np.argmax([R[0, 0], R[1, 1], R[2, 2]]))
    j, m = (i + 1) % 3, (i + 2) % 3
    s = 2.0 * math.sqrt(1.0 + R[i, i] - R[j, j] - R[m, m])
    v = [0.0, 0.0, 0.0]
    v[i] = 0.25 * s
    v[j] = (R[j, i] + R[i, j]) / s
    v[m] = (R[m, i] + R[i, m]) / s
    return v[0], v[1], v[2], (R[m, j] - R[j, m]) / s


class TracIk:
    """TRAC-IK (pytracik) on the flange poses of one arm, its limits = our soft limits."""

    def __init__(self, k):
        import pytracik

        cfg = k.cfg
        self._pt = pytracik
        self.solver = pytracik.TRAC_IK(cfg.base_link, cfg.flange_link,
                                       pathlib.Path(cfg.urdf_path).read_text(), 0.005, 1e-5,
                                       pytracik.SolveType.Speed)
        lim = cfg.joint_soft_limits
        pytracik.set_joint_limits(self.solver, lim[:, 0].copy(), lim[:, 1].copy())

    def __call__(self, T, seed):
        """``(q or None, seconds, CPU seconds of the process: TRAC-IK's two threads)``."""
        qx, qy, qz, qw = quaternion_xyzw(T[:3, :3])
        c0, t0 = time.process_time(), time.perf_counter()
        r = self._pt.ik(self.solver, seed, T[0, 3], T[1, 3], T[2, 3], qx, qy, qz, qw)
        dt, dc = time.perf_counter() - t0, time.process_time() - c0
        return (np.asarray(r[1:], dtype=float) if r[0] >= 0 else None), dt, dc


def run_side_by_side(k, targets, seed_q, flag, n_trac):
    """Ours and TRAC-IK on the same poses, alternating pose by pose, so that both see the
    same load of the shared machine: ``((success, times), (success, times))``."""
    lim = k.cfg.joint_soft_limits
    trac = TracIk(k) if n_trac else None
    seed = np.asarray(seed_q, dtype=float)
    ours_t, ours_c = np.empty(len(targets)), np.empty(len(targets))
    trac_t, trac_c = np.empty(n_trac), np.empty(n_trac)
    ours_ok = trac_ok = 0
    for i, T in enumerate(targets):
        c0, t0 = time.process_time(), time.perf_counter()
        try:
            r = k.ik(T, seed_q, flag, 0.0)
            good = True
        except ActError:
            good = False
        ours_t[i], ours_c[i] = time.perf_counter() - t0, time.process_time() - c0
        ours_ok += good and _ok(k, r.q, T, lim)
        if i < n_trac:
            q, trac_t[i], trac_c[i] = trac(T, seed)
            trac_ok += q is not None and _ok(k, q, T, lim)
    return ((ours_ok / len(targets), ours_t, ours_c),
            (trac_ok / max(1, n_trac), trac_t, trac_c))


def run_track(k, rng, paths=40, steps=50, step_m=0.001):
    """ik_track along straight 50 mm lines from random configurations, 1 mm per call."""
    lim = k.cfg.joint_soft_limits
    span = lim[:, 1] - lim[:, 0]
    times, cpu, ok = [], [], 0
    for _ in range(paths):
        q = rng.uniform(lim[:, 0] + 0.2 * span, lim[:, 1] - 0.2 * span)
        T = k.tcp_in_robot(q)
        d = rng.normal(size=3)
        d *= step_m / np.linalg.norm(d)
        e = k.elbow_angle(q) if k.n == 7 else None
        for _ in range(steps):
            T = T.copy()
            T[:3, 3] += d
            c0, t0 = time.process_time(), time.perf_counter()
            try:
                q = k.ik_track(T, q, elbow=e).q
                good = True
            except ActError:
                good = False
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
            ok += good and _ok(k, q, T, lim)
            if not good:
                break       # the line left the limits or the reach: the path ends here
    return ok / len(times), np.array(times), np.array(cpu)


def fk_cost(k, n=2000):
    q = k.cfg.home
    t0 = time.perf_counter()
    for _ in range(n):
        k.flange_in_base(q)
    return (time.perf_counter() - t0) / n


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--n', type=int, default=10000)
    ap.add_argument('--trac-n', type=int, default=10000, help='poses for TRAC-IK (0: none)')
    ap.add_argument('--n-elbow', type=int, default=1000,
                    help='poses of the 7-axis "elbow given" rows (the Panda\'s J7 search is slow)')
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--robots', nargs='*', default=ROBOTS)
    a = ap.parse_args()
    rows, solvers = [], {}
    for name in a.robots:
        k = Kinematics(config_of(name))
        solvers[name] = k.solver_name
        lim = k.cfg.joint_soft_limits
        rng = np.random.default_rng(a.seed)
        qs = rng.uniform(lim[:, 0], lim[:, 1], size=(a.n, k.n))
        targets = [k.tcp_in_robot(q) for q in qs]
        mid = lim.mean(axis=1)
        fk = fk_cost(k)
        flag = ELBOW_FREE if k.n == 7 else 0
        m_trac = min(a.trac_n, a.n) if k.n >= 6 else 0
        (succ, t, c), (tsucc, tt, tc) = run_side_by_side(k, targets, mid, flag, m_trac)
        rows.append(_row(name, 'ik', a.n, succ, t, c, fk))
        if k.n == 7:
            m = min(a.n, a.n_elbow)
            succ, t, c = run_ik(k, targets[:m], mid, 0, [k.elbow_angle(q) for q in qs[:m]])
            rows.append(_row(name, 'ik, elbow given', m, succ, t, c, fk))
        succ, t, c = run_track(k, np.random.default_rng(a.seed + 1))
        rows.append(_row(name, 'ik_track, 1 mm steps', len(t), succ, t, c, fk))
        if m_trac:
            rows.append(_row(name, 'TRAC-IK', m_trac, tsucc, tt, tc, fk))
        print(f'{name}: done', file=sys.stderr, flush=True)
    print(f'IK benchmark (TRAC-IK method, tolerance {TOL:g} m / {TOL:g} rad, seed {a.seed})')
    for name, s in solvers.items():
        print(f'solver {name}: {s}')
    hdr = (f'{"robot":<18} {"solver":<24} {"poses":>6} {"success %":>10} {"mean ms":>8} '
           f'{"p99 ms":>8} {"mean/FK":>8}')
    print(hdr)
    print('-' * len(hdr))
    for name, label, n, succ, mean, p99, fk, _, _ in rows:
        print(f'{name:<18} {label:<24} {n:>6} {100 * succ:>10.2f} {mean * 1e3:>8.3f} '
              f'{p99 * 1e3:>8.3f} {mean / fk:>8.0f}')
    print('ik_track: success = calls answered within tolerance; a path (random 50 mm line) '
          'ends at its first refusal (joint limit or reach), which counts as one failure')
    print('CPU per call (process time, all threads: TRAC-IK runs two; the load of the shared '
          'machine inflates it less than the wall time above)')
    for name, label, _, _, _, _, _, cmean, cp99 in rows:
        print(f'cpu {name:<18} {label:<24} mean {cmean * 1e3:8.3f} ms  p99 {cp99 * 1e3:8.3f} ms')
    trac = {r[0]: r for r in rows if r[1] == 'TRAC-IK'}
    for r in rows:
        if r[1] == 'ik' and r[0] in trac:
            b = trac[r[0]]
            closed = not solvers[r[0]].startswith('numerical')
            target = 0.05e-3 if closed else 0.5e-3
            holds = r[3] >= 0.999 and r[4] <= target and r[3] >= b[3] and r[4] < b[4]
            print(f'{r[0]}: ik mean time = {r[4] / b[4]:.3f} x TRAC-IK\'s, success '
                  f'{100 * r[3]:.2f} % vs {100 * b[3]:.2f} %; target {target * 1e3:g} ms '
                  f'({"closed form" if closed else "numerical"}): '
                  f'{"holds" if holds else "not met"}')
            cpu_holds = r[3] >= 0.999 and r[7] <= target and r[3] >= b[3] and r[7] < b[7]
            print(f'{r[0]}: ik CPU mean {r[7] * 1e3:.3f} ms = {r[7] / b[7]:.3f} x TRAC-IK\'s '
                  f'{b[7] * 1e3:.3f} ms; target {target * 1e3:g} ms on CPU time: '
                  f'{"holds" if cpu_holds else "not met"}')


def _row(name, label, n, succ, wall, cpu, fk):
    """One table row: wall mean and p99, FK cost, CPU mean and p99 (s)."""
    return (name, label, n, succ, wall.mean(), np.percentile(wall, 99), fk, cpu.mean(),
            np.percentile(cpu, 99))


if __name__ == '__main__':
    main()
