"""Load a robot configuration: one YAML file per robot (``config/<name>.yaml``) plus its URDF.

The YAML holds what the ACT interface needs, in ACT units (deg, mm) so that a person can read
it.  Only ``urdf`` and the chain (``frames.base_link``, ``frames.flange_link``) are required;
every other value has a default derived from the URDF (:mod:`~act_interface.robot.defaults`).
:func:`load_config` validates everything, converts to SI and returns a frozen
:class:`~act_interface.robot.config.RobotConfig`.  Every problem raises
:class:`~act_interface.errors.ConfigError` naming the key (``joints[2].soft_limits``) or the
URDF element and the offending value.  The steps run in the order of the file: top level,
URDF and chain, kind, frames, cycle, joints, home, Cartesian limits, gripper, meshes.

Hard limits come from the URDF (``<limit lower upper>``; none for a continuous joint); the
YAML's soft limits must lie inside them.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
from numbers import Real
from typing import Literal, NoReturn, overload

import numpy as np
import yaml

from act_interface.errors import ConfigError
from act_interface.robot import defaults as dflt
from act_interface.robot.config import (
    CONFIG_DIR,
    CONFIG_NAMES,
    GripperSpec,
    JointSpec,
    RobotConfig,
)
from act_interface.robot.kinds import AXES_OF_KIND, KINDS, kind_of
from act_interface.robot.meshes import MeshResolver
from act_interface.robot.prepared import prepare_urdf
from act_interface.robot.srdf import read_disabled_pairs
from act_interface.robot.urdf import MOVABLE, UrdfError, UrdfJoint, UrdfTree, read_urdf
from act_interface.units import M_PER_MM, PRISMATIC, RAD_PER_DEG, REVOLUTE

__all__ = ['config_from_data', 'load_config']


class _Reader:
    """Typed access to a YAML mapping; every failure names the dotted key and the value."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str, value: object, reason: str) -> NoReturn:
        raise ConfigError(self.source, key, value, reason)

    def mapping(self, data, key: str, required: tuple[str, ...], optional: tuple[str, ...] = ()):
        if data is None and not required:
            return {}
        if not isinstance(data, dict):
            self.fail(key, data, 'must be a mapping')
        for k in required:
            if k not in data:
                self.fail(f'{key}.{k}' if key else k, None,
                          'missing key; required keys here: ' + ', '.join(required))
        allowed = set(required) | set(optional)
        for k in data:
            if k not in allowed:
                self.fail(f'{key}.{k}' if key else str(k), data[k],
                          'unknown key; valid keys here: ' + ', '.join(sorted(allowed)))
        return data

    def number(self, value, key: str, positive: bool = False, nonneg: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, Real):
            self.fail(key, value, 'must be a number')
        v = float(value)
        if not math.isfinite(v):
            self.fail(key, value, 'must be finite')
        if positive and v <= 0:
            self.fail(key, value, 'must be > 0')
        if nonneg and v < 0:
            self.fail(key, value, 'must be >= 0')
        return v

    def integer(self, value, key: str, minimum: int = 1) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, value, 'must be an integer')
        if value < minimum:
            self.fail(key, value, f'must be >= {minimum}')
        return int(value)

    @overload
    def string(self, value: object, key: str, allow_none: Literal[False] = False) -> str: ...
    @overload
    def string(self, value: object, key: str, allow_none: bool) -> str | None: ...

    def string(self, value: object, key: str, allow_none: bool = False) -> str | None:
        if value is None and allow_none:
            return None
        if not isinstance(value, str) or not value:
            self.fail(key, value, 'must be a non-empty string' + (' or null' if allow_none else ''))
        return value

    def pair(self, value, key: str) -> tuple[float, float]:
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            self.fail(key, value, 'must be a list [lower, upper]')
        lo = self.number(value[0], f'{key}[0]')
        hi = self.number(value[1], f'{key}[1]')
        if lo >= hi:
            self.fail(key, value, f'lower {lo:g} must be below upper {hi:g}')
        return lo, hi


_TOP_REQUIRED = ('urdf', 'frames')
_TOP_OPTIONAL = ('name', 'kind', 'axis_num', 'manufacturer', 'type', 'packages', 'srdf',
                 'cmd_cycle_ms', 'queue_depth', 'joints', 'home', 'cartesian', 'gripper')
