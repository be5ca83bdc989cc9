"""Cost of the planning-time collision world (act_interface.collision.CollisionWorld), per config.

Run as a script (``python test/benchmarks/bench_collision.py [--repeat N]``).  For each of the
seven configs it prints:

- ``check/s``: :meth:`CollisionWorld.check` on random configurations within the soft limits;
- for two paths, the samples the bound needs (1 deg | 2 mm per joint, 2 mm per link origin)
  and the wall time of ``check_motion`` (sampling and checking, one pose per sample):
  ``J1 180``: the first joint over 180 deg (-90 .. +90 from home, inside its soft limits),
  ``all 180``: every revolute joint over 180 deg at once (prismatic: 200 mm), clipped to the
  soft limits.

Median of ``--repeat`` runs, on whatever else the machine is running: figures, no assertions.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import statistics
import sys
import time

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[2]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from act_interface.collision import CollisionWorld  # noqa: E402
from act_interface.robot import available_configs, load_config  # noqa: E402


def paths(cfg):
    lo, hi = cfg.joint_soft_limits.T
    home = np.asarray(cfg.home, float)
    half = np.array([math.pi / 2 if k == 'revolute' else 0.1 for k in cfg.joint_kinds])
    j1 = np.zeros_like(home)
    j1[0] = half[0]
    return {'J1 180': [np.clip(home - j1, lo, hi), np.clip(home + j1, lo, hi)],
            'all 180': [np.clip(home - half, lo, hi), np.clip(home + half, lo, hi)]}


def timed(fn, repeat):
    out, times = None, []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, statistics.median(times)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--repeat', type=int, default=5)
    args = ap.parse_args(argv)
    print(f'{"config":<18} {"check/s":>8} | {"path":<8} {"samples":>7} {"check_motion":>13} '
          f'{"per sample":>10}')
    for name in available_configs():
        cfg = load_config(name)
        with CollisionWorld(cfg) as world:
            lim = cfg.joint_soft_limits
            qs = np.random.default_rng(0).uniform(lim[:, 0], lim[:, 1], size=(4000, cfg.axis_num))
            _, t = timed(lambda qs=qs: [world.check(q) for q in qs], args.repeat)
            rate = len(qs) / t
            for k, (label, wps) in enumerate(paths(cfg).items()):
                n = len(world.sample(wps))
                hit, t = timed(lambda wps=wps: world.check_motion(wps), args.repeat)
                head = f'{name:<18} {rate:>8.0f}' if k == 0 else ' ' * 27
                print(f'{head} | {label:<8} {n:>7} {t * 1e3:>10.1f} ms {t / n * 1e6:>7.1f} us'
                      + ('' if hit is None else f'   (first collision at '
                                                f'{hit.fraction * 100:.0f} %)'))
    return 0


if __name__ == '__main__':
    sys.exit(main())
