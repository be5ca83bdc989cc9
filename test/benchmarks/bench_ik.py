"""IK benchmark, method of the TRAC-IK evaluation (Beeson & Ames 2015).

For each articulated robot: random joint configurations uniformly inside the (soft) joint
limits -> forward kinematics -> solve from the mid-range seed; success = a solution inside the
limits whose kept components meet 1e-5 m and 1e-5 rad.  Prints success rate, mean and p99 time
of ``Kinematics.ik`` and, as the baseline measured in the same run, a plain numerical solver
(Levenberg-Marquardt on Pinocchio with random restarts, 5 ms budget as TRAC-IK's default
timeout) on a subset; times are also given as ratios to the cost of one FK call.

Run:  python test/benchmarks/bench_ik.py [--n 10000] [--baseline-n 1000] [--seed 1]
Anchors (TRAC-IK paper): 99.17 % in 0.37 ms (UR5), 99.92 % in 0.28 ms (iiwa),
99.88 % in 0.37 ms (Panda).  Target here: >= 99.9 % on the 6- and 7-axis arms, mean <= 0.5 ms.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2]))

from act_interface.errors import ActError  # noqa: E402
from act_interface.kinematics import Kinematics  # noqa: E402
from act_interface.robot import ELBOW_FREE, load_config  # noqa: E402

TOL = 1e-5


def _ok(k, q, T, lim):
    pe, re = k.kept_error(q, T)
    inside = np.all(q >= lim[:, 0] - 1e-12) and np.all(q <= lim[:, 1] + 1e-12)
    return pe <= TOL and re <= TOL and inside


def run_ik(k, targets, seed_q, flag, elbows=None):
    lim = k.cfg.soft_limits
    times = np.empty(len(targets))
    ok = 0
    for i, T in enumerate(targets):
        e = 0.0 if elbows is None else elbows[i]
        t0 = time.perf_counter()
        try:
            r = k.ik(T, seed_q, flag, e)
            good = True
        except ActError:
            good = False
        times[i] = time.perf_counter() - t0
        ok += good and _ok(k, r.q, T, lim)
    return ok / len(targets), times


def run_baseline(k, targets, seed_q, budget_s=0.005, seed=0):
    """Numerical only: LM from the seed, then from random seeds until the budget is spent."""
    lim = k.cfg.soft_limits
    rng = np.random.default_rng(seed)
    times = np.empty(len(targets))
    ok = 0
    eye = np.eye(4)
    for i, T in enumerate(targets):
        t0 = time.perf_counter()
        s = seed_q
        good = False
        while True:
            q, _ = k._lm(s, T, None, eye, lim, iters=100)
            if _ok(k, q, T, lim):
                good = True
                break
            if time.perf_counter() - t0 > budget_s:
                break
            s = rng.uniform(lim[:, 0], lim[:, 1])
        times[i] = time.perf_counter() - t0
        ok += good
    return ok / len(targets), times


def run_track(k, rng, paths=40, steps=50, step_m=0.001):
    """ik_track along straight 50 mm lines from random configurations, 1 mm per call."""
    lim = k.cfg.soft_limits
    span = lim[:, 1] - lim[:, 0]
    times, ok = [], 0
    for _ in range(paths):
        q = rng.uniform(lim[:, 0] + 0.2 * span, lim[:, 1] - 0.2 * span)
        T = k.tcp_in_robot(q)
        d = rng.normal(size=3)
        d *= step_m / np.linalg.norm(d)
        e = k.elbow_angle(q) if k.n == 7 else None
        for _ in range(steps):
            T = T.copy()
            T[:3, 3] += d
            t0 = time.perf_counter()
            try:
                q = k.ik_track(T, q, elbow=e).q
                good = True
            except ActError:
                good = False
            times.append(time.perf_counter() - t0)
            ok += good and _ok(k, q, T, lim)
            if not good:
                break       # the line left the limits or the reach: the path ends here
    return ok / len(times), np.array(times)


def fk_cost(k, n=2000):
    q = k.cfg.home
    t0 = time.perf_counter()
    for _ in range(n):
        k.flange_in_base(q)
    return (time.perf_counter() - t0) / n


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--n', type=int, default=10000)
    ap.add_argument('--baseline-n', type=int, default=1000)
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--robots', nargs='*', default=['scara_4axis', 'articulated_5axis',
                                                    'articulated_6axis', 'articulated_7axis'])
    a = ap.parse_args()
    rows = []
    for name in a.robots:
        k = Kinematics(load_config(name))
        lim = k.cfg.soft_limits
        rng = np.random.default_rng(a.seed)
        qs = rng.uniform(lim[:, 0], lim[:, 1], size=(a.n, k.n))
        targets = [k.tcp_in_robot(q) for q in qs]
        mid = lim.mean(axis=1)
        fk = fk_cost(k)
        cases = [('ik', ELBOW_FREE if k.n == 7 else 0, None)]
        if k.n == 7:
            cases.append(('ik, elbow given', 0, [k.elbow_angle(q) for q in qs]))
        for label, flag, elbows in cases:
            succ, t = run_ik(k, targets, mid, flag, elbows)
            rows.append((name, label, a.n, succ, t.mean(), np.percentile(t, 99), fk))
        succ, t = run_track(k, np.random.default_rng(a.seed + 1))
        rows.append((name, 'ik_track, 1 mm steps', len(t), succ, t.mean(), np.percentile(t, 99),
                     fk))
        if a.baseline_n and k.n >= 6:
            succ, t = run_baseline(k, targets[:a.baseline_n], mid)
            rows.append((name, 'baseline: LM + restarts', a.baseline_n, succ, t.mean(),
                         np.percentile(t, 99), fk))
    print(f'IK benchmark (TRAC-IK method, tolerance {TOL:g} m / {TOL:g} rad, seed {a.seed})')
    hdr = (f'{"robot":<18} {"solver":<24} {"poses":>6} {"success %":>10} {"mean ms":>8} '
           f'{"p99 ms":>8} {"mean/FK":>8}')
    print(hdr)
    print('-' * len(hdr))
    for name, label, n, succ, mean, p99, fk in rows:
        print(f'{name:<18} {label:<24} {n:>6} {100 * succ:>10.2f} {mean * 1e3:>8.3f} '
              f'{p99 * 1e3:>8.3f} {mean / fk:>8.0f}')
    print('ik_track: success = calls answered within tolerance; a path (random 50 mm line) '
          'ends at its first refusal (joint limit or reach), which counts as one failure')
    base = {r[0]: r for r in rows if r[1].startswith('baseline')}
    for r in rows:
        if r[1] == 'ik' and r[0] in base:
            print(f'{r[0]}: ik mean time = {r[4] / base[r[0]][4]:.3f} x the baseline\'s, '
                  f'success {100 * r[3]:.2f} % vs {100 * base[r[0]][3]:.2f} %')


if __name__ == '__main__':
    main()