_JOINT_KEYS = ('kind', 'unit', 'soft_limits', 'max_speed', 'min_accel_time', 'max_jerk',
               'max_effort')
_FRAME_KEYS = ('base_link', 'flange_link', 'shoulder_link', 'elbow_link', 'wrist_link')
_CART_KEYS = ('max_speed', 'min_accel_time', 'max_jerk', 'soft_limits')
_GRIP_KEYS = ('closed_mm', 'open_mm', 'max_speed_mm_s', 'max_force_n')
_UNIT_OF_KIND = {REVOLUTE: 'deg', PRISMATIC: 'mm'}
#: SI per YAML unit of a joint kind (rad per deg, m per mm)
_SI_PER_UNIT = {REVOLUTE: RAD_PER_DEG, PRISMATIC: M_PER_MM}


def _resolve(name_or_path: str) -> pathlib.Path:
    p = pathlib.Path(name_or_path)
    if p.suffix in ('.yaml', '.yml') or p.is_file():
        return p.resolve()
    if name_or_path not in CONFIG_NAMES and not (CONFIG_DIR / f'{name_or_path}.yaml').is_file():
        raise ConfigError(name_or_path, 'name', name_or_path,
                          'no such robot config; available: ' + ', '.join(CONFIG_NAMES)
                          + ', or a path to a robot YAML')
    return (CONFIG_DIR / f'{name_or_path}.yaml').resolve()


def _read_yaml(path: pathlib.Path, src: str):
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(src, '(file)', src, f'cannot read: {exc}') from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(src, '(file)', src, f'invalid YAML: {exc}') from None


def _path(value: str, yaml_path: pathlib.Path) -> pathlib.Path:
    """A path of the YAML: ``~`` expanded, relative to the YAML's folder."""
    return (yaml_path.parent / pathlib.Path(value).expanduser()).resolve()


def _urdf(data, path: pathlib.Path, r: _Reader) -> UrdfTree:
    urdf_rel = r.string(data['urdf'], 'urdf')
    urdf_path = _path(urdf_rel, path)
    if not urdf_path.is_file():
        r.fail('urdf', urdf_rel, f'URDF file not found at {urdf_path}')
    return read_urdf(urdf_path, r.source)


def _robot_kind(data, arm: list[UrdfJoint], chain_text: str, r: _Reader) -> tuple[str, int]:
    """The kind and axis count: given (checked against the chain) or derived from it."""
    kinds = dflt.chain_kinds(arm)
    pattern = ''.join('R' if k == REVOLUTE else 'P' for k in kinds)
    fits = dflt.kinds_of_pattern(kinds)
    if 'axis_num' in data:
        axis_num = r.integer(data['axis_num'], 'axis_num')
        if axis_num != len(kinds):
            r.fail('axis_num', axis_num, f'the chain {chain_text} has {len(kinds)} movable '
                   f'joints ({pattern})')
    if 'kind' not in data:
        if not fits:
            r.fail('frames', chain_text, f'the chain has the joint pattern {pattern or "none"} '
                   '(R revolute, P prismatic), which is none of the seven kinds: P, PP, PPP '
                   'cartesian, RRPR scara, 5-7 R articulated; pick another base or tip link')
        return fits[0], len(kinds)
    kind = r.string(data['kind'], 'kind')
    if kind not in KINDS:
        r.fail('kind', kind, 'must be one of ' + ', '.join(KINDS))
    if len(kinds) not in AXES_OF_KIND[kind]:
        r.fail('kind', kind, f'a {kind} robot has '
               + ' or '.join(str(a) for a in AXES_OF_KIND[kind]) + f' axes; the chain '
               f'{chain_text} has {len(kinds)} ({pattern})')
    if kind not in fits:
        r.fail('kind', kind, f'the chain {chain_text} has the joint pattern {pattern}; '
               + kind_of(kind, len(kinds)).joint_kinds_rule
               + (f' (the chain fits {fits[0]})' if fits else ''))
    return kind, len(kinds)


