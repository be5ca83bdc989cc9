"""``actctl robot-config URDF --base LINK --tip LINK [--gripper JOINT ...]``: a robot YAML with
every value derived from the URDF, commented, ready to edit (README "Your own arm").

The values are :func:`~act_interface.robot.load_config`'s defaults, with one exception: the
home.  The loader's default (0, or mid-range) can stand in the floor or stretch the arm into a
singularity (a UR arm at zero lies on the floor, stretched out), so the generator chooses one
among the zero pose and 3000 seeded configurations on a 15 deg grid within the soft limits:
of those free of collisions (self, and 20 mm above the floor, by the planning-time collision
world) with the flange, elbow and wrist points 150 mm above the floor, those whose distance to
a singularity (the smallest singular value of the flange Jacobian, translation scaled by the
reach; on a 7-axis arm also of its 6-joint sub-Jacobians) is at least 70 % of the best's and
whose smallest distance of any checked pair is 30 mm (or half the best's), the nearest to
zero (smallest sum of |q|) from which joint moves of 5 % of every axis' range, towards the
middle and away from it, are free of collisions.
"""

from __future__ import annotations

import json
import pathlib
import sys

import numpy as np

__all__ = ['add_parsers', 'choose_home', 'robot_config_text']

_HOME_SAMPLES = 3000
_HOME_GRID_DEG = 15.0
_HOME_FLOOR_MARGIN_M = 0.02
#: distance of every checked pair (self, floor) at home, at least, m
_HOME_CLEARANCE_M = 0.03
#: height of the flange, the elbow and the wrist above the floor at home, at least, m
_HOME_LIFT_M = 0.15
_SEED = 21
#: room to move from home, a share of each axis' range (the conformance kit steps 5 %)
_HOME_ROOM = 0.05
#: a candidate is far enough from a singularity with this share of the best's score
_HOME_GOOD_SHARE = 0.7


def choose_home(cfg) -> tuple[np.ndarray, str]:
    """A home for ``cfg`` (SI) and how it was chosen (the module docstring)."""
    from act_interface.collision import CollisionWorld
    from act_interface.kinematics import Kinematics
    from act_interface.robot import kind_of
    from act_interface.units import RAD_PER_DEG, REVOLUTE

    lim = cfg.joint_soft_limits
    rng = np.random.default_rng(_SEED)
    step = _HOME_GRID_DEG * RAD_PER_DEG
    rev = np.array([k == REVOLUTE for k in cfg.joint_kinds])
    lo, hi = np.maximum(lim[:, 0], -np.pi), np.minimum(lim[:, 1], np.pi)
    raw = lo + rng.random((_HOME_SAMPLES, cfg.axis_num)) * (hi - lo)
    grid = np.where(rev, np.clip(np.round(raw / step) * step, lim[:, 0], lim[:, 1]), raw)
    cands = np.vstack([cfg.home[None], grid])
    if not kind_of(cfg).keeps_rotation:           # Cartesian robots: mid-stroke is fine
        cands = cands[:1]
    kin = Kinematics(cfg)
    scale = np.ones(6)
    free, scores, clear = [], [], []
    with CollisionWorld(cfg, margin_m=_HOME_FLOOR_MARGIN_M) as world:
        reach = float(np.abs(cfg.cart_soft_limits).max())
        scale[:3] = 1.0 / max(reach, 1e-3)
        for q in cands:
            if world.check(q) is None and _lifted(kin, q):
                free.append(q)
                scores.append(_singularity_distance(kin.jacobian(q) * scale[:, None]))
                clear.append(world.clearance_at(q))
        if not free:
            return cfg.home, ('0 / mid-range: NO COLLISION-FREE HOME FOUND among the samples; '
                              'set one')
        scores, clear = np.array(scores), np.array(clear)
        good = np.flatnonzero((scores >= _HOME_GOOD_SHARE * scores.max())
                              & (clear >= min(_HOME_CLEARANCE_M, 0.5 * clear.max())))
        good = sorted(good.tolist(), key=lambda k: float(np.abs(free[k]).sum()))
        roomy = (k for k in good if _room_to_move(world, free[k], lim))
        best = free[next(roomy, good[0])]
    if np.array_equal(best, cfg.home):
        return best, 'the zero pose: collision-free, far from a singularity'
    return best, ('chosen by actctl robot-config: clear of collisions, flange, elbow and wrist '
                  '150 mm above the floor, far from a singularity, near zero')


