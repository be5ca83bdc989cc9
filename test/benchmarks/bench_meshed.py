"""Motion acceptance on meshed third-party arms: plan a PTP and check it for collisions, as the
motion queue does before it answers OK (pybullet_data's xArm6 and iiwa, example-robot-data's
UR5, from the YAML ``actctl robot-config`` writes).

Run as a script (``python test/benchmarks/bench_meshed.py [--repeat N]``).  Per arm: CPU time
(this thread), median and p99, of planning alone, planning + the swept collision check on the
meshes' convex hulls (what the node does), and, as the baseline of the same run, the same check
on the meshes' triangles (what it did before: Pinocchio's BVH models), over ``--repeat`` PTP
motions from home to seeded collision-free targets.  Target: acceptance (plan + check) under
5 ms.  No assertions: figures only.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import tempfile
import time

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[2]
for p in (REPO, REPO / 'test'):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

from arms import ARMS, generated_yaml  # noqa: E402

from act_interface.collision import CollisionWorld  # noqa: E402
from act_interface.kinematics import Kinematics  # noqa: E402
from act_interface.motion import MotionPlanner, MotionSettings  # noqa: E402
from act_interface.motion.collision import CollisionCheck  # noqa: E402
from act_interface.robot import load_config  # noqa: E402

TARGET_MS = 5.0


def _stat(values) -> tuple[float, float]:
    a = np.array(values) * 1e3
    return float(np.median(a)), float(np.percentile(a, 99))


def bench(arm: str, folder: pathlib.Path, repeat: int, baseline_repeat: int) -> str:
    cfg = load_config(str(generated_yaml(arm, folder)))
    planner = MotionPlanner(Kinematics(cfg), cfg)
    settings = MotionSettings.from_config(cfg, joint_speed_ratio=0.5, cart_speed_ratio=0.5)
    lim = cfg.joint_soft_limits
    rng = np.random.default_rng(7)
    with CollisionWorld(cfg) as world, CollisionWorld(cfg, mesh_hulls=False) as triangles:
        check = CollisionCheck(world, planner.joint_limits)
        before = CollisionCheck(triangles, planner.joint_limits)
        targets = []
        while len(targets) < repeat:
            q = cfg.home + 0.4 * (lim[:, 0] + rng.random(cfg.axis_num) * (lim[:, 1] - lim[:, 0])
                                  - cfg.home)
            if world.check(q) is None:
                targets.append(q)
        plan_s, accept_s, check_s, tri_s, hits = [], [], [], [], 0
        for k, q in enumerate(targets):
            c0 = time.thread_time()
            m = planner.ptp.plan(cfg.home, q, settings)
            c1 = time.thread_time()
            hit = check.first_collision(m)
            c2 = time.thread_time()
            plan_s.append(c1 - c0)
            check_s.append(c2 - c1)
            accept_s.append(c2 - c0)
            hits += hit is not None
            if k < baseline_repeat:
                c3 = time.thread_time()
                before.first_collision(m)
                tri_s.append(time.thread_time() - c3)
    (pm, pp), (am, ap), (cm, cp), (tm, tp) = (_stat(v) for v in (plan_s, accept_s, check_s,
                                                                   tri_s))
    ok = 'ok' if ap < TARGET_MS else ('median ok' if am < TARGET_MS else 'MISSED')
    return (f'meshed {arm} ptp: accept (plan + check) {am:.3f} / {ap:.3f} ms, plan {pm:.3f} / '
            f'{pp:.3f} ms, hull check {cm:.3f} / {cp:.3f} ms, triangle check (before) '
            f'{tm:.1f} / {tp:.1f} ms, {len(targets)} motions ({hits} colliding), target '
            f'{TARGET_MS:.1f} ms: {ok}')


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--repeat', type=int, default=100)
    ap.add_argument('--baseline-repeat', type=int, default=5)
    args = ap.parse_args()
    print(f'meshed arms: PTP acceptance, CPU ms median / p99 ({args.repeat} motions; the '
          f'triangle baseline over {args.baseline_repeat})')
    with tempfile.TemporaryDirectory() as tmp:
        for arm in ARMS:
            print(bench(arm, pathlib.Path(tmp), args.repeat, args.baseline_repeat), flush=True)


if __name__ == '__main__':
    main()