def _frames(data, spec, tree: UrdfTree, arm: list[UrdfJoint], r: _Reader) -> dict:
    frames = r.mapping(data['frames'], 'frames', _FRAME_KEYS[:2], _FRAME_KEYS[2:])
    fr = {}
    for k in _FRAME_KEYS:
        v = r.string(frames.get(k), f'frames.{k}', allow_none=k not in _FRAME_KEYS[:2])
        if v is not None:
            tree.check_link(v, f'frames.{k}')
        fr[k] = v
    sew = dflt.SEW_JOINTS.get(len(arm))
    for k, number in zip(('shoulder_link', 'elbow_link', 'wrist_link'), sew or ()):
        if k not in frames:                      # absent: derived; null: none
            fr[k] = arm[number - 1].child
    if spec.kind == 'articulated' and None in (fr['shoulder_link'], fr['elbow_link'],
                                               fr['wrist_link']):
        r.fail('frames', frames, 'an articulated arm needs shoulder_link, elbow_link and '
               'wrist_link (the posture bits; the 7-axis elbow swivel angle); leave them out '
               'for the defaults')
    return fr


def _joint(jd, i: int, uj: UrdfJoint, spec, r: _Reader) -> JointSpec:
    key = f'joints[{i}]'
    if isinstance(jd, dict) and 'name' in jd:
        jd = {k: v for k, v in jd.items() if k != 'name'}
    r.mapping(jd, key, (), _JOINT_KEYS)
    jkind = MOVABLE[uj.type]       # an arm joint: movable
    if 'kind' in jd:
        given = r.string(jd['kind'], f'{key}.kind')
        if given not in (REVOLUTE, PRISMATIC):
            r.fail(f'{key}.kind', given, f'must be {REVOLUTE} or {PRISMATIC}')
        if given != spec.joint_kinds[i]:
            r.fail(f'{key}.kind', given, spec.joint_kinds_rule)
        if given != jkind:
            r.fail(f'{key}.kind', given, f'the URDF joint {uj.name} is {uj.type}')
    unit = _UNIT_OF_KIND[jkind]
    if 'unit' in jd and jd['unit'] != unit:
        r.fail(f'{key}.unit', jd['unit'], f'a {jkind} joint is given in {unit}')
    scale = _SI_PER_UNIT[jkind]
    hlo, hhi = uj.lower, uj.upper
    if uj.type == 'continuous':
        hlo, hhi = -math.inf, math.inf
    elif not (math.isfinite(hlo) and math.isfinite(hhi) and hlo < hhi):
        raise ConfigError(r.source, f'{key}.name', uj.name,
                          f'the URDF joint {uj.name} ({uj.type}) needs <limit lower upper> '
                          f'with lower < upper (got {hlo} .. {hhi})')
    if 'soft_limits' in jd:
        lo, hi = r.pair(jd['soft_limits'], f'{key}.soft_limits')
        lo, hi = lo * scale, hi * scale
        if lo < hlo - 1e-12 or hi > hhi + 1e-12:
            r.fail(f'{key}.soft_limits', jd['soft_limits'],
                   f'must lie inside the URDF limits {hlo / scale:.6g} .. {hhi / scale:.6g} '
                   f'{unit}')
    elif uj.type == 'continuous':
        lo, hi = (-dflt.CONTINUOUS_SOFT_LIMIT_DEG * RAD_PER_DEG,
                  dflt.CONTINUOUS_SOFT_LIMIT_DEG * RAD_PER_DEG)
    else:
        lo, hi = hlo, hhi
    speed = (r.number(jd['max_speed'], f'{key}.max_speed', positive=True) * scale
             if 'max_speed' in jd else
             uj.velocity if dflt.is_finite_positive(uj.velocity) else dflt.DEFAULT_SPEED[jkind])
    acc_t = (r.number(jd['min_accel_time'], f'{key}.min_accel_time', positive=True)
             if 'min_accel_time' in jd else dflt.DEFAULT_MIN_ACCEL_TIME_S)
    max_jerk = (r.number(jd['max_jerk'], f'{key}.max_jerk', positive=True) * scale
                if 'max_jerk' in jd else dflt.jerk(speed, acc_t))
    effort = (r.number(jd['max_effort'], f'{key}.max_effort', positive=True)
              if 'max_effort' in jd else uj.effort)   # nan: derived by the caller
    return JointSpec(name=uj.name, kind=jkind, soft_lower=lo, soft_upper=hi, hard_lower=hlo,
                     hard_upper=hhi, max_speed=speed, min_accel_time=acc_t, max_jerk=max_jerk,
                     max_effort=effort)