def _room_to_move(world, q, lim) -> bool:
    """Joint moves of :data:`_HOME_ROOM` of each axis' range from ``q``, all axes at once,
    towards the middle of the ranges and away from it, are free of collisions."""
    towards = np.where(q < lim.mean(axis=1), 1.0, -1.0) * _HOME_ROOM * (lim[:, 1] - lim[:, 0])
    for d in (towards, -towards):
        end = np.clip(q + d, lim[:, 0], lim[:, 1])
        if world.check_motion(np.array([q, end])) is not None:
            return False
    return True


def _singularity_distance(J: np.ndarray) -> float:
    """The smallest singular value of the Jacobian, and on a redundant arm of each of its
    6-joint sub-Jacobians too (a 7-axis arm with J5 and J7 in line has a full-rank Jacobian,
    yet its wrist is singular)."""
    cols = J.shape[1]
    subsets = [list(range(cols))] + ([[k for k in range(cols) if k != drop]
                                      for drop in range(cols)] if cols > 6 else [])
    return min(float(np.linalg.svd(J[:, s], compute_uv=False)[-1]) for s in subsets)


def _lifted(kin, q) -> bool:
    """The flange (and the elbow and wrist points, where the arm names them) at least
    :data:`_HOME_LIFT_M` above the floor."""
    points = [kin.flange_in_base(q)[:3, 3]]
    if kin.has_sew_frames:
        points += kin.sew_points(q)[1:]
    return min(float(p[2]) for p in points) >= _HOME_LIFT_M


def robot_config_text(urdf: str, base: str, tip: str, gripper=(), kind: str | None = None,
                      name: str | None = None, packages: dict[str, str] | None = None,
                      pick_home: bool = True, srdf: str | None = None) -> str:
    """The commented YAML of an arm (raises :class:`~act_interface.errors.ConfigError` as
    :func:`~act_interface.robot.load_config` would)."""
    from act_interface.robot.loader import config_from_data
    from act_interface.robot.template import config_yaml

    urdf_path = pathlib.Path(urdf).expanduser().resolve()
    data: dict = {'urdf': str(urdf_path), 'frames': {'base_link': base, 'flange_link': tip}}
    if gripper:
        data['gripper'] = {'joints': list(gripper)}
    if kind:
        data['kind'] = kind
    if name:
        data['name'] = name
    if packages:
        data['packages'] = dict(packages)
    srdf_text = None
    if srdf:
        srdf_text = json.dumps(str(pathlib.Path(srdf).expanduser().resolve()))
        data['srdf'] = json.loads(srdf_text)
    cfg = config_from_data(data, pathlib.Path.cwd() / 'robot.yaml')
    notes = {}
    if pick_home:
        import dataclasses
        home, how = choose_home(cfg)
        cfg = dataclasses.replace(cfg, home=np.array(home))
        notes['home'] = how
    return config_yaml(cfg, json.dumps(str(urdf_path)), notes, packages, srdf_text)


def cmd_robot_config(args) -> int:
    packages = {}
    for item in args.package or ():
        pkg, sep, folder = item.partition('=')
        if not sep or not pkg or not folder:
            print(f'actctl robot-config: --package takes NAME=FOLDER (got {item!r})',
                  file=sys.stderr)
            return 2
        packages[pkg] = str(pathlib.Path(folder).expanduser().resolve())
    text = robot_config_text(args.urdf, args.base, args.tip, args.gripper or (), args.kind,
                             args.name, packages, pick_home=not args.no_home_search,
                             srdf=args.srdf)
    if args.output:
        pathlib.Path(args.output).write_text(text)
        print(f'actctl robot-config: wrote {args.output}', file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0


def add_parsers(sub) -> None:
    p = sub.add_parser('robot-config', help='a robot YAML derived from a URDF, commented',
                       description=__doc__.split('\n\n')[0])
    p.add_argument('urdf', help='the URDF file (run xacro first)')
    p.add_argument('--base', required=True, help='base link of the chain')
    p.add_argument('--tip', required=True, help='tip (flange) link of the chain')
    p.add_argument('--gripper', nargs='+', metavar='JOINT',
                   help='finger joints, the axis first (joints that mimic it are added)')
    p.add_argument('--kind', help='robot kind (default: from the chain)')
    p.add_argument('--name', help='robot name (default: the URDF robot name)')
    p.add_argument('--package', action='append', metavar='NAME=FOLDER',
                   help='where a package:// package lives (repeatable)')
    p.add_argument('--srdf', help='an SRDF whose <disable_collisions> pairs are not checked')
    p.add_argument('--no-home-search', action='store_true',
                   help='keep the default home (0, or mid-range)')
    p.add_argument('-o', '--output', help='write to this file instead of stdout')
    p.set_defaults(func=cmd_robot_config)