def _joints(data, spec, arm: list[UrdfJoint], urdf_path, r: _Reader) -> list[JointSpec]:
    jl = data.get('joints')
    chain = ', '.join(j.name for j in arm)
    if jl is None:
        jl = [{} for _ in arm]
    if not isinstance(jl, list):
        r.fail('joints', jl, 'must be a list of joint mappings (ACT order J1..Jn)')
    if len(jl) != spec.axis_num:
        r.fail('joints', f'{len(jl)} joints', f'the chain has {spec.axis_num} movable '
               f'joints ({chain}): list that many, in that order, or leave joints out')
    for i, (jd, uj) in enumerate(zip(jl, arm)):
        name = jd.get('name', uj.name) if isinstance(jd, dict) else None
        if name is not None and name != uj.name:
            r.fail(f'joints[{i}].name', name, f'the chain from the base to the flange link has '
                   f'{uj.name} here (its movable joints in order: {chain})')
    joints = [_joint(jd, i, uj, spec, r) for i, (jd, uj) in enumerate(zip(jl, arm))]
    missing = [k for k, j in enumerate(joints) if not dflt.is_finite_positive(j.max_effort)]
    if missing:
        effort = dflt.default_effort(urdf_path, [j.name for j in joints], np.array(
            [[j.soft_lower, j.soft_upper] for j in joints]))
        joints = [dataclasses.replace(j, max_effort=float(effort[k])) if k in missing else j
                  for k, j in enumerate(joints)]
    return joints


def _home(data, joints: list[JointSpec], r: _Reader) -> np.ndarray:
    limits = np.array([[j.soft_lower, j.soft_upper] for j in joints])
    if 'home' not in data:
        return dflt.default_home(limits)
    home_raw = data['home']
    if not isinstance(home_raw, list) or len(home_raw) != len(joints):
        r.fail('home', home_raw, f'must be a list of {len(joints)} joint values')
    home = np.array([r.number(v, f'home[{i}]') * _SI_PER_UNIT[j.kind]
                     for i, (v, j) in enumerate(zip(home_raw, joints))])
    for i, (jv, j) in enumerate(zip(home, joints)):
        if not j.soft_lower <= jv <= j.soft_upper:
            r.fail(f'home[{i}]', home_raw[i], f'outside the soft limits of {j.name}')
    return home


def _cartesian(data, chain: list[UrdfJoint], joints: list[JointSpec], r: _Reader) -> dict:
    """The Cartesian speed, jerk, accel time and soft-limit box (SI), as RobotConfig fields."""
    cart = r.mapping(data.get('cartesian'), 'cartesian', (), _CART_KEYS)
    limits = np.array([[j.soft_lower, j.soft_upper] for j in joints])
    kinds = [j.kind for j in joints]
    d_speed = dflt.cartesian_speeds(chain, limits, kinds, np.array([j.max_speed for j in joints]))
    min_acc = (r.number(cart['min_accel_time'], 'cartesian.min_accel_time', positive=True)
               if 'min_accel_time' in cart else max(j.min_accel_time for j in joints))
    ms = r.mapping(cart.get('max_speed'), 'cartesian.max_speed', (),
                   ('translation_mm_s', 'rotation_deg_s'))
    max_speed = (r.number(ms['translation_mm_s'], 'cartesian.max_speed.translation_mm_s',
                          positive=True) * M_PER_MM if 'translation_mm_s' in ms else d_speed[0],
                 r.number(ms['rotation_deg_s'], 'cartesian.max_speed.rotation_deg_s',
                          positive=True) * RAD_PER_DEG if 'rotation_deg_s' in ms else d_speed[1])
    mj = r.mapping(cart.get('max_jerk'), 'cartesian.max_jerk', (),
                   ('translation_mm_s3', 'rotation_deg_s3'))
    max_jerk = (r.number(mj['translation_mm_s3'], 'cartesian.max_jerk.translation_mm_s3',
                         positive=True) * M_PER_MM if 'translation_mm_s3' in mj
                else dflt.jerk(max_speed[0], min_acc),
                r.number(mj['rotation_deg_s3'], 'cartesian.max_jerk.rotation_deg_s3',
                         positive=True) * RAD_PER_DEG if 'rotation_deg_s3' in mj
                else dflt.jerk(max_speed[1], min_acc))
    sl = r.mapping(cart.get('soft_limits'), 'cartesian.soft_limits', (), ('x', 'y', 'z'))
    box = dflt.cartesian_box(chain, limits) if len(sl) < 3 else np.zeros((3, 2))
    for k, a in enumerate('xyz'):
        if a in sl:
            box[k] = np.array(r.pair(sl[a], f'cartesian.soft_limits.{a}')) * M_PER_MM
    return dict(max_speed_cartesian=max_speed, min_accel_time_cartesian=min_acc,
                max_jerk_cartesian=max_jerk, cart_soft_limits=box)


def _gripper(data, arm_names: list[str], tree: UrdfTree, flange: str,
             r: _Reader) -> GripperSpec | None:
    if data.get('gripper') is None:
        return None
    g = r.mapping(data['gripper'], 'gripper', ('joints',), _GRIP_KEYS)
    gj = g['joints']
    if isinstance(gj, str):
        gj = [gj]
    if not isinstance(gj, list) or not gj:
        r.fail('gripper.joints', gj, 'must be a non-empty list of URDF joint names')
    below = tree.below(flange)
    for i, n in enumerate(gj):
        r.string(n, f'gripper.joints[{i}]')
        if n not in tree.joints:
            r.fail(f'gripper.joints[{i}]', n, 'no such joint in the URDF; joints: '
                   + ', '.join(tree.joints))
        uj = tree.joints[n]
        if uj.type != 'prismatic':
            r.fail(f'gripper.joints[{i}]', n, f'a gripper finger joint must be prismatic '
                   f'(the URDF joint is {uj.type})')
        if n in arm_names:
            r.fail(f'gripper.joints[{i}]', n, 'is an arm joint')
        if uj.child not in below:
            r.fail(f'gripper.joints[{i}]', n, f'the finger does not hang below the flange '
                   f'link {flange}')
    # joints that mimic the axis (transitively) move with it: they are fingers too
    names = list(gj)
    grew = True
    while grew:
        grew = False
        for j in tree.joints.values():
            if j.mimic and j.mimic[0] in names and j.name not in names and j.type == 'prismatic':
                names.append(j.name)
                grew = True
    axis = tree.joints[gj[0]]
    hlo, hhi = axis.lower, axis.upper
    if not (math.isfinite(hlo) and math.isfinite(hhi) and hlo < hhi):
        r.fail('gripper.joints[0]', gj[0], 'the finger joint needs <limit lower upper> in the '
               'URDF')
    near, far = (hlo, hhi) if abs(hlo) <= abs(hhi) else (hhi, hlo)
    closed = (r.number(g['closed_mm'], 'gripper.closed_mm') * M_PER_MM
              if 'closed_mm' in g else near)
    opened = (r.number(g['open_mm'], 'gripper.open_mm') * M_PER_MM if 'open_mm' in g else far)
    if closed == opened:
        r.fail('gripper.open_mm', g.get('open_mm', opened / M_PER_MM),
               'must differ from closed_mm')
    for k, v in (('closed_mm', closed), ('open_mm', opened)):
        if not hlo - 1e-12 <= v <= hhi + 1e-12:
            r.fail(f'gripper.{k}', g[k], f'outside the URDF limits of {gj[0]} '
                   f'{hlo / M_PER_MM:.6g} .. {hhi / M_PER_MM:.6g} mm')
    speed = (r.number(g['max_speed_mm_s'], 'gripper.max_speed_mm_s', positive=True) * M_PER_MM
             if 'max_speed_mm_s' in g else axis.velocity
             if dflt.is_finite_positive(axis.velocity) else dflt.DEFAULT_GRIPPER_SPEED)
    force = (r.number(g['max_force_n'], 'gripper.max_force_n', positive=True)
             if 'max_force_n' in g else axis.effort
             if dflt.is_finite_positive(axis.effort) else dflt.DEFAULT_GRIPPER_FORCE_N)
    return GripperSpec(joints=tuple(names), closed=closed, open=opened, max_speed=speed,
                       max_force=force)


def _packages(data, path: pathlib.Path, r: _Reader) -> dict[str, pathlib.Path]:
    pk = data.get('packages')
    if pk is None:
        return {}
    if not isinstance(pk, dict):
        r.fail('packages', pk, 'must be a mapping {package name: folder}')
    out = {}
    for name, folder in pk.items():
        r.string(folder, f'packages.{name}')
        out[str(name)] = _path(folder, path)
        if not out[str(name)].is_dir():
            r.fail(f'packages.{name}', folder, f'no such folder ({out[str(name)]})')
    return out


def _srdf(data, path: pathlib.Path, tree: UrdfTree, r: _Reader) -> tuple:
    if data.get('srdf') is None:
        return ()
    srdf = _path(r.string(data['srdf'], 'srdf'), path)
    return read_disabled_pairs(srdf, set(tree.links), r.source)


def load_config(name_or_path: str) -> RobotConfig:
    """Load and validate a robot configuration.

    :param name_or_path: one of :func:`~act_interface.robot.config.available_configs` or a
        path to a YAML file.
    :raises ConfigError: naming the bad key (or URDF element) and value.
    """
    path = _resolve(str(name_or_path))
    return config_from_data(_read_yaml(path, str(path)), path)


def config_from_data(data: object, path: pathlib.Path) -> RobotConfig:
    """:func:`load_config` of YAML content already read (``data``) as if it stood in the file
    ``path`` (relative paths start from its folder; errors name it)."""
    try:
        return _config(data, path)
    except UrdfError as exc:   # a link the config names, queried on the URDF's tree
        raise ConfigError(str(path), exc.key, exc.value, exc.reason) from None


def _config(data, path: pathlib.Path) -> RobotConfig:
    src = str(path)
    r = _Reader(src)
    r.mapping(data, '', _TOP_REQUIRED, _TOP_OPTIONAL)
    tree = _urdf(data, path, r)
    frames = r.mapping(data['frames'], 'frames', _FRAME_KEYS[:2], _FRAME_KEYS[2:])
    base = r.string(frames['base_link'], 'frames.base_link')
    flange = r.string(frames['flange_link'], 'frames.flange_link')
    chain = tree.chain(base, flange)
    arm = [j for j in chain if j.movable]
    for j in arm:
        if j.mimic is not None:
            r.fail('frames.flange_link', flange, f'joint {j.name} between {base} and {flange} '
                   f'mimics {j.mimic[0]}: an arm axis must be driven on its own (a mimic '
                   f'joint is supported in the gripper only)')
    chain_text = f'{base} -> {flange}'
    kind, axis_num = _robot_kind(data, arm, chain_text, r)
    spec = kind_of(kind, axis_num)
    fr = _frames(data, spec, tree, arm, r)
    name = r.string(data.get('name', tree.robot_name), 'name')
    manufacturer = r.string(data.get('manufacturer', 'unknown'), 'manufacturer')
    type_name = r.string(data.get('type', f'{tree.robot_name} ({axis_num}-axis {kind}, from '
                                          f'its URDF)'), 'type')
    cmd_cycle_ms = r.integer(data.get('cmd_cycle_ms', dflt.DEFAULT_CYCLE_MS), 'cmd_cycle_ms')
    queue_depth = r.integer(data.get('queue_depth', dflt.DEFAULT_QUEUE_DEPTH), 'queue_depth')
    joints = _joints(data, spec, arm, tree.path, r)
    home = _home(data, joints, r)
    cartesian = _cartesian(data, chain, joints, r)
    gripper = _gripper(data, [j.name for j in joints], tree, flange, r)
    disabled = _srdf(data, path, tree, r)
    assert tree.path is not None          # read_urdf sets it
    resolver = MeshResolver(tree.path, _packages(data, path, r), src)
    urdf_path = prepare_urdf(tree, base, resolver)
    return RobotConfig(
        name=name, kind=kind, axis_num=axis_num, joints=tuple(joints), gripper=gripper,
        urdf_path=urdf_path, base_link=fr['base_link'], flange_link=fr['flange_link'],
        shoulder_link=fr['shoulder_link'], elbow_link=fr['elbow_link'], wrist_link=fr['wrist_link'],
        home=home, cmd_cycle_ms=cmd_cycle_ms, queue_depth=queue_depth, manufacturer=manufacturer,
        type_name=type_name, source=src, urdf_source=tree.path,
        base_in_root=tree.transform(tree.chain(tree.root, base, 'frames.base_link',
                                               'frames.base_link')),
        disabled_collisions=disabled, **cartesian)
